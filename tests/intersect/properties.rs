//! Property tests tying the methods together: on random rational patches
//! (weights spanning 1e-3..1e3 on one patch) and
//! coherent rays, the hybrid (full and simple Newton) finds the same closest
//! hits as pure Bézier clipping, and any-hit agrees with closest-hit.

use glam::DVec3;
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Hit, Method, TraceContext};
use patchtrace::geometry::Ray;
use patchtrace::intersect::NewtonVariant;
use patchtrace::scene::Scene;
use patchtrace::surface::RationalBezierPatch;
use proptest::prelude::*;

/// A wavy, possibly folded rational patch of degree (n, m).
fn patch_strategy() -> impl Strategy<Value = RationalBezierPatch> {
    (1usize..=4, 1usize..=4).prop_flat_map(|(n, m)| {
        let k = (n + 1) * (m + 1);
        (
            prop::collection::vec((-0.3f64..0.3, -0.3f64..0.3, -0.8f64..0.8, -3.0f64..3.0), k),
            Just((n, m)),
        )
            .prop_map(|(c, (n, m))| {
                let pts: Vec<[f64; 4]> = c
                    .iter()
                    .enumerate()
                    .map(|(q, &(dx, dy, z, lw))| {
                        let (i, j) = (q % (n + 1), q / (n + 1));
                        [
                            2.0 * i as f64 / n as f64 - 1.0 + dx,
                            2.0 * j as f64 / m as f64 - 1.0 + dy,
                            z,
                            10f64.powf(lw),
                        ]
                    })
                    .collect();
                RationalBezierPatch::from_euclidean(n, m, &pts).unwrap()
            })
    })
}

/// A short scanline: rays from one eye towards points marching across the patch.
fn scanline_strategy() -> impl Strategy<Value = Vec<Ray>> {
    (
        -1.0f64..1.0,
        -1.0f64..1.0,
        0.3f64..1.0,
        -1.2f64..1.2,
        -1.2f64..1.2,
        0.01f64..0.2,
        0.0f64..std::f64::consts::TAU,
    )
        .prop_map(|(ex, ey, ez, tx, ty, step, ang)| {
            let eye = DVec3::new(ex, ey, ez).normalize() * 4.0;
            let dir = DVec3::new(ang.cos(), ang.sin(), 0.0);
            (0..8)
                .map(|k| {
                    let target = DVec3::new(tx, ty, 0.0) + dir * (step * k as f64);
                    Ray::new(eye, target - eye)
                })
                .collect()
        })
}

fn trace(
    scene: &Scene,
    method: Method,
    newton: NewtonVariant,
    rays: &[Ray],
) -> (ExactAccel, Vec<Option<Hit>>) {
    let accel = ExactAccel::new(
        scene,
        ExactOptions {
            method,
            tolerance: 1e-10,
            newton,
            ..ExactOptions::default()
        },
    );
    let mut hits = vec![None; rays.len()];
    accel.closest_hits(rays, &mut hits, &mut TraceContext::default());
    (accel, hits)
}

/// |cos| between the ray and the exact normal at a hit.
fn incidence(scene: &Scene, ray: &Ray, h: &Hit) -> f64 {
    let patchtrace::accel::Prim::Patch(p) = h.prim else {
        return 1.0;
    };
    let n = scene.patches[p as usize].patch.normal(h.u, h.v);
    n.dot(ray.d.normalize()).abs()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, ..ProptestConfig::default() })]

    #[test]
    fn hybrid_equals_clipping(patch in patch_strategy(), rays in scanline_strategy()) {
        let scene = Scene::from_patches(vec![patch]);
        let (clip, reference) = trace(&scene, Method::Clip, NewtonVariant::Full, &rays);
        for variant in [NewtonVariant::Full, NewtonVariant::Simple] {
            let (_, hits) = trace(&scene, Method::Hybrid, variant, &rays);
            for (k, (a, b)) in reference.iter().zip(&hits).enumerate() {
                match (a, b) {
                    (Some(a), Some(b)) => {
                        if incidence(&scene, &rays[k], a) < 1e-3 || incidence(&scene, &rays[k], b) < 1e-3 {
                            continue; // tangent within tolerance
                        }
                        prop_assert!((a.t - b.t).abs() <= 1e-8 * a.t, "{variant:?} ray {k}: t {} vs {}", a.t, b.t);
                    }
                    (None, None) => {}
                    (Some(h), None) | (None, Some(h)) => {
                        prop_assert!(incidence(&scene, &rays[k], h) < 1e-3, "{variant:?} ray {k}: hit/miss differ at a transversal hit {h:?}");
                    }
                }
            }
        }
        // Any-hit agrees with closest-hit.
        let mut ctx = TraceContext::default();
        for (r, h) in rays.iter().zip(&reference) {
            let occluded = clip.occluded(r, &mut ctx);
            match h {
                Some(h) if incidence(&scene, r, h) >= 1e-3 => prop_assert!(occluded),
                None => prop_assert!(!occluded, "occluded but no closest hit"),
                _ => {}
            }
        }
    }
}
