//! Hard cases: scale and precision. The same rays (in units of the object)
//! against the sphere and the torus scaled by 1e-4, 1 and 1e5, each also
//! moved 1e3×scale from the origin: hit/miss identical in all six and every
//! t within the same relative bound, i.e. no absolute epsilon anywhere; and,
//! at the tight tolerance Cv = 1e-10 and the same three scales, hit points on
//! the analytic sphere and torus to 16 ulps.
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
use patchtrace::geometry::Ray;
use std::f64::consts::TAU;
use std::time::Instant;

// ---------------------------------------------------------------------------
// Scale invariance
// ---------------------------------------------------------------------------

hard_case!(answers_are_scale_and_translation_invariant);

fn answers_are_scale_and_translation_invariant(method: &MethodUnderTest) {
    // The same rays (in units of the object) against the sphere and the torus
    // scaled by 1e-4, 1 and 1e5, each also moved 1e3×scale from the origin:
    // hit/miss must be identical in all six and every t within the same
    // relative bound (1e-9 plus the rounding of the coordinates actually
    // present), i.e. no absolute epsilon anywhere.
    let start = Instant::now();
    let mut all = Vec::new();
    let far = DVec3::new(0.6, -0.48, 0.64); // unit
    for torus in [false, true] {
        let mut rng = Rng(0x7feb352d846ca6b5 ^ torus as u64);
        let rays = ray_set(&mut rng, torus, 1500);
        let mut pattern: Option<Vec<Option<bool>>> = None;
        for s in [1e-4, 1.0, 1e5] {
            for shift in [0.0, 1e3] {
                let c = shift * s * far;
                let label = format!(
                    "{} ×{s:e} +{shift:e}×scale",
                    if torus { "torus" } else { "sphere" }
                );
                let (mut e, want_of): (Engine, ReferenceAnswer) = if torus {
                    let (e, t) = torus_setup(method, s, c, TOL);
                    (e, Box::new(move |r: &Ray| t.answer(r)))
                } else {
                    let (e, sp) = sphere_setup(method, s, c, TOL);
                    (e, Box::new(move |r: &Ray| sp.answer(r)))
                };
                let mut t = Tally::default();
                let mut this = Vec::with_capacity(rays.len());
                let mut max_rel: f64 = 0.0;
                for r in &rays {
                    let rs = ray(c + s * r.o, s * r.d);
                    let want = want_of(&rs);
                    let out = check_into(&mut e, &mut t, &rs, &want, &label);
                    let clear = want.tangency >= AMB_REL * e.size;
                    this.push(clear.then(|| out.accel.is_some()));
                    if let (Some(tw), Some(h), true) = (want.t, out.accel, want.sin >= 1e-2) {
                        max_rel = max_rel.max((h.t - tw).abs() / tw);
                    }
                }
                eprintln!("{label}: max relative Δt (sin ≥ 1e-2) {max_rel:.3e}");
                assert!(
                    max_rel <= T_REL,
                    "{label}: relative error {max_rel:e} > {T_REL:e}"
                );
                if let Some(p) = &pattern {
                    let diff = p
                        .iter()
                        .zip(&this)
                        .filter(|(a, b)| a.is_some() && b.is_some() && a != b)
                        .count();
                    assert_eq!(
                        diff, 0,
                        "{label}: hit/miss differs from scale 1e-4 on {diff} rays"
                    );
                } else {
                    pattern = Some(this);
                }
                flush(&mut e, &mut t);
                all.push((label, t));
            }
        }
    }
    eprintln!("scale invariance: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}
// ---------------------------------------------------------------------------
// Tight tolerance: hit points on the analytic surface to ulps
// ---------------------------------------------------------------------------

hard_case!(tight_tolerance_hits_lie_on_the_analytic_surface);

fn tight_tolerance_hits_lie_on_the_analytic_surface(method: &MethodUnderTest) {
    // At Cv = 1e-10, transversal rays (incidence ≥ 0.05) from outside: the
    // hit point (interaction().p) must lie on the analytic sphere/torus to
    // 16 ulps of its size. The ray's own point o + t·d is a root only up to
    // the polish's residual floor, which is relative to the coordinates the
    // computation sees (|o| plus the largest control point, 2(R+r) on the
    // torus's 120° arcs): it must lie within 16 ulps of that magnitude.
    let start = Instant::now();
    let mut rng = Rng(0x8cb92ba72f3d8dd7);
    let mut all = Vec::new();
    for s in [1.0, 1e-4, 1e5] {
        let (mut es, sph) = sphere_setup(method, s, DVec3::ZERO, 1e-10);
        let (mut et, tor) = torus_setup(method, s, DVec3::ZERO, 1e-10);
        let (mut ts, mut tt) = (Tally::default(), Tally::default());
        let (mut sp, mut sq, mut tp, mut tq) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let (mut sq_r, mut tq_r) = (0.0f64, 0.0f64);
        let reach = |e: &Engine| {
            e.nets
                .iter()
                .flat_map(|(_, _, p)| p.iter().map(|q| DVec3::new(q[0], q[1], q[2]).length()))
                .fold(0.0, f64::max)
        };
        let (xs, xt) = (reach(&es), reach(&et));
        for _ in 0..2000 {
            let n = rng.unit();
            let w = rng.hemisphere(n, 0.05);
            let r = ray(
                sph.r * n + s * rng.range(0.5, 3.0) * w,
                -w * rng.log_range(0.25, 4.0) * s,
            );
            let out = check_into(&mut es, &mut ts, &r, &sph.answer(&r), "tight sphere");
            if let Some(h) = out.accel {
                let si = es.accel.interaction(&r, &h);
                sp = sp.max(((si.p - sph.c).length() - sph.r).abs() / (EPS * sph.r));
                let d = ((r.at(h.t) - sph.c).length() - sph.r).abs();
                sq_r = sq_r.max(d / (EPS * sph.r));
                sq = sq.max(d / (EPS * (r.o.length() + xs)));
            }
            let (p, n) = tor.point(rng.range(0.0, TAU), rng.range(0.0, TAU));
            let w = rng.hemisphere(n, 0.05);
            let o = p + s * rng.range(0.3, 3.0) * w;
            if tor.sdf(o) <= 0.0 {
                continue;
            }
            let r = ray(o, -w * rng.log_range(0.25, 4.0) * s);
            let out = check_into(&mut et, &mut tt, &r, &tor.answer(&r), "tight torus");
            if let Some(h) = out.accel {
                let si = et.accel.interaction(&r, &h);
                let size = tor.big + tor.r;
                tp = tp.max(tor.sdf(si.p).abs() / (EPS * size));
                let d = tor.sdf(r.at(h.t)).abs();
                tq_r = tq_r.max(d / (EPS * size));
                tq = tq.max(d / (EPS * (r.o.length() + xt)));
            }
        }
        eprintln!(
            "tight tolerance, scale {s:e}: sphere ||p|−R| ≤ {sp:.1} ulps·R at the hit point; the ray point {sq:.1} ulps·(|o|+max|P|) ({sq_r:.1} ulps·R); torus |g| ≤ {tp:.1} ulps·(R+r) at the hit point; the ray point {tq:.1} ulps·(|o|+max|P|) ({tq_r:.1} ulps·(R+r))"
        );
        for (what, v) in [
            ("sphere hit point", sp),
            ("sphere ray point", sq),
            ("torus hit point", tp),
            ("torus ray point", tq),
        ] {
            assert!(
                v <= 16.0,
                "scale {s:e}: {what} off the analytic surface by {v:.1} ulps (> 16)"
            );
        }
        flush(&mut es, &mut ts);
        flush(&mut et, &mut tt);
        all.push((format!("tight sphere ×{s:e}"), ts));
        all.push((format!("tight torus ×{s:e}"), tt));
    }
    eprintln!("tight tolerance: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}
