//! The gallery scene (the paper's Fig. 11, [`gallery_scene`]): a teapot,
//! rings and a glass sphere before a backdrop of curved NURBS mirrors, and
//! the curved mirror panel itself.

use super::pieces::{
    bezier_object, ceramic, copper, floor, gold, point_light, silver, teapot_transform, GAP,
};
use super::quadrics::sphere_patches;
use super::rings::Ring;
use glam::{DMat4, DVec3};
use patchtrace_model::{
    CameraData, MaterialData, NurbsData, ObjectData, PatchData, SceneData, SurfaceData,
};

/// One curved mirror of [`gallery_scene`], in its own frame: a bicubic NURBS
/// surface `width` wide (x from −width/2 to width/2, along u) and `height`
/// tall (y from 0, along v), bowing up to `bow` towards +z (its front).
///
/// 5 × 4 control points, knots u = [0,0,0,0,½,1,1,1,1] (one interior knot, so
/// two Bézier pieces across) and v = [0,0,0,0,1,1,1,1]. The control points
/// sit over the Greville abscissae, bowed parabolically (a gentle cylinder
/// across, a quarter of the bow upright); the middle column has weight 1.25 to
/// make the surface genuinely rational.
fn curved_mirror(width: f64, height: f64, bow: f64) -> NurbsData {
    let greville_u: [f64; 5] = [0.0, 1.0 / 6.0, 0.5, 5.0 / 6.0, 1.0];
    let greville_v: [f64; 4] = [0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0];
    let mut points = Vec::with_capacity(20);
    for &t in &greville_v {
        for (i, &s) in greville_u.iter().enumerate() {
            let across = 1.0 - (2.0 * s - 1.0).powi(2);
            let upright = 1.0 - (2.0 * t - 1.0).powi(2);
            let z = bow * (across + 0.25 * upright);
            let w = if i == 2 { 1.25 } else { 1.0 };
            points.push([width * (s - 0.5), height * t, z, w]);
        }
    }
    NurbsData {
        degree: (3, 3),
        count: (5, 4),
        knots_u: vec![0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0],
        knots_v: vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
        points,
        trim: Vec::new(),
    }
}

/// The paper's Fig. 11: a teapot, rings and a glass sphere before a backdrop
/// of 14 curved bicubic NURBS mirrors.
///
/// The mirrors (see `curved_mirror`: 5 × 4 control points, one interior knot
/// in u, slightly rational, gently bowed towards the objects) stand in two
/// rows of 7 along an arc of radius 2.4 around the objects, each facing the
/// arc's centre. `teapot` are the z-up teapot patches. The sphere is an exact
/// 8-patch sphere of solid glass (ior 1.5). Camera aspect 4:3.
pub fn gallery_scene(teapot: Vec<PatchData>) -> SceneData {
    const FLOOR: usize = 0;
    const MIRROR: usize = 1;
    const CERAMIC: usize = 2;
    const GLASS: usize = 3;
    const GOLD: usize = 4;
    const SILVER: usize = 5;
    const COPPER: usize = 6;

    let (radius, width, height, gap) = (2.4, 0.72, 0.72, 0.03);
    let panel = curved_mirror(width, height, 0.06);
    let step = (width + gap) / radius;
    let centre = [0.0, 0.0, -0.3];
    let mut objects = Vec::new();
    for row in 0..2 {
        for col in 0..7 {
            // Column angle, 0 straight behind the objects (−z).
            let alpha = (col as f64 - 3.0) * step;
            let base = [
                centre[0] + radius * alpha.sin(),
                GAP + row as f64 * (height + gap),
                centre[2] - radius * alpha.cos(),
            ];
            // rotation_y(−α) takes the panel's front (+z) to (−sin α, 0, cos α),
            // towards the arc's centre.
            objects.push(ObjectData {
                name: format!("mirror{}", row * 7 + col),
                surfaces: vec![SurfaceData::Nurbs(panel.clone())],
                material: MIRROR,
                transform: (DMat4::from_translation(DVec3::from_array(base))
                    * DMat4::from_rotation_y(-alpha))
                .to_cols_array(),
                instances: Vec::new(),
            });
        }
    }
    objects.push(bezier_object(
        "teapot",
        teapot,
        CERAMIC,
        teapot_transform([0.05, 0.0, -0.35], -0.3),
    ));
    let sphere_radius = 0.24;
    objects.push(bezier_object(
        "glass sphere",
        sphere_patches(sphere_radius),
        GLASS,
        DMat4::from_translation(DVec3::new(-0.95, sphere_radius + GAP, 0.35)),
    ));
    let rings = [
        Ring::standing(0.2, 0.035, 0.95, 0.4, -0.5, GOLD),
        Ring::lying(0.16, 0.03, 0.2, 0.0, 0.55, SILVER),
        Ring::standing(0.13, 0.025, -0.3, 0.75, 0.9, COPPER),
    ];
    objects.extend(
        rings
            .iter()
            .enumerate()
            .map(|(k, ring)| ring.object(&format!("ring{k}"))),
    );
    let target = [0.0, 0.4, 0.0];
    SceneData {
        objects,
        meshes: vec![floor("floor", 6.0, 0.0, 0.0, 0.0, FLOOR)],
        materials: vec![
            MaterialData::diffuse("floor", [0.45, 0.42, 0.4], 0.7),
            MaterialData::mirror("mirror", [0.95, 0.95, 0.95]),
            ceramic(),
            MaterialData::glass("glass", 1.5),
            gold(),
            silver(),
            copper(),
        ],
        camera: Some(CameraData::y_up(
            [0.0, 1.6, 3.9],
            [0.0, 0.55, -0.6],
            0.6,
            4.0 / 3.0,
        )),
        lights: vec![
            point_light("key", [1.2, 2.7, 2.3], target, 1.0),
            point_light("fill", [-1.8, 2.0, 1.6], target, 0.5),
        ],
    }
}
