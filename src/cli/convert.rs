//! `patchtrace convert ...`.

use std::path::PathBuf;

/// What to convert.
#[derive(clap::Subcommand)]
pub enum ConvertCommand {
    /// Newell's teaset format to .bpt or glTF.
    Newell {
        /// Input file in the Newell teaset format.
        input: PathBuf,
        /// Output `.bpt`, `.gltf` or `.glb`.
        #[arg(short, long)]
        output: PathBuf,
    },
}

/// Run a conversion.
pub fn run(_c: ConvertCommand) -> anyhow::Result<()> {
    anyhow::bail!("not yet implemented")
}
