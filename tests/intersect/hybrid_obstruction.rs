//! Obstruction detection, the hybrid's guard against Newton converging to a
//! farther root: §3's incorrect solution (a fold whose front sheet appears
//! abruptly, where Newton alone goes wrong and the verified hybrid does not),
//! and the counterexample to Eq. 13 as published on the teapot's bottom,
//! where the grid's crossing cone must not skip the nearer root.

use crate::common;
use common::hybrid::*;
use glam::DVec3;
use patchtrace::accel::{ExactAccel, Method};
use patchtrace::geometry::Ray;
use patchtrace::intersect::{newton, NewtonOptions, NewtonOutcome, NewtonVariant, RayFrame};
use patchtrace_model::PatchData;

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
        trim: Vec::new(),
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
            if t > 0.0 && (0.0..=1.0).contains(&y) && best.is_none_or(|b| t < b) {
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
        own_ends: true,
        tolerance: 1e-4,
        trim: None,
        query: Query::Closest,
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

// ---------------------------------------------------------------------------
// Beyond the cones: regions that bend away from the ray's side.
// ---------------------------------------------------------------------------

/// A biquadratic graph `z = a·x² + b·y² + c·x·y` over `[−½, ½]²` (exact
/// Bernstein coefficients), normals towards `+z`.
fn quadric(a: f64, b: f64, c: f64) -> patchtrace::surface::RationalBezierPatch {
    let sq = [0.25, -0.25, 0.25];
    let lin = [-0.5, 0.0, 0.5];
    let pts: Vec<[f64; 4]> = (0..3)
        .flat_map(|j| {
            (0..3).map(move |i| {
                let z = a * sq[i] + b * sq[j] + c * lin[i] * lin[j];
                [i as f64 / 2.0 - 0.5, j as f64 / 2.0 - 0.5, z, 1.0]
            })
        })
        .collect();
    patchtrace::surface::RationalBezierPatch::from_euclidean(2, 2, &pts).unwrap()
}

/// Rays leaving a surface point and rays arriving at one, on either side,
/// down to 1e-3 rad from the tangent plane, through the grid walk from that
/// root against Bézier clipping of the whole patch on the same segment:
/// every other root clipping finds, the walk finds. On a cap the walk
/// proves most grazing rays free by the cap's bending (no cone can); on a
/// saddle, a twisted quadric and the teapot, clipping does find roots
/// beside the known one, which a bending proof claimed wrongly would skip.
#[test]
fn walks_from_a_root_skip_only_regions_bending_away() {
    use patchtrace::geometry::BoxRay;
    use patchtrace::intersect::obstruction::{GridCounters, ObstructionGrid, Segment, WalkScratch};
    use patchtrace::intersect::{clip_patch, ClipScratch, ClipStats, Query};
    let teapot = load("teapot.bpt");
    let mut shapes = vec![
        ("cap", quadric(-1.0, -0.6, 0.0)),
        ("bowl", quadric(0.8, 1.0, 0.0)),
        ("saddle", quadric(1.0, -1.0, 0.0)),
        ("twisted", quadric(-1.0, -1.0, 3.0)),
    ];
    for (k, sp) in teapot.patches.iter().enumerate() {
        shapes.push((
            if k < 12 { "teapot body" } else { "teapot" },
            sp.patch.clone(),
        ));
    }
    let mut rng = common::rng::Rng(0xc0ffee);
    let (mut sc, mut st) = (ClipScratch::default(), ClipStats::default());
    let (mut convex_caps, mut rehits) = (0u64, 0usize);
    for (name, patch) in &shapes {
        let grid = ObstructionGrid::build(patch);
        let size = patch.bounds().diagonal();
        let mut counters = GridCounters::default();
        for _ in 0..300 {
            let (u, v) = (rng.range(0.02, 0.98), rng.range(0.02, 0.98));
            let (x, pu, pv) = patch.first_derivatives(u, v);
            let n = patch.normal(u, v);
            let tangent = (rng.range(-1.0, 1.0) * pu.normalize()
                + rng.range(-1.0, 1.0) * pv.normalize())
            .try_normalize()
            .unwrap_or(pu.normalize());
            let tangent = (tangent - n * n.dot(tangent)).normalize();
            let alpha = 10f64.powf(rng.range(-3.0, -0.3));
            let side = if rng.next() < 0.5 { 1.0 } else { -1.0 };
            let arriving = rng.next() < 0.5;
            let up = tangent * alpha.cos() + n * (side * alpha.sin());
            // Leaving x along `up`, or arriving at x along `-up` from a
            // patch size away; the segment stops short of x by 1e-6 of it.
            let (ray, t0, t1) = if arriving {
                (Ray::new(x + size * up, -up), 0.0, size * (1.0 - 1e-6))
            } else {
                (Ray::new(x, up), 1e-6 * size, 4.0 * size)
            };
            let seg = Segment {
                patch,
                ray: &ray,
                br: &BoxRay::new(&ray),
                t0,
                t1,
                own: Some((u, v)),
                own_ends: arriving,
                tolerance: 1e-10,
                trim: None,
                query: Query::Closest,
            };
            let mut work = WalkScratch {
                clip: &mut sc,
                clip_stats: &mut st,
                counters: &mut counters,
            };
            let got = grid.closest_on_segment(&seg, &mut work);
            let range = Ray {
                tmin: t0,
                tmax: t1,
                ..ray
            };
            let want = clip_patch(patch, &range, 1e-10, Query::Closest, &mut sc, &mut st);
            match (got, want) {
                (None, None) => {}
                (Some(g), Some(w)) => assert!(
                    (g.t - w.t).abs() <= 1e-7 * size,
                    "{name}: walk {g:?}, clipping {w:?} for {ray:?}"
                ),
                _ => panic!(
                    "{name}: walk {got:?}, clipping {want:?} for {ray:?} (arriving {arriving})"
                ),
            }
            rehits += (want.is_some() && *name != "cap") as usize;
        }
        if *name == "cap" {
            convex_caps = counters.own_convex;
        }
    }
    assert!(
        convex_caps > 50,
        "the cap's bending proved {convex_caps} walks"
    );
    assert!(
        rehits > 20,
        "only {rehits} rays met a non-convex patch again"
    );
}
