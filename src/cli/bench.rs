//! `patchtrace bench SCENE`: the paper's Tables 1 and 2, measured side by
//! side in one run (pure Bézier clipping against the hybrid, alternating,
//! median of several repetitions).

use anyhow::Context;
use patchtrace::accel::{
    Accelerator, ExactAccel, ExactOptions, GridBuild, Hit, Method, TraceContext, TraceStats,
};
use patchtrace::geometry::Ray;
use patchtrace::intersect::NewtonVariant;
use patchtrace::render::Pool;
use patchtrace::scene::{load_scene, write_atomically, LoadOptions, Scene};
use rayon::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    /// Scene file (.bpt, .gltf or .glb).
    pub scene: PathBuf,
    /// Image width (primary rays, one per pixel centre).
    #[arg(long, default_value_t = 512)]
    pub width: usize,
    /// Image height.
    #[arg(long, default_value_t = 512)]
    pub height: usize,
    /// Repetitions of each method (the median time is reported).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Convergence tolerance Cv.
    #[arg(long, default_value_t = 1e-4)]
    pub tolerance: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Also write the figures as JSON.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Let the scene reference files outside its folder.
    #[arg(long)]
    pub allow_external_files: bool,
    /// Time only the hybrid (for profiling), with both kinds of patch boxes
    /// unless `--tight false`; tables then omit clipping.
    #[arg(long)]
    pub hybrid_only: bool,
    /// Also time both methods with tight patch boxes (the renderer's
    /// default) besides the paper's min-max boxes
    #[arg(long, default_value_t = true, action = clap::ArgAction::Set)]
    pub tight: bool,
    /// Also print the paper's Tables 3 and 4: secondary and shadow rays of a
    /// render (depth 3, one sample per pixel) with and without the §5
    /// self-test skipping, alternating, median time.
    #[arg(long)]
    pub secondary: bool,
    /// Also print the paper's Table 5: full and simple Newton at each of
    /// these tolerances, with the hit error against clipping at 1e-12.
    #[arg(long, value_delimiter = ',')]
    pub tolerances: Vec<f64>,
}

/// Primary rays through pixel centres, one scanline per image row.
pub fn camera_rays(scene: &Scene, width: usize, height: usize) -> Vec<Vec<Ray>> {
    patchtrace::render::RenderCamera::new(&scene.camera_or_framing(), width as u32, height as u32)
        .pixel_centre_rows()
}

/// One timed pass over all scanlines: seconds, counters, hit count.
fn pass(accel: &ExactAccel, lines: &[Vec<Ray>]) -> (f64, TraceStats, usize) {
    let (secs, s, hits) = pass_hits(accel, lines);
    (
        secs,
        s,
        hits.iter().flatten().filter(|h| h.is_some()).count(),
    )
}

/// One timed pass returning every hit, scanline by scanline.
fn pass_hits(accel: &ExactAccel, lines: &[Vec<Ray>]) -> (f64, TraceStats, Vec<Vec<Option<Hit>>>) {
    let t = Instant::now();
    // One scanline per task (they cost unevenly; see `render`), each on a
    // context from a pool (a fresh one per row would grow its buffers anew).
    let contexts = Pool::new();
    let per_line: Vec<(TraceStats, Vec<Option<Hit>>)> = lines
        .par_iter()
        .with_max_len(1)
        .map(|rays| {
            contexts.with(TraceContext::default, |ctx| {
                ctx.stats = TraceStats::default();
                let mut hits: Vec<Option<Hit>> = vec![None; rays.len()];
                accel.closest_hits(rays, &mut hits, ctx);
                (ctx.stats, hits)
            })
        })
        .collect();
    let secs = t.elapsed().as_secs_f64();
    let mut s = TraceStats::default();
    let mut all = Vec::with_capacity(per_line.len());
    for (st, h) in per_line {
        s.add(&st);
        all.push(h);
    }
    (secs, s, all)
}

/// Hit-point error against a reference, relative to the scene diagonal:
/// (max, mean) over rays both hit, and the number of hit/miss disagreements.
fn hit_error(
    accel: &ExactAccel,
    reference: &ExactAccel,
    lines: &[Vec<Ray>],
    hits: &[Vec<Option<Hit>>],
    refs: &[Vec<Option<Hit>>],
    diag: f64,
) -> (f64, f64, usize) {
    let (mut max, mut sum, mut n, mut mismatch) = (0.0f64, 0.0, 0usize, 0usize);
    for ((rays, a), b) in lines.iter().zip(hits).zip(refs) {
        for ((r, x), y) in rays.iter().zip(a).zip(b) {
            match (x, y) {
                (Some(x), Some(y)) => {
                    let e =
                        (accel.interaction(r, x).p - reference.interaction(r, y).p).length() / diag;
                    max = max.max(e);
                    sum += e;
                    n += 1;
                }
                (None, None) => {}
                _ => mismatch += 1,
            }
        }
    }
    (max, sum / n.max(1) as f64, mismatch)
}

/// The paper's Tables 3 and 4: a Whitted render (depth 3, 1 spp, the
/// hybrid) with the §5 self-test skipping off and on, alternating; the
/// accelerator's time and counters by ray kind and depth.
fn tables34(
    scene: &Scene,
    a: &BenchArgs,
    pool: &rayon::ThreadPool,
) -> anyhow::Result<serde_json::Value> {
    use patchtrace::render::{render, RenderOptions};
    let camera = scene.camera_or_framing();
    let opts = RenderOptions {
        width: a.width as u32,
        height: a.height as u32,
        spp: 1,
        max_depth: 3,
        threads: Some(pool.current_num_threads()),
        ..RenderOptions::default()
    };
    let accel = |self_skip, secondary_coherence| {
        ExactAccel::new(
            scene,
            ExactOptions {
                method: Method::Hybrid,
                tolerance: a.tolerance,
                self_skip,
                secondary_coherence,
                grids: GridBuild::AtSetup,
                // The paper's algorithm on every patch, whatever their size.
                grid_min_rays: 0.0,
                ..ExactOptions::default()
            },
        )
    };
    // Before and after the §5 improvement, and after it without coherent
    // Newton for reflected and refracted rays.
    let (before, after, incoherent) = (accel(false, true), accel(true, true), accel(true, false));
    let mut runs: [Vec<patchtrace::render::RenderStats>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..a.reps {
        for (k, acc) in [&before, &after, &incoherent].into_iter().enumerate() {
            runs[k].push(render(scene, acc, &camera, &opts, None)?.stats);
        }
    }
    // Median thread-seconds per kind and depth.
    let med = |k: usize, f: &dyn Fn(&patchtrace::render::RenderStats) -> f64| {
        let mut v: Vec<f64> = runs[k].iter().map(f).collect();
        median(&mut v)
    };
    let depth_time = |d: usize| {
        move |s: &patchtrace::render::RenderStats| {
            s.accel_time
                .secondary_by_depth
                .get(d)
                .map_or(0.0, |t| t.as_secs_f64())
        }
    };
    let shadow_time = |s: &patchtrace::render::RenderStats| s.accel_time.shadow.as_secs_f64();
    let (b, f) = (&runs[0][0], &runs[1][0]);
    let sec = |s: &patchtrace::render::RenderStats, d: usize| {
        s.trace_by_kind
            .secondary
            .get(d)
            .copied()
            .unwrap_or_default()
    };
    println!();
    // Self tests that needed Bézier clipping: all of them before, those the
    // grid could not rule out after.
    let needed = |t: &TraceStats| t.self_calls - t.self_avoided;
    println!(
        "Table 3 (ray/own-patch tests that needed Bezier clipping; shadow self tests avoided)"
    );
    println!("  ray depth             2nd          3rd");
    println!(
        "  before improvement   {:>10}   {:>10}",
        needed(&sec(b, 1)),
        needed(&sec(b, 2))
    );
    println!(
        "  after improvement    {:>10}   {:>10}",
        needed(&sec(f, 1)),
        needed(&sec(f, 2))
    );
    println!(
        "  clipping calls: before {}, after {} (all secondary and shadow rays)",
        b.trace_by_kind
            .secondary
            .iter()
            .map(|t| t.clip.calls)
            .sum::<u64>()
            + b.trace_by_kind.shadow.clip.calls,
        f.trace_by_kind
            .secondary
            .iter()
            .map(|t| t.clip.calls)
            .sum::<u64>()
            + f.trace_by_kind.shadow.clip.calls
    );
    let sh = &f.trace_by_kind.shadow;
    let avoid = sh.self_avoided as f64 / sh.self_calls.max(1) as f64;
    println!(
        "  shadow rays: Avoid/Call {:.1}% ({} of {} ray-own-patch pairs)",
        100.0 * avoid,
        sh.self_avoided,
        sh.self_calls
    );
    println!();
    println!("Table 4 (accelerator thread-seconds, median of {})", a.reps);
    println!("  ray depth            2nd        3rd        shadow");
    let row = |k: usize| {
        (
            med(k, &depth_time(1)),
            med(k, &depth_time(2)),
            med(k, &shadow_time),
        )
    };
    let (b2, b3, bs) = row(0);
    let (a2, a3, as_) = row(1);
    println!("  before improvement  {b2:>8.4}   {b3:>8.4}   {bs:>8.4}");
    println!("  after improvement   {a2:>8.4}   {a3:>8.4}   {as_:>8.4}");
    let ratio = |x: f64, y: f64| if y > 0.0 { x / y } else { f64::NAN };
    println!(
        "  speed-up            {}   {}   {}",
        speedup(ratio(b2, a2)),
        speedup(ratio(b3, a3)),
        speedup(ratio(bs, as_))
    );
    println!(
        "  rays: 2nd {}, 3rd {}, shadow {}",
        b.rays.by_depth().get(1).copied().unwrap_or(0),
        b.rays.by_depth().get(2).copied().unwrap_or(0),
        b.rays.shadow_total()
    );
    // Coherence for secondary rays: the paper's §4 seeds, applied along the
    // scanline to reflected and refracted rays of the same depth.
    let (i2, i3, _) = row(2);
    let nb = &runs[2][0];
    println!();
    if b.rays.by_depth().iter().skip(1).all(|&n| n == 0) {
        println!("Secondary-ray coherence: no reflected or refracted rays in this scene");
    }
    println!("Secondary-ray coherence (reflected and refracted rays, after the improvement)");
    println!("  ray depth            2nd        3rd");
    println!("  rays one by one     {i2:>8.4}   {i3:>8.4}");
    println!("  coherent Newton     {a2:>8.4}   {a3:>8.4}");
    println!(
        "  speed-up            {}   {}",
        speedup(ratio(i2, a2)),
        speedup(ratio(i3, a3))
    );
    let conv = |t: &TraceStats| {
        let h = &t.hybrid;
        (
            h.newton_calls,
            h.newton_converged as f64 / h.newton_calls.max(1) as f64,
            h.closest,
            h.not_closest,
            h.newton_iterations as f64 / h.newton_converged.max(1) as f64,
            h.clip_hits,
        )
    };
    for d in [1, 2] {
        let (calls, c, closest, not, it, clip) = conv(&sec(f, d));
        println!(
            "  Table 1, depth {}: Newton calls {calls}, Conv./Call {:.1}%, closest {closest}, not closest {not}, iterations {it:.2}, clipping pts {clip} (one by one: {})",
            d + 1,
            100.0 * c,
            sec(nb, d).hybrid.clip_hits
        );
    }
    Ok(serde_json::json!({
        "coherence": {
            "one_by_one_seconds": {"depth2": i2, "depth3": i3},
            "coherent_seconds": {"depth2": a2, "depth3": a3},
            "speedup": {"depth2": ratio(i2, a2), "depth3": ratio(i3, a3)},
            "table1_depth2": {"newton_calls": conv(&sec(f, 1)).0, "conv_per_call": conv(&sec(f, 1)).1, "closest": conv(&sec(f, 1)).2, "not_closest": conv(&sec(f, 1)).3, "avg_iterations": conv(&sec(f, 1)).4, "clip_hits": conv(&sec(f, 1)).5},
        },
        "table3": {
            "self_tests_clipped_before": [needed(&sec(b, 1)), needed(&sec(b, 2))],
            "self_tests_clipped_after": [needed(&sec(f, 1)), needed(&sec(f, 2))],
            "shadow_self_calls": sh.self_calls, "shadow_self_avoided": sh.self_avoided, "shadow_avoid_per_call": avoid,
        },
        "table4": {
            "before_seconds": {"depth2": b2, "depth3": b3, "shadow": bs},
            "after_seconds": {"depth2": a2, "depth3": a3, "shadow": as_},
            "speedup": {"depth2": ratio(b2, a2), "depth3": ratio(b3, a3), "shadow": ratio(bs, as_)},
        },
    }))
}

/// The paper's Table 5: primary rays with full and simple Newton at each
/// tolerance, timed side by side, with the hit error against clipping at 1e-12.
fn table5(
    scene: &Scene,
    lines: &[Vec<Ray>],
    a: &BenchArgs,
    pool: &rayon::ThreadPool,
) -> serde_json::Value {
    let diag = scene.bounds().diagonal().max(f64::MIN_POSITIVE);
    let reference = ExactAccel::new(
        scene,
        ExactOptions {
            method: Method::Clip,
            tolerance: 1e-12,
            ..ExactOptions::default()
        },
    );
    let refs = pool.install(|| pass_hits(&reference, lines).2);
    println!();
    println!(
        "Table 5 (primary rays; error = hit-point distance to clipping at 1e-12, / scene diagonal)"
    );
    println!("  tolerance  Newton   Conv./Call  iterations   time (s)   max error   mean error  mismatches");
    let mut rows = Vec::new();
    for &tol in &a.tolerances {
        let accels: Vec<(NewtonVariant, ExactAccel)> = [NewtonVariant::Full, NewtonVariant::Simple]
            .into_iter()
            .map(|v| {
                let o = ExactOptions {
                    method: Method::Hybrid,
                    tolerance: tol,
                    newton: v,
                    grids: GridBuild::AtSetup,
                    ..ExactOptions::default()
                };
                (v, ExactAccel::new(scene, o))
            })
            .collect();
        // Alternate the variants, median time.
        let mut times = vec![Vec::new(); 2];
        let mut last = Vec::new();
        pool.install(|| {
            for _ in 0..a.reps {
                last.clear();
                for (k, (_, acc)) in accels.iter().enumerate() {
                    let (t, st, hits) = pass_hits(acc, lines);
                    times[k].push(t);
                    last.push((st, hits));
                }
            }
        });
        for (k, (variant, acc)) in accels.iter().enumerate() {
            let (st, hits) = &last[k];
            let h = &st.hybrid;
            let conv = h.newton_converged as f64 / h.newton_calls.max(1) as f64;
            let iters = h.newton_iterations as f64 / h.newton_converged.max(1) as f64;
            let secs = median(&mut times[k]);
            let (emax, emean, mism) = hit_error(acc, &reference, lines, hits, &refs, diag);
            println!(
                "  {tol:>9.0e}  {:<7} {:>9.1}%  {:>10.2}  {:>9.4}  {:>10.2e}  {:>10.2e}  {:>10}",
                format!("{variant:?}"),
                100.0 * conv,
                iters,
                secs,
                emax,
                emean,
                mism
            );
            rows.push(serde_json::json!({
                "tolerance": tol, "newton": format!("{variant:?}"), "conv_per_call": conv,
                "avg_iterations": iters, "seconds": secs, "hit_error_max": emax,
                "hit_error_mean": emean, "hit_mismatches": mism,
            }));
        }
    }
    serde_json::Value::Array(rows)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// A speed-up as the tables print it, `-` where there was nothing to time
/// (no rays of that depth).
fn speedup(x: f64) -> String {
    if x.is_finite() {
        format!("{x:>7.2}x")
    } else {
        format!("{:>8}", "-")
    }
}

/// Run the benchmark.
pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(a.reps > 0, "--reps must be at least 1");
    super::checks::image(a.width as u64, a.height as u64)?;
    if let Some(j) = &a.json {
        super::checks::output(j, "the report (--json)")?;
    }
    super::checks::tolerance(a.tolerance)?;
    super::checks::threads(a.threads)?;
    for &t in &a.tolerances {
        super::checks::tolerance(t)?;
    }
    let scene = load_scene(
        &a.scene,
        &LoadOptions {
            allow_external_files: a.allow_external_files,
            ..LoadOptions::default()
        },
    )?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.unwrap_or(0))
        .build()
        .context("cannot start the thread pool")?;
    let lines = camera_rays(&scene, a.width, a.height);
    // The paper's setup: both methods bound patches by their nets' min-max
    // boxes. The renderer's default (tight boxes of refined nets) is timed
    // too, for both methods.
    // Grids at setup, as the paper preprocesses: the trace is timed apart.
    let opts = |method, tight_bounds| ExactOptions {
        method,
        tolerance: a.tolerance,
        newton: NewtonVariant::Full,
        tight_bounds,
        grids: GridBuild::AtSetup,
        ..ExactOptions::default()
    };
    let t = Instant::now();
    let clip = ExactAccel::new(&scene, opts(Method::Clip, false));
    let clip_setup = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let hybrid = ExactAccel::new(&scene, opts(Method::Hybrid, false));
    let hybrid_setup = t.elapsed().as_secs_f64();
    let clip_tight = ExactAccel::new(&scene, opts(Method::Clip, true));
    let hybrid_tight = ExactAccel::new(&scene, opts(Method::Hybrid, true));

    // Alternate the methods so drift on a shared machine hits all alike.
    let (mut tc, mut th) = (Vec::new(), Vec::new());
    let (mut tct, mut tht) = (Vec::new(), Vec::new());
    let (mut sc, mut sh) = (TraceStats::default(), TraceStats::default());
    let (mut hc, mut hh) = (0, 0);
    pool.install(|| {
        for _ in 0..a.reps {
            let (t1, s1, n1) = if a.hybrid_only {
                (f64::NAN, TraceStats::default(), 0)
            } else {
                pass(&clip, &lines)
            };
            let (t2, s2, n2) = pass(&hybrid, &lines);
            tc.push(t1);
            th.push(t2);
            (sc, sh, hc, hh) = (s1, s2, n1, n2);
            if a.tight {
                if !a.hybrid_only {
                    tct.push(pass(&clip_tight, &lines).0);
                }
                tht.push(pass(&hybrid_tight, &lines).0);
            }
        }
    });
    let (mc, mh) = (median(&mut tc), median(&mut th));
    let (mct, mht) = match (a.tight, a.hybrid_only) {
        (false, _) => (f64::NAN, f64::NAN),
        (true, true) => (f64::NAN, median(&mut tht)),
        (true, false) => (median(&mut tct), median(&mut tht)),
    };
    let rays = a.width * a.height;
    let h = &sh.hybrid;
    let conv = h.newton_converged as f64 / h.newton_calls.max(1) as f64;
    let iters = h.newton_iterations as f64 / h.newton_converged.max(1) as f64;

    println!(
        "scene {}  {}x{} primary rays, Cv {:e}, {} threads, median of {}",
        a.scene.display(),
        a.width,
        a.height,
        a.tolerance,
        pool.current_num_threads(),
        a.reps
    );
    println!("hits: clip {hc}, hybrid {hh}");
    println!();
    println!("Table 1 (hybrid, primary rays)");
    println!("  Newton calls          {:>10}", h.newton_calls);
    println!("  Conv./Call            {:>9.1}%", 100.0 * conv);
    println!("  Closest               {:>10}", h.closest);
    println!("  Not closest           {:>10}", h.not_closest);
    println!("  Av. iterations/pt     {:>10.2}", iters);
    println!("  Bezier clipping pts   {:>10}", h.clip_hits);
    println!(
        "  failed: left patch {}, ill-conditioned {}, no convergence {}; converged across a shared edge {}",
        h.newton_left_domain, h.newton_ill_conditioned, h.newton_no_convergence, h.newton_handovers
    );
    println!(
        "  traversal: {:.1}% of rays tested their predecessor's primitive first; it stayed closest on {:.1}%",
        100.0 * sh.lead_tests as f64 / sh.rays.max(1) as f64,
        100.0 * sh.lead_kept as f64 / sh.rays.max(1) as f64
    );
    println!(
        "  fans: {:.1}% of rays walked the BVH as fans of {} (one walk for all), reaching {:.2} leaves each, {:.2} box-tested",
        100.0 * sh.fan_rays as f64 / sh.rays.max(1) as f64,
        patchtrace::accel::FAN_RAYS,
        sh.fan_leaves as f64 / sh.fan_rays.max(1) as f64,
        sh.fan_box_tests as f64 / sh.fan_rays.max(1) as f64
    );
    println!();
    println!(
        "Table 2 (primary rays; patches bounded by their nets' min-max boxes, as in the paper)"
    );
    println!("  method        Newton pts   clipping pts   time (s)   Mrays/s");
    println!(
        "  hybrid        {:>10}   {:>12}   {:>8.4}   {:>7.2}",
        h.newton_converged,
        sh.clip.hits,
        mh,
        rays as f64 / mh / 1e6
    );
    println!(
        "  pure clipping {:>10}   {:>12}   {:>8.4}   {:>7.2}",
        0,
        sc.clip.hits,
        mc,
        rays as f64 / mc / 1e6
    );
    println!("  speed-up      {:>10.2}x", mc / mh);
    if a.tight && a.hybrid_only {
        println!(
            "  with tight patch boxes (the renderer's default): hybrid {:.4} s ({:.2} Mrays/s)",
            mht,
            rays as f64 / mht / 1e6
        );
    }
    if a.tight && !a.hybrid_only {
        println!(
        "  with tight patch boxes (the renderer's default) for both: hybrid {:.4} s ({:.2} Mrays/s), clipping {:.4} s, speed-up {:.2}x",
        mht,
        rays as f64 / mht / 1e6,
        mct,
        mct / mht
    );
    }
    println!("  setup (s)     clip {clip_setup:.4}, hybrid {hybrid_setup:.4} (obstruction grids)");
    println!();
    println!("Work per ray");
    println!("  method        patch tests  triangle tests  clip calls  voxels  slab tests  sub clips  Newton pieces  missed pieces  own clipped  verify clips  clip boxes  clip passes");
    let per = |x: u64| x as f64 / rays as f64;
    for (name, s) in [("hybrid", &sh), ("pure clipping", &sc)] {
        if s.rays == 0 {
            continue;
        }
        println!(
            "  {name:<13} {:>11.3}  {:>14.3}  {:>10.3}  {:>6.3}  {:>10.3}  {:>9.3}  {:>13.3}  {:>13.3}  {:>11.3}  {:>12.3}  {:>10.3}  {:>11.3}",
            per(s.patch_tests),
            per(s.triangle_tests),
            per(s.clip.calls),
            per(s.grid.voxels),
            per(s.grid.slab_tests),
            per(s.grid.sub_clips),
            per(s.grid.newton_pieces),
            per(s.grid.pieces_missed),
            per(s.grid.own_clipped),
            per(s.grid.clips_from_root),
            per(s.clip.boxes),
            per(s.clip.clips / 2)
        );
    }
    if hc != hh && !a.hybrid_only {
        eprintln!(
            "warning: the methods disagree on {} hits",
            (hc as i64 - hh as i64).abs()
        );
    }
    let t34 = if a.secondary {
        tables34(&scene, &a, &pool)?
    } else {
        serde_json::Value::Null
    };
    let t5 = if a.tolerances.is_empty() {
        serde_json::Value::Null
    } else {
        table5(&scene, &lines, &a, &pool)
    };
    if let Some(path) = &a.json {
        let v = serde_json::json!({
            "table5": t5,
            "tables34": t34,
            "version": 1,
            "scene": a.scene.display().to_string(),
            "width": a.width, "height": a.height, "tolerance": a.tolerance,
            "threads": pool.current_num_threads(), "reps": a.reps,
            "table1": {
                "newton_calls": h.newton_calls, "newton_converged": h.newton_converged,
                "conv_per_call": conv, "closest": h.closest, "not_closest": h.not_closest,
                "avg_iterations": iters, "clip_hits": h.clip_hits,
                "lead_tests": sh.lead_tests, "lead_kept": sh.lead_kept,
                "fan_rays": sh.fan_rays, "fan_leaves": sh.fan_leaves, "fan_box_tests": sh.fan_box_tests,
            },
            "table2": {
                "hybrid": {"newton_points": h.newton_converged, "clip_points": sh.clip.hits, "seconds": mh, "setup_seconds": hybrid_setup, "hits": hh},
                "clip": {"clip_points": sc.clip.hits, "seconds": mc, "setup_seconds": clip_setup, "hits": hc},
                "speedup": mc / mh,
                "bounds": "net min-max boxes (the paper's)",
            },
            "table2_tight_bounds": {"hybrid_seconds": mht, "clip_seconds": mct, "speedup": mct / mht},
            "times": {"clip": tc, "hybrid": th},
        });
        write_atomically(path, serde_json::to_string_pretty(&v)?.as_bytes())?;
    }
    Ok(())
}
