//! `patchtrace render SCENE -o OUT.png|OUT.exr`: a Whitted-style image of a
//! scene through the exact backend (or the Embree baseline on a tessellation,
//! `--method embree`, with the `embree` feature).

use anyhow::{bail, Context, Result};
use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions, Method};
use patchtrace::render::{
    encode_image, image_size, render, write_atomically, write_image_with, ImageFormat, PixelWindow,
    Progress, RenderOptions,
};
use patchtrace::scene::{load_scene, LoadOptions};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::time::Instant;

/// Patch intersection method on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum MethodArg {
    /// Coherent Newton + obstruction detection, clipping as fallback.
    Hybrid,
    /// Pure Bézier clipping.
    Clip,
    /// Embree 3 on a dense tessellation (needs the `embree` cargo feature).
    Embree,
}

/// Arguments of `render`.
///
/// Serialized, they are the options an image's description records (see
/// `tiles::image_info`): every option that can change a pixel must be
/// serialized, every other one skipped.
#[derive(clap::Args, serde::Serialize)]
pub struct RenderArgs {
    /// Scene file (.bpt, .gltf or .glb).
    #[serde(skip)]
    pub scene: PathBuf,
    /// Output image: .png (8-bit sRGB) or .exr (float RGB, Z, N, surface_id);
    /// `-` writes PNG to standard output.
    #[arg(short, long)]
    #[serde(skip)]
    pub output: PathBuf,
    /// Image width [default: 512, or from the height and the camera's aspect
    /// (square without one)].
    #[arg(long)]
    #[serde(skip)] // the image's size is recorded as rendered
    pub width: Option<u32>,
    /// Image height [default: from the width and the camera's aspect (square
    /// without one), or 512].
    #[arg(long)]
    #[serde(skip)]
    pub height: Option<u32>,
    /// Render only this crop window of the image: x0,x1,y0,y1, fractions of
    /// the image from its top-left corner (pbrt's --cropwindow). Its pixels
    /// equal those of the whole image; `patchtrace merge` puts windows
    /// together.
    #[arg(long, value_parser = super::tiles::parse_crop, allow_hyphen_values = true)]
    #[serde(skip)]
    pub crop: Option<super::tiles::Crop>,
    /// Render only tile I (from 0) of N: strips of whole rows, or pieces of
    /// rows when N exceeds the height (see docs/farm.md).
    #[arg(long, value_parser = super::tiles::parse_tile, conflicts_with = "crop")]
    #[serde(skip)]
    pub tile: Option<super::tiles::Tile>,
    /// Scene time in seconds at which glTF animations are evaluated
    /// [default: the nodes as they stand, unanimated].
    #[arg(long, conflicts_with_all = ["frame", "fps"], allow_hyphen_values = true)]
    #[serde(skip)] // recorded as the time rendered
    pub time: Option<f64>,
    /// Frame to render (from 0), at time FRAME / FPS.
    #[arg(long, requires = "fps")]
    #[serde(skip)]
    pub frame: Option<u64>,
    /// Frames per second of --frame.
    #[arg(long, requires = "frame")]
    #[serde(skip)]
    pub fps: Option<f64>,
    /// Samples per pixel (stratified, deterministic jitter).
    #[arg(long, default_value_t = 4)]
    pub spp: u32,
    /// Longest path in rays (1: camera rays and shadows only).
    #[arg(long, default_value_t = 3)]
    pub depth: u32,
    /// Patch intersection method.
    #[arg(long, value_enum, default_value_t = MethodArg::Hybrid)]
    pub method: MethodArg,
    /// Convergence tolerance on |Δu| + |Δv| (the paper's Cv).
    #[arg(long, default_value_t = 1e-4)]
    pub tolerance: f64,
    /// Tessellation tolerance of `--method embree`, relative to the scene's
    /// bounding-box diagonal.
    #[arg(long, default_value_t = 1e-4)]
    pub tess_tolerance: f64,
    /// Worker threads [default: one per core].
    #[arg(long)]
    #[serde(skip)]
    pub threads: Option<usize>,
    /// Write timings and counters as JSON to this file.
    #[arg(long)]
    #[serde(skip)]
    pub stats: Option<PathBuf>,
    /// Test secondary rays against their own surface even when the
    /// obstruction test proves it unnecessary (the paper's §5 off).
    #[arg(long)]
    pub no_self_skip: bool,
    /// Let the scene reference files outside its folder or by absolute path.
    #[arg(long)]
    #[serde(skip)]
    pub allow_external_files: bool,
    /// glTF: render scene INDEX of the file's `scenes` [default: the
    /// file's default scene].
    #[arg(long = "scene", value_name = "INDEX")]
    pub scene_index: Option<usize>,
    /// Patch files (.bpt): the patches are z-up (like Newell's teapot):
    /// turn them y-up.
    #[arg(long)]
    pub z_up: bool,
    /// The camera.
    #[command(flatten)]
    pub view: super::view::ViewArgs,
    /// Exposure, tone mapping, background.
    #[command(flatten)]
    pub picture: super::picture::PictureArgs,
}

/// Render the scene and write the image (and the statistics).
pub fn run(a: RenderArgs) -> Result<()> {
    // Fail on a bad output name before spending time on the render.
    let to_stdout = super::checks::is_stdio(&a.output);
    let format = if to_stdout {
        if std::io::stdout().is_terminal() {
            bail!("-o -: refusing to write a PNG image to a terminal; redirect standard output or name a file");
        }
        ImageFormat::Png
    } else {
        let format = ImageFormat::from_path(&a.output)?;
        super::checks::output(&a.output, "the image")?;
        format
    };
    super::checks::tolerance(a.tolerance)?;
    if let Some(s) = &a.stats {
        super::checks::output(s, "the statistics (--stats)")?;
    }
    if a.spp == 0 {
        bail!("--spp must be at least 1");
    }
    if a.depth == 0 {
        bail!("--depth must be at least 1");
    }
    if a.width == Some(0) || a.height == Some(0) {
        bail!("--width and --height must be at least 1");
    }
    if let (Some(w), Some(h)) = (a.width, a.height) {
        super::checks::image(w as u64, h as u64)?;
    }
    super::checks::threads(a.threads)?;
    if !(a.tess_tolerance.is_finite() && a.tess_tolerance > 0.0) {
        bail!(
            "--tess-tolerance must be a positive number, not {}",
            a.tess_tolerance
        );
    }
    if a.method == MethodArg::Embree && !patchtrace::accel::embree_available() {
        bail!("{}", patchtrace::accel::EMBREE_MISSING);
    }
    let is_bpt = a
        .scene
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("bpt"));
    if a.z_up && !is_bpt {
        bail!("--z-up is for patch files (.bpt); glTF is y-up by definition");
    }
    if a.scene_index.is_some() && is_bpt {
        bail!("--scene is for glTF files; a patch file holds one scene");
    }
    a.view.check()?;
    let image_options = a.picture.image_options()?;
    let background = a.picture.background()?;
    let time = super::tiles::scene_time(a.time, a.frame, a.fps)?;

    let t_setup = Instant::now();
    let load = LoadOptions {
        allow_external_files: a.allow_external_files,
        scene: a.scene_index,
        z_up: a.z_up,
        time,
    };
    // Hash the scene file for the image's description beside the load.
    let (scene, scene_hash) = std::thread::scope(|s| {
        let hash = s.spawn(|| super::tiles::scene_hash(&a.scene));
        let scene = load_scene(&a.scene, &load);
        let hash = hash
            .join()
            .unwrap_or_else(|_| Err(anyhow::anyhow!("hashing the scene file failed")));
        (scene, hash)
    });
    let mut scene = scene?;
    let scene_hash = scene_hash?;
    let load_seconds = t_setup.elapsed().as_secs_f64();
    let patches_stored = scene.patches.len()
        + scene
            .instanced
            .iter()
            .map(|o| o.patches.len())
            .sum::<usize>();
    let patches_placed = scene.patch_count();
    let camera = a.view.camera(&scene)?;
    let (width, height) = image_size(a.width, a.height, camera.aspect);
    super::checks::image(width as u64, height as u64)?;
    if let Some(warning) = aspect_warning(camera.aspect, width, height) {
        eprintln!("warning: {warning}");
    }
    let window = super::tiles::window(a.crop, a.tile, width, height)?;
    let info = super::tiles::image_info(
        &a.scene,
        scene_hash,
        serde_json::to_value(&a)?,
        time,
        width,
        height,
        window.unwrap_or(PixelWindow::full(width, height)),
    )?;
    let accel: Box<dyn Accelerator> = match a.method {
        // The accelerator takes the geometry: the renderer needs only the
        // materials, lights and camera from the scene.
        MethodArg::Hybrid | MethodArg::Clip => Box::new(ExactAccel::from_scene(
            &mut scene,
            ExactOptions {
                method: if a.method == MethodArg::Hybrid {
                    Method::Hybrid
                } else {
                    Method::Clip
                },
                tolerance: a.tolerance,
                self_skip: !a.no_self_skip,
                ..ExactOptions::default()
            },
        )),
        MethodArg::Embree => embree_accel(&scene, a.tess_tolerance)?,
    };
    let setup = t_setup.elapsed();

    let opts = RenderOptions {
        width,
        height,
        spp: a.spp,
        max_depth: a.depth,
        threads: a.threads,
        background,
        window,
        ..RenderOptions::default()
    };
    let progress = Progress::new(info.window.height as u64, true);
    let tick = || progress.row_done();
    let out = render(&scene, accel.as_ref(), &camera, &opts, Some(&tick));
    progress.finish();
    let out = out?;

    if to_stdout {
        let bytes = encode_image(&out.film, format, &image_options, Some(&info))
            .map_err(|e| anyhow::anyhow!("cannot encode the image: {e}"))?;
        let mut stdout = std::io::stdout().lock();
        stdout
            .write_all(&bytes)
            .and_then(|()| stdout.flush())
            .context("writing the image to standard output")?;
    } else {
        write_image_with(&out.film, &a.output, &image_options, Some(&info))?;
    }
    if let Some(path) = &a.stats {
        let mut stats = out.stats.to_json(setup);
        // What the scale benchmark reads: setup split into loading and the
        // accelerator's build, the accelerator's bytes, the process's peak.
        stats["timings"]["load_seconds"] = load_seconds.into();
        stats["timings"]["accel_seconds"] = (setup.as_secs_f64() - load_seconds).into();
        stats["memory"] = serde_json::json!({
            "accel_bytes": accel.memory_bytes(),
            "peak_rss_bytes": peak_rss_bytes(),
            "patches_stored": patches_stored,
            "patches_placed": patches_placed,
        });
        let mut json = serde_json::to_string_pretty(&stats)?;
        json.push('\n');
        write_atomically(path, json.as_bytes())
            .with_context(|| format!("writing the statistics to {}", path.display()))?;
    }
    eprintln!("{}", out.stats.summary(setup));
    if out.stats.nonfinite_samples > 0 {
        eprintln!(
            "warning: {} samples had non-finite radiance (written as black)",
            out.stats.nonfinite_samples
        );
    }
    Ok(())
}

/// The warning for a camera whose declared aspect ratio the image size does
/// not follow (both sizes given): the image keeps the camera's vertical
/// field of view (or extent) and square pixels, so it shows more or less
/// across than the camera declares. Sizes that are the declared ratio,
/// rounded, get none.
fn aspect_warning(aspect: Option<f64>, width: u32, height: u32) -> Option<String> {
    let a = aspect.filter(|a| a.is_finite() && *a > 0.0)?;
    if image_size(Some(width), None, Some(a)) == (width, height)
        || image_size(None, Some(height), Some(a)) == (width, height)
    {
        return None;
    }
    let image = width as f64 / height as f64;
    Some(format!(
        "the camera's aspect ratio is {a} but the image is {width} × {height} ({image:.4}): \
         rendered with the camera's vertical view and square pixels, so the image shows {} \
         across than the camera frames",
        if image < a { "less" } else { "more" }
    ))
}

/// The process's peak resident set (`VmHWM` of `/proc/self/status`), where
/// the system reports it.
fn peak_rss_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// The Embree baseline over a tessellation within `tess_tolerance` of the
/// scene diagonal.
#[cfg(feature = "embree")]
fn embree_accel(
    scene: &patchtrace::scene::Scene,
    tess_tolerance: f64,
) -> Result<Box<dyn Accelerator>> {
    let acc = patchtrace::accel::EmbreeAccel::new(scene, tess_tolerance)?;
    eprintln!(
        "embree: {} triangles, tessellation {:.3} s, build {:.3} s",
        acc.triangle_count(),
        acc.tessellation_seconds(),
        acc.build_seconds()
    );
    Ok(Box::new(acc))
}

/// Without the feature: the message saying how to get it.
#[cfg(not(feature = "embree"))]
fn embree_accel(
    _scene: &patchtrace::scene::Scene,
    _tess_tolerance: f64,
) -> Result<Box<dyn Accelerator>> {
    bail!("{}", patchtrace::accel::EMBREE_MISSING)
}
