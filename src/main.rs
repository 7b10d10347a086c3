//! The `patchtrace` command line.

mod cli;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// Exact ray tracing of rational Bézier and NURBS surfaces.
#[derive(Parser)]
#[command(name = "patchtrace", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List a scene's surfaces, patches, meshes, camera, lights and materials.
    Info(cli::info::InfoArgs),
    /// Convert foreign data or generate the paper's scenes.
    #[command(subcommand)]
    Convert(cli::convert::ConvertCommand),
    /// Render an image (PNG or EXR) of a scene with a Whitted ray tracer.
    Render(cli::render::RenderArgs),
    /// Merge the tiles of one render (PNG or EXR) into the whole image.
    Merge(cli::merge::MergeArgs),
    /// Intersect rays read from a JSON-lines file with a scene.
    TraceRays(cli::trace_rays::TraceRaysArgs),
    /// The paper's Tables 1 and 2: pure clipping against the hybrid, side by side.
    Bench(cli::bench::BenchArgs),
    /// Scale: load, setup, first image and peak memory from thousands of
    /// patches to millions, the exact tracer and Embree side by side.
    BenchScale(cli::bench_scale::BenchScaleArgs),
    /// Speed against error: the exact hybrid and the Embree baseline against
    /// an exact reference (JSON report and SVG plot).
    Compare(cli::compare::CompareArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info(a) => cli::info::run(a),
        Command::Convert(c) => cli::convert::run(c),
        Command::Render(a) => cli::render::run(a),
        Command::Merge(a) => cli::merge::run(a),
        Command::TraceRays(a) => cli::trace_rays::run(a),
        Command::Bench(a) => cli::bench::run(a),
        Command::Compare(a) => cli::compare::run(a),
        Command::BenchScale(a) => cli::bench_scale::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
