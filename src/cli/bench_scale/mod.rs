//! `patchtrace bench-scale`: from thousands of patches to a million, the
//! whole life of a first image (load, setup, render) and the memory it
//! takes, for the exact tracer and the Embree baseline side by side.
//!
//! Each measurement is a fresh `patchtrace render` process, so that load
//! and setup are what a user waits for and the peak resident set is that
//! one configuration's; the configurations of a scene run one after the
//! other in the same invocation. The scenes are fields of turned and scaled
//! teapots (`convert generate field`), generated into `--dir` when missing.

use anyhow::{bail, Context, Result};
use patchtrace::render::write_atomically;
use patchtrace::scene::write_gltf;
use patchtrace_converters::{generate, newell};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

mod plot;

/// Arguments of `bench-scale`.
#[derive(clap::Args)]
pub struct BenchScaleArgs {
    /// Where the generated scenes are kept (made when missing).
    #[arg(long, default_value = "target/scale")]
    pub dir: PathBuf,
    /// Distinct patch counts (teapots of 32 patches, rounded up).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "3200,32000,320000,1000000"
    )]
    pub sizes: Vec<usize>,
    /// Teapots placed by instancing (0: none).
    #[arg(long, default_value_t = 1_000_000)]
    pub instances: usize,
    /// Image width and height.
    #[arg(long, default_value_t = 1024)]
    pub resolution: u32,
    /// Embree's tessellation tolerances (empty without the `embree` feature).
    #[arg(long, value_delimiter = ',', default_value = "1e-3,1e-4")]
    pub tess_tolerances: Vec<f64>,
    /// Render threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Skip a run whose peak memory, extrapolated from the same
    /// configuration on the previous (smaller) scene, would exceed this
    /// fraction of the memory available now.
    #[arg(long, default_value_t = 0.7)]
    pub memory_fraction: f64,
    /// JSON report.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// SVG plot of time to first image and peak memory against patches.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// One configuration: the exact hybrid, or Embree at a tolerance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Backend {
    Exact,
    Embree(f64),
}

impl Backend {
    pub(super) fn label(&self) -> String {
        match self {
            Backend::Exact => "exact hybrid".into(),
            Backend::Embree(t) => format!("Embree {t:.0e}"),
        }
    }
}

/// One scene of the series.
pub(super) struct SceneSpec {
    pub name: String,
    pub teapots: usize,
    pub instanced: bool,
}

impl SceneSpec {
    pub(super) fn placed_patches(&self) -> usize {
        32 * self.teapots
    }
}

/// One measured (or skipped) run.
pub(super) struct Run {
    pub scene: usize,
    pub backend: Backend,
    /// Why it did not run.
    pub skipped: Option<String>,
    pub wall_seconds: f64,
    pub load_seconds: f64,
    pub accel_seconds: f64,
    pub render_seconds: f64,
    pub peak_rss_bytes: Option<u64>,
    pub accel_bytes: u64,
    pub patches_stored: u64,
    /// As the renderer counted them (the scene's own plus every placement's).
    pub patches_placed: u64,
}

/// Generate what is missing, run every configuration on every scene, print
/// the table, write the report and the plot.
pub fn run(a: BenchScaleArgs) -> Result<()> {
    super::checks::image(a.resolution as u64, a.resolution as u64)?;
    super::checks::threads(a.threads)?;
    if !(a.memory_fraction > 0.0) {
        bail!("--memory-fraction must be positive");
    }
    let mut backends = vec![Backend::Exact];
    if patchtrace::accel::embree_available() {
        backends.extend(a.tess_tolerances.iter().map(|&t| Backend::Embree(t)));
    } else {
        eprintln!("note: built without the `embree` feature: the exact tracer only");
    }
    let mut scenes: Vec<SceneSpec> = a
        .sizes
        .iter()
        .filter(|&&n| n > 0)
        .map(|&n| SceneSpec {
            name: format!("field-{n}"),
            teapots: n.div_ceil(32),
            instanced: false,
        })
        .collect();
    if a.instances > 0 {
        scenes.push(SceneSpec {
            name: format!("field-{}-instanced", a.instances),
            teapots: a.instances,
            instanced: true,
        });
    }
    std::fs::create_dir_all(&a.dir).with_context(|| format!("creating {}", a.dir.display()))?;
    // The outputs may be in that folder: checked once it exists.
    for (p, what) in [
        (&a.json, "the report (--json)"),
        (&a.plot, "the plot (--plot)"),
    ] {
        if let Some(p) = p {
            super::checks::output(p, what)?;
        }
    }
    let exe = std::env::current_exe().context("finding the patchtrace executable")?;

    let mut runs: Vec<Run> = Vec::new();
    for (k, spec) in scenes.iter().enumerate() {
        let path = ensure_scene(&a.dir, spec)?;
        for &backend in &backends {
            // Extrapolate the last scene of the same kind and backend.
            let previous = runs.iter().rev().find(|r| {
                r.backend == backend
                    && r.skipped.is_none()
                    && scenes[r.scene].instanced == spec.instanced
            });
            if let Some(skip) =
                previous.and_then(|p| too_big(p, &scenes[p.scene], spec, a.memory_fraction))
            {
                eprintln!("{} {}: skipped, {skip}", spec.name, backend.label());
                runs.push(Run::skipped(k, backend, skip));
                continue;
            }
            let r = measure(&exe, &path, &a, k, backend)?;
            if r.patches_placed != spec.placed_patches() as u64 {
                bail!(
                    "{} holds {} patches, not the {} asked for (remove it to regenerate)",
                    path.display(),
                    r.patches_placed,
                    spec.placed_patches()
                );
            }
            eprintln!(
                "{} {}: first image {:.2} s (load {:.2} s, setup {:.2} s, render {:.2} s), peak {}",
                spec.name,
                backend.label(),
                r.wall_seconds,
                r.load_seconds,
                r.accel_seconds,
                r.render_seconds,
                r.peak_rss_bytes
                    .map_or("?".into(), |b| format!("{:.0} MiB", mib(b)))
            );
            runs.push(r);
        }
    }

    print!("{}", table(&scenes, &runs, &a));
    let report = report_json(&scenes, &runs, &a);
    if let Some(p) = &a.json {
        let mut s = serde_json::to_string_pretty(&report)?;
        s.push('\n');
        write_atomically(p, s.as_bytes()).with_context(|| format!("writing {}", p.display()))?;
    }
    if let Some(p) = &a.plot {
        let svg = plot::svg(&scenes, &runs, a.resolution)?;
        write_atomically(p, svg.as_bytes()).with_context(|| format!("writing {}", p.display()))?;
    }
    Ok(())
}

impl Run {
    fn skipped(scene: usize, backend: Backend, why: String) -> Self {
        Run {
            scene,
            backend,
            skipped: Some(why),
            wall_seconds: 0.0,
            load_seconds: 0.0,
            accel_seconds: 0.0,
            render_seconds: 0.0,
            peak_rss_bytes: None,
            accel_bytes: 0,
            patches_stored: 0,
            patches_placed: 0,
        }
    }
}

/// The scene's file in `dir`, generated first if it is not there.
fn ensure_scene(dir: &Path, spec: &SceneSpec) -> Result<PathBuf> {
    let path = dir.join(format!("{}.glb", spec.name));
    if path.exists() {
        return Ok(path);
    }
    let t0 = Instant::now();
    let layout = if spec.instanced {
        generate::FieldLayout::Instanced
    } else {
        generate::FieldLayout::Distinct
    };
    let data = generate::field_scene(&newell::teapot(), spec.teapots, layout);
    write_gltf(&path, &data).with_context(|| format!("writing {}", path.display()))?;
    eprintln!(
        "generated {} ({} teapots) in {:.1} s",
        path.display(),
        spec.teapots,
        t0.elapsed().as_secs_f64()
    );
    Ok(path)
}

/// Why a run would not fit, judged from `previous` (the same backend on a
/// smaller scene of the same kind) scaled by the patches placed.
fn too_big(
    previous: &Run,
    prev_spec: &SceneSpec,
    spec: &SceneSpec,
    fraction: f64,
) -> Option<String> {
    let peak = previous.peak_rss_bytes? as f64;
    let estimate = peak * spec.placed_patches() as f64 / prev_spec.placed_patches().max(1) as f64;
    let available = available_memory()? as f64;
    (estimate > fraction * available).then(|| {
        format!(
            "an estimated {:.1} GiB (from {:.0} MiB at {} patches) is over {:.0}% of the {:.1} GiB available",
            estimate / 1073741824.0,
            mib(previous.peak_rss_bytes.unwrap_or(0)),
            prev_spec.placed_patches(),
            100.0 * fraction,
            available / 1073741824.0
        )
    })
}

/// `MemAvailable` of `/proc/meminfo`, where the system reports it.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// One `patchtrace render` of `scene` at 1 spp, depth 1 (camera rays and
/// their shadow rays), timed from outside and read back from its stats.
fn measure(
    exe: &Path,
    scene: &Path,
    a: &BenchScaleArgs,
    k: usize,
    backend: Backend,
) -> Result<Run> {
    let out_dir = a.dir.join("runs");
    std::fs::create_dir_all(&out_dir)?;
    let tag = match backend {
        Backend::Exact => "exact".to_string(),
        Backend::Embree(t) => format!("embree-{t:e}"),
    };
    let stem = scene
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("scene");
    let image = out_dir.join(format!("{stem}-{tag}.png"));
    let stats = out_dir.join(format!("{stem}-{tag}.json"));
    let res = a.resolution.to_string();
    let mut cmd = Command::new(exe);
    cmd.arg("render")
        .arg(scene)
        .arg("-o")
        .arg(&image)
        .args([
            "--width", &res, "--height", &res, "--spp", "1", "--depth", "1",
        ])
        .arg("--stats")
        .arg(&stats);
    if let Some(t) = a.threads {
        cmd.args(["--threads", &t.to_string()]);
    }
    if let Backend::Embree(t) = backend {
        cmd.args(["--method", "embree", "--tess-tolerance", &t.to_string()]);
    }
    let t0 = Instant::now();
    let output = cmd
        .output()
        .with_context(|| format!("running {}", exe.display()))?;
    let wall_seconds = t0.elapsed().as_secs_f64();
    if !output.status.success() {
        bail!(
            "{} with {} failed ({}): {}",
            scene.display(),
            backend.label(),
            output.status,
            String::from_utf8_lossy(&output.stderr).trim()
        );
    }
    let text =
        std::fs::read_to_string(&stats).with_context(|| format!("reading {}", stats.display()))?;
    let v: Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", stats.display()))?;
    let f = |p: &str| v.pointer(p).and_then(Value::as_f64).unwrap_or(f64::NAN);
    let u = |p: &str| v.pointer(p).and_then(Value::as_u64);
    Ok(Run {
        scene: k,
        backend,
        skipped: None,
        wall_seconds,
        load_seconds: f("/timings/load_seconds"),
        accel_seconds: f("/timings/accel_seconds"),
        render_seconds: f("/timings/render_seconds"),
        peak_rss_bytes: u("/memory/peak_rss_bytes"),
        accel_bytes: u("/memory/accel_bytes").unwrap_or(0),
        patches_stored: u("/memory/patches_stored").unwrap_or(0),
        patches_placed: u("/memory/patches_placed").unwrap_or(0),
    })
}

fn mib(b: u64) -> f64 {
    b as f64 / 1048576.0
}

/// The table: one row per scene and backend, and the ratio of each
/// backend's time to first image to the exact tracer's on the same scene.
fn table(scenes: &[SceneSpec], runs: &[Run], a: &BenchScaleArgs) -> String {
    let mut o = format!(
        "first image {r}x{r}, 1 spp, depth 1 with shadows; every run a fresh process\n\
         | scene | patches placed | backend | load s | setup s | render s | first image s | vs exact | peak RSS MiB | accel bytes/placed patch |\n\
         |---|---|---|---|---|---|---|---|---|---|\n",
        r = a.resolution
    );
    for r in runs {
        let s = &scenes[r.scene];
        if let Some(why) = &r.skipped {
            o += &format!(
                "| {} | {} | {} | skipped: {why} | | | | | | |\n",
                s.name,
                s.placed_patches(),
                r.backend.label()
            );
            continue;
        }
        let exact = runs
            .iter()
            .find(|x| x.scene == r.scene && x.backend == Backend::Exact && x.skipped.is_none());
        let ratio = exact.map_or("-".into(), |x| {
            format!("{:.2}×", r.wall_seconds / x.wall_seconds)
        });
        let per_patch = if r.backend == Backend::Exact {
            format!(
                "{:.0}",
                r.accel_bytes as f64 / r.patches_placed.max(1) as f64
            )
        } else {
            "-".into()
        };
        o += &format!(
            "| {} | {} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {ratio} | {} | {per_patch} |\n",
            s.name,
            r.patches_placed,
            r.backend.label(),
            r.load_seconds,
            r.accel_seconds,
            r.render_seconds,
            r.wall_seconds,
            r.peak_rss_bytes
                .map_or("?".into(), |b| format!("{:.0}", mib(b))),
        );
    }
    o
}

fn report_json(scenes: &[SceneSpec], runs: &[Run], a: &BenchScaleArgs) -> Value {
    json!({
        "resolution": a.resolution,
        "threads": a.threads,
        "runs": runs.iter().map(|r| {
            let s = &scenes[r.scene];
            json!({
                "scene": s.name,
                "teapots": s.teapots,
                "instanced": s.instanced,
                "patches_placed": r.patches_placed,
                "patches_stored": r.patches_stored,
                "backend": r.backend.label(),
                "tess_tolerance": match r.backend { Backend::Embree(t) => Some(t), Backend::Exact => None },
                "skipped": r.skipped,
                "first_image_seconds": r.wall_seconds,
                "load_seconds": r.load_seconds,
                "setup_seconds": r.accel_seconds,
                "render_seconds": r.render_seconds,
                "peak_rss_bytes": r.peak_rss_bytes,
                "accel_bytes": r.accel_bytes,
            })
        }).collect::<Vec<_>>(),
    })
}
