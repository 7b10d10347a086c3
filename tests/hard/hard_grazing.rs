//! Hard cases: grazing rays and silhouettes. Rays tilted α = 1e-1 … 1e-8
//! into the sphere and the torus at random points; scanlines of parallel rays
//! across the silhouettes (0.99 … 1.01 of the radius; on the torus its outer,
//! inner and top silhouettes and oblique lines); and rays at (1 ± δ) of each
//! silhouette for δ = 1e-7 … 1e-10. References: the ray/sphere quadratic and
//! the ray/torus quartic.
//!
//! Each case is three tests, one per method (`case::clip`,
//! `case::hybrid_full`, `case::hybrid_simple`; see `hard_case!`). The
//! harness, the independent references and the rules (what "correct" means)
//! are in `tests/common/hard/`; figures are printed with
//! `cargo test --test hard -- --nocapture`.

use crate::common;
use common::hard::*;
use glam::DVec3;
use std::f64::consts::TAU;
use std::time::Instant;

// ---------------------------------------------------------------------------
// Grazing rays
// ---------------------------------------------------------------------------

hard_case!(grazing_rays_on_sphere_and_torus);

fn grazing_rays_on_sphere_and_torus(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0x9e3779b97f4a7c15);
    let (mut es, sph) = sphere_setup(method, 1.0, DVec3::ZERO, TOL);
    let (mut et, tor) = torus_setup(method, 1.0, DVec3::ZERO, TOL);
    let mut all = Vec::new();
    for e in 1..=8 {
        let alpha = 10f64.powi(-e);
        let (mut ts, mut tt) = (Tally::default(), Tally::default());
        for _ in 0..150 {
            // Sphere: a random point, a random tangent.
            let n = rng.unit();
            let p = sph.r * n;
            let tg = rng.tangent(n);
            let r = grazing_ray(
                p,
                n,
                tg,
                alpha,
                rng.range(1.5, 3.0),
                rng.log_range(0.25, 4.0),
            );
            let want = sph.answer(&r);
            check_into(&mut es, &mut ts, &r, &want, &format!("sphere α=1e-{e}"));
            // Torus: a random point (elliptic and hyperbolic parts alike).
            let (p, n) = tor.point(rng.range(0.0, TAU), rng.range(0.0, TAU));
            let tg = rng.tangent(n);
            let r = grazing_ray(
                p,
                n,
                tg,
                alpha,
                rng.range(1.0, 3.0),
                rng.log_range(0.25, 4.0),
            );
            let want = tor.answer(&r);
            check_into(&mut et, &mut tt, &r, &want, &format!("torus α=1e-{e}"));
        }
        flush(&mut es, &mut ts);
        flush(&mut et, &mut tt);
        all.push((format!("grazing sphere α=1e-{e}"), ts));
        all.push((format!("grazing torus α=1e-{e}"), tt));
    }
    eprintln!("grazing: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}

// ---------------------------------------------------------------------------
// Silhouettes
// ---------------------------------------------------------------------------

hard_case!(silhouette_scanlines_and_near_tangent_rays);

fn silhouette_scanlines_and_near_tangent_rays(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0x5851f42d4c957f2d);
    let (mut es, sph) = sphere_setup(method, 1.0, DVec3::ZERO, TOL);
    let (mut et, tor) = torus_setup(method, 1.0, DVec3::ZERO, TOL);
    let mut all = Vec::new();

    // Sphere: scanlines of 2000 parallel rays whose distance from the centre
    // sweeps 0.99R..1.01R, in random directions.
    let mut t_scan = Tally::default();
    for _ in 0..4 {
        let dn = rng.unit();
        let e = rng.tangent(dn);
        for k in 0..2000 {
            let s = sph.r * (0.99 + 0.02 * k as f64 / 1999.0);
            let r = ray(sph.c + s * e - 3.0 * dn, dn);
            check_into(&mut es, &mut t_scan, &r, &sph.answer(&r), "sphere scanline");
        }
    }
    flush(&mut es, &mut t_scan);
    all.push(("sphere scanlines".to_string(), t_scan));

    // Sphere: rays at R(1 ± δ) for δ = 1e-7 down to 1e-10 (10× outside the
    // tangency band).
    for e in 7..=10 {
        let delta = 10f64.powi(-e);
        let mut t = Tally::default();
        for _ in 0..200 {
            let dn = rng.unit();
            let ee = rng.tangent(dn);
            for side in [-1.0, 1.0] {
                let s = sph.r * (1.0 + side * delta);
                let r = ray(sph.c + s * ee - 3.0 * dn, dn * rng.log_range(0.5, 2.0));
                let want = sph.answer(&r);
                assert_eq!(want.t.is_some(), side < 0.0, "reference itself at δ=1e-{e}");
                check_into(&mut es, &mut t, &r, &want, &format!("sphere R(1±1e-{e})"));
            }
        }
        flush(&mut es, &mut t);
        all.push((format!("sphere R(1±1e-{e})"), t));
    }

    // Torus scanlines: (a) horizontal rays across the outer silhouette
    // (tangent at the outer equator); (b) vertical rays across the outer and
    // the inner silhouettes; (c) horizontal rays across the top circle;
    // (d) oblique random lines through the silhouette region.
    let (rr, r) = (tor.big, tor.r);
    let mut t_scan = Tally::default();
    for _ in 0..2 {
        let phi = rng.range(0.0, TAU);
        let (e, dn) = (
            DVec3::new(phi.cos(), phi.sin(), 0.0),
            DVec3::new(-phi.sin(), phi.cos(), 0.0),
        );
        for k in 0..2000 {
            let s = (rr + r) * (0.99 + 0.02 * k as f64 / 1999.0);
            let ry = ray(tor.c + s * e - 3.0 * dn, dn);
            check_into(
                &mut et,
                &mut t_scan,
                &ry,
                &tor.answer(&ry),
                "torus scan (a)",
            );
        }
        for base in [rr + r, rr - r] {
            for k in 0..1000 {
                let s = base * (0.99 + 0.02 * k as f64 / 999.0);
                let ry = ray(tor.c + s * e + DVec3::new(0.0, 0.0, 2.0), -DVec3::Z);
                check_into(
                    &mut et,
                    &mut t_scan,
                    &ry,
                    &tor.answer(&ry),
                    "torus scan (b)",
                );
            }
        }
        let y0 = rng.range(-0.9, 0.9) * rr;
        for k in 0..1000 {
            let z = r * (0.99 + 0.02 * k as f64 / 999.0);
            let ry = ray(tor.c + y0 * e + DVec3::new(0.0, 0.0, z) - 3.0 * dn, dn);
            check_into(
                &mut et,
                &mut t_scan,
                &ry,
                &tor.answer(&ry),
                "torus scan (c)",
            );
        }
        let dn = rng.unit();
        let e = rng.tangent(dn);
        for k in 0..2000 {
            let s = (rr + r) * (0.5 + 0.55 * k as f64 / 1999.0);
            let ry = ray(tor.c + s * e - 3.0 * dn, dn);
            check_into(
                &mut et,
                &mut t_scan,
                &ry,
                &tor.answer(&ry),
                "torus scan (d)",
            );
        }
    }
    flush(&mut et, &mut t_scan);
    all.push(("torus scanlines".to_string(), t_scan));

    // Torus rays at (1 ± δ) of each silhouette.
    for e in 7..=10 {
        let delta = 10f64.powi(-e);
        let mut t = Tally::default();
        for _ in 0..50 {
            let phi = rng.range(0.0, TAU);
            let (ee, dn) = (
                DVec3::new(phi.cos(), phi.sin(), 0.0),
                DVec3::new(-phi.sin(), phi.cos(), 0.0),
            );
            for side in [-1.0, 1.0] {
                let f = 1.0 + side * delta;
                let rays = [
                    ray(tor.c + (rr + r) * f * ee - 3.0 * dn, dn),
                    ray(
                        tor.c + (rr + r) * f * ee + DVec3::new(0.0, 0.0, 2.0),
                        -DVec3::Z,
                    ),
                    ray(
                        tor.c + (rr - r) / f * ee + DVec3::new(0.0, 0.0, 2.0),
                        -DVec3::Z,
                    ),
                    ray(tor.c + DVec3::new(0.0, 0.0, r * f) - 3.0 * dn, dn),
                ];
                for ry in rays {
                    let want = tor.answer(&ry);
                    assert_eq!(
                        want.t.is_some(),
                        side < 0.0,
                        "reference itself at δ=1e-{e}: {ry:?}"
                    );
                    check_into(&mut et, &mut t, &ry, &want, &format!("torus (1±1e-{e})"));
                }
            }
        }
        flush(&mut et, &mut t);
        all.push((format!("torus silhouettes (1±1e-{e})"), t));
    }
    eprintln!("silhouettes: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}
