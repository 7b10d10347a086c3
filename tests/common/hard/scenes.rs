//! Scenes built from plain patch data, and the Euclidean control nets the
//! brute-force finder reads.

use glam::DVec3;
use patchtrace::scene::Scene;
use patchtrace::surface::RationalBezierPatch;
use patchtrace_model::PatchData;

/// A scene with one Bézier surface per patch, every control point mapped by
/// `map` (weights unchanged: an affine map of the Euclidean points is exact
/// for rational patches).
pub fn scene_of(patches: &[PatchData], map: impl Fn(DVec3) -> DVec3) -> Scene {
    Scene::from_patches(
        patches
            .iter()
            .map(|pd| {
                let pts: Vec<[f64; 4]> = pd
                    .points
                    .iter()
                    .map(|p| {
                        let q = map(DVec3::new(p[0], p[1], p[2]));
                        [q.x, q.y, q.z, p[3]]
                    })
                    .collect();
                RationalBezierPatch::from_euclidean(pd.degree.0, pd.degree.1, &pts).unwrap()
            })
            .collect(),
    )
}

/// The Euclidean `[x, y, z, w]` control points of every patch of a scene (for
/// the brute-force finder, which never sees the library's types).
pub fn euclid_nets(scene: &Scene) -> Vec<(usize, usize, Vec<[f64; 4]>)> {
    scene
        .patches
        .iter()
        .map(|p| {
            let (n, m) = p.patch.degree();
            (n, m, p.patch.euclidean_points())
        })
        .collect()
}
