//! `patchtrace convert ...`: foreign data and generated scenes to `.bpt` or
//! glTF.

use anyhow::{bail, Context, Result};
use patchtrace::scene::{read_bpt, scene_data_from_surfaces, write_bpt, write_gltf, Z_UP_TO_Y_UP};
use patchtrace_converters::{generate, newell};
use patchtrace_model::{PatchData, SurfaceData, IDENTITY};
use std::path::{Path, PathBuf};

/// What to convert.
#[derive(clap::Subcommand)]
pub enum ConvertCommand {
    /// Newell's teaset format to .bpt (the bare patches) or glTF (the teapot
    /// scene: floor, camera, lights).
    Newell {
        /// Input file in the Newell teaset format.
        input: PathBuf,
        /// Output `.bpt`, `.gltf` or `.glb`.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// A patch file to glTF: one object with the default material, a camera
    /// framing it and a key light.
    Bpt {
        /// Input patch file.
        input: PathBuf,
        /// Output `.gltf` or `.glb`.
        #[arg(short, long)]
        output: PathBuf,
        /// The patches are z-up (like Newell's teapot): turn them y-up.
        #[arg(long)]
        z_up: bool,
    },
    /// One of the paper's test scenes.
    Generate {
        /// Which scene.
        #[arg(value_enum)]
        scene: Generated,
        /// Output `.gltf` or `.glb`.
        #[arg(short, long)]
        output: PathBuf,
        /// A teapot patch file for `mirrors` and `gallery` (default: Newell's
        /// teapot, built into the binary).
        #[arg(long)]
        teapot: Option<PathBuf>,
    },
}

/// The generated scenes.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum Generated {
    /// Fig. 9: 24 exact tori.
    Rings,
    /// Fig. 10: teapot and rings between two flat mirrors.
    Mirrors,
    /// Fig. 11: teapot, rings, glass sphere and 14 curved NURBS mirrors.
    Gallery,
}

/// Run a conversion.
pub fn run(c: ConvertCommand) -> Result<()> {
    match c {
        ConvertCommand::Newell { input, output } => {
            let text = std::fs::read_to_string(&input)
                .with_context(|| format!("cannot read {}", input.display()))?;
            let patches = newell::parse_newell(&text, &input.display().to_string())?;
            if has_extension(&output, "bpt") {
                let surfaces: Vec<SurfaceData> =
                    patches.into_iter().map(SurfaceData::Bezier).collect();
                write_bpt(&output, &surfaces)?;
            } else {
                write_gltf(&output, &generate::teapot_scene(patches))?;
            }
        }
        ConvertCommand::Bpt {
            input,
            output,
            z_up,
        } => {
            let surfaces = read_bpt(&input)?;
            let name = input
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("object");
            let transform = if z_up { Z_UP_TO_Y_UP } else { IDENTITY };
            let scene = scene_data_from_surfaces(name, surfaces, transform)
                .with_context(|| format!("in {}", input.display()))?;
            write_gltf(&output, &scene)?;
        }
        ConvertCommand::Generate {
            scene,
            output,
            teapot,
        } => {
            let teapot = || match &teapot {
                Some(path) => teapot_patches(path),
                None => Ok(newell::teapot()),
            };
            let data = match scene {
                Generated::Rings => generate::rings_scene(),
                Generated::Mirrors => generate::mirrors_scene(teapot()?),
                Generated::Gallery => generate::gallery_scene(teapot()?),
            };
            write_gltf(&output, &data)?;
        }
    }
    Ok(())
}

/// The teapot as Bézier patches from a patch file.
fn teapot_patches(path: &Path) -> Result<Vec<PatchData>> {
    let surfaces = read_bpt(path).context("reading the teapot (see --teapot)")?;
    surfaces
        .into_iter()
        .enumerate()
        .map(|(k, s)| match s {
            SurfaceData::Bezier(p) => Ok(p),
            SurfaceData::Nurbs(_) => bail!(
                "{}: surface {k} is NURBS; the teapot must be Bézier patches",
                path.display()
            ),
        })
        .collect()
}

fn has_extension(p: &Path, ext: &str) -> bool {
    p.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case(ext))
}
