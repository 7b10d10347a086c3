//! Hard cases: seams, corners and rays from inside. Points on the patch seams
//! and corners of the sphere and the torus, nudged −3 … 3 ulps across; the
//! teapot's shared edges and 4-patch corners (found by equal control
//! points), against the brute-force finder; and rays through and from the
//! centre of the sphere and the tube's centre circle of the torus, none of
//! which may escape: no cracks anywhere.
//!
//! Each case is three tests, one per method (`case::clip`,
//! `case::hybrid_full`, `case::hybrid_simple`; see `hard_case!`). The
//! harness, the independent references and the rules (what "correct" means)
//! are in `tests/common/hard/`; figures are printed with
//! `cargo test --test hard -- --nocapture`.

use crate::common;
use common::brute;
use common::hard::*;
use glam::DVec3;
use patchtrace::scene::{load_scene, LoadOptions};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::time::Instant;

hard_case!(sphere_and_torus_seams_have_no_cracks);

fn sphere_and_torus_seams_have_no_cracks(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0x94d049bb133111eb);
    let mut all = Vec::new();
    let (mut es, sph) = sphere_setup(method, 1.0, DVec3::ZERO, TOL);
    let rs = sph.r;
    // Sphere seams: 4 meridians (y = 0 or x = 0 exactly), the equator (z = 0)
    // and the 4 equator corners where 4 patches meet; each point nudged by
    // −3..3 ulps across the seam; 20 000 rays.
    let mut t = Tally::default();
    for k in 0..20_000 {
        let (p, across) = match k % 3 {
            0 => {
                let th = rng.range(-FRAC_PI_2, FRAC_PI_2) * 0.999;
                let (c, s) = (rs * th.cos(), rs * th.sin());
                match rng.next_u64() % 4 {
                    0 => (DVec3::new(c, 0.0, s), DVec3::Y),
                    1 => (DVec3::new(0.0, c, s), DVec3::X),
                    2 => (DVec3::new(-c, 0.0, s), DVec3::Y),
                    _ => (DVec3::new(0.0, -c, s), DVec3::X),
                }
            }
            1 => {
                let ph = rng.range(0.0, TAU);
                (DVec3::new(rs * ph.cos(), rs * ph.sin(), 0.0), DVec3::Z)
            }
            _ => {
                let c = [DVec3::X, DVec3::Y, -DVec3::X, -DVec3::Y][(k / 3) % 4] * rs;
                (c, rng.unit())
            }
        };
        let p = nudge(p, across, (rng.next_u64() % 7) as i32 - 3);
        let n = p.normalize();
        let w = rng.hemisphere(n, 1e-3);
        let r = ray(
            p + rs * rng.range(0.2, 4.0) * w,
            -rng.log_range(0.25, 4.0) * w,
        );
        let want = sph.answer(&r);
        assert!(want.t.is_some());
        check_into(&mut es, &mut t, &r, &want, "sphere seam");
    }
    flush(&mut es, &mut t);
    all.push(("sphere seams/corners".to_string(), t));

    // Torus seams: u-seams at 0°, 120°, 240°; v-seams at tube angles 0°,
    // 90°, 180°, 270°; and their 12 corners; 20 000 rays from outside.
    let (mut et, tor) = torus_setup(method, 1.0, DVec3::ZERO, TOL);
    let us = [0.0, TAU / 3.0, 2.0 * TAU / 3.0];
    let vs = [0.0, FRAC_PI_2, PI, 3.0 * FRAC_PI_2];
    let mut t = Tally::default();
    let mut k = 0;
    while k < 20_000 {
        let (phi, theta) = match k % 3 {
            0 => (us[rng.next_u64() as usize % 3], rng.range(0.0, TAU)),
            1 => (rng.range(0.0, TAU), vs[rng.next_u64() as usize % 4]),
            _ => (
                us[rng.next_u64() as usize % 3],
                vs[rng.next_u64() as usize % 4],
            ),
        };
        let (p, n) = tor.point(phi, theta);
        let p = nudge(p, rng.unit(), (rng.next_u64() % 7) as i32 - 3);
        let w = rng.hemisphere(n, 1e-3);
        let o = p + (tor.big + tor.r) * rng.range(0.05, 3.0) * w;
        if tor.sdf(o) <= 0.01 * tor.r {
            continue; // the origin must be outside
        }
        k += 1;
        let r = ray(o, -rng.log_range(0.25, 4.0) * w);
        let want = tor.answer(&r);
        check_into(&mut et, &mut t, &r, &want, "torus seam");
    }
    flush(&mut et, &mut t);
    all.push(("torus seams/corners".to_string(), t));

    // Rays through the centre from outside must go in; rays from the centre
    // (sphere) or from the tube's centre circle (torus) must never escape.
    let mut t_in = Tally::default();
    let mut escapes = 0;
    for _ in 0..5000 {
        let w = rng.unit();
        let r = ray(
            sph.c + rs * rng.range(1.1, 5.0) * w,
            -w * rng.log_range(0.25, 4.0),
        );
        check_into(
            &mut es,
            &mut t_in,
            &r,
            &sph.answer(&r),
            "sphere through centre",
        );
        let r = ray(sph.c, rng.unit() * rng.log_range(0.25, 4.0));
        let out = check_into(
            &mut es,
            &mut t_in,
            &r,
            &sph.answer(&r),
            "sphere from centre",
        );
        escapes += out.accel.is_none() as usize + out.clip.is_none() as usize;
        let phi = rng.range(0.0, TAU);
        let cc = tor.c + tor.big * DVec3::new(phi.cos(), phi.sin(), 0.0);
        let o = loop {
            let o = cc + (tor.big + tor.r) * rng.range(0.5, 3.0) * rng.unit();
            if tor.sdf(o) > 0.01 * tor.r {
                break o;
            }
        };
        let r = ray(o, (cc - o) * rng.log_range(0.25, 4.0));
        check_into(
            &mut et,
            &mut t_in,
            &r,
            &tor.answer(&r),
            "torus through tube centre",
        );
        let r = ray(cc, rng.unit() * rng.log_range(0.25, 4.0));
        let out = check_into(
            &mut et,
            &mut t_in,
            &r,
            &tor.answer(&r),
            "torus from tube centre",
        );
        escapes += out.accel.is_none() as usize + out.clip.is_none() as usize;
    }
    eprintln!("rays from inside: escapes {escapes}");
    assert_eq!(escapes, 0, "rays escaped from inside a closed surface");
    flush(&mut es, &mut t_in);
    flush(&mut et, &mut t_in);
    all.push(("through/from centre".to_string(), t_in));
    eprintln!("sphere/torus seams: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}

/// Shared boundary curves and corners of the teapot's closed parts (rim,
/// body, lid, bottom: patches 0–11 and 20–31), found by equal control points.
struct Seam {
    /// (patch, edge) pairs: edge 0 is v = 0, 1 is u = 1, 2 is v = 1, 3 is u = 0.
    a: (usize, usize),
    b: (usize, usize),
    reversed: bool,
}

fn edge_points(n: usize, m: usize, pts: &[[f64; 4]], edge: usize) -> Vec<[f64; 4]> {
    match edge {
        0 => (0..=n).map(|i| pts[i]).collect(),
        1 => (0..=m).map(|j| pts[j * (n + 1) + n]).collect(),
        2 => (0..=n).map(|i| pts[m * (n + 1) + i]).collect(),
        _ => (0..=m).map(|j| pts[j * (n + 1)]).collect(),
    }
}

/// (u, v) of parameter `s` along `edge`.
fn edge_uv(edge: usize, s: f64) -> (f64, f64) {
    match edge {
        0 => (s, 0.0),
        1 => (1.0, s),
        2 => (s, 1.0),
        _ => (0.0, s),
    }
}

fn unit_normal(nets: &[(usize, usize, Vec<[f64; 4]>)], k: usize, u: f64, v: f64) -> Option<DVec3> {
    let (n, m, pts) = &nets[k];
    let (_, pu, pv) = brute::eval(*n, *m, pts, u, v);
    let c = DVec3::from(pu).cross(DVec3::from(pv));
    (c.length() > 1e-9).then(|| c.normalize())
}

hard_case!(teapot_seams_have_no_cracks);

fn teapot_seams_have_no_cracks(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0xbf58476d1ce4e5b9);
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.bpt");
    let scene = load_scene(&path, &LoadOptions::default()).unwrap();
    let nets = euclid_nets(&scene);
    let closed: Vec<usize> = (0..12).chain(20..32).collect();
    let mut seams = Vec::new();
    for (ia, &a) in closed.iter().enumerate() {
        for &b in &closed[ia + 1..] {
            for ea in 0..4 {
                for eb in 0..4 {
                    let pa = edge_points(nets[a].0, nets[a].1, &nets[a].2, ea);
                    let pb = edge_points(nets[b].0, nets[b].1, &nets[b].2, eb);
                    if pa.iter().all(|p| *p == pa[0]) {
                        continue; // collapsed (a pole): covered by the pole test
                    }
                    let rev: Vec<_> = pb.iter().rev().copied().collect();
                    if pa == pb || pa == rev {
                        seams.push(Seam {
                            a: (a, ea),
                            b: (b, eb),
                            reversed: pa != pb,
                        });
                    }
                }
            }
        }
    }
    // Corners shared by 4 patches.
    // Each corner point with the (patch, u, v) that meet there.
    let mut corners: Vec<(DVec3, Vec<PatchPoint>)> = Vec::new();
    for &k in &closed {
        let (n, m, pts) = &nets[k];
        for (u, v) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
            let q = pts[(v as usize) * m * (n + 1) + (u as usize) * n];
            let p = DVec3::new(q[0], q[1], q[2]);
            match corners.iter_mut().find(|c| c.0 == p) {
                Some(c) => c.1.push((k, u, v)),
                None => corners.push((p, vec![(k, u, v)])),
            }
        }
    }
    corners.retain(|c| {
        c.1.len() == 4
            && c.1
                .iter()
                .all(|&(k, u, v)| unit_normal(&nets, k, u, v).is_some())
    });
    eprintln!(
        "teapot: {} shared edges, {} 4-patch corners",
        seams.len(),
        corners.len()
    );
    assert!(seams.len() >= 30 && corners.len() >= 8);

    let mut e = Engine::new(method, &scene, TOL, 3.5);
    let mut t = Tally::default();
    let mut made = 0;
    while made < 3000 {
        // A point on a shared edge or a corner, and the outward normals of
        // every patch there; the ray comes from in front of all of them.
        let (p, normals) = if made % 4 == 3 {
            let c = &corners[rng.next_u64() as usize % corners.len()];
            let ns: Vec<_> =
                c.1.iter()
                    .map(|&(k, u, v)| unit_normal(&nets, k, u, v).unwrap())
                    .collect();
            (c.0, ns)
        } else {
            let sm = &seams[rng.next_u64() as usize % seams.len()];
            let s = rng.range(0.0, 1.0);
            let sb = if sm.reversed { 1.0 - s } else { s };
            let (ua, va) = edge_uv(sm.a.1, s);
            let (ub, vb) = edge_uv(sm.b.1, sb);
            let (n, m, pts) = &nets[sm.a.0];
            let p = DVec3::from(brute::eval(*n, *m, pts, ua, va).0);
            let (Some(na), Some(nb)) = (
                unit_normal(&nets, sm.a.0, ua, va),
                unit_normal(&nets, sm.b.0, ub, vb),
            ) else {
                continue;
            };
            (p, vec![na, nb])
        };
        let avg = normals.iter().fold(DVec3::ZERO, |a, n| a + *n).normalize();
        let w = rng.hemisphere(avg, 0.05);
        if normals.iter().any(|n| n.dot(w) < 0.02) {
            continue;
        }
        made += 1;
        let r = ray(p + rng.range(0.3, 5.0) * w, -rng.log_range(0.25, 4.0) * w);
        let want = brute_answer(&nets, &r);
        check_into(&mut e, &mut t, &r, &want, "teapot seam");
    }
    eprintln!("teapot seams: {:.2?}", start.elapsed());
    flush(&mut e, &mut t);
    assert_all(method.variant, &[("teapot seams/corners".to_string(), t)]);
}

/// A parameter point of a patch: `(patch, u, v)`.
type PatchPoint = (usize, f64, f64);
