//! The paper's hybrid against pure Bézier clipping and, for analytic shapes,
//! against the geometry: a torus seen through its hole and two spheres, one
//! in front of the other, traced along scanlines across silhouettes and
//! depth jumps; the hybrid must equal clipping and both the analytic roots.

use crate::common;
use common::hybrid::*;
use glam::DVec3;
use patchtrace::accel::{ExactAccel, Method, Prim, TraceStats};
use patchtrace::geometry::Ray;
use patchtrace::intersect::NewtonVariant;
use patchtrace::scene::Scene;
use patchtrace_converters::generate::{sphere_patches, torus_patches};

/// First t > 0 where the ray meets the torus about z (major R, minor r,
/// centred at `c`): dense sign-change scan of the implicit quartic, then
/// bisection. Independent of every Bézier routine.
fn torus_analytic(ray: &Ray, c: DVec3, big: f64, r: f64) -> Option<f64> {
    let f = |t: f64| {
        let p = ray.at(t) - c;
        let s = p.length_squared() + big * big - r * r;
        s * s - 4.0 * big * big * (p.x * p.x + p.y * p.y)
    };
    // The torus lies in the sphere of radius R + r about c.
    let dl = ray.d.length();
    let oc = ray.o - c;
    let b = oc.dot(ray.d) / dl;
    let disc = b * b - (oc.length_squared() - (big + r).powi(2));
    if disc < 0.0 {
        return None;
    }
    let (t0, t1) = (((-b - disc.sqrt()) / dl).max(0.0), (-b + disc.sqrt()) / dl);
    let n = 40_000;
    let mut a = t0;
    let mut fa = f(a);
    for k in 1..=n {
        let bt = t0 + (t1 - t0) * k as f64 / n as f64;
        let fb = f(bt);
        if (fa > 0.0) != (fb > 0.0) {
            let (mut lo, mut hi) = (a, bt);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if (f(m) > 0.0) == (fa > 0.0) {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            return Some(0.5 * (lo + hi));
        }
        a = bt;
        fa = fb;
    }
    None
}

fn sphere_analytic(ray: &Ray, c: DVec3, r: f64) -> Option<f64> {
    let oc = ray.o - c;
    let a = ray.d.length_squared();
    let b = oc.dot(ray.d);
    let cc = oc.length_squared() - r * r;
    let disc = b * b - a * cc;
    if disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    let q = -(b + b.signum() * s);
    let (x0, x1) = (q / a, cc / q);
    let (lo, hi) = (x0.min(x1), x0.max(x1));
    if lo > 0.0 {
        Some(lo)
    } else if hi > 0.0 {
        Some(hi)
    } else {
        None
    }
}

/// Trace `rows` with clip and hybrid; require hybrid == clip exactly as above
/// and both == `analytic` (skipping only grazing rays, where a sampled
/// analytic root is ill-conditioned). Returns (hybrid stats, depth jumps).
fn analytic_scene(
    what: &str,
    scene: &Scene,
    rows: &[Vec<Ray>],
    analytic: &dyn Fn(&Ray) -> Option<f64>,
) -> (TraceStats, usize) {
    let diag = scene.bounds().diagonal();
    let tol = 1e-10;
    let clip = ExactAccel::new(scene, opts(Method::Clip, tol, NewtonVariant::Full));
    let (cl, _) = trace_rows(&clip, rows);
    let mut full = None;
    for variant in [NewtonVariant::Full, NewtonVariant::Simple] {
        let hyb = ExactAccel::new(scene, opts(Method::Hybrid, tol, variant));
        let (hy, st) = trace_rows(&hyb, rows);
        let w = format!("{what} {variant:?}");
        let (hits, _, _) = compare_all(scene, rows, &hy, &cl, 1e-9, 1e-9 * diag, &w);
        print_table1(&w, &st, hits);
        full.get_or_insert(st);
    }
    // Clipping (hence the hybrid) against the geometry.
    let mut bad = Vec::new();
    let mut jumps = 0;
    let mut graze = 0;
    for (j, row) in rows.iter().enumerate() {
        let mut prev_t: Option<f64> = None;
        for (i, r) in row.iter().enumerate() {
            let a = analytic(r);
            let c = cl[j][i];
            if let (Some(p), Some(h)) = (prev_t, c) {
                if (h.t - p).abs() > 0.1 * p {
                    jumps += 1;
                }
            }
            // Across misses too: silhouette, gap, then the far side.
            prev_t = c.map(|h| h.t).or(prev_t);
            // Grazing: the hit's normal nearly perpendicular to the ray.
            let grazing = c.is_some_and(|h| {
                let Prim::Patch(p) = h.prim else { return false };
                let n = scene.patches[p as usize].patch.normal(h.u, h.v);
                n.dot(r.d.normalize()).abs() < 1e-2
            });
            match (a, c) {
                (None, None) => {}
                (Some(ta), Some(h)) if (ta - h.t).abs() <= 1e-9 * ta => {}
                _ if grazing || a.is_some() != c.is_some() && near_silhouette(r, analytic) => {
                    graze += 1
                }
                _ => bad.push(format!(
                    "{what} pixel ({i},{j}): analytic {a:?}, clip {c:?}"
                )),
            }
        }
    }
    for b in bad.iter().take(10) {
        eprintln!("{b}");
    }
    eprintln!("{what}: {jumps} depth jumps along scanlines, {graze} grazing rays not checked analytically");
    assert!(
        bad.is_empty(),
        "{what}: {} rays differ from the geometry",
        bad.len()
    );
    (full.unwrap(), jumps)
}

/// Whether a slightly perturbed ray changes hit/miss (the ray is tangent).
fn near_silhouette(r: &Ray, analytic: &dyn Fn(&Ray) -> Option<f64>) -> bool {
    let a = analytic(r).is_some();
    let s = 1e-6 * r.d.length();
    [
        DVec3::X,
        DVec3::Y,
        DVec3::Z,
        -DVec3::X,
        -DVec3::Y,
        -DVec3::Z,
    ]
    .iter()
    .any(|e| analytic(&Ray::new(r.o, r.d + s * *e)).is_some() != a)
}

/// Scanlines of a look-at camera; `vertical`: image columns, top to bottom,
/// are the scanlines (to sweep across the torus hole).
fn look_rows(eye: DVec3, target: DVec3, n: usize, yfov: f64, vertical: bool) -> Vec<Vec<Ray>> {
    let cam = patchtrace::scene::Camera::look_at(eye, target, DVec3::Z, yfov);
    let scene = Scene {
        camera: Some(cam),
        ..Default::default()
    };
    let rows = camera_rows(&scene, n, n);
    if !vertical {
        return rows;
    }
    (0..n)
        .map(|i| (0..n).map(|j| rows[j][i]).collect())
        .collect()
}

#[test]
fn torus_hole_and_silhouettes() {
    // Seen from above at ~29°: vertical scanlines run down the far tube's
    // inside, through the hole onto the near tube's top (a depth jump at the
    // near tube's inner silhouette), and over the outer silhouettes.
    let (big, r) = (1.0, 0.35);
    let scene = scene_of(&[(torus_patches(big, r), DVec3::ZERO)]);
    let rows = look_rows(DVec3::new(0.3, -4.0, 2.2), DVec3::ZERO, 160, 0.75, true);
    let (st, jumps) = analytic_scene("torus", &scene, &rows, &|ray| {
        torus_analytic(ray, DVec3::ZERO, big, r)
    });
    assert!(
        jumps >= 40,
        "the scanlines should cross depth jumps (got {jumps})"
    );
    assert!(st.hybrid.newton_converged > 0);
    // The scanlines cross the seams between the torus's 16 patches: Newton
    // carried on across them, and every answer above was still right.
    assert!(st.hybrid.newton_handovers > 0, "{:?}", st.hybrid);
}

#[test]
fn sphere_in_front_of_sphere() {
    let (c0, r0) = (DVec3::new(0.0, 0.0, 0.0), 1.0);
    let (c1, r1) = (DVec3::new(0.6, -1.8, 0.3), 0.5);
    let scene = scene_of(&[(sphere_patches(r0), c0), (sphere_patches(r1), c1)]);
    let rows = look_rows(
        DVec3::new(0.4, -6.0, 0.5),
        DVec3::new(0.2, 0.0, 0.1),
        120,
        0.5,
        false,
    );
    let (st, jumps) = analytic_scene("two spheres", &scene, &rows, &|ray| match (
        sphere_analytic(ray, c0, r0),
        sphere_analytic(ray, c1, r1),
    ) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    });
    assert!(
        jumps > 20,
        "the scanlines should cross from sphere to sphere (got {jumps})"
    );
    assert!(st.hybrid.newton_converged > 0);
}
