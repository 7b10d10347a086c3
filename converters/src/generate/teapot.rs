//! The teapot scene: Newell's teapot (or any z-up patch set) standing on a
//! floor, the camera fitted to it.

use super::pieces::{bezier_object, ceramic, fill_light, floor, point_light, teapot_transform};
use glam::{DMat4, DVec3};
use patchtrace_model::{CameraData, MaterialData, PatchData, SceneData};

/// Axis-aligned bounds of the transformed control points (the convex hull
/// property makes them bounds of the surfaces); `None` if there are no finite
/// points.
fn world_bounds(patches: &[PatchData], transform: &DMat4) -> Option<([f64; 3], [f64; 3])> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for q in patches.iter().flat_map(|p| &p.points) {
        let p = transform
            .transform_point3(DVec3::new(q[0], q[1], q[2]))
            .to_array();
        if p.iter().all(|c| c.is_finite()) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
    }
    (lo[0] <= hi[0]).then_some((lo, hi))
}

/// Newell's teapot on a floor, in a 3/4 view from front-left-above.
///
/// `patches` are the z-up teapot patches (from [`crate::newell::parse_newell`]);
/// any z-up patch set works: the object is scaled by ¼, turned y-up
/// ((x, y, z) → (x, z, −y), so the spout points to +x), its lowest point is put
/// on the floor y = 0 at the origin, and the camera (aspect 1, yfov 0.6) is
/// placed just far enough for all control points to be in view with 10% to
/// spare.
/// One point light (≈ 2 lux on the object) and a weak directional fill.
pub fn teapot_scene(patches: Vec<PatchData>) -> SceneData {
    let unplaced = teapot_transform([0.0; 3], 0.0);
    let (lo, hi) = world_bounds(&patches, &unplaced).unwrap_or(([-1.0; 3], [1.0; 3]));
    // Centre the footprint on the origin and stand the lowest point on y = 0.
    let shift = [-0.5 * (lo[0] + hi[0]), -lo[1], -0.5 * (lo[2] + hi[2])];
    let transform = DMat4::from_translation(DVec3::from_array(shift)) * unplaced;
    let size = [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]];
    let radius = 0.5 * (size[0].powi(2) + size[1].powi(2) + size[2].powi(2)).sqrt();
    let centre = [0.0, 0.5 * size[1], 0.0];

    let yfov: f64 = 0.6;
    let (azimuth, elevation) = (35f64.to_radians(), 25f64.to_radians());
    let towards_eye = DVec3::new(
        -azimuth.sin() * elevation.cos(),
        elevation.sin(),
        azimuth.cos() * elevation.cos(),
    );
    let placed: Vec<DVec3> = patches
        .iter()
        .flat_map(|p| &p.points)
        .map(|q| transform.transform_point3(DVec3::new(q[0], q[1], q[2])))
        .collect();
    let view = CameraData::fit(
        &placed,
        DVec3::from_array(centre),
        towards_eye,
        yfov,
        1.0,
        1.1,
    );
    let key = [
        centre[0] + 1.2 * radius,
        centre[1] + 2.5 * radius,
        centre[2] + 2.0 * radius,
    ];

    SceneData {
        objects: vec![bezier_object("teapot", patches, 0, transform)],
        meshes: vec![floor("floor", 10.0 * radius, 0.0, 0.0, 0.0, 1)],
        materials: vec![
            ceramic(),
            MaterialData::diffuse("floor", [0.5, 0.5, 0.5], 0.8),
        ],
        camera: Some(view),
        lights: vec![point_light("key", key, centre, 1.0), fill_light()],
    }
}
