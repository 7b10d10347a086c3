//! Scenes built from plain patch data, the Euclidean control nets the
//! brute-force finder reads, and the standard setups: the exact sphere and
//! torus (1, 0.4), scaled and moved, with their engine and reference.

use super::engine::Engine;
use super::method::MethodUnderTest;
use super::reference::{Sphere, Torus};
use glam::DVec3;
use patchtrace::scene::Scene;
use patchtrace::surface::RationalBezierPatch;
use patchtrace_converters::generate::{sphere_patches, torus_patches};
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

/// The paper's Cv, the library default.
pub const TOL: f64 = 1e-4;
pub const BIG: f64 = 1.0;
pub const SMALL: f64 = 0.4;

pub fn sphere_setup(method: &MethodUnderTest, s: f64, c: DVec3, tol: f64) -> (Engine, Sphere) {
    let scene = scene_of(&sphere_patches(1.0), |p| c + s * p);
    let sph = Sphere { c, r: s };
    let mut e = Engine::new(method, &scene, tol, s);
    e.dist = Some(Box::new(move |p: DVec3| {
        ((p - sph.c).length() - sph.r).abs()
    }));
    (e, sph)
}

pub fn torus_setup(method: &MethodUnderTest, s: f64, c: DVec3, tol: f64) -> (Engine, Torus) {
    let scene = scene_of(&torus_patches(BIG, SMALL), |p| c + s * p);
    let tor = Torus {
        c,
        big: s * BIG,
        r: s * SMALL,
    };
    let mut e = Engine::new(method, &scene, tol, s * (BIG + SMALL));
    e.dist = Some(Box::new(move |p: DVec3| tor.sdf(p).abs()));
    (e, tor)
}
