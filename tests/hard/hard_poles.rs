//! Hard cases: poles and collapsed edges. Rays aimed exactly at the sphere's
//! poles and at the teapot's knob top and bottom centre (collapsed rows of
//! their patches) from directions spread over the hemisphere, down to 1e-3
//! above the tangent plane: the hit must be the pole, and the shading normal
//! unit, outward and the pole's own.
//!
//! Each case is three tests, one per method (`case::clip`,
//! `case::hybrid_full`, `case::hybrid_simple`; see `hard_case!`). The
//! harness, the independent references and the rules (what "correct" means)
//! are in `tests/common/hard/`; figures are printed with
//! `cargo test --test hard -- --nocapture`.

use crate::common;
use common::hard::*;
use glam::DVec3;
use patchtrace::accel::Accelerator;
use patchtrace::scene::{load_scene, LoadOptions};
use std::f64::consts::PI;
use std::time::Instant;

/// `count` directions spread over the hemisphere around `axis` (a
/// Fibonacci lattice), the lowest at `min_cos` above the tangent plane.
fn hemisphere_dirs(axis: DVec3, count: usize, min_cos: f64) -> Vec<DVec3> {
    let (a, b) = axis.any_orthonormal_pair();
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..count)
        .map(|k| {
            let c = 1.0 - (1.0 - min_cos) * k as f64 / (count - 1) as f64;
            let s = (1.0 - c * c).max(0.0).sqrt();
            let phi = golden * k as f64;
            c * axis + s * (phi.cos() * a + phi.sin() * b)
        })
        .collect()
}

/// A pole of a surface: the point, its outward normal and the surface's
/// size.
struct Pole {
    at: DVec3,
    normal: DVec3,
    scale: f64,
}

/// Rays aimed exactly at the pole from `dirs`: the hit must be the pole,
/// the normal unit and the pole's; returns (max distance of the hit point
/// from the pole / scale, max angle of ns from the normal).
fn shoot_at_pole(
    e: &mut Engine,
    acc: &mut Tally,
    pole: &Pole,
    dirs: &[DVec3],
    rng: &mut Rng,
    label: &str,
) -> (f64, f64) {
    let Pole {
        at: pole,
        normal: n,
        scale,
    } = *pole;
    let (mut max_p, mut max_n) = (0.0f64, 0.0f64);
    for &w in dirs {
        let l = scale * rng.range(0.5, 4.0);
        let k = rng.log_range(0.25, 4.0);
        let r = ray(pole + l * w, -k * w);
        // Nothing of the surface lies beyond the pole's tangent plane (the
        // pole is the extreme point along n), so the first root is the pole:
        // t is where the ray reaches the pole (its closest point to it).
        let t = (pole - r.o).dot(r.d) / r.d.length_squared();
        let want = Answer {
            t: Some(t),
            sin: w.dot(n),
            tangency: f64::INFINITY,
            contact: None,
            brute: false,
            undecided: false,
        };
        let out = check_into(e, acc, &r, &want, label);
        if let Some(h) = out.accel {
            let si = e.accel.interaction(&r, &h);
            let dp = (si.p - pole).length().max((r.at(h.t) - pole).length()) / scale;
            let dn = si.ns.angle_between(n);
            max_p = max_p.max(dp);
            max_n = max_n.max(if dn.is_nan() { f64::INFINITY } else { dn });
            assert!(
                dp <= 1e-9,
                "{label}: hit {:?} is {dp:e} from the pole; ray {r:?}",
                si.p
            );
            // Outward, unit, and the pole's own normal. (The surface's
            // cross-product normal loses ε·|P|/δ of its direction at a
            // distance δ from a collapsed edge; with the root reported within
            // ~1e-13 of the pole it uses the limit instead: measured 0.)
            assert!(
                si.ns.dot(n) > 0.0 && dn <= 1e-6,
                "{label}: normal {:?} at the pole, want {n:?}; ray {r:?} hit {h:?}",
                si.ns
            );
        }
    }
    (max_p, max_n)
}

hard_case!(poles_and_collapsed_edges);

fn poles_and_collapsed_edges(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0x2545f4914f6cdd1d);
    let mut all = Vec::new();
    let (mut es, sph) = sphere_setup(method, 1.0, DVec3::ZERO, TOL);
    for (pole, n, name) in [
        (DVec3::Z, DVec3::Z, "north"),
        (-DVec3::Z, -DVec3::Z, "south"),
    ] {
        let mut t = Tally::default();
        let dirs = hemisphere_dirs(n, 200, 1e-3);
        let at = Pole {
            at: sph.r * pole,
            normal: n,
            scale: sph.r,
        };
        let (dp, dn) = shoot_at_pole(&mut es, &mut t, &at, &dirs, &mut rng, name);
        eprintln!("sphere {name} pole: max |p − pole|/R {dp:.3e}, max normal angle {dn:.3e}");
        flush(&mut es, &mut t);
        all.push((format!("sphere {name} pole"), t));
    }

    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.bpt");
    let scene = load_scene(&path, &LoadOptions::default()).unwrap();
    let mut e = Engine::new(method, &scene, TOL, 3.5);
    for (pole, n, name) in [
        (DVec3::new(0.0, 0.0, 3.15), DVec3::Z, "teapot knob top"),
        (DVec3::ZERO, -DVec3::Z, "teapot bottom centre"),
    ] {
        // The pole is the extreme point along n: all control points satisfy
        // (p − pole)·n ≤ 0.
        for sp in &scene.patches {
            for q in sp.patch.euclidean_points() {
                assert!((DVec3::new(q[0], q[1], q[2]) - pole).dot(n) <= 0.0);
            }
        }
        let mut t = Tally::default();
        let dirs = hemisphere_dirs(n, 200, 1e-3);
        let at = Pole {
            at: pole,
            normal: n,
            scale: 3.15,
        };
        let (dp, dn) = shoot_at_pole(&mut e, &mut t, &at, &dirs, &mut rng, name);
        eprintln!("{name}: max |p − pole|/3.15 {dp:.3e}, max normal angle {dn:.3e}");
        flush(&mut e, &mut t);
        all.push((name.to_string(), t));
    }
    eprintln!("poles: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}
