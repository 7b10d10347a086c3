//! Hard cases: double and near-double roots, and folds. Exactly tangent rays
//! on the sphere (at a pole, an equator corner, random points) and the torus
//! (outer equator, top circle, the inner equator's saddle, random points),
//! then the same lines moved inwards by δ = 1e-2 … 1e-11 so that two roots
//! close in (the closest must win); and a rational bicubic patch folded over
//! itself, crossed up to three times by one line, each layer taken as the
//! closest once (tmin just past the previous root), against the brute-force
//! finder.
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
use patchtrace_model::PatchData;
use std::f64::consts::TAU;
use std::time::Instant;

hard_case!(tangent_rays_and_close_root_pairs);

fn tangent_rays_and_close_root_pairs(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0xd6e8feb86659fd93);
    let mut all = Vec::new();
    let (mut es, sph) = sphere_setup(method, 1.0, DVec3::ZERO, TOL);
    let (mut et, tor) = torus_setup(method, 1.0, DVec3::ZERO, TOL);
    // Exactly tangent rays (tangent within tolerance: a hit, if any, must be
    // at the contact) at the sphere's pole (a collapsed edge), at an equator
    // corner and at random points; and the same lines moved inwards by
    // δ = 1e-2 … 1e-11 of R (two roots 2√(2Rδ) apart: the closest must win).
    let mut t_sph = Tally::default();
    for k in 0..400 {
        let (p, n) = match k % 3 {
            0 => (DVec3::Z, DVec3::Z),
            1 => (DVec3::X, DVec3::X),
            _ => {
                let n = rng.unit();
                (n, n)
            }
        };
        let tg = rng.tangent(n);
        for e in [0, 2, 4, 6, 8, 10, 11] {
            let delta = if e == 0 { 0.0 } else { 10f64.powi(-e) };
            let q = sph.r * (p - delta * n);
            let r = ray(q - 3.0 * tg, tg * rng.log_range(0.25, 4.0));
            check_into(
                &mut es,
                &mut t_sph,
                &r,
                &sph.answer(&r),
                &format!("sphere tangent δ=1e-{e}"),
            );
        }
    }
    flush(&mut es, &mut t_sph);
    all.push(("sphere tangent/near-tangent".to_string(), t_sph));

    // Torus: tangent at the outer equator (a corner of 4 patches), along the
    // top circle (two contacts), at the inner equator (vertical line: a
    // saddle), the inner equator's in-plane tangent (inside the solid after
    // the first, transversal, root), and random tangent lines.
    let (rr, r) = (tor.big, tor.r);
    let mut t_tor = Tally::default();
    for k in 0..300 {
        let phi = rng.range(0.0, TAU);
        let (er, eph) = (
            DVec3::new(phi.cos(), phi.sin(), 0.0),
            DVec3::new(-phi.sin(), phi.cos(), 0.0),
        );
        for e in [0, 2, 4, 6, 8, 10, 11] {
            let delta = if e == 0 { 0.0 } else { 10f64.powi(-e) };
            let rays = [
                ray((rr + r - delta) * er - 3.0 * eph, eph),
                ray(
                    DVec3::new(0.0, 0.0, r - delta) + rng.range(-0.5, 0.5) * eph - 3.0 * er,
                    er,
                ),
                ray((rr - r + delta) * er + DVec3::new(0.0, 0.0, 2.0), -DVec3::Z),
                ray((rr - r + delta) * er - 3.0 * eph, eph),
                {
                    let (p, n) = tor.point(phi, rng.range(0.0, TAU) + k as f64);
                    let tg = rng.tangent(n);
                    ray(p - delta * n - 3.0 * tg, tg)
                },
            ];
            for ry in rays {
                let ry = Ray {
                    d: ry.d * rng.log_range(0.25, 4.0),
                    ..ry
                };
                check_into(
                    &mut et,
                    &mut t_tor,
                    &ry,
                    &tor.answer(&ry),
                    &format!("torus tangent δ=1e-{e}"),
                );
            }
        }
    }
    flush(&mut et, &mut t_tor);
    all.push(("torus tangent/near-tangent".to_string(), t_tor));
    eprintln!("tangents: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}

/// A bicubic rational patch whose control net folds over itself twice along
/// u (x control values −1, 2.5, −2.5, 1), so a line along z crosses it up to
/// three times, the layers separated in z.
fn folded_patch(rng: &mut Rng) -> PatchData {
    let xs = [-1.0, 2.5, -2.5, 1.0];
    let zs = [0.0, 0.4, 0.8, 1.2];
    let mut points = Vec::new();
    for j in 0..4 {
        for i in 0..4 {
            let fj = j as f64 / 3.0;
            points.push([
                xs[i] + 0.2 * fj * fj + 0.05 * rng.range(-1.0, 1.0),
                2.0 * fj - 1.0 + 0.05 * rng.range(-1.0, 1.0),
                zs[i] + 0.15 * fj * (i % 2) as f64 + 0.05 * rng.range(-1.0, 1.0),
                rng.log_range(0.5, 2.0),
            ]);
        }
    }
    PatchData {
        degree: (3, 3),
        points,
        trim: Vec::new(),
    }
}

hard_case!(folded_patch_closest_root_matches_brute_force);

fn folded_patch_closest_root_matches_brute_force(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0xa0761d6478bd642f);
    let mut t = Tally::default();
    let (mut layers2, mut layers3) = (0, 0);
    for _ in 0..6 {
        let pd = folded_patch(&mut rng);
        let scene = scene_of(&[pd], |p| p);
        let nets = euclid_nets(&scene);
        let mut e = Engine::new(method, &scene, TOL, 3.0);
        for k in 0..150 {
            let x0 = rng.range(-0.8, 0.8);
            let y0 = rng.range(-0.9, 0.9);
            let tilt = DVec3::new(rng.range(-0.3, 0.3), rng.range(-0.3, 0.3), 0.0);
            let (o, d) = if k % 2 == 0 {
                (DVec3::new(x0, y0, 3.0), tilt - DVec3::Z)
            } else {
                (DVec3::new(x0, y0, -2.0), tilt + DVec3::Z)
            };
            let mut r = ray(o, d * rng.log_range(0.25, 4.0));
            // The first, second and third crossings: each time start just
            // past the previous root (tmin), so every layer is the closest once.
            for layer in 0..3 {
                let want = brute_answer(&nets, &r);
                let out = check_into(&mut e, &mut t, &r, &want, &format!("fold layer {layer}"));
                let Some(tw) = want.t else { break };
                if out.accel.is_none() {
                    break;
                }
                match layer {
                    1 => layers2 += 1,
                    2 => layers3 += 1,
                    _ => {}
                }
                r.tmin = tw * (1.0 + 1e-6) + 1e-6 / r.d.length();
            }
        }
        flush(&mut e, &mut t);
    }
    eprintln!(
        "fold: rays with a 2nd layer {layers2}, 3rd layer {layers3}; {:.2?}",
        start.elapsed()
    );
    assert!(
        layers3 > 50,
        "the fold must be pierced three times often ({layers3})"
    );
    assert_all(method.variant, &[("folded patch".to_string(), t)]);
}
