//! Building plain scene data (what the writers take) from bare surfaces.

use super::build::SceneBuilder;
use super::error::WriteError;
use super::types::{Camera, Material};
use glam::{DMat4, DVec3};
use patchtrace_model::{
    CameraData, LightData, LightKind, MaterialData, ObjectData, SceneData, SurfaceData,
};

pub use patchtrace_model::Z_UP_TO_Y_UP;

/// Vertical field of view of the framing camera, radians.
const FRAMING_YFOV: f64 = 0.7;

/// A ready-to-render scene around bare surfaces (a patch file): one object
/// `name` placed by `transform` (column-major), the default material
/// ([`Material::default`]), a camera framing it from the front-left-above
/// with y up ([`Camera::framing`]) and a white directional key light from
/// above the camera's side.
///
/// ```
/// use patchtrace::scene::{scene_data_from_surfaces, Z_UP_TO_Y_UP};
/// use patchtrace_model::{PatchData, SurfaceData};
/// let s = SurfaceData::Bezier(PatchData {
///     degree: (1, 1),
///     points: vec![[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0], [0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 1.0]],
///     trim: Vec::new(),
/// });
/// let d = scene_data_from_surfaces("square", vec![s], Z_UP_TO_Y_UP).unwrap();
/// assert_eq!(d.objects.len(), 1);
/// assert!(d.camera.is_some() && d.lights.len() == 1);
/// ```
///
/// # Errors
/// [`WriteError::Surface`] when a surface is invalid.
pub fn scene_data_from_surfaces(
    name: &str,
    surfaces: Vec<SurfaceData>,
    transform: [f64; 16],
) -> Result<SceneData, WriteError> {
    let m = DMat4::from_cols_array(&transform);
    let mut b = SceneBuilder::new(vec![Material::default()]);
    for (k, s) in surfaces.iter().enumerate() {
        b.add_surface(s, &m, 0, name)
            .map_err(|error| WriteError::Surface {
                what: format!("surface {k}"),
                error,
            })?;
    }
    let bounds = b.scene.bounds();
    let cam = Camera::framing(&bounds, FRAMING_YFOV);
    let d = Material::default();
    let light_dir = DVec3::new(1.0, -2.0, -1.5).normalize();
    Ok(SceneData {
        objects: vec![ObjectData {
            name: name.to_string(),
            surfaces,
            material: 0,
            transform,
            instances: Vec::new(),
        }],
        meshes: Vec::new(),
        materials: vec![MaterialData {
            name: d.name,
            base_color: d.base_color.to_array(),
            metallic: d.metallic,
            roughness: d.roughness,
            transmission: d.transmission,
            ior: d.ior,
            thickness: d.thickness,
            emissive: [0.0; 3],
            textures: patchtrace_model::MaterialTextures::default(),
        }],
        camera: Some(CameraData {
            eye: cam.position.to_array(),
            target: bounds.center().to_array(),
            up: cam.up.to_array(),
            yfov: FRAMING_YFOV,
            aspect: 4.0 / 3.0,
        }),
        lights: vec![LightData {
            name: "key".into(),
            kind: LightKind::Directional {
                direction: light_dir.to_array(),
            },
            color: [1.0, 1.0, 1.0],
            intensity: 3.0,
        }],
    })
}

/// Give `scene` the camera and key light [`scene_data_from_surfaces`] gives
/// a patch file, framing every placement of every object (a converted CAD
/// model: `patchtrace convert step`).
///
/// # Errors
/// [`WriteError::Surface`] when a surface is invalid.
pub fn frame_scene_data(scene: &mut SceneData) -> Result<(), WriteError> {
    let mut b = SceneBuilder::new(vec![Material::default()]);
    for o in &scene.objects {
        for placement in std::iter::once(&o.transform).chain(&o.instances) {
            let m = DMat4::from_cols_array(placement);
            for (k, s) in o.surfaces.iter().enumerate() {
                b.add_surface(s, &m, 0, &o.name)
                    .map_err(|error| WriteError::Surface {
                        what: format!("surface {k} of object {}", o.name),
                        error,
                    })?;
            }
        }
    }
    let bounds = b.scene.bounds();
    let cam = Camera::framing(&bounds, FRAMING_YFOV);
    let light_dir = DVec3::new(1.0, -2.0, -1.5).normalize();
    scene.camera = Some(CameraData {
        eye: cam.position.to_array(),
        target: bounds.center().to_array(),
        up: cam.up.to_array(),
        yfov: FRAMING_YFOV,
        aspect: 4.0 / 3.0,
    });
    scene.lights = vec![LightData {
        name: "key".into(),
        kind: LightKind::Directional {
            direction: light_dir.to_array(),
        },
        color: [1.0, 1.0, 1.0],
        intensity: 3.0,
    }];
    Ok(())
}
