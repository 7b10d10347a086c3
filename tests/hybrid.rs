//! The paper's hybrid (coherent Newton + obstruction detection, §3–§4)
//! against pure Bézier clipping (the reference: "the hybrid's closest hits
//! equal pure clipping's") and, for analytic shapes, against the geometry.

use glam::DVec3;
use patchtrace::accel::{
    Accelerator, ExactAccel, ExactOptions, Hit, Method, Prim, TraceContext, TraceStats,
};
use patchtrace::geometry::Ray;
use patchtrace::intersect::{newton, NewtonOptions, NewtonOutcome, NewtonVariant, RayFrame};
use patchtrace::scene::{
    load_scene, LoadOptions, Material, Scene, ScenePatch, SurfaceInfo, SurfaceKind,
};
use patchtrace::surface::RationalBezierPatch;
use patchtrace_converters::generate::{sphere_patches, torus_patches};
use patchtrace_model::PatchData;
use rayon::prelude::*;
use std::path::Path;

fn opts(method: Method, tolerance: f64, newton: NewtonVariant) -> ExactOptions {
    ExactOptions {
        method,
        tolerance,
        newton,
        ..ExactOptions::default()
    }
}

fn load(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    load_scene(&p, &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A scene of surfaces, each a list of patches translated by an offset.
fn scene_of(surfaces: &[(Vec<PatchData>, DVec3)]) -> Scene {
    let mut scene = Scene {
        materials: vec![Material::default()],
        ..Default::default()
    };
    for (si, (patches, off)) in surfaces.iter().enumerate() {
        let first = scene.patches.len();
        for pd in patches {
            let pts: Vec<[f64; 4]> = pd
                .points
                .iter()
                .map(|p| [p[0] + off.x, p[1] + off.y, p[2] + off.z, p[3]])
                .collect();
            let patch =
                RationalBezierPatch::from_euclidean(pd.degree.0, pd.degree.1, &pts).unwrap();
            scene.patches.push(ScenePatch {
                patch,
                surface: si,
                u_range: (0.0, 1.0),
                v_range: (0.0, 1.0),
            });
        }
        scene.surfaces.push(SurfaceInfo {
            kind: SurfaceKind::Bezier,
            degree: patches[0].degree,
            domain: ((0.0, 1.0), (0.0, 1.0)),
            material: 0,
            name: format!("s{si}"),
            first_patch: first,
            patch_count: patches.len(),
        });
    }
    scene
}

/// Primary rays of the scene camera, row by row (each row one scanline).
fn camera_rows(scene: &Scene, w: usize, h: usize) -> Vec<Vec<Ray>> {
    patchtrace::render::RenderCamera::new(&scene.camera_or_framing(), w as u32, h as u32)
        .pixel_centre_rows()
}

/// Trace each row as one scanline through `closest_hits` (rows in parallel,
/// each with its own context); returns the hits and the merged counters.
fn trace_rows(accel: &ExactAccel, rows: &[Vec<Ray>]) -> (Vec<Vec<Option<Hit>>>, TraceStats) {
    let out: Vec<(Vec<Option<Hit>>, TraceStats)> = rows
        .par_iter()
        .map(|row| {
            let mut ctx = TraceContext::default();
            let mut hits = vec![None; row.len()];
            accel.closest_hits(row, &mut hits, &mut ctx);
            (hits, ctx.stats)
        })
        .collect();
    let mut stats = TraceStats::default();
    let mut hits = Vec::new();
    for (h, s) in out {
        stats.add(&s);
        hits.push(h);
    }
    (hits, stats)
}

/// Compare one hybrid answer with the clipping reference. `rel_t`: relative
/// tolerance on t; `seam`: how far apart (world units) the two patches' points
/// may be when the answers name different patches of the same surface.
fn compare(
    scene: &Scene,
    ray: &Ray,
    h: Option<Hit>,
    c: Option<Hit>,
    rel_t: f64,
    seam: f64,
) -> Result<(), String> {
    match (h, c) {
        (None, None) => Ok(()),
        (Some(h), None) => Err(format!("hybrid hit {h:?}, clip missed")),
        (None, Some(c)) => Err(format!("hybrid missed, clip hit {c:?}")),
        (Some(h), Some(c)) => {
            if (h.t - c.t).abs() > rel_t * c.t.abs() {
                return Err(format!(
                    "t differs: hybrid {h:?} clip {c:?} (rel {:e})",
                    (h.t - c.t).abs() / c.t
                ));
            }
            if h.prim != c.prim {
                let (Prim::Patch(a), Prim::Patch(b)) = (h.prim, c.prim) else {
                    return Err(format!("different prims: hybrid {h:?} clip {c:?}"));
                };
                let (pa, pb) = (&scene.patches[a as usize], &scene.patches[b as usize]);
                if pa.surface != pb.surface {
                    return Err(format!("different surfaces: hybrid {h:?} clip {c:?}"));
                }
                let d = (pa.patch.eval(h.u, h.v) - pb.patch.eval(c.u, c.v)).length();
                if d > seam {
                    return Err(format!(
                        "different patches {a} vs {b}, points {d:e} apart: hybrid {h:?} clip {c:?}"
                    ));
                }
            }
            let _ = ray;
            Ok(())
        }
    }
}

fn compare_all(
    scene: &Scene,
    rows: &[Vec<Ray>],
    hy: &[Vec<Option<Hit>>],
    cl: &[Vec<Option<Hit>>],
    rel_t: f64,
    seam: f64,
    what: &str,
) -> (usize, usize, usize) {
    let mut bad = Vec::new();
    let (mut hits, mut seams) = (0, 0);
    for (j, row) in rows.iter().enumerate() {
        for (i, r) in row.iter().enumerate() {
            if cl[j][i].is_some() {
                hits += 1;
            }
            if let (Some(a), Some(b)) = (hy[j][i], cl[j][i]) {
                if a.prim != b.prim {
                    seams += 1;
                }
            }
            if let Err(e) = compare(scene, r, hy[j][i], cl[j][i], rel_t, seam) {
                bad.push(format!("{what} pixel ({i},{j}) ray {r:?}: {e}"));
            }
        }
    }
    for b in bad.iter().take(10) {
        eprintln!("{b}");
    }
    assert!(
        bad.is_empty(),
        "{what}: {} of {} rays differ from clipping",
        bad.len(),
        rows.len() * rows[0].len()
    );
    (hits, seams, bad.len())
}

/// Every hit on the reference's patch has `|Δu| + |Δv| ≤ cv` from the
/// reference root.
fn within_cv(
    scene: &Scene,
    rows: &[Vec<Ray>],
    hy: &[Vec<Option<Hit>>],
    reference: &[Vec<Option<Hit>>],
    cv: f64,
    what: &str,
) {
    let _ = scene;
    let mut worst: f64 = 0.0;
    for (j, row) in rows.iter().enumerate() {
        for i in 0..row.len() {
            if let (Some(a), Some(b)) = (hy[j][i], reference[j][i]) {
                if a.prim == b.prim {
                    let d = (a.u - b.u).abs() + (a.v - b.v).abs();
                    worst = worst.max(d);
                    assert!(
                        d <= cv,
                        "{what} ({i},{j}): |du|+|dv| = {d:e} > Cv: {a:?} vs {b:?}"
                    );
                }
            }
        }
    }
    eprintln!("{what}: worst |du|+|dv| to the Cv=1e-10 root {worst:e}");
}

fn print_table1(what: &str, s: &TraceStats, hits: usize) {
    let h = &s.hybrid;
    eprintln!(
        "{what}: hits {hits}, newton_calls {}, converged {} ({:.2}%), iterations {} (avg {:.2}), closest {}, not_closest {}, clip_hits {}",
        h.newton_calls,
        h.newton_converged,
        100.0 * h.newton_converged as f64 / h.newton_calls.max(1) as f64,
        h.newton_iterations,
        h.newton_iterations as f64 / h.newton_converged.max(1) as f64,
        h.closest,
        h.not_closest,
        h.clip_hits
    );
}

/// Hybrid (Full and Simple Newton) vs clipping on a scene's camera image, at
/// Cv = 1e-4 and Cv = 1e-10. Returns the Full/1e-4 counters and hit count.
fn scene_vs_clip(name: &str, n: usize) -> (TraceStats, usize) {
    let scene = load(name);
    let diag = scene.bounds().diagonal();
    let rows = camera_rows(&scene, n, n);
    let mut first = None;
    let tight = ExactAccel::new(&scene, opts(Method::Clip, 1e-10, NewtonVariant::Full));
    let (reference, _) = trace_rows(&tight, &rows);
    for (tol, rel_t, seam) in [(1e-4, 1e-6, 1e-6 * diag), (1e-10, 1e-9, 1e-9 * diag)] {
        let clip = ExactAccel::new(&scene, opts(Method::Clip, tol, NewtonVariant::Full));
        let (cl, _) = trace_rows(&clip, &rows);
        for variant in [NewtonVariant::Full, NewtonVariant::Simple] {
            let hyb = ExactAccel::new(&scene, opts(Method::Hybrid, tol, variant));
            let (hy, st) = trace_rows(&hyb, &rows);
            let what = format!("{name} {variant:?} Cv={tol:e}");
            let (hits, seams) = if variant == NewtonVariant::Simple && tol > 1e-6 {
                // Simple Newton converges linearly: stopping at a step of Cv
                // leaves an error of order Cv in (u, v) (measured up to
                // ~1.2e-4, t up to ~6e-6 relative): the last step is ≤ Cv,
                // the remaining error is step·ρ/(1−ρ) for contraction ρ.
                // Require same hit/miss and surface as clipping, and (u, v)
                // within 2·Cv of the tight root (ρ ≤ 2/3).
                let (h, s, _) = compare_all(&scene, &rows, &hy, &cl, 1e-4, 1e-4 * diag, &what);
                within_cv(&scene, &rows, &hy, &reference, 2.0 * tol, &what);
                (h, s)
            } else {
                let (h, s, _) = compare_all(&scene, &rows, &hy, &cl, rel_t, seam, &what);
                (h, s)
            };
            print_table1(&what, &st, hits);
            eprintln!("{what}: {seams} seam hits on a neighbouring patch");
            assert!(st.hybrid.newton_calls > 0, "{what}: Newton never ran");
            // Traversal coherence: most rays start from what their
            // predecessor hit, and mostly hit it again.
            assert!(
                st.lead_tests as f64 > 0.8 * st.rays as f64 && st.lead_kept * 2 > st.lead_tests,
                "{what}: {} of {} rays tested their predecessor's hit first, {} kept it",
                st.lead_tests,
                st.rays,
                st.lead_kept
            );
            if first.is_none() {
                first = Some((st, hits));
            }
        }
    }
    first.unwrap()
}

#[test]
fn teapot_hybrid_equals_clip() {
    let (st, _) = scene_vs_clip("teapot.gltf", 160);
    let h = st.hybrid;
    // The scene has a floor mesh: Newton's share is measured on patch hits.
    let hits = h.closest + h.not_closest + h.clip_hits;
    assert!(
        h.newton_converged as f64 >= 0.95 * h.newton_calls as f64,
        "Newton converged in only {} of {} runs",
        h.newton_converged,
        h.newton_calls
    );
    assert!(
        h.newton_converged as f64 > 0.5 * hits as f64,
        "Newton found only {} of {} hits",
        h.newton_converged,
        hits
    );
}

#[test]
fn rings_hybrid_equals_clip() {
    let (st, _) = scene_vs_clip("rings.gltf", 160);
    // Rings has a floor mesh: Newton's share is measured on patch hits.
    let h = st.hybrid;
    assert!(h.newton_converged as f64 > 0.5 * (h.closest + h.not_closest + h.clip_hits) as f64);
    // First hits on a patch: many single-crossing pieces were settled by
    // Newton instead of clipping (and the hits above still equal clipping's).
    assert!(
        st.grid.newton_pieces > st.grid.sub_clips / 4,
        "Newton settled {} pieces, {} were clipped",
        st.grid.newton_pieces,
        st.grid.sub_clips
    );
}

#[test]
fn mirrors_hybrid_equals_clip() {
    scene_vs_clip("mirrors.gltf", 160);
}

// ---------------------------------------------------------------------------
// Analytic shapes: silhouettes and depth jumps along scanlines.
// ---------------------------------------------------------------------------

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
            let grazing = c.map_or(false, |h| {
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

// ---------------------------------------------------------------------------
// §3's incorrect solution: a fold whose front sheet appears abruptly.
// ---------------------------------------------------------------------------

/// The fold's profile in (x, z): a cubic from (-3, -1) along the back, round
/// the bend and back over it to (0, 1), where the front sheet ends. z(u) is
/// monotone (z' = 12u(1-u)), so a ray along -z at x = c meets the back sheet
/// alone for c < 0 and both sheets for 0 < c < max x.
const FOLD: [[f64; 2]; 4] = [[-3.0, -1.0], [3.0, -1.0], [3.0, 1.0], [0.0, 1.0]];

fn fold_patch() -> PatchData {
    let mut points = Vec::new();
    for j in 0..4 {
        let y = j as f64 / 3.0;
        for p in FOLD {
            points.push([p[0], y, p[1], 1.0]);
        }
    }
    PatchData {
        degree: (3, 3),
        points,
    }
}

fn bez3(c: [f64; 4], u: f64) -> f64 {
    let s = 1.0 - u;
    s * s * s * c[0] + 3.0 * s * s * u * c[1] + 3.0 * s * u * u * c[2] + u * u * u * c[3]
}

/// The fold's closest crossing for a ray o + t·d with d.x = 0, d.z = -1:
/// all roots u of x(u) = o.x (dense bracketing + bisection), t = o.z - z(u),
/// keeping those whose y lies on [0, 1].
fn fold_analytic(ray: &Ray) -> Option<f64> {
    assert!(ray.d.x == 0.0 && ray.d.z == -1.0);
    let xs = FOLD.map(|p| p[0]);
    let zs = FOLD.map(|p| p[1]);
    let g = |u: f64| bez3(xs, u) - ray.o.x;
    let n = 20_000;
    let mut best: Option<f64> = None;
    for k in 0..n {
        let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        let (ga, gb) = (g(a), g(b));
        if ga == 0.0 || (ga > 0.0) != (gb > 0.0) {
            let (mut lo, mut hi) = (a, b);
            for _ in 0..200 {
                let m = 0.5 * (lo + hi);
                if (g(m) > 0.0) == (ga > 0.0) {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            let u = 0.5 * (lo + hi);
            let t = ray.o.z - bez3(zs, u);
            let y = ray.o.y + t * ray.d.y;
            if t > 0.0 && (0.0..=1.0).contains(&y) && best.map_or(true, |b| t < b) {
                best = Some(t);
            }
        }
    }
    best
}

#[test]
fn fold_obstruction_detection_catches_the_far_root() {
    let scene = scene_of(&[(vec![fold_patch()], DVec3::ZERO)]);
    // Scanlines along +x, from where only the back sheet is hit into where
    // the front sheet covers it (from x = 0 on).
    let rows: Vec<Vec<Ray>> = (0..9)
        .map(|j| {
            let y = 0.1 + 0.1 * j as f64;
            (0..101)
                .map(|i| {
                    let x = -1.0 + 2.5 * i as f64 / 100.0 + 0.00371;
                    Ray::new(DVec3::new(x, y, 5.0), DVec3::new(0.0, 0.013, -1.0))
                })
                .collect()
        })
        .collect();
    for tol in [1e-4, 1e-10] {
        let clip = ExactAccel::new(&scene, opts(Method::Clip, tol, NewtonVariant::Full));
        let (cl, _) = trace_rows(&clip, &rows);
        // Clipping against the geometry.
        for (j, row) in rows.iter().enumerate() {
            for (i, r) in row.iter().enumerate() {
                let a = fold_analytic(r);
                let c = cl[j][i].map(|h| h.t);
                let ok = match (a, c) {
                    (None, None) => true,
                    (Some(a), Some(c)) => (a - c).abs() <= 1e-6 * a,
                    _ => false,
                };
                assert!(ok, "fold ({i},{j}) Cv={tol:e}: analytic {a:?}, clip {c:?}");
            }
        }
        let rel_t = if tol > 1e-6 { 1e-6 } else { 1e-9 };
        for variant in [NewtonVariant::Full, NewtonVariant::Simple] {
            let hyb = ExactAccel::new(&scene, opts(Method::Hybrid, tol, variant));
            let (hy, st) = trace_rows(&hyb, &rows);
            let what = format!("fold {variant:?} Cv={tol:e}");
            let (hits, _, _) = compare_all(&scene, &rows, &hy, &cl, rel_t, 1e-9 * 8.0, &what);
            print_table1(&what, &st, hits);
            assert!(
                st.hybrid.not_closest >= rows.len() as u64,
                "{what}: obstruction detection should reject the seeded far root on every scanline (not_closest = {})",
                st.hybrid.not_closest
            );
        }
        // Without verification: Newton alone, from the previous ray's
        // (reference) root, lands on the back sheet, behind the true hit.
        let patch = &scene.patches[0].patch;
        let mut wrong = 0;
        for (j, row) in rows.iter().enumerate() {
            for i in 1..row.len() {
                let (Some(prev), Some(cur)) = (cl[j][i - 1], cl[j][i]) else {
                    continue;
                };
                let nopts = NewtonOptions {
                    variant: NewtonVariant::Full,
                    max_iterations: 8,
                    tolerance: tol,
                };
                if let NewtonOutcome::Converged(h, _) =
                    newton(patch, &RayFrame::new(&row[i]), (prev.u, prev.v), &nopts)
                {
                    if h.t > cur.t * (1.0 + 1e-3) {
                        wrong += 1;
                        if wrong == 1 {
                            eprintln!(
                                "fold Cv={tol:e}: Newton from the previous root converges to t = {} (u = {}), the closest hit is t = {} (u = {})",
                                h.t, h.u, cur.t, cur.u
                            );
                        }
                    }
                }
            }
        }
        eprintln!("fold Cv={tol:e}: {wrong} rays where unverified Newton returns a farther root");
        assert!(
            wrong >= rows.len(),
            "Newton alone should go wrong where the front sheet appears"
        );
    }
}

// ---------------------------------------------------------------------------
// Non-seeded single rays.
// ---------------------------------------------------------------------------

#[test]
fn single_closest_hit_equals_clip() {
    for name in ["teapot.gltf", "rings.gltf"] {
        let scene = load(name);
        let diag = scene.bounds().diagonal();
        let rows = camera_rows(&scene, 64, 64);
        for tol in [1e-4, 1e-10] {
            let clip = ExactAccel::new(&scene, opts(Method::Clip, tol, NewtonVariant::Full));
            let hyb = ExactAccel::new(&scene, opts(Method::Hybrid, tol, NewtonVariant::Full));
            let mut cctx = TraceContext::default();
            let mut hctx = TraceContext::default();
            let cl: Vec<Vec<Option<Hit>>> = rows
                .iter()
                .map(|row| row.iter().map(|r| clip.closest_hit(r, &mut cctx)).collect())
                .collect();
            // Rays in a scattered order, all through one context: no seeds.
            let mut hy = vec![vec![None; rows[0].len()]; rows.len()];
            let n = rows.len() * rows[0].len();
            for k in 0..n {
                let idx = (k * 1597) % n;
                let (j, i) = (idx / rows[0].len(), idx % rows[0].len());
                hy[j][i] = hyb.closest_hit(&rows[j][i], &mut hctx);
            }
            let (rel_t, seam) = if tol > 1e-6 {
                (1e-6, 1e-6 * diag)
            } else {
                (1e-9, 1e-9 * diag)
            };
            let what = format!("{name} single rays Cv={tol:e}");
            let (hits, _, _) = compare_all(&scene, &rows, &hy, &cl, rel_t, seam, &what);
            print_table1(&what, &hctx.stats, hits);
            assert_eq!(hctx.stats.hybrid.newton_calls, 0, "no scanline, no seeds");
            assert!(hits > 0);
        }
    }
}

// ---------------------------------------------------------------------------
// Coherent secondary rays.
// ---------------------------------------------------------------------------

/// Mirror rays of a row of camera hits (from the clipping reference, so both
/// methods trace the very same rays), each with the hit it leaves from;
/// `None` where the camera ray missed.
fn reflection_rows(scene: &Scene, clip: &ExactAccel, w: usize) -> Vec<Vec<Option<(Ray, Hit)>>> {
    let rows = camera_rows(scene, w, w);
    let mut ctx = TraceContext::default();
    rows.iter()
        .map(|row| {
            row.iter()
                .map(|r| {
                    let h = clip.closest_hit(r, &mut ctx)?;
                    let si = clip.interaction(r, &h);
                    let d = r.d.normalize();
                    let n = if si.ns.dot(d) > 0.0 { -si.ns } else { si.ns };
                    let refl = d - 2.0 * d.dot(n) * n;
                    Some((patchtrace::render::spawn::spawn_ray(&si, refl), h))
                })
                .collect()
        })
        .collect()
}

/// Reflected rays traced in scanline order through one context per row reuse
/// the previous ray's roots as Newton seeds, and still find exactly what
/// clipping finds; with the option off, no Newton run starts at all.
#[test]
fn coherent_reflection_rays_equal_clip() {
    for name in ["mirrors.gltf", "gallery.gltf"] {
        let scene = load(name);
        let diag = scene.bounds().diagonal();
        let clip = ExactAccel::new(&scene, opts(Method::Clip, 1e-4, NewtonVariant::Full));
        let rows = reflection_rows(&scene, &clip, 48);
        let mut one_by_one_clip_hits = 0;
        for coherent in [false, true] {
            let hyb = ExactAccel::new(
                &scene,
                ExactOptions {
                    secondary_coherence: coherent,
                    ..opts(Method::Hybrid, 1e-4, NewtonVariant::Full)
                },
            );
            let (mut hctx, mut cctx) = (TraceContext::default(), TraceContext::default());
            let (mut traced, mut bad) = (0usize, Vec::new());
            for (j, row) in rows.iter().enumerate() {
                hctx.start_scanline();
                for (i, item) in row.iter().enumerate() {
                    let Some((ray, origin)) = item else { continue };
                    traced += 1;
                    let h = hyb.closest_hit_from(ray, origin, &mut hctx);
                    let c = clip.closest_hit_from(ray, origin, &mut cctx);
                    if let Err(e) = compare(&scene, ray, h, c, 1e-6, 1e-6 * diag) {
                        bad.push(format!("{name} reflection ({i},{j}): {e}"));
                    }
                }
            }
            for b in bad.iter().take(10) {
                eprintln!("{b}");
            }
            assert!(
                bad.is_empty(),
                "{name}: {} of {traced} reflected rays differ",
                bad.len()
            );
            let s = &hctx.stats.hybrid;
            eprintln!(
                "{name} coherent={coherent}: {traced} rays, Newton calls {}, converged {}, clip hits {}",
                s.newton_calls, s.newton_converged, s.clip_hits
            );
            if coherent {
                // Seeds were used, mostly converged, and spared clipping runs.
                assert!(
                    s.newton_calls > traced as u64 / 10,
                    "coherence unused: {s:?}"
                );
                assert!(s.newton_converged * 10 >= s.newton_calls * 7, "{s:?}");
                assert!(s.clip_hits < one_by_one_clip_hits, "{s:?}");
            } else {
                assert_eq!(s.newton_calls, 0);
                one_by_one_clip_hits = s.clip_hits;
            }
        }
    }
}

// ---------------------------------------------------------------------------
// Eq. 13 as published is a heuristic; the crossing cone is not.
// ---------------------------------------------------------------------------

/// A camera ray of the teapot scene meets the bottom patch twice, 0.02 apart
/// near its rim, although that patch is flat by the paper's measure. Eq. 13
/// (`tan α ≥ k·h/w`) says one crossing; the grid's crossing cone must not
/// skip the nearer root's piece when verifying the farther one, and the
/// hybrid must return the nearer.
#[test]
fn eq13_counterexample_on_the_teapot_bottom() {
    use patchtrace::geometry::BoxRay;
    use patchtrace::intersect::obstruction::{ObstructionGrid, Segment, SlabBox, WalkScratch};
    use patchtrace::intersect::{clip_patch, ClipScratch, ClipStats, Query};
    let scene = load("teapot.gltf");
    let patch = &scene.patches[31].patch;
    let ray = Ray {
        o: DVec3::new(-1.4548602928331875, 1.4175784655365875, 1.8951155087876261),
        d: DVec3::new(0.5606854735920402, -0.5575853991217095, -0.6121522052473168),
        tmin: 0.0,
        tmax: f64::INFINITY,
    };
    // Both roots, by clipping: the closest, then the closest beyond it.
    let (mut sc, mut st) = (ClipScratch::default(), ClipStats::default());
    let near = clip_patch(patch, &ray, 1e-10, Query::Closest, &mut sc, &mut st).expect("a hit");
    let beyond = Ray {
        tmin: near.t * (1.0 + 1e-9),
        ..ray
    };
    let far =
        clip_patch(patch, &beyond, 1e-10, Query::Closest, &mut sc, &mut st).expect("a second root");
    assert!(far.t - near.t > 1e-3 * near.t, "{near:?} {far:?}");
    // The paper's test on the whole (flat) patch claims a single crossing.
    let whole = SlabBox::of_patch(patch);
    assert!(whole.thickness() <= 0.1 * whole.width());
    assert!(
        whole.single_crossing(ray.d),
        "Eq. 13 should (wrongly) pass here"
    );
    // The cone never covers the near root's piece from the far root.
    let grid = ObstructionGrid::build(patch);
    let near_piece = grid.locate(near.u, near.v);
    if let Some((lo, hi)) = grid.single_crossing_range(far.u, far.v, ray.d) {
        assert!(!(lo..hi).contains(&near_piece), "cone skips the near root");
    }
    // Obstruction detection from the far root (what the hybrid runs after
    // Newton converges there) finds the near one.
    let frame = RayFrame::new(&ray);
    let NewtonOutcome::Converged(h, _) =
        newton(patch, &frame, (far.u, far.v), &NewtonOptions::default())
    else {
        panic!("Newton from the far root should converge to it");
    };
    assert!((h.t - far.t).abs() < 1e-9 * far.t);
    let seg = Segment {
        patch,
        ray: &ray,
        br: &BoxRay::new(&ray),
        t0: 0.0,
        t1: h.t * (1.0 - 1e-9),
        own: Some((h.u, h.v)),
        tolerance: 1e-4,
    };
    let mut work = WalkScratch {
        clip: &mut sc,
        clip_stats: &mut st,
        counters: &mut Default::default(),
    };
    let found = grid
        .closest_on_segment(&seg, &mut work)
        .expect("the near root");
    assert!(
        (found.t - near.t).abs() < 1e-9 * near.t,
        "{found:?} vs {near:?}"
    );
}

/// Scanlines traced as fans (one BVH walk per run of rays) find the same
/// closest hits as the same rays traced one by one with a walk each.
#[test]
fn fans_find_what_single_rays_find() {
    for name in ["rings.gltf", "teapot.gltf"] {
        let scene = load(name);
        for tight_bounds in [false, true] {
            let accel = ExactAccel::new(
                &scene,
                ExactOptions {
                    tight_bounds,
                    ..opts(Method::Clip, 1e-9, NewtonVariant::Full)
                },
            );
            let rows = camera_rows(&scene, 96, 72);
            let (fanned, stats) = trace_rows(&accel, &rows);
            assert!(
                stats.fan_rays * 10 >= stats.rays * 9,
                "{name}: only {} of {} rays in fans",
                stats.fan_rays,
                stats.rays
            );
            let mut ctx = TraceContext::default();
            for (row, hits) in rows.iter().zip(&fanned) {
                for (ray, fan_hit) in row.iter().zip(hits) {
                    let single = accel.closest_hit(ray, &mut ctx);
                    assert_eq!(
                        fan_hit.map(|h| h.t),
                        single.map(|h| h.t),
                        "{name} (tight {tight_bounds}): {ray:?}"
                    );
                }
            }
        }
    }
}

/// Grids built when a ray first needs them give the same hits, bit for bit,
/// and the same counters, as grids built at setup, whatever order the
/// patches are first met in: here the lazy accelerator traces the rows
/// bottom first, in parallel, so other threads build other grids first.
#[test]
fn grids_built_on_first_use_equal_grids_built_at_setup() {
    use patchtrace::accel::GridBuild;
    for name in ["teapot.gltf", "rings.gltf", "mirrors.gltf", "gallery.gltf"] {
        let scene = load(name);
        let rows = camera_rows(&scene, 96, 72);
        let with = |grids| {
            ExactAccel::new(
                &scene,
                ExactOptions {
                    grids,
                    ..opts(Method::Hybrid, 1e-4, NewtonVariant::Full)
                },
            )
        };
        let eager = with(GridBuild::AtSetup);
        let lazy = with(GridBuild::OnFirstUse);
        assert_eq!(lazy.memory().grids_built, 0, "{name}: built before any ray");
        let (want, want_stats) = trace_rows(&eager, &rows);
        let reversed: Vec<Vec<Ray>> = rows.iter().rev().cloned().collect();
        let (mut got, got_stats) = trace_rows(&lazy, &reversed);
        got.reverse();
        assert!(got == want, "{name}: lazy grids changed a hit");
        assert_eq!(got_stats, want_stats, "{name}: lazy grids changed the work");
        let built = lazy.memory().grids_built;
        assert!(
            built > 0 && built <= scene.patches.len(),
            "{name}: {built} grids"
        );
    }
}
