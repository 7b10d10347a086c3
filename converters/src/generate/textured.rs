//! The textured scene: a checker-mapped exact sphere, a wavy bicubic sheet
//! whose texture is tiled by `KHR_texture_transform`, and a floor mesh with
//! texture coordinates; the small textures are generated PNGs embedded in
//! the file.

use super::pieces::{bezier_object, fill_light, floor, point_light, GAP};
use super::png::png_rgb8;
use super::quadrics::sphere_patches;
use glam::{DMat4, DVec3};
use patchtrace_model::{
    CameraData, FilterData, ImageData, MaterialData, PatchData, SceneData, TextureData,
    TextureTransformData, WrapData,
};

/// A `n × n` checker of texels `a` and `b` (`a` at the top-left), as PNG.
pub fn checker_png(n: u32, a: [u8; 3], b: [u8; 3]) -> Vec<u8> {
    let pixels: Vec<[u8; 3]> = (0..n * n)
        .map(|k| if (k % n + k / n) & 1 == 0 { a } else { b })
        .collect();
    png_rgb8(n, n, &pixels)
}

/// A PNG image named `name`.
fn png(name: &str, bytes: Vec<u8>) -> ImageData {
    ImageData {
        name: name.to_string(),
        mime_type: "image/png".to_string(),
        bytes,
    }
}

/// An upright bicubic sheet facing +z, 3 m wide and 1.5 m tall, its base
/// on the floor, waving in depth about z = `z`.
fn wavy_sheet(z: f64) -> PatchData {
    let wave = [0.0, 0.35, -0.35, 0.0];
    let mut points = Vec::with_capacity(16);
    for j in 0..4 {
        for (i, dz) in wave.iter().enumerate() {
            points.push([-1.5 + i as f64, GAP + 0.5 * j as f64, z + dz, 1.0]);
        }
    }
    PatchData {
        degree: (3, 3),
        points,
        trim: Vec::new(),
    }
}

/// The textured scene (see the module's documentation). Materials: 0 the
/// sphere's checker (8 × 8 texels, nearest, so the squares stay sharp), 1
/// the sheet's checker (4 × 4 texels, bilinear, tiled 3 × 2 and shifted by
/// its transform, mirrored along s), 2 the floor's (2 × 2 texels, nearest,
/// its texture coordinates running to 8 across it).
pub fn textured_scene() -> SceneData {
    let sphere_centre = [-0.55, 0.5 + GAP, 0.1];
    let sphere = bezier_object(
        "checker sphere",
        sphere_patches(0.5),
        0,
        DMat4::from_translation(DVec3::from_array(sphere_centre)),
    );
    let sheet = bezier_object("wavy sheet", vec![wavy_sheet(-1.0)], 1, DMat4::IDENTITY);
    let mut ground = floor("floor", 2.0, 0.0, 0.0, 0.0, 2);
    ground.texcoords = vec![[0.0, 0.0], [0.0, 8.0], [8.0, 8.0], [8.0, 0.0]];

    let nearest = |image| TextureData {
        filter: FilterData::Nearest,
        ..TextureData::new(image)
    };
    let mut checker = MaterialData::diffuse("checker", [1.0; 3], 0.4);
    checker.textures.base_color = Some(nearest(png(
        "checker",
        checker_png(8, [235, 225, 200], [170, 40, 35]),
    )));
    let mut tiles = MaterialData::diffuse("tiles", [1.0; 3], 0.6);
    tiles.textures.base_color = Some(TextureData {
        wrap: [WrapData::MirroredRepeat, WrapData::Repeat],
        transform: Some(TextureTransformData {
            offset: [0.25, 0.0],
            rotation: 0.0,
            scale: [3.0, 2.0],
        }),
        ..TextureData::new(png("tiles", checker_png(4, [240, 200, 60], [40, 110, 130])))
    });
    let mut ground_material = MaterialData::diffuse("floor", [1.0; 3], 0.8);
    ground_material.textures.base_color = Some(nearest(png(
        "floor",
        checker_png(2, [200, 200, 200], [90, 90, 90]),
    )));

    let points: Vec<DVec3> = [&sphere, &sheet]
        .iter()
        .flat_map(|o| {
            let m = DMat4::from_cols_array(&o.transform);
            o.surfaces.iter().flat_map(move |s| match s {
                patchtrace_model::SurfaceData::Bezier(p) => p
                    .points
                    .iter()
                    .map(|q| m.transform_point3(DVec3::new(q[0], q[1], q[2])))
                    .collect::<Vec<_>>(),
                patchtrace_model::SurfaceData::Nurbs(_) => Vec::new(),
            })
        })
        .collect();
    let centre = DVec3::new(0.0, 0.6, -0.3);
    let towards_eye = DVec3::new(0.35, 0.45, 1.0).normalize();
    let camera = CameraData::fit(&points, centre, towards_eye, 0.6, 4.0 / 3.0, 1.1);
    SceneData {
        objects: vec![sphere, sheet],
        meshes: vec![ground],
        materials: vec![checker, tiles, ground_material],
        camera: Some(camera),
        lights: vec![
            point_light("key", [1.5, 3.0, 2.5], [0.0, 0.5, 0.0], 1.0),
            fill_light(),
        ],
    }
}
