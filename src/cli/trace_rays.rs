//! `patchtrace trace-rays SCENE --rays RAYS.jsonl -o HITS.jsonl`.

use std::path::PathBuf;

/// Arguments of `trace-rays`.
#[derive(clap::Args)]
pub struct TraceRaysArgs {
    /// Scene file.
    pub scene: PathBuf,
}

/// Trace the rays.
pub fn run(_a: TraceRaysArgs) -> anyhow::Result<()> {
    anyhow::bail!("not yet implemented")
}
