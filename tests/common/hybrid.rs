//! Shared helpers of the hybrid tests (`tests/intersect/hybrid_*.rs`):
//! accelerator options, the checked-in scenes, scenes of translated patch
//! sets, camera rays as scanlines, tracing rows through `closest_hits`, and
//! comparing the hybrid's hits with the clipping reference (and printing the
//! paper's Table 1 counters).
#![allow(dead_code)]

use glam::DVec3;
use patchtrace::accel::{
    Accelerator, ExactAccel, ExactOptions, Hit, Method, Prim, TraceContext, TraceStats,
};
use patchtrace::geometry::Ray;
use patchtrace::intersect::NewtonVariant;
use patchtrace::scene::{
    load_scene, LoadOptions, Material, Scene, ScenePatch, SurfaceInfo, SurfaceKind,
};
use patchtrace::surface::RationalBezierPatch;
use patchtrace_model::PatchData;
use rayon::prelude::*;
use std::path::Path;

pub fn opts(method: Method, tolerance: f64, newton: NewtonVariant) -> ExactOptions {
    ExactOptions {
        method,
        tolerance,
        newton,
        ..ExactOptions::default()
    }
}

pub fn load(name: &str) -> Scene {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    load_scene(&p, &LoadOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// A scene of surfaces, each a list of patches translated by an offset.
pub fn scene_of(surfaces: &[(Vec<PatchData>, DVec3)]) -> Scene {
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
                trim: None,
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
            texcoord: glam::DAffine2::IDENTITY,
        });
    }
    scene
}

/// Primary rays of the scene camera, row by row (each row one scanline).
pub fn camera_rows(scene: &Scene, w: usize, h: usize) -> Vec<Vec<Ray>> {
    patchtrace::render::RenderCamera::new(&scene.camera_or_framing(), w as u32, h as u32)
        .pixel_centre_rows()
}

/// Trace each row as one scanline through `closest_hits` (rows in parallel,
/// each with its own context); returns the hits and the merged counters.
pub fn trace_rows(accel: &ExactAccel, rows: &[Vec<Ray>]) -> (Vec<Vec<Option<Hit>>>, TraceStats) {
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
pub fn compare(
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

pub fn compare_all(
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

pub fn print_table1(what: &str, s: &TraceStats, hits: usize) {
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
