//! The renderer: a Whitted ray tracer over any [`Accelerator`], parallel over
//! scanlines, with deterministic output for every thread count.
//!
//! Each image row is one job: its camera rays (all samples of all its pixels,
//! ordered along x) go to [`Accelerator::closest_hits`] as one scanline batch,
//! so a coherent backend can follow the scanline; then every sample is shaded
//! by the [`Whitted`] integrator, whose reflection, refraction and shadow rays
//! go through the `*_from` queries that know their origin hit. Rows run on a
//! local rayon pool, each worker with its own [`TraceContext`]; rows come
//! back in order and their counters are summed in row order.
//!
//! ```
//! use patchtrace::accel::{ExactAccel, ExactOptions};
//! use patchtrace::render::{render, RenderOptions};
//! use patchtrace::scene::Scene;
//! let scene = Scene { materials: vec![Default::default()], ..Scene::default() };
//! let accel = ExactAccel::new(&scene, ExactOptions::default());
//! let opts = RenderOptions { width: 4, height: 3, spp: 1, ..RenderOptions::default() };
//! let out = render(&scene, &accel, &scene.camera_or_framing(), &opts, None).unwrap();
//! assert_eq!(out.film.rgb.len(), 12);
//! assert_eq!(out.stats.rays.camera, 12);
//! ```
//!
//! [`TraceContext`]: crate::accel::TraceContext

mod camera;
mod environment;
mod film;
mod image_info;
mod input;
mod integrator;
pub mod light;
pub mod material;
mod merge;
mod output;
mod pool;
mod progress;
mod sampler;
pub mod spawn;
mod stats;
pub mod texture;
mod tonemap;
mod window;

pub use camera::{image_size, RenderCamera, DEFAULT_SIZE};
pub use environment::{Environment, EnvironmentError, MAX_ENVIRONMENT_TEXELS};
pub use film::{encode_srgb8, linear_to_srgb, Film, PixelValue};
pub use image_info::{ImageInfo, INFO_KEY};
pub use input::{read_image_file, ImageFile, Pixels, ReadImageError};
pub use integrator::{Background, CameraSample, ThreadState, Whitted, MIN_WEIGHT};
pub use merge::{merge_tiles, write_merged, MergeError, Merged};
pub use output::{
    encode_image, write_atomically, write_image, write_image_with, write_image_with_info,
    ImageFormat, ImageOptions, OutputError,
};
pub use pool::Pool;
pub use progress::{Progress, SHOW_AFTER};
pub use sampler::{centre_sample, pixel_samples};
pub use stats::{AccelTime, RayCounts, RayKind, RenderStats, TraceByKind};
pub use tonemap::{exposure_scale, ToneMap};
pub use window::{PixelWindow, WindowError};

use crate::accel::{Accelerator, Hit, FAN_RAYS};
use crate::geometry::Ray;
use crate::scene::{Camera, Scene};
use rayon::prelude::*;
use std::time::Instant;

/// How to render.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel (see [`pixel_samples`]).
    pub spp: u32,
    /// Longest path in rays: 1 traces camera (and shadow) rays only, 3 allows
    /// two bounces.
    pub max_depth: u32,
    /// Worker threads; `None` for rayon's default (one per core).
    pub threads: Option<usize>,
    /// Jitter samples within their strata (by a fixed per-pixel hash).
    pub jitter: bool,
    /// Constant ambient radiance, times the diffuse albedo.
    pub ambient: f64,
    /// What rays that leave the scene see.
    pub background: Background,
    /// The pixels to render (a crop window or tile), `None` for the whole
    /// image. Each pixel comes out bit-identical to the same pixel of the
    /// whole image.
    pub window: Option<PixelWindow>,
}

impl Default for RenderOptions {
    /// 512 × 512, 4 samples per pixel (jittered 2 × 2), depth 3, all cores,
    /// ambient 0.03, the default grey-blue background.
    fn default() -> Self {
        RenderOptions {
            width: DEFAULT_SIZE,
            height: DEFAULT_SIZE,
            spp: 4,
            max_depth: 3,
            threads: None,
            jitter: true,
            ambient: 0.03,
            background: Background::default(),
            window: None,
        }
    }
}

/// Why a render could not run.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// Zero width, height, samples or depth, or a non-finite ambient term.
    #[error("invalid render options: {0}")]
    Options(String),
    /// The worker pool could not be started.
    #[error("cannot start {threads} worker threads: {source}")]
    Threads {
        /// Threads asked for.
        threads: usize,
        /// The pool's error.
        source: rayon::ThreadPoolBuildError,
    },
}

/// A finished render.
#[derive(Clone, Debug)]
pub struct RenderOutput {
    /// The image and its channels: the window's pixels.
    pub film: Film,
    /// Where the film lies in the whole image (the whole image without a
    /// window).
    pub window: PixelWindow,
    /// Counters and timings.
    pub stats: RenderStats,
}

/// One row's pixels and counters.
struct Row {
    pixels: Vec<PixelValue>,
    rays: RayCounts,
    trace: TraceByKind,
    time: AccelTime,
    nonfinite: u64,
}

/// Render `scene` through `accel` from `camera`. `on_row` is called once for
/// every finished row (from worker threads), e.g. to advance a progress bar.
///
/// The image depends only on the scene, the camera and the options other than
/// `threads`: it is bit-identical for every thread count.
///
/// With [`RenderOptions::window`] only the window's rows are rendered, and
/// its pixels are bit-identical to the same pixels of the whole image (so
/// tiles rendered apart merge into the whole image). Rows are independent,
/// but along a row each pixel depends on those left of it (Newton's seeds,
/// fans of camera rays, coherent secondary rays), so a window's rows are
/// traced from the image's left edge (and on to the end of the fan holding
/// the window's last pixel): tiles of whole rows cost nothing extra. The
/// backend plans for the whole image's view either way.
///
/// # Errors
/// [`RenderError::Options`] for a zero size, sample count or depth, a
/// non-finite ambient term, or a window outside the image;
/// [`RenderError::Threads`] when the worker pool cannot be started.
pub fn render(
    scene: &Scene,
    accel: &dyn Accelerator,
    camera: &Camera,
    opts: &RenderOptions,
    on_row: Option<&(dyn Fn() + Sync)>,
) -> Result<RenderOutput, RenderError> {
    if opts.width == 0 || opts.height == 0 {
        return Err(RenderError::Options(format!(
            "image size {}x{} is empty",
            opts.width, opts.height
        )));
    }
    if opts.spp == 0 || opts.max_depth == 0 {
        return Err(RenderError::Options(
            "samples per pixel and depth must be at least 1".into(),
        ));
    }
    if !opts.ambient.is_finite() {
        return Err(RenderError::Options(
            "the ambient term must be finite".into(),
        ));
    }
    let window = opts
        .window
        .unwrap_or(PixelWindow::full(opts.width, opts.height));
    if !window.fits(opts.width, opts.height) {
        return Err(RenderError::Options(format!(
            "window {window:?} is empty or not within the {}x{} image",
            opts.width, opts.height
        )));
    }
    let mut builder = rayon::ThreadPoolBuilder::new();
    if let Some(n) = opts.threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build().map_err(|source| RenderError::Threads {
        threads: opts.threads.unwrap_or(0),
        source,
    })?;
    let threads = pool.current_num_threads();
    let cam = RenderCamera::new(camera, opts.width, opts.height);
    accel.plan_view(&cam.view(opts.spp));
    let whitted = Whitted::new(
        scene,
        camera,
        accel,
        opts.max_depth,
        opts.ambient,
        opts.background.clone(),
    );

    let start = Instant::now();
    // One row per task, so that threads share out uneven rows evenly (rayon's
    // default chunks left one thread the last quarter of an image); the
    // scratch state goes from task to task through a pool.
    let states = Pool::new();
    let rows: Vec<Row> = pool.install(|| {
        (window.y0..window.y1())
            .into_par_iter()
            .with_max_len(1)
            .map(|y| {
                let row = states.with(
                    || ThreadState::new(opts.max_depth),
                    |st| render_row(&whitted, accel, &cam, opts, y, window, st),
                );
                if let Some(f) = on_row {
                    f();
                }
                row
            })
            .collect()
    });
    let render_time = start.elapsed();

    let mut stats = RenderStats {
        width: opts.width,
        height: opts.height,
        spp: opts.spp,
        max_depth: opts.max_depth,
        threads,
        rays: RayCounts::new(opts.max_depth),
        render_time,
        ..RenderStats::default()
    };
    for r in &rows {
        stats.rays.add(&r.rays);
        stats.trace_by_kind.add(&r.trace);
        stats.accel_time.add(&r.time);
        stats.nonfinite_samples += r.nonfinite;
    }
    let k = &stats.trace_by_kind;
    let mut total = k.camera;
    total.add(&k.shadow);
    for s in &k.secondary {
        total.add(s);
    }
    stats.trace = total;
    let film = Film::from_pixels(
        window.width,
        window.height,
        rows.into_iter().flat_map(|r| r.pixels),
    );
    Ok(RenderOutput {
        film,
        window,
        stats,
    })
}

/// The pixels of a row traced for a window ending at column `x1`, when each
/// pixel gives a scanline `per_pixel` rays: up to the end of the run of
/// [`FAN_RAYS`] rays holding its last sample (or of the row), so that every
/// run a backend splits the scanline into (fans of [`FAN_RAYS`], Embree's
/// packets of 16) is the same as in the whole row.
fn traced_pixels(x1: u32, width: u32, per_pixel: u32) -> u32 {
    let rays = x1 as u64 * per_pixel as u64;
    let end = rays.div_ceil(FAN_RAYS as u64) * FAN_RAYS as u64;
    end.div_ceil(per_pixel as u64).min(width as u64) as u32
}

/// How a row's samples are traced: as `bands` scanlines of `per_band`
/// samples per pixel. A `k × k` pattern is `k` scanlines, one per row of
/// cells, each running straight along the image: in pixel order its samples
/// would zigzag between the rows, and Newton's seeds (extrapolated from the
/// previous rays' roots) with them (2.8 iterations per point against 1.2 on
/// the teapot at 4 spp). Other counts are one scanline, pixel by pixel.
fn sample_bands(spp: u32) -> (usize, usize) {
    let k = (spp as f64).sqrt().round() as usize;
    if spp > 1 && k * k == spp as usize {
        (k, k)
    } else {
        (1, spp as usize)
    }
}

/// Render the pixels of `window` in image row `y`; the row's counters are
/// taken out of `st` (its scratch buffers stay for the next row).
fn render_row(
    whitted: &Whitted<'_>,
    accel: &dyn Accelerator,
    cam: &RenderCamera,
    opts: &RenderOptions,
    y: u32,
    window: PixelWindow,
    st: &mut ThreadState,
) -> Row {
    let spp = opts.spp as usize;
    let (bands, per_band) = sample_bands(opts.spp);
    // The row from its left edge: each pixel depends on those before it.
    let traced = traced_pixels(window.x1(), cam.width(), per_band as u32) as usize;
    let mut samples = Vec::with_capacity(traced * spp);
    let mut centre = Vec::with_capacity(traced);
    let mut pixel = Vec::with_capacity(spp);
    for x in 0..traced {
        pixel_samples(x as u32, y, opts.spp, opts.jitter, &mut pixel);
        centre.push(centre_sample(&pixel));
        samples.extend_from_slice(&pixel);
    }
    // Sample `i` of band `b` in a pixel's list (column by column for k × k).
    let index = |b: usize, i: usize| if bands == 1 { i } else { i * bands + b };
    // Each band a scanline of its own: traced, then shaded up to the window's
    // end (in order: secondary rays are coherent too), from a fresh start so
    // that no band depends on where another one stopped.
    let shaded_pixels = window.x1() as usize;
    let mut cams = vec![None; shaded_pixels * spp];
    let mut rays: Vec<Ray> = Vec::with_capacity(traced * per_band);
    let mut hits: Vec<Option<Hit>> = Vec::with_capacity(traced * per_band);
    for b in 0..bands {
        st.start_scanline();
        rays.clear();
        for x in 0..traced {
            for i in 0..per_band {
                let (sx, sy) = samples[x * spp + index(b, i)];
                rays.push(cam.ray(x as f64 + sx, y as f64 + sy));
            }
        }
        hits.clear();
        hits.resize(rays.len(), None);
        st.rays.camera += rays.len() as u64;
        let t0 = Instant::now();
        accel.closest_hits(&rays, &mut hits, &mut st.ctx);
        st.time.camera += t0.elapsed();
        let shaded = shaded_pixels * per_band;
        let band = whitted.shade_scanline(&rays[..shaded], &hits[..shaded], st);
        for (r, c) in band.into_iter().enumerate() {
            cams[(r / per_band) * spp + index(b, r % per_band)] = Some(c);
        }
    }
    let cams: Vec<_> = cams
        .into_iter()
        .map(|c| c.expect("every band shades every sample of its pixels"))
        .collect();
    let mut nonfinite = 0;
    let mut pixels = Vec::with_capacity(window.width as usize);
    for (x, c) in centre.iter().enumerate().take(window.x1() as usize) {
        let mut sum = glam::DVec3::ZERO;
        let mut px = PixelValue::MISS;
        for s in 0..spp {
            let cs = &cams[x * spp + s];
            if cs.radiance.is_finite() {
                sum += cs.radiance;
            } else if x >= window.x0 as usize {
                nonfinite += 1;
            }
            if s == *c {
                px.depth = cs.t as f32;
                px.normal = cs.normal.as_vec3().to_array();
                px.surface_id = cs.surface.map_or(-1.0, |i| i as f32);
            }
        }
        px.rgb = (sum / spp as f64).as_vec3().to_array();
        if x >= window.x0 as usize {
            pixels.push(px);
        }
    }
    Row {
        pixels,
        rays: std::mem::replace(&mut st.rays, RayCounts::new(opts.max_depth)),
        trace: TraceByKind {
            camera: std::mem::take(&mut st.ctx.stats),
            secondary: {
                let mut by_depth: Vec<_> = st
                    .secondary_ctx
                    .iter_mut()
                    .map(|c| std::mem::take(&mut c.stats))
                    .collect();
                for (d, c) in st.refraction_ctx.iter_mut().enumerate() {
                    if by_depth.len() <= d {
                        by_depth.resize_with(d + 1, Default::default);
                    }
                    by_depth[d].add(&std::mem::take(&mut c.stats));
                }
                by_depth
            },
            shadow: std::mem::take(&mut st.shadow_ctx.stats),
        },
        time: std::mem::take(&mut st.time),
        nonfinite,
    }
}
