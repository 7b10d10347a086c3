//! `patchtrace compare SCENE --report R.json --plot R.svg`: speed against
//! error of the exact hybrid and the Embree baseline (see
//! [`patchtrace::compare`]).

use anyhow::{bail, Context, Result};
use patchtrace::compare::{compare, plot, CompareOptions};
use patchtrace::render::image_size;
use patchtrace::scene::{load_scene, write_atomically, LoadOptions};
use std::path::PathBuf;

/// Arguments of `compare`.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// Scene file (.bpt, .gltf or .glb).
    pub scene: PathBuf,
    /// The JSON report to write.
    #[arg(long)]
    pub report: PathBuf,
    /// The SVG plot (time against hit error) to write.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Image width [default: 512, or from the height and the camera's aspect].
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height [default: from the width and the camera's aspect].
    #[arg(long)]
    pub height: Option<u32>,
    /// Embree tessellation tolerances, relative to the scene diagonal.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1e-2,1e-3,1e-4,1e-5,1e-6"
    )]
    pub tess_tolerances: Vec<f64>,
    /// The hybrid's Newton tolerances.
    #[arg(long, value_delimiter = ',', default_value = "1e-4,1e-6,1e-8,1e-10")]
    pub tolerances: Vec<f64>,
    /// Samples per pixel of the image renders.
    #[arg(long, default_value_t = 1)]
    pub spp: u32,
    /// Path depth of the image renders.
    #[arg(long, default_value_t = 3)]
    pub depth: u32,
    /// Worker threads [default: one per core].
    #[arg(long)]
    pub threads: Option<usize>,
    /// Time every setup and trace this many times and report the median.
    #[arg(long, default_value_t = 3)]
    pub reps: u32,
    /// Let the scene reference files outside its folder or by absolute path.
    #[arg(long)]
    pub allow_external_files: bool,
}

/// Run the comparison, print the table, write the report and the plot.
pub fn run(a: CompareArgs) -> Result<()> {
    for t in a.tess_tolerances.iter().chain(&a.tolerances) {
        if !(t.is_finite() && *t > 0.0) {
            bail!("tolerances must be positive numbers, not {t}");
        }
    }
    if a.spp == 0 || a.depth == 0 {
        bail!("--spp and --depth must be at least 1");
    }
    if a.width == Some(0) || a.height == Some(0) {
        bail!("--width and --height must be at least 1");
    }
    if let (Some(w), Some(h)) = (a.width, a.height) {
        super::checks::image(w as u64, h as u64)?;
    }
    super::checks::threads(a.threads)?;
    super::checks::output(&a.report, "the report (--report)")?;
    if let Some(p) = &a.plot {
        super::checks::output(p, "the plot (--plot)")?;
    }
    let scene = load_scene(
        &a.scene,
        &LoadOptions {
            allow_external_files: a.allow_external_files,
            ..LoadOptions::default()
        },
    )?;
    let (width, height) = image_size(a.width, a.height, scene.camera_or_framing().aspect);
    super::checks::image(width as u64, height as u64)?;
    let opts = CompareOptions {
        width,
        height,
        tess_tolerances: a.tess_tolerances,
        tolerances: a.tolerances,
        spp: a.spp,
        depth: a.depth,
        threads: a.threads,
        reps: a.reps,
        ..CompareOptions::default()
    };
    let name = a.scene.display().to_string();
    let report = compare(&scene, &name, &opts, &mut |s| eprintln!("{s}"))?;
    print!("{}", report.table());
    let mut json = serde_json::to_string_pretty(&report)?;
    json.push('\n');
    write_atomically(&a.report, json.as_bytes())
        .with_context(|| format!("writing the report to {}", a.report.display()))?;
    if let Some(p) = &a.plot {
        let svg = plot::svg(&report)?;
        write_atomically(p, svg.as_bytes())
            .with_context(|| format!("writing the plot to {}", p.display()))?;
    }
    Ok(())
}
