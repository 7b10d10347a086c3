//! Hard cases: any-hit queries on ray windows. A mixed set of rays on the
//! sphere and the torus (grazing, silhouettes, seams, from inside), and rays
//! at the teapot, traced over (0, ∞) and again over windows that end just
//! before the first root, start just after it or end just after it:
//! occluded / Query::Any must exist exactly when closest-hit does, and
//! closest-hit must give the reference's root in each window.
//!
//! Each case is three tests, one per method (`case::clip`,
//! `case::hybrid_full`, `case::hybrid_simple`; see `hard_case!`). The
//! harness, the independent references and the rules (what "correct" means)
//! are in `tests/common/hard/`; figures are printed with
//! `cargo test --test hard -- --nocapture`.

use crate::common;
use common::hard::*;
use glam::DVec3;
use patchtrace::geometry::Ray;
use patchtrace::scene::{load_scene, LoadOptions};
use std::time::Instant;

hard_case!(any_hit_agrees_with_closest_hit_on_ray_windows);

fn any_hit_agrees_with_closest_hit_on_ray_windows(method: &MethodUnderTest) {
    // Every ray of the mixed set through (0, ∞) (checked by the harness), and
    // again through windows that end just before the first root, start just
    // after it, or end just after it: occluded / Query::Any must exist exactly
    // when closest-hit does, and closest-hit must give the reference's root
    // in each window.
    let start = Instant::now();
    let mut rng = Rng(0x1b873593cc9e2d51);
    let mut all = Vec::new();
    for torus in [false, true] {
        let (mut e, want_of): (Engine, ReferenceAnswer) = if torus {
            let (e, t) = torus_setup(method, 1.0, DVec3::ZERO, TOL);
            (e, Box::new(move |r: &Ray| t.answer(r)))
        } else {
            let (e, s) = sphere_setup(method, 1.0, DVec3::ZERO, TOL);
            (e, Box::new(move |r: &Ray| s.answer(r)))
        };
        let mut t = Tally::default();
        let mut windows = 0;
        for r in ray_set(&mut rng, torus, 3000) {
            let want = want_of(&r);
            check_into(&mut e, &mut t, &r, &want, "window (0, ∞)");
            let Some(t1) = want.t else { continue };
            if want.sin < 1e-3 || want.tangency < 1e-6 * e.size {
                continue; // the windows below need a clear, well-conditioned root
            }
            let eps = 1e-6 * t1;
            for (tmin, tmax) in [
                (0.0, t1 - eps),
                (t1 + eps, f64::INFINITY),
                (0.0, t1 + eps),
                (t1 - eps, t1 + eps),
            ] {
                let rw = Ray::with_range(r.o, r.d, tmin, tmax);
                let want = want_of(&rw);
                check_into(
                    &mut e,
                    &mut t,
                    &rw,
                    &want,
                    &format!("window ({tmin:.3}, {tmax:.3})"),
                );
                windows += 1;
            }
        }
        eprintln!(
            "{}: {windows} windowed rays",
            if torus { "torus" } else { "sphere" }
        );
        flush(&mut e, &mut t);
        all.push((
            format!("any-hit {}", if torus { "torus" } else { "sphere" }),
            t,
        ));
    }
    // The teapot (brute force) with windows around its first root.
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.bpt");
    let scene = load_scene(&path, &LoadOptions::default()).unwrap();
    let nets = euclid_nets(&scene);
    let mut e = Engine::new(method, &scene, TOL, 3.5);
    let mut t = Tally::default();
    for _ in 0..300 {
        let target = DVec3::new(
            rng.range(-3.0, 3.4),
            rng.range(-2.0, 2.0),
            rng.range(0.0, 3.15),
        );
        let o = target + rng.range(3.0, 8.0) * rng.unit();
        let r = ray(o, (target - o) * rng.log_range(0.25, 4.0));
        let want = brute_answer(&nets, &r);
        check_into(&mut e, &mut t, &r, &want, "teapot (0, ∞)");
        let Some(t1) = want.t else { continue };
        if want.sin < 1e-2 {
            continue;
        }
        let eps = 1e-6 * t1;
        for (tmin, tmax) in [(0.0, t1 - eps), (t1 + eps, f64::INFINITY)] {
            let rw = Ray::with_range(r.o, r.d, tmin, tmax);
            let want = brute_answer(&nets, &rw);
            check_into(&mut e, &mut t, &rw, &want, "teapot window");
        }
    }
    flush(&mut e, &mut t);
    all.push(("any-hit teapot".to_string(), t));
    eprintln!("any-hit windows: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}
