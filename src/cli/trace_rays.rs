//! `patchtrace trace-rays SCENE --rays RAYS.jsonl -o HITS.jsonl`: intersect
//! rays read from a file with a scene, one JSON object per line each way.

use anyhow::Context;
use glam::DVec3;
use patchtrace::accel::{
    Accelerator, ExactAccel, ExactOptions, Hit, Method, TraceContext, TraceStats,
};
use patchtrace::geometry::Ray;
use patchtrace::scene::{load_scene, write_atomically, LoadOptions};
use rayon::prelude::*;
use serde_json::Value;
use std::fmt::Write as _;
use std::io::{Read, Write as _};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which intersection method to use.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum MethodArg {
    /// Pure Bézier clipping.
    Clip,
    /// Coherent Newton + obstruction detection, clipping as fallback.
    Hybrid,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Clip => Method::Clip,
            MethodArg::Hybrid => Method::Hybrid,
        }
    }
}

/// Arguments of `trace-rays`.
#[derive(clap::Args)]
pub struct TraceRaysArgs {
    /// Scene file (.bpt, .gltf or .glb).
    pub scene: PathBuf,
    /// Rays, one JSON object per line: {"o": [x,y,z], "d": [x,y,z], "tmin": 0,
    /// "tmax": 1e300, "line": 7} (`-`: standard input). `d` is any finite
    /// non-zero vector; `t` counts in units of its length; consecutive rays
    /// with the same `line` are traced in order as one coherent scanline.
    #[arg(long)]
    pub rays: PathBuf,
    /// Output hits, one JSON object per line, in ray order (`-`: standard
    /// output): {"hit":false}, or {"hit":true,"t":..,"surface":k,"u":..,
    /// "v":..,"p":[x,y,z],"n":[x,y,z]} with `u`, `v` in the surface's own
    /// domain and `n` the unit surface normal (∂P/∂u × ∂P/∂v, not turned
    /// towards the ray); mesh hits have "surface":null and "mesh":k.
    #[arg(short, long)]
    pub output: PathBuf,
    /// Intersection method.
    #[arg(long, value_enum, default_value = "hybrid")]
    pub method: MethodArg,
    /// Convergence tolerance Cv on |Δu| + |Δv| (the paper's 1e-4 by default).
    #[arg(long, default_value_t = 1e-4)]
    pub tolerance: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Let the scene reference files outside its folder.
    #[arg(long)]
    pub allow_external_files: bool,
}

/// Trace the rays.
pub fn run(a: TraceRaysArgs) -> anyhow::Result<()> {
    super::checks::tolerance(a.tolerance)?;
    let to_stdout = super::checks::is_stdio(&a.output);
    if !to_stdout {
        super::checks::output(&a.output, "the hits")?;
    }
    super::checks::threads(a.threads)?;
    let scene = load_scene(
        &a.scene,
        &LoadOptions {
            allow_external_files: a.allow_external_files,
            ..LoadOptions::default()
        },
    )?;
    let text = if super::checks::is_stdio(&a.rays) {
        let mut text = String::new();
        std::io::stdin()
            .lock()
            .read_to_string(&mut text)
            .context("cannot read the rays from standard input")?;
        text
    } else {
        std::fs::read_to_string(&a.rays)
            .with_context(|| format!("cannot read {}", a.rays.display()))?
    };
    let (rays, scales, groups) = parse_rays(&text, &a.rays)?;

    let t0 = Instant::now();
    let accel = ExactAccel::new(
        &scene,
        ExactOptions {
            method: a.method.into(),
            tolerance: a.tolerance,
            ..ExactOptions::default()
        },
    );
    let setup = t0.elapsed().as_secs_f64();

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("cannot start the thread pool")?;
    let t1 = Instant::now();
    // Scanlines are traced in order inside one task, so coherence holds.
    let results: Vec<(Vec<Option<Hit>>, TraceStats)> = pool.install(|| {
        groups
            .par_iter()
            .map(|&(s, e)| {
                let mut ctx = TraceContext::default();
                let mut hits = vec![None; e - s];
                accel.closest_hits(&rays[s..e], &mut hits, &mut ctx);
                (hits, ctx.stats)
            })
            .collect()
    });
    let trace = t1.elapsed().as_secs_f64();

    // Write the hits in ray order.
    let mut stats = TraceStats::default();
    let mut out = String::with_capacity(rays.len() * 160);
    let mut k = 0;
    for (hits, st) in &results {
        stats.add(st);
        for h in hits {
            write_hit(&mut out, &accel, &rays[k], scales[k], h.as_ref());
            k += 1;
        }
    }
    if to_stdout {
        let mut stdout = std::io::stdout().lock();
        stdout
            .write_all(out.as_bytes())
            .and_then(|()| stdout.flush())
            .context("writing the hits to standard output")?;
    } else {
        write_atomically(&a.output, out.as_bytes())?;
    }

    let hits = results
        .iter()
        .flat_map(|r| r.0.iter())
        .filter(|h| h.is_some())
        .count();
    eprintln!(
        "{} rays, {} hits, setup {:.3} s, trace {:.3} s, {:.2} Mrays/s ({:?}, tolerance {:e})",
        rays.len(),
        hits,
        setup,
        trace,
        rays.len() as f64 / trace.max(1e-9) / 1e6,
        a.method,
        a.tolerance
    );
    eprintln!("counters: {}", serde_json::to_string(&stats_json(&stats))?);
    Ok(())
}

fn stats_json(s: &TraceStats) -> Value {
    serde_json::json!({
        "rays": s.rays,
        "patch_tests": s.patch_tests,
        "triangle_tests": s.triangle_tests,
        "clip_calls": s.clip.calls,
        "clip_hits": s.clip.hits,
        "clip_boxes": s.clip.boxes,
        "clip_splits": s.clip.splits,
        "clip_polished": s.clip.polished,
        "clip_by_size": s.clip.by_size,
        "clip_capped": s.clip.capped,
        "clip_left_behind": s.clip.left_behind,
        "newton_calls": s.hybrid.newton_calls,
        "newton_converged": s.hybrid.newton_converged,
        "newton_iterations": s.hybrid.newton_iterations,
        "newton_closest": s.hybrid.closest,
        "newton_not_closest": s.hybrid.not_closest,
        "hybrid_clip_hits": s.hybrid.clip_hits,
        "grid_voxels": s.grid.voxels,
        "grid_slab_tests": s.grid.slab_tests,
        "grid_sub_clips": s.grid.sub_clips,
        "grid_newton_pieces": s.grid.newton_pieces,
        "grid_pieces_missed": s.grid.pieces_missed,
        "grid_own_skipped": s.grid.own_skipped,
        "grid_own_clipped": s.grid.own_clipped,
        "grid_own_convex": s.grid.own_convex,
    })
}

/// One hit's line; `scale` turns the traced ray's `t` back into units of
/// the file's direction (see [`parse_rays`]).
fn write_hit(out: &mut String, accel: &ExactAccel, ray: &Ray, scale: f64, h: Option<&Hit>) {
    let Some(h) = h else {
        out.push_str("{\"hit\":false}\n");
        return;
    };
    let si = accel.interaction(ray, h);
    let p = ray.at(h.t);
    let surface = match si.surface {
        Some(s) => s.to_string(),
        None => "null".into(),
    };
    let mesh = match h.prim {
        patchtrace::accel::Prim::Triangle { mesh, .. } => format!(",\"mesh\":{mesh}"),
        _ => String::new(),
    };
    let _ = writeln!(
        out,
        "{{\"hit\":true,\"t\":{:?},\"surface\":{surface}{mesh},\"u\":{:?},\"v\":{:?},\"p\":[{:?},{:?},{:?}],\"n\":[{:?},{:?},{:?}]}}",
        h.t * scale,
        si.uv.0,
        si.uv.1,
        p.x,
        p.y,
        p.z,
        si.ns.x,
        si.ns.y,
        si.ns.z
    );
}

/// Parse the rays file; returns the rays, the factor of each that turns
/// its traced `t` into the file's (see [`direction_scale`]), and the index
/// ranges of scanlines (consecutive rays with the same `line`; rays without
/// one stand alone).
fn parse_rays(text: &str, path: &Path) -> anyhow::Result<(Vec<Ray>, Vec<f64>, Vec<Scanline>)> {
    let mut rays = Vec::new();
    let mut scales = Vec::new();
    let mut groups: Vec<Scanline> = Vec::new();
    let mut last_line: Option<i64> = None;
    for (i, raw) in text.lines().enumerate() {
        let lineno = i + 1;
        let s = raw.trim();
        if s.is_empty() {
            continue;
        }
        let err = |what: String| anyhow::anyhow!("{}:{lineno}: {what}", path.display());
        let v: Value =
            serde_json::from_str(s).map_err(|e| err(format!("not a JSON object: {e}")))?;
        let obj = v
            .as_object()
            .ok_or_else(|| err("expected a JSON object".into()))?;
        let vec3 = |key: &str| -> anyhow::Result<DVec3> {
            let a = obj
                .get(key)
                .and_then(|x| x.as_array())
                .ok_or_else(|| err(format!("`{key}` must be an array of 3 numbers")))?;
            if a.len() != 3 {
                return Err(err(format!("`{key}` has {} elements, expected 3", a.len())));
            }
            let mut c = [0.0; 3];
            for (k, x) in a.iter().enumerate() {
                c[k] = x
                    .as_f64()
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| err(format!("`{key}[{k}]` is not a finite number")))?;
            }
            Ok(DVec3::from(c))
        };
        let num = |key: &str, default: f64| -> anyhow::Result<f64> {
            match obj.get(key) {
                None => Ok(default),
                Some(x) => x
                    .as_f64()
                    .filter(|f| !f.is_nan())
                    .ok_or_else(|| err(format!("`{key}` is not a number"))),
            }
        };
        let o = vec3("o")?;
        let d = vec3("d")?;
        let e =
            direction_exponent(d).ok_or_else(|| err("`d` must be a non-zero direction".into()))?;
        let tmin = num("tmin", 0.0)?;
        let tmax = num("tmax", f64::INFINITY)?;
        if !(tmin < tmax) {
            return Err(err(format!(
                "`tmin` ({tmin}) must be below `tmax` ({tmax})"
            )));
        }
        // Traced along d·2^−e: the file's t is the traced one times 2^−e.
        let (tmin, tmax) = (times_pow2(tmin, e), times_pow2(tmax, e));
        if !(tmin < tmax) {
            return Err(err(format!(
                "`tmin` and `tmax` times |d| ({:e}) are not finite and distinct",
                d.abs().max_element()
            )));
        }
        let line = match obj.get("line") {
            None | Some(Value::Null) => None,
            Some(x) => Some(
                x.as_i64()
                    .ok_or_else(|| err("`line` must be an integer".into()))?,
            ),
        };
        let k = rays.len();
        rays.push(Ray::with_range(
            o,
            DVec3::from(d.to_array().map(|c| times_pow2(c, -e))),
            tmin,
            tmax,
        ));
        scales.push(times_pow2(1.0, -e));
        match (line, last_line, groups.last_mut()) {
            (Some(l), Some(p), Some(g)) if l == p => g.1 = k + 1,
            _ => groups.push((k, k + 1)),
        }
        last_line = line;
    }
    Ok((rays, scales, groups))
}

/// The exponent `e` of the finite direction `d`'s largest component
/// (`2^e <= max |d_k| < 2^(e+1)`), so that `d·2^−e` (exact) has a finite,
/// normal squared length; `None` for a zero direction. A ray traced along
/// `d·2^−e` reaches the file's point `o + t·d` at `t·2^e`, and its hit at
/// `t'` is the file's `t'·2^−e`.
fn direction_exponent(d: DVec3) -> Option<i32> {
    let m = d.abs().max_element();
    if !(m > 0.0 && m.is_finite()) {
        return None;
    }
    // Subnormals are brought into the normal range first: their exponent
    // bits undercount.
    let (m, shift) = if m < f64::MIN_POSITIVE {
        (times_pow2(m, 64), 64)
    } else {
        (m, 0)
    };
    Some(((m.to_bits() >> 52) & 0x7ff) as i32 - 1023 - shift)
}

/// `x · 2^k`, exact unless it overflows or underflows, for `|k|` up to
/// 2 × 1023 (in two steps: one power of two that large is not a finite
/// number).
fn times_pow2(x: f64, k: i32) -> f64 {
    let half = k / 2;
    x * 2f64.powi(half) * 2f64.powi(k - half)
}

/// The index range `(first, end)` of a scanline's rays.
type Scanline = (usize, usize);
