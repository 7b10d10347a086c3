//! The hard cases of exact closest-hit tracing: grazing rays and silhouettes;
//! roots on patch boundaries, seams and corners; collapsed edges and poles;
//! rational weights (the sphere, torus and NURBS sphere nets, random weights on
//! the folded patch); double and near-double roots (tangent rays, close root
//! pairs); Newton converging to a farther root (the hybrid traces every case
//! again along scanlines, Newton seeded by the previous ray's hit; the folded
//! patch stacks three layers); and self-intersection of secondary rays (windows
//! starting just past the first root, rays from inside a closed surface). Each
//! is checked against an independent answer: the ray/sphere quadratic, the
//! ray/torus quartic (all real roots isolated by the recursive derivative
//! method; tangency measured by the exact signed distance at its critical
//! points), or the brute-force quadtree finder (`tests/common/brute.rs`), its
//! root taken to ulps by an independent 3×3 Newton. Nothing expected comes from
//! the code under test. Each case is three tests, one per method (`case::clip`,
//! `case::hybrid_full`, `case::hybrid_simple`; see `hard_case!`). Every ray
//! goes through both `ExactAccel` with that method (`closest_hit`, `occluded`,
//! `interaction`; for the hybrid also `closest_hits` along scanlines) and
//! `clip_patch` on every patch (Query::Closest and Query::Any); see
//! `tests/common/hard.rs`.
//!
//! # The rules (what "correct" means)
//!
//! - **Hit/miss** must match the reference on every ray further than
//!   `AMB_REL = 1e-11` of the object's size from tangency (sphere: `|R −
//!   distance of the line from the centre|`; torus: `|g|` at the quartic's
//!   critical points before the first root, or the depth of the pair it
//!   opens). That is 100× tighter than a band of 1e-9 of the size and 10× the
//!   clipper's own singular-case tolerance (1e-12 of a patch). Silhouette
//!   scanlines from 0.99R to 1.01R and rays at R(1 ± 1e-7) are covered, and
//!   rays are checked down to R(1 ± 1e-10).
//! - Inside that band a ray is **tangent within tolerance** (e.g. grazing
//!   rays at α ≤ 1e-6 on the unit sphere: the chord's depth α²R/2 is below
//!   it): a hit or a miss are both right, but a reported hit must lie within
//!   the band of the surface (independent distance of `o + t·d`).
//! - **t**: `|Δt| ≤ 1e-9·t + 64·ε·scale / (sin α·|d|)`, α the grazing angle
//!   at the reference root, `scale` the magnitude of the coordinates (|o| plus
//!   the scene's). The first term is a 1e-9 relative bar; the second is
//!   the conditioning of the root itself: every coordinate is rounded by
//!   ~ε·scale and grazing incidence stretches that by 1/sin α along the ray,
//!   so no method can do better. Every ray with sin α ≥ 1e-3 must also meet
//!   1e-9 relative outright. The measured conditioning coefficient is printed
//!   ("max cond coeff", ≤ ~20 against the allowed 64).
//! - **Any-hit** (`occluded`, Query::Any) must exist exactly when closest-hit
//!   does, on every ray outside the tangency band, also on windows
//!   `(tmin, tmax)` that end just before or start just after the first root.
//! - Brute-force references: a root with incidence |cos| < 1e-4 is tangent
//!   within tolerance (as in `clip_vs_bruteforce.rs`).
//!
//! Figures (max errors, leak counts, timings, and per test the scanline
//! Newton counters) are printed with
//! `cargo test --test clip_hard_cases -- --nocapture`.

mod common;
use common::brute;
use common::hard::*;
use glam::DVec3;
use patchtrace::accel::Accelerator;
use patchtrace::geometry::Ray;
use patchtrace::scene::{load_scene, LoadOptions};
use patchtrace_converters::generate::{sphere_patches, torus_patches};
use patchtrace_model::PatchData;
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::time::Instant;

/// `hard_case!(name)` makes the module `name` of three tests, one per
/// method, each running `fn name(method: &MethodUnderTest)` with its method:
/// `name::clip` (Method::Clip), `name::hybrid_full` and `name::hybrid_simple`
/// (Method::Hybrid with full or simple Newton). A failure thus names its
/// method, `cargo test --test clip_hard_cases name` runs all three, and
/// `cargo test --test clip_hard_cases hybrid_simple` runs one method on
/// every case. (The module lives in the type namespace, the function in the
/// value namespace, so they can share the name.)
macro_rules! hard_case {
    ($name:ident) => {
        mod $name {
            use super::common::hard::{run_hard_case, Variant};

            #[test]
            fn clip() {
                run_hard_case(stringify!($name), Variant::Clip, super::$name);
            }

            #[test]
            fn hybrid_full() {
                run_hard_case(stringify!($name), Variant::HybridFull, super::$name);
            }

            #[test]
            fn hybrid_simple() {
                run_hard_case(stringify!($name), Variant::HybridSimple, super::$name);
            }
        }
    };
}

/// The paper's Cv, the library default.
const TOL: f64 = 1e-4;
const BIG: f64 = 1.0;
const SMALL: f64 = 0.4;

fn sphere_setup(method: &MethodUnderTest, s: f64, c: DVec3, tol: f64) -> (Engine, Sphere) {
    let scene = scene_of(&sphere_patches(1.0), |p| c + s * p);
    let sph = Sphere { c, r: s };
    let mut e = Engine::new(method, &scene, tol, s);
    e.dist = Some(Box::new(move |p: DVec3| {
        ((p - sph.c).length() - sph.r).abs()
    }));
    (e, sph)
}

fn torus_setup(method: &MethodUnderTest, s: f64, c: DVec3, tol: f64) -> (Engine, Torus) {
    let scene = scene_of(&torus_patches(BIG, SMALL), |p| c + s * p);
    let tor = Torus {
        c,
        big: s * BIG,
        r: s * SMALL,
    };
    let mut e = Engine::new(method, &scene, tol, s * (BIG + SMALL));
    e.dist = Some(Box::new(move |p: DVec3| tor.sdf(p).abs()));
    (e, tor)
}

/// A ray from `o` along `d` over (0, ∞).
fn ray(o: DVec3, d: DVec3) -> Ray {
    Ray::new(o, d)
}

/// A grazing ray: through surface point `p` (outward normal `n`) along
/// tangent `tg`, tilted `alpha` into the surface; origin `l` before `p`;
/// direction length `k`.
fn grazing_ray(p: DVec3, n: DVec3, tg: DVec3, alpha: f64, l: f64, k: f64) -> Ray {
    let d = alpha.cos() * tg - alpha.sin() * n;
    ray(p - l * d, k * d)
}

/// Print every tally, then assert them all (so one failure shows the rest).
fn assert_all(variant: Variant, all: &[(String, Tally)]) {
    for (label, t) in all {
        let r = std::panic::catch_unwind(|| t.assert_clean(variant, label));
        if r.is_err() {
            for (l, t) in all {
                eprintln!(
                    "{l}: leaks {} false {} wrong-t {} any {} accel {} nan {} far {}",
                    t.leaks,
                    t.false_hits,
                    t.wrong_t,
                    t.any_mismatch,
                    t.accel_mismatch,
                    t.nan,
                    t.ambiguous_far
                );
            }
            panic!("{label} failed (see above)");
        }
    }
}

/// Run `e.check` on one ray and fold the result into `acc`.
///
/// For the hybrid the ray is also queued, in order, for the scanline pass
/// (`closest_hits`: Newton seeded from the previous ray); the queue is traced
/// every `SCAN_LEN` rays (and by `flush`) and its tally folded into `acc`.
fn check_into(e: &mut Engine, acc: &mut Tally, r: &Ray, want: &Answer, label: &str) -> Outcome {
    e.tally = Tally::default();
    let out = e.check(r, want, label);
    acc.merge(&e.tally);
    e.queue(r, want, label, &out);
    if e.scan.len() >= SCAN_LEN {
        flush(e, acc);
    }
    out
}

/// Rays per scanline pass.
const SCAN_LEN: usize = 500;

/// Trace the rays queued on `e` as one scanline and fold the tally into `acc`.
fn flush(e: &mut Engine, acc: &mut Tally) {
    let t = e.flush_scan();
    acc.merge(&t);
}

// ---------------------------------------------------------------------------
// 1. Grazing rays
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
// 2. Silhouettes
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

// ---------------------------------------------------------------------------
// 3. Poles and collapsed edges
// ---------------------------------------------------------------------------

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

/// Rays aimed exactly at `pole` (outward normal `n`) from `dirs`: the hit
/// must be the pole, the normal unit and `n`; returns (max distance of the
/// hit point from the pole / scale, max angle of ns from n).
fn shoot_at_pole(
    e: &mut Engine,
    acc: &mut Tally,
    pole: DVec3,
    n: DVec3,
    scale: f64,
    dirs: &[DVec3],
    rng: &mut Rng,
    label: &str,
) -> (f64, f64) {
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
        let (dp, dn) = shoot_at_pole(
            &mut es,
            &mut t,
            sph.r * pole,
            n,
            sph.r,
            &dirs,
            &mut rng,
            name,
        );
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
        let (dp, dn) = shoot_at_pole(&mut e, &mut t, pole, n, 3.15, &dirs, &mut rng, name);
        eprintln!("{name}: max |p − pole|/3.15 {dp:.3e}, max normal angle {dn:.3e}");
        flush(&mut e, &mut t);
        all.push((name.to_string(), t));
    }
    eprintln!("poles: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}

// ---------------------------------------------------------------------------
// 4. Seams and corners; rays from inside
// ---------------------------------------------------------------------------

/// `p` moved by `k` ulps of its magnitude along `dir` (across a seam).
fn nudge(p: DVec3, dir: DVec3, k: i32) -> DVec3 {
    p + (k as f64 * EPS * p.length().max(1e-300)) * dir
}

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
    let mut corners: Vec<(DVec3, Vec<(usize, f64, f64)>)> = Vec::new();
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

// ---------------------------------------------------------------------------
// 5. Double roots and folds
// ---------------------------------------------------------------------------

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

// ---------------------------------------------------------------------------
// 6. Any-hit queries with ray windows
// ---------------------------------------------------------------------------

/// A mixed bag of rays in unit coordinates for a sphere of radius 1 or the
/// torus (1, 0.4) at the origin: grazing at 1e-1..1e-3, silhouettes at
/// (1 ± 1e-5) and (1 ± 1e-7), seam points, and rays from inside.
fn ray_set(rng: &mut Rng, torus: bool, count: usize) -> Vec<Ray> {
    let tor = Torus {
        c: DVec3::ZERO,
        big: BIG,
        r: SMALL,
    };
    let size = if torus { BIG + SMALL } else { 1.0 };
    let mut rays = Vec::with_capacity(count);
    while rays.len() < count {
        let (p, n) = if torus {
            let seam = rng.next_u64() % 2 == 0;
            let phi = if seam {
                TAU / 3.0 * (rng.next_u64() % 3) as f64
            } else {
                rng.range(0.0, TAU)
            };
            tor.point(phi, rng.range(0.0, TAU))
        } else {
            let n = rng.unit();
            (n, n)
        };
        let k = rng.log_range(0.25, 4.0);
        let r = match rays.len() % 4 {
            0 => {
                let alpha = 10f64.powi(-(1 + (rng.next_u64() % 3) as i32));
                grazing_ray(p, n, rng.tangent(n), alpha, size * rng.range(1.0, 3.0), k)
            }
            1 => {
                // Silhouette: lines at (1 ± δ)·R from the sphere's centre, or
                // at (1 ± δ)·(R + r) from the torus axis in its mid-plane.
                let delta = [1e-5, 1e-7][(rng.next_u64() % 2) as usize];
                let f = 1.0 + delta * if rng.next_u64() % 2 == 0 { 1.0 } else { -1.0 };
                if torus {
                    let phi = rng.range(0.0, TAU);
                    let er = DVec3::new(phi.cos(), phi.sin(), 0.0);
                    let et = DVec3::new(-phi.sin(), phi.cos(), 0.0);
                    ray(size * f * er - 3.0 * size * et, k * et)
                } else {
                    let dn = rng.unit();
                    let e = rng.tangent(dn);
                    ray(f * e - 3.0 * dn, k * dn)
                }
            }
            2 => {
                let w = rng.hemisphere(n, 0.05);
                ray(p + size * rng.range(0.3, 3.0) * w, -k * w)
            }
            _ => {
                let o = if torus {
                    let phi = rng.range(0.0, TAU);
                    DVec3::new(phi.cos(), phi.sin(), 0.0) * BIG
                } else {
                    0.5 * rng.next() * rng.unit()
                };
                ray(o, k * rng.unit())
            }
        };
        if torus && tor.sdf(r.o) < 0.01 * SMALL && rays.len() % 4 != 3 {
            continue;
        }
        rays.push(r);
    }
    rays
}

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
        let (mut e, want_of): (Engine, Box<dyn Fn(&Ray) -> Answer>) = if torus {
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

// ---------------------------------------------------------------------------
// 7. Scale invariance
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
                let (mut e, want_of): (Engine, Box<dyn Fn(&Ray) -> Answer>) = if torus {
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
// 8. Tight tolerance: hit points on the analytic surface to ulps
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

// ---------------------------------------------------------------------------
// 9. Degree extremes: planar and bilinear (1, 1) patches; degree 15 by exact
//    elevation; a NURBS sphere with double interior knots
// ---------------------------------------------------------------------------

/// The plane `n̂·(x − p0) = 0` restricted to the parallelogram
/// `p0 + a·eu + b·ev`, `(a, b) ∈ [0, 1]²`: `t` is linear; `tangency` is the
/// in-plane distance of the crossing from the boundary times the incidence
/// (how far the line passes from the nearest edge, to first order).
fn plane_answer(p0: DVec3, eu: DVec3, ev: DVec3, r: &Ray) -> Answer {
    let n = eu.cross(ev).normalize();
    let dn = r.d.dot(n);
    let sin = dn.abs() / r.d.length();
    let mut a = Answer {
        t: None,
        sin,
        tangency: f64::INFINITY,
        contact: None,
        brute: false,
        undecided: false,
    };
    if sin < 1e-12 {
        a.tangency = 0.0;
        return a;
    }
    let t = (p0 - r.o).dot(n) / dn;
    // (a, b) of the crossing, by the dual basis of (eu, ev) in the plane.
    let x = r.at(t) - p0;
    let (g11, g12, g22) = (eu.dot(eu), eu.dot(ev), ev.dot(ev));
    let det = g11 * g22 - g12 * g12;
    let (xu, xv) = (x.dot(eu), x.dot(ev));
    let ca = (g22 * xu - g12 * xv) / det;
    let cb = (g11 * xv - g12 * xu) / det;
    // Distance from the boundary lines: |coordinate − edge| × height.
    let (hu, hv) = (det.sqrt() / ev.length(), det.sqrt() / eu.length());
    let edge = (ca.abs().min((1.0 - ca).abs()) * hu).min(cb.abs().min((1.0 - cb).abs()) * hv);
    a.tangency = edge * sin;
    a.contact = Some(t);
    if t > r.tmin && t < r.tmax && (0.0..=1.0).contains(&ca) && (0.0..=1.0).contains(&cb) {
        a.t = Some(t);
    }
    a
}

/// The hyperbolic paraboloid `z = x·y` over `[0, 1]²` (the bilinear patch
/// with corners (0,0,0), (1,0,0), (0,1,0), (1,1,1)): along the ray
/// `f(t) = (ox + t dx)(oy + t dy) − (oz + t dz)` is a quadratic, solved in
/// the stable form and polished by two Newton steps on `f` itself. A root's
/// conditioning is `|f'(t)| / (|d|·|∇g|)` (g = xy − z); `tangency` is the
/// smallest of: the distance of each root in the window from the square's
/// boundary (times its incidence), and the clearance `|g|/|∇g|` at the
/// vertex of the parabola when that lies over the square.
fn saddle_answer(r: &Ray) -> Answer {
    let (o, d) = (r.o, r.d);
    let dl = d.length();
    let qa = d.x * d.y;
    let qb = o.x * d.y + o.y * d.x - d.z;
    let qc = o.x * o.y - o.z;
    let f = |t: f64| (o.x + t * d.x) * (o.y + t * d.y) - (o.z + t * d.z);
    let fp = |t: f64| 2.0 * qa * t + qb;
    let grad = |p: DVec3| DVec3::new(p.y, p.x, -1.0);
    let polish = |mut t: f64| {
        for _ in 0..2 {
            let s = fp(t);
            if s != 0.0 {
                t -= f(t) / s;
            }
        }
        t
    };
    let mut roots = Vec::new();
    if qa == 0.0 {
        if qb != 0.0 {
            roots.push(polish(-qc / qb));
        }
    } else {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let q = -0.5 * (qb + qb.signum() * disc.sqrt());
            if q != 0.0 {
                roots.push(polish(q / qa));
                roots.push(polish(qc / q));
            } else {
                roots.push(0.0);
            }
        }
    }
    roots.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let inside = |p: DVec3| (0.0..=1.0).contains(&p.x) && (0.0..=1.0).contains(&p.y);
    let mut a = Answer {
        t: None,
        sin: 0.0,
        tangency: f64::INFINITY,
        contact: None,
        brute: false,
        undecided: false,
    };
    for &t in &roots {
        if !(t > r.tmin && t < r.tmax) {
            continue;
        }
        let p = r.at(t);
        let g = grad(p);
        let sin = (fp(t) / (dl * g.length())).abs();
        let edge =
            p.x.abs()
                .min((1.0 - p.x).abs())
                .min(p.y.abs().min((1.0 - p.y).abs()));
        if edge * sin.max(1e-300) < a.tangency {
            a.tangency = edge * sin;
            a.contact = Some(t);
        }
        if a.t.is_none() && inside(p) {
            a.t = Some(t);
            a.sin = sin;
        }
    }
    if qa != 0.0 {
        let tv = -qb / (2.0 * qa);
        let p = r.at(tv);
        let ex = 1e-6;
        if tv > r.tmin && tv < r.tmax && p.x > -ex && p.x < 1.0 + ex && p.y > -ex && p.y < 1.0 + ex
        {
            let clear = f(tv).abs() / grad(p).length();
            if clear < a.tangency {
                a.tangency = clear;
                a.contact = Some(tv);
            }
        }
    }
    a
}

hard_case!(planar_and_bilinear_patches);

fn planar_and_bilinear_patches(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0x3c6ef372fe94f82b);
    let mut all = Vec::new();
    // An oblique parallelogram (degree (1, 1), weights 1).
    let (p0, eu, ev) = (
        DVec3::new(0.3, -0.2, 0.1),
        DVec3::new(1.0, 0.2, -0.3),
        DVec3::new(-0.25, 0.8, 0.5),
    );
    let pd = patchtrace_converters::generate::flat_patch(p0.into(), eu.into(), ev.into());
    let scene = scene_of(&[pd], |p| p);
    let mut e = Engine::new(method, &scene, TOL, eu.length().max(ev.length()));
    let nrm = eu.cross(ev).normalize();
    e.dist = Some(Box::new(move |p: DVec3| (p - p0).dot(nrm).abs()));
    let mut t = Tally::default();
    for k in 0..3000 {
        let (a, b) = (rng.range(-0.2, 1.2), rng.range(-0.2, 1.2));
        let p = p0 + a * eu + b * ev;
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        let w = rng.hemisphere(side * nrm, 1e-3);
        let r = ray(p + rng.range(0.2, 3.0) * w, -rng.log_range(0.25, 4.0) * w);
        check_into(&mut e, &mut t, &r, &plane_answer(p0, eu, ev, &r), "plane");
    }
    // Scanlines across the parallelogram and over its edges (a = −0.01 …
    // 1.01 at fixed b), at decreasing incidence.
    for &c in &[0.9, 0.1, 1e-2, 1e-3] {
        let (ta, _) = nrm.any_orthonormal_pair();
        let w = (c * nrm + (1.0 - c * c).sqrt() * ta).normalize();
        let b = rng.range(0.0, 1.0);
        for k in 0..1000 {
            let a = -0.01 + 1.02 * k as f64 / 999.0;
            let p = p0 + a * eu + b * ev;
            let r = ray(p + 2.0 * w, -w);
            check_into(
                &mut e,
                &mut t,
                &r,
                &plane_answer(p0, eu, ev, &r),
                "plane scanline",
            );
        }
        flush(&mut e, &mut t);
    }
    flush(&mut e, &mut t);
    all.push(("plane (1,1)".to_string(), t));

    // The saddle z = xy.
    let pd = PatchData {
        degree: (1, 1),
        points: vec![
            [0.0, 0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0, 1.0],
            [0.0, 1.0, 0.0, 1.0],
            [1.0, 1.0, 1.0, 1.0],
        ],
    };
    let scene = scene_of(&[pd], |p| p);
    let mut e = Engine::new(method, &scene, TOL, 1.5);
    e.dist = Some(Box::new(|p: DVec3| {
        (p.x * p.y - p.z).abs() / DVec3::new(p.y, p.x, -1.0).length()
    }));
    let mut t = Tally::default();
    let mut doubles = 0;
    for k in 0..3000 {
        let (x, y) = (rng.range(-0.1, 1.1), rng.range(-0.1, 1.1));
        let p = DVec3::new(x, y, x * y);
        let n = DVec3::new(-y, -x, 1.0).normalize();
        let side = if k % 2 == 0 { 1.0 } else { -1.0 };
        let w = if k % 3 == 2 {
            rng.unit() // anything: many of these cross the saddle twice
        } else {
            rng.hemisphere(side * n, 1e-3)
        };
        let r = ray(p + rng.range(0.2, 3.0) * w, -rng.log_range(0.25, 4.0) * w);
        let want = saddle_answer(&r);
        let out = check_into(&mut e, &mut t, &r, &want, "saddle");
        if let (Some(h), Some(tw)) = (out.accel, want.t) {
            let rr = Ray::with_range(r.o, r.d, tw * (1.0 + 1e-6), f64::INFINITY);
            if saddle_answer(&rr).t.is_some() && h.t < tw * (1.0 + 1e-6) {
                doubles += 1;
            }
        }
    }
    // Scanlines of parallel rays across the saddle (sweeps in x, several
    // directions, including near-asymptotic ones that cross it twice).
    for _ in 0..6 {
        let dn = rng.unit();
        let (e1, _) = dn.any_orthonormal_pair();
        let base = DVec3::new(0.5, 0.5, 0.25) - 3.0 * dn;
        for k in 0..800 {
            let s = -1.0 + 2.0 * k as f64 / 799.0;
            let r = ray(base + s * e1, dn);
            check_into(&mut e, &mut t, &r, &saddle_answer(&r), "saddle scanline");
        }
        flush(&mut e, &mut t);
    }
    flush(&mut e, &mut t);
    eprintln!("saddle: {doubles} rays with a second root behind the first");
    assert!(
        doubles > 50,
        "the saddle must be crossed twice often ({doubles})"
    );
    all.push(("saddle (1,1)".to_string(), t));
    eprintln!("planar/bilinear: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}

/// Raise the degree in u of a tensor net (homogeneous points, u fastest) by
/// one: `Q_i = i/(n+1)·P_{i−1} + (1 − i/(n+1))·P_i`, i = 0..=n+1.
fn elevate_u(n: usize, m: usize, h: &[[f64; 4]]) -> Vec<[f64; 4]> {
    let mut out = Vec::with_capacity((n + 2) * (m + 1));
    for j in 0..=m {
        let row = &h[j * (n + 1)..(j + 1) * (n + 1)];
        for i in 0..=n + 1 {
            let a = i as f64 / (n + 1) as f64;
            let mut q = [0.0; 4];
            for c in 0..4 {
                let lo = if i > 0 { row[i - 1][c] } else { 0.0 };
                let hi = if i <= n { row[i][c] } else { 0.0 };
                q[c] = a * lo + (1.0 - a) * hi;
            }
            out.push(q);
        }
    }
    out
}

/// Transpose a tensor net of (n+1)×(m+1) points (u fastest → v fastest).
fn transpose(n: usize, m: usize, h: &[[f64; 4]]) -> Vec<[f64; 4]> {
    let mut out = Vec::with_capacity(h.len());
    for i in 0..=n {
        for j in 0..=m {
            out.push(h[j * (n + 1) + i]);
        }
    }
    out
}

/// A patch elevated exactly to degree `(du, dv)` (homogeneous points).
fn elevate(pd: &PatchData, du: usize, dv: usize) -> PatchData {
    let (mut n, mut m) = pd.degree;
    let mut h: Vec<[f64; 4]> = pd
        .points
        .iter()
        .map(|p| [p[0] * p[3], p[1] * p[3], p[2] * p[3], p[3]])
        .collect();
    while n < du {
        h = elevate_u(n, m, &h);
        n += 1;
    }
    h = transpose(n, m, &h);
    while m < dv {
        h = elevate_u(m, n, &h);
        m += 1;
    }
    h = transpose(m, n, &h);
    PatchData {
        degree: (n, m),
        points: h
            .iter()
            .map(|q| [q[0] / q[3], q[1] / q[3], q[2] / q[3], q[3]])
            .collect(),
    }
}

/// The unit sphere's battery for a scene that represents it exactly
/// (whatever the degree or the patch layout, as long as its seams lie on the
/// meridians x = 0, y = 0 and the equator): transversal rays, grazing series
/// (α = 1e-1 … 1e-8 at one point, traced in order), silhouette scanlines
/// (0.99R … 1.01R), seam and corner rays nudged ±3 ulps, and rays from the
/// centre (none may escape).
fn unit_sphere_battery(
    method: &MethodUnderTest,
    scene: &patchtrace::scene::Scene,
    name: &str,
    rng: &mut Rng,
    n_rays: usize,
) -> Vec<(String, Tally)> {
    let sph = Sphere {
        c: DVec3::ZERO,
        r: 1.0,
    };
    let mut e = Engine::new(method, scene, TOL, 1.0);
    e.dist = Some(Box::new(|p: DVec3| (p.length() - 1.0).abs()));
    let mut all = Vec::new();
    let mut t = Tally::default();
    for _ in 0..n_rays {
        let n = rng.unit();
        let w = rng.hemisphere(n, 1e-3);
        let r = ray(n + rng.range(0.2, 3.0) * w, -rng.log_range(0.25, 4.0) * w);
        check_into(
            &mut e,
            &mut t,
            &r,
            &sph.answer(&r),
            &format!("{name} transversal"),
        );
    }
    flush(&mut e, &mut t);
    all.push((format!("{name} transversal"), t));
    let mut t = Tally::default();
    for _ in 0..n_rays / 16 {
        let n = rng.unit();
        let tg = rng.tangent(n);
        for k in 1..=8 {
            let r = grazing_ray(n, n, tg, 10f64.powi(-k), 2.0, 1.0);
            check_into(
                &mut e,
                &mut t,
                &r,
                &sph.answer(&r),
                &format!("{name} grazing 1e-{k}"),
            );
        }
        flush(&mut e, &mut t);
    }
    for _ in 0..2 {
        let dn = rng.unit();
        let ee = rng.tangent(dn);
        for k in 0..n_rays / 2 {
            let s = 0.99 + 0.02 * k as f64 / (n_rays / 2 - 1) as f64;
            let r = ray(s * ee - 3.0 * dn, dn);
            check_into(
                &mut e,
                &mut t,
                &r,
                &sph.answer(&r),
                &format!("{name} silhouette"),
            );
        }
        flush(&mut e, &mut t);
    }
    all.push((format!("{name} grazing/silhouette"), t));
    let mut t = Tally::default();
    // Seam grid: along each seam curve in order (meridians and the equator),
    // the same direction per line so consecutive rays are coherent.
    for line in 0..12 {
        let w0 = rng.unit();
        for k in 0..n_rays / 12 {
            let s = k as f64 / (n_rays / 12) as f64;
            let (p, across) = match line % 3 {
                0 => {
                    let th = (s - 0.5) * PI * 0.999;
                    let (c, z) = (th.cos(), th.sin());
                    match line % 4 {
                        0 => (DVec3::new(c, 0.0, z), DVec3::Y),
                        1 => (DVec3::new(0.0, c, z), DVec3::X),
                        2 => (DVec3::new(-c, 0.0, z), DVec3::Y),
                        _ => (DVec3::new(0.0, -c, z), DVec3::X),
                    }
                }
                1 => {
                    let ph = s * TAU;
                    (DVec3::new(ph.cos(), ph.sin(), 0.0), DVec3::Z)
                }
                _ => (
                    [DVec3::X, DVec3::Y, -DVec3::X, -DVec3::Y][k % 4],
                    rng.unit(),
                ),
            };
            let p = nudge(p, across, (k % 7) as i32 - 3);
            let n = p.normalize();
            let w = if w0.dot(n) > 1e-3 {
                w0
            } else {
                rng.hemisphere(n, 1e-3)
            };
            let r = ray(p + rng.range(0.2, 4.0) * w, -w);
            let want = sph.answer(&r);
            assert!(want.t.is_some());
            check_into(&mut e, &mut t, &r, &want, &format!("{name} seam"));
        }
        flush(&mut e, &mut t);
    }
    let mut escapes = 0;
    for _ in 0..n_rays / 4 {
        let r = ray(DVec3::ZERO, rng.unit() * rng.log_range(0.25, 4.0));
        let out = check_into(
            &mut e,
            &mut t,
            &r,
            &sph.answer(&r),
            &format!("{name} from centre"),
        );
        escapes += out.accel.is_none() as usize + out.clip.is_none() as usize;
    }
    flush(&mut e, &mut t);
    assert_eq!(escapes, 0, "{name}: rays escaped from the centre");
    all.push((format!("{name} seams/centre"), t));
    all
}

hard_case!(degree_15_sphere_by_exact_elevation);

fn degree_15_sphere_by_exact_elevation(method: &MethodUnderTest) {
    let start = Instant::now();
    let mut rng = Rng(0xbb67ae8584caa73b);
    let mut all = Vec::new();
    for (du, dv, n_rays) in [(15, 2, 320), (15, 15, 160)] {
        let pds: Vec<PatchData> = sphere_patches(1.0)
            .iter()
            .map(|p| elevate(p, du, dv))
            .collect();
        // The elevation is exact: every net evaluates to the sphere.
        let scene = scene_of(&pds, |p| p);
        for sp in &scene.patches {
            assert_eq!(sp.patch.degree(), (du, dv));
            for k in 0..=10 {
                for l in 0..=10 {
                    let q = sp.patch.eval(k as f64 / 10.0, l as f64 / 10.0);
                    assert!(
                        (q.length() - 1.0).abs() < 1e-14,
                        "elevated net off the sphere: {q:?}"
                    );
                }
            }
        }
        let s = Instant::now();
        all.extend(unit_sphere_battery(
            method,
            &scene,
            &format!("sphere ({du},{dv})"),
            &mut rng,
            n_rays,
        ));
        eprintln!("sphere ({du},{dv}): {:.2?}", s.elapsed());
    }
    eprintln!("degree 15: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}

hard_case!(nurbs_sphere_with_double_interior_knots);

fn nurbs_sphere_with_double_interior_knots(method: &MethodUnderTest) {
    use patchtrace::surface::NurbsSurface;
    let start = Instant::now();
    let mut rng = Rng(0x510e527fade682d1);
    let h = std::f64::consts::FRAC_1_SQRT_2;
    // The unit circle: 9 points, weights 1, √2/2 alternating; knots
    // [0,0,0,1,1,2,2,3,3,4,4,4]/4 (double interior knots). The meridian: a
    // half circle, 5 points, knots [0,0,0,1,1,2,2,2]/2.
    let circle = [
        ([1.0, 0.0], 1.0),
        ([1.0, 1.0], h),
        ([0.0, 1.0], 1.0),
        ([-1.0, 1.0], h),
        ([-1.0, 0.0], 1.0),
        ([-1.0, -1.0], h),
        ([0.0, -1.0], 1.0),
        ([1.0, -1.0], h),
        ([1.0, 0.0], 1.0),
    ];
    let meridian = [
        ([0.0, -1.0], 1.0),
        ([1.0, -1.0], h),
        ([1.0, 0.0], 1.0),
        ([1.0, 1.0], h),
        ([0.0, 1.0], 1.0),
    ];
    let mut pts = Vec::new();
    for &([rho, z], wm) in &meridian {
        for &([cx, cy], wc) in &circle {
            pts.push([rho * cx + 0.0, rho * cy + 0.0, z, wc * wm]);
        }
    }
    let ku: Vec<f64> = [0., 0., 0., 1., 1., 2., 2., 3., 3., 4., 4., 4.]
        .iter()
        .map(|k| k / 4.0)
        .collect();
    let kv: Vec<f64> = [0., 0., 0., 1., 1., 2., 2., 2.]
        .iter()
        .map(|k| k / 2.0)
        .collect();
    let nurbs = NurbsSurface::from_euclidean((2, 2), (9, 5), ku, kv, &pts).unwrap();
    let pieces = nurbs.to_bezier();
    assert_eq!(pieces.len(), 8, "one Bézier piece per knot span pair");
    let scene =
        patchtrace::scene::Scene::from_patches(pieces.iter().map(|p| p.patch.clone()).collect());
    // Rays aimed exactly at the interior-knot seams are in the battery (the
    // u knots are the meridians x = 0 / y = 0, the v knot the equator).
    let all = unit_sphere_battery(method, &scene, "NURBS sphere", &mut rng, 2400);
    eprintln!("NURBS sphere: {:.2?}", start.elapsed());
    assert_all(method.variant, &all);
}
