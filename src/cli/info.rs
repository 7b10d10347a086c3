//! `patchtrace info SCENE`.

use std::path::PathBuf;

/// Arguments of `info`.
#[derive(clap::Args)]
pub struct InfoArgs {
    /// Scene file (.bpt, .gltf or .glb).
    pub scene: PathBuf,
}

/// Print the scene summary.
pub fn run(_a: InfoArgs) -> anyhow::Result<()> {
    anyhow::bail!("not yet implemented")
}
