//! The paper's hybrid (coherent Newton + obstruction detection, §3–§4)
//! against pure Bézier clipping (the reference: "the hybrid's closest hits
//! equal pure clipping's") on the checked-in scenes: camera images traced
//! along scanlines (Full and Simple Newton, Cv = 1e-4 and 1e-10), single rays
//! with no seeds, coherent secondary (reflected) rays, and the traversal's
//! own variations (fans of rays, grids built on first use), which must not
//! change a hit either.

use crate::common;
use common::hybrid::*;
use patchtrace::accel::{
    Accelerator, ExactAccel, ExactOptions, Hit, Method, TraceContext, TraceStats,
};
use patchtrace::geometry::Ray;
use patchtrace::intersect::NewtonVariant;
use patchtrace::scene::Scene;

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
// Traversal variations: fans and lazily built grids.
// ---------------------------------------------------------------------------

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
