//! `patchtrace convert ...`: foreign data and generated scenes to `.bpt` or
//! glTF.

use anyhow::{bail, Context, Result};
use patchtrace::scene::{
    frame_scene_data, read_bpt, scene_data_from_surfaces, write_animated_gltf, write_bpt,
    write_gltf, Z_UP_TO_Y_UP,
};
use patchtrace_converters::{generate, newell, step};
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
    /// A STEP file (AP203, AP214, AP242) to glTF: every B-rep face as an
    /// exact trimmed NURBS surface, assemblies as nodes, colours as
    /// materials, with a framing camera and a key light. What is not
    /// supported is listed on stderr with its entity number.
    Step {
        /// Input `.step` / `.stp` file.
        input: PathBuf,
        /// Output `.gltf` or `.glb`.
        #[arg(short, long)]
        output: PathBuf,
    },
    /// One of the paper's test scenes, or a field of teapots.
    Generate {
        /// Which scene.
        #[arg(value_enum)]
        scene: Generated,
        /// Output `.gltf` or `.glb` (a distinct `field` also as `.bpt`).
        #[arg(short, long)]
        output: PathBuf,
        /// `field`: the number of teapots (32 patches each).
        #[arg(long, default_value_t = 100)]
        count: usize,
        /// `field`: store the teapot once and place it per copy.
        #[arg(long)]
        instanced: bool,
        /// A teapot patch file for `mirrors`, `gallery` and `orbit` (default: Newell's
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
    /// The teapot scene with its camera orbiting the teapot once in 4 s (a
    /// glTF animation; render it with --time or --frame and --fps).
    Orbit,
    /// Textures: a checker-mapped exact sphere and sheet, a textured floor.
    Textured,
    /// Trimmed faces: a plate with round and curved holes, a cylinder cut
    /// at a slant.
    Trimmed,
    /// `--count` teapots, each turned and scaled, on a cubic lattice (the
    /// scale benchmark's scenes).
    Field,
}

/// Run a conversion.
pub fn run(c: ConvertCommand) -> Result<()> {
    let (ConvertCommand::Newell { output, .. }
    | ConvertCommand::Bpt { output, .. }
    | ConvertCommand::Step { output, .. }
    | ConvertCommand::Generate { output, .. }) = &c;
    super::checks::output(output, "the converted scene")?;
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
        ConvertCommand::Step { input, output } => {
            let bytes = std::fs::read(&input)
                .with_context(|| format!("cannot read {}", input.display()))?;
            let import = step::read_step(&bytes, &input.display().to_string())?;
            for w in &import.warnings {
                eprintln!("warning: {}: {w}", input.display());
            }
            let mut scene = import.scene;
            frame_scene_data(&mut scene).with_context(|| format!("in {}", input.display()))?;
            write_gltf(&output, &scene)?;
        }
        ConvertCommand::Generate {
            scene,
            output,
            count,
            instanced,
            teapot,
        } => {
            if !matches!(scene, Generated::Field) && (instanced || count != 100) {
                bail!("--count and --instanced are for `generate field` only");
            }
            let teapot = || match &teapot {
                Some(path) => teapot_patches(path),
                None => Ok(newell::teapot()),
            };
            let data = match scene {
                Generated::Rings => generate::rings_scene(),
                Generated::Mirrors => generate::mirrors_scene(teapot()?),
                Generated::Gallery => generate::gallery_scene(teapot()?),
                Generated::Orbit => {
                    let (data, animations) = generate::teapot_orbit_scene(teapot()?);
                    write_animated_gltf(&output, &data, &animations)?;
                    return Ok(());
                }
                Generated::Textured => generate::textured_scene(),
                Generated::Trimmed => generate::trimmed_scene(),
                Generated::Field => {
                    if count == 0 {
                        bail!("--count must be at least 1");
                    }
                    let layout = if instanced {
                        generate::FieldLayout::Instanced
                    } else {
                        generate::FieldLayout::Distinct
                    };
                    let data = generate::field_scene(&teapot()?, count, layout);
                    if has_extension(&output, "bpt") {
                        // The distinct field is one object already in world space.
                        if instanced {
                            bail!("a .bpt file has no instancing: write --instanced fields as .gltf or .glb");
                        }
                        write_bpt(&output, &data.objects[0].surfaces)?;
                        return Ok(());
                    }
                    data
                }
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
