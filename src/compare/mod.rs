//! Speed against error: the exact hybrid over its Newton tolerances and the
//! Embree baseline over its tessellation tolerances, measured in one run
//! against the exact tracer with pure clipping at 1e-12.
//!
//! For every configuration: setup time (building the accelerator; for Embree
//! tessellation + BVH build), trace time of one primary ray per pixel centre
//! (scanline batches through [`Accelerator::closest_hits`] on a rayon pool),
//! memory ([`Accelerator::memory_bytes`]), primary hit-point and
//! shading-normal errors, silhouette mismatches, and the mean LDR-FLIP and
//! PSNR of a full render (same renderer, size, samples and depth) against the
//! reference render. See [`metrics`] for the definitions, [`report`] for the
//! JSON and [`plot`] for the SVG.

pub mod metrics;
pub mod plot;
pub mod report;

use crate::accel::{Accelerator, ExactAccel, ExactOptions, GridBuild, Hit, Method, TraceContext};
use crate::geometry::Ray;
use crate::render::{render, Film, RenderCamera, RenderOptions};
use crate::scene::Scene;
use metrics::{flip_mean, psnr_db, HitErrors, PrimarySample, DEFAULT_PPD};
use rayon::prelude::*;
use report::{Entry, Machine, Report, Target, REPORT_VERSION};
use std::time::Instant;

/// The reference's Newton/clipping tolerance.
pub const REFERENCE_TOLERANCE: f64 = 1e-12;

/// The tolerance of the second image reference (pure clipping): image errors
/// are also given against this render, a cross-check that the reference image
/// does not depend on the clipping tolerance (it once did: shadow-ray
/// self-hits at 1e-10 and below, fixed in the clipper since).
pub const IMAGE_REFERENCE_TOLERANCE: f64 = 1e-8;

/// The hit-error threshold of the report's [`Target`] check.
pub const TARGET_ERROR: f64 = 1e-5;

/// What to compare.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareOptions {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Embree tessellation tolerances, relative to the scene diagonal
    /// (ignored without the `embree` feature).
    pub tess_tolerances: Vec<f64>,
    /// The exact hybrid's Newton tolerances.
    pub tolerances: Vec<f64>,
    /// Samples per pixel of the image renders.
    pub spp: u32,
    /// Path depth of the image renders.
    pub depth: u32,
    /// Worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// FLIP's pixels per degree.
    pub ppd: f64,
    /// Every setup and trace is timed this many times; the median counts
    /// (this machine is shared and noisy).
    pub reps: u32,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            width: 512,
            height: 512,
            tess_tolerances: vec![1e-2, 1e-3, 1e-4, 1e-5, 1e-6],
            tolerances: vec![1e-4, 1e-6, 1e-8, 1e-10],
            spp: 1,
            depth: 3,
            threads: None,
            reps: 3,
            ppd: DEFAULT_PPD,
        }
    }
}

/// Why a comparison could not run.
#[derive(Debug, thiserror::Error)]
pub enum CompareError {
    /// Rendering failed (bad options or no worker pool).
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    /// The worker pool could not be started.
    #[error("cannot start the worker pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
    /// Embree failed.
    #[cfg(feature = "embree")]
    #[error(transparent)]
    Embree(#[from] crate::accel::EmbreeError),
}

/// Everything measured of one configuration, before it becomes an [`Entry`].
struct Measured {
    setup_seconds: f64,
    trace_seconds: f64,
    render_seconds: f64,
    render_4spp_seconds: f64,
    memory_bytes: usize,
    samples: Vec<Option<PrimarySample>>,
    film: Film,
}

/// The primary rays through the pixel centres, row by row.
fn primary_rays(cam: &RenderCamera) -> Vec<Ray> {
    let (w, h) = (cam.width(), cam.height());
    let mut rays = Vec::with_capacity(w as usize * h as usize);
    for y in 0..h {
        for x in 0..w {
            rays.push(cam.ray(x as f64 + 0.5, y as f64 + 0.5));
        }
    }
    rays
}

/// Trace the primary rays (timed: only `closest_hits`), then evaluate the
/// hits (untimed).
fn trace_primary(
    pool: &rayon::ThreadPool,
    accel: &dyn Accelerator,
    rays: &[Ray],
    width: usize,
) -> (f64, Vec<Option<PrimarySample>>) {
    let t0 = Instant::now();
    let hits: Vec<Option<Hit>> = pool.install(|| {
        // One row per task: rows cost unevenly (the object sits in some),
        // and rayon's default chunks left one thread the last of them.
        let contexts = crate::render::Pool::new();
        rays.par_chunks(width)
            .with_max_len(1)
            .map(|row| {
                contexts.with(TraceContext::default, |ctx| {
                    let mut hits = vec![None; row.len()];
                    accel.closest_hits(row, &mut hits, ctx);
                    hits
                })
            })
            .flatten_iter()
            .collect()
    });
    let secs = t0.elapsed().as_secs_f64();
    let samples = pool.install(|| {
        rays.par_iter()
            .zip(hits.par_iter())
            .map(|(r, h)| {
                h.map(|h| {
                    let si = accel.interaction(r, &h);
                    let key = match si.surface {
                        Some(k) => k as i64,
                        None => -1 - si.material as i64,
                    };
                    PrimarySample {
                        p: si.p,
                        ns: si.ns,
                        key,
                    }
                })
            })
            .collect()
    });
    (secs, samples)
}

/// What every configuration is measured on: the scene, its primary rays
/// (row after row), the worker pool and the options.
struct Setting<'a> {
    scene: &'a Scene,
    rays: &'a [Ray],
    pool: &'a rayon::ThreadPool,
    opts: &'a CompareOptions,
}

/// One configuration: trace, render, measure; `setup_seconds` is the time the
/// caller spent building `accel`.
fn measure(
    setting: &Setting,
    accel: &dyn Accelerator,
    setup_seconds: f64,
) -> Result<Measured, CompareError> {
    let Setting {
        scene,
        rays,
        pool,
        opts,
    } = *setting;
    let mut times = Vec::new();
    let mut samples = Vec::new();
    for _ in 0..opts.reps.max(1) {
        let (t, s) = trace_primary(pool, accel, rays, opts.width as usize);
        times.push(t);
        samples = s;
    }
    let trace_seconds = median(&mut times);
    let ropts = RenderOptions {
        width: opts.width,
        height: opts.height,
        spp: opts.spp,
        max_depth: opts.depth,
        threads: opts.threads,
        ..RenderOptions::default()
    };
    let camera = scene.camera_or_framing();
    let out = render(scene, accel, &camera, &ropts, None)?;
    let render_seconds = out.stats.render_time.as_secs_f64();
    // The same render at 4 samples per pixel, for its time (what a user
    // rendering a finished image waits for).
    let render_4spp_seconds = if opts.spp == 4 {
        render_seconds
    } else {
        let four = RenderOptions { spp: 4, ..ropts };
        render(scene, accel, &camera, &four, None)?
            .stats
            .render_time
            .as_secs_f64()
    };
    Ok(Measured {
        setup_seconds,
        trace_seconds,
        render_seconds,
        render_4spp_seconds,
        memory_bytes: accel.memory_bytes(),
        samples,
        film: out.film,
    })
}

fn entry(m: &Measured, reference: &Measured, diagonal: f64, opts: &CompareOptions) -> Entry {
    let e = HitErrors::compute(&reference.samples, &m.samples, diagonal);
    let psnr = psnr_db(&reference.film.rgb, &m.film.rgb);
    Entry {
        method: String::new(),
        tolerance: None,
        tess_tolerance: None,
        triangles: None,
        tessellation_seconds: None,
        build_seconds: None,
        setup_seconds: m.setup_seconds,
        trace_seconds: m.trace_seconds,
        total_seconds: m.setup_seconds + m.trace_seconds,
        render_seconds: m.render_seconds,
        render_4spp_seconds: m.render_4spp_seconds,
        memory_bytes: m.memory_bytes as u64,
        hit_error_max: e.max,
        hit_error_mean: e.mean,
        hit_error_p99: e.p99,
        normal_error_max_deg: e.normal_max_deg,
        normal_error_mean_deg: e.normal_mean_deg,
        both_hit_pixels: e.both_hit as u64,
        silhouette_mismatch_pixels: e.silhouette_mismatch as u64,
        surface_mismatch_pixels: e.surface_mismatch as u64,
        hit_error_max_same_surface: e.max_same_surface,
        flip_mean: flip_mean(
            &reference.film.rgb,
            &m.film.rgb,
            opts.width as usize,
            opts.height as usize,
            opts.ppd,
        ),
        psnr_db: psnr.is_finite().then_some(psnr),
        flip_mean_alt: 0.0,
        psnr_db_alt: None,
    }
}

/// The machine: core count and the CPU model from `/proc/cpuinfo`.
pub fn machine() -> Machine {
    let cpu = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into());
    Machine {
        nproc: std::thread::available_parallelism().map_or(1, |n| n.get()),
        cpu,
    }
}

/// Run the whole comparison; `log` hears about each configuration as it
/// finishes.
///
/// # Errors
/// [`CompareError`] when rendering, the worker pool or Embree fails.
pub fn compare(
    scene: &Scene,
    scene_name: &str,
    opts: &CompareOptions,
    log: &mut dyn FnMut(&str),
) -> Result<Report, CompareError> {
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = opts.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build()?;
    let camera = scene.camera_or_framing();
    let cam = RenderCamera::new(&camera, opts.width, opts.height);
    let rays = primary_rays(&cam);
    let diagonal = scene.bounds().diagonal().max(f64::MIN_POSITIVE);
    let setting = Setting {
        scene,
        rays: &rays,
        pool: &pool,
        opts,
    };

    let exact = |method, tolerance| {
        let mut times = Vec::new();
        let mut built = None;
        for _ in 0..opts.reps.max(1) {
            let t0 = Instant::now();
            let acc = ExactAccel::new(
                scene,
                ExactOptions {
                    method,
                    tolerance,
                    grids: GridBuild::AtSetup,
                    ..ExactOptions::default()
                },
            );
            times.push(t0.elapsed().as_secs_f64());
            built = Some(acc);
        }
        let acc = built.expect("at least one build");
        (acc, median(&mut times))
    };

    let (acc, setup) = exact(Method::Clip, REFERENCE_TOLERANCE);
    let reference = measure(&setting, &acc, setup)?;
    drop(acc);
    let (acc, setup) = exact(Method::Clip, IMAGE_REFERENCE_TOLERANCE);
    let image_ref = measure(&setting, &acc, setup)?;
    drop(acc);
    let alt = |m: &Measured, e: &mut Entry| {
        e.flip_mean_alt = flip_mean(
            &image_ref.film.rgb,
            &m.film.rgb,
            opts.width as usize,
            opts.height as usize,
            opts.ppd,
        );
        let p = psnr_db(&image_ref.film.rgb, &m.film.rgb);
        e.psnr_db_alt = p.is_finite().then_some(p);
    };
    let mut ref_entry = entry(&reference, &reference, diagonal, opts);
    alt(&reference, &mut ref_entry);
    ref_entry.method = "clip".into();
    ref_entry.tolerance = Some(REFERENCE_TOLERANCE);
    log(&format!(
        "reference (clip {REFERENCE_TOLERANCE:e}): setup {:.3} s, trace {:.3} s",
        reference.setup_seconds, reference.trace_seconds
    ));

    let mut exact_entries = Vec::new();
    for &tol in &opts.tolerances {
        let (acc, setup) = exact(Method::Hybrid, tol);
        let m = measure(&setting, &acc, setup)?;
        drop(acc);
        let mut e = entry(&m, &reference, diagonal, opts);
        alt(&m, &mut e);
        e.method = "hybrid".into();
        e.tolerance = Some(tol);
        log(&format!(
            "hybrid {tol:e}: setup {:.3} s, trace {:.3} s, max error {:.2e}",
            e.setup_seconds, e.trace_seconds, e.hit_error_max
        ));
        exact_entries.push(e);
    }

    let (embree_entries, note) = embree_entries(&setting, &reference, diagonal, &alt, log)?;

    let target = Target::evaluate(TARGET_ERROR, &exact_entries, &embree_entries);
    Ok(Report {
        version: REPORT_VERSION,
        scene: scene_name.to_string(),
        width: opts.width,
        height: opts.height,
        spp: opts.spp,
        depth: opts.depth,
        threads: pool.current_num_threads(),
        flip_ppd: opts.ppd,
        psnr_note: report::PSNR_NOTE.into(),
        image_reference_alt: format!(
            "flip_mean_alt and psnr_db_alt are against a render with pure clipping at \
             {IMAGE_REFERENCE_TOLERANCE:e}, a cross-check that the reference image does not \
             depend on the clipping tolerance"
        ),
        machine: machine(),
        diagonal,
        reference: ref_entry,
        exact: exact_entries,
        embree: embree_entries,
        embree_note: note,
        target,
    })
}

#[cfg(feature = "embree")]
fn embree_entries(
    setting: &Setting,
    reference: &Measured,
    diagonal: f64,
    alt: &dyn Fn(&Measured, &mut Entry),
    log: &mut dyn FnMut(&str),
) -> Result<(Vec<Entry>, Option<String>), CompareError> {
    let (scene, opts) = (setting.scene, setting.opts);
    let mut out = Vec::new();
    for &tt in &opts.tess_tolerances {
        // Build `reps` times; the build with the median setup (tessellation
        // + BVH build) is the one measured.
        let mut builds = Vec::new();
        for _ in 0..opts.reps.max(1) {
            let acc = crate::accel::EmbreeAccel::new(scene, tt)?;
            builds.push((acc.tessellation_seconds() + acc.build_seconds(), acc));
        }
        builds.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mid = builds.len() / 2;
        let acc = builds.swap_remove(mid).1;
        drop(builds);
        let (ts, bs) = (acc.tessellation_seconds(), acc.build_seconds());
        let tris = acc.triangle_count();
        let m = measure(setting, &acc, ts + bs)?;
        drop(acc);
        let mut e = entry(&m, reference, diagonal, opts);
        alt(&m, &mut e);
        e.method = "embree".into();
        e.tess_tolerance = Some(tt);
        e.triangles = Some(tris as u64);
        e.tessellation_seconds = Some(ts);
        e.build_seconds = Some(bs);
        log(&format!(
            "embree {tt:e}: {tris} triangles, setup {:.3} s, trace {:.3} s, max error {:.2e}",
            e.setup_seconds, e.trace_seconds, e.hit_error_max
        ));
        out.push(e);
    }
    Ok((out, None))
}

#[cfg(not(feature = "embree"))]
fn embree_entries(
    _setting: &Setting,
    _reference: &Measured,
    _diagonal: f64,
    _alt: &dyn Fn(&Measured, &mut Entry),
    _log: &mut dyn FnMut(&str),
) -> Result<(Vec<Entry>, Option<String>), CompareError> {
    Ok((
        Vec::new(),
        Some(format!(
            "no Embree baseline in this build: {}",
            crate::accel::EMBREE_MISSING
        )),
    ))
}

/// The median of `v` (sorted in place).
///
/// # Panics
/// If `v` is empty.
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}
