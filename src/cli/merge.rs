//! `patchtrace merge TILES... -o OUT`: the tiles of one render (from
//! `render --tile` or `--crop`) put together into the whole image.

use anyhow::Result;
use patchtrace::render::{merge_tiles, write_merged, ImageFormat};
use std::path::PathBuf;

/// Arguments of `merge`.
#[derive(clap::Args)]
pub struct MergeArgs {
    /// The tiles: PNG or EXR files written by `patchtrace render` for one
    /// scene, options and image size, together covering the image once.
    #[arg(required = true)]
    pub tiles: Vec<PathBuf>,
    /// The whole image: .png (from PNG or EXR tiles) or .exr (from EXR tiles).
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Merge the tiles and write the image.
pub fn run(a: MergeArgs) -> Result<()> {
    // Fail on a bad output before reading any tile.
    ImageFormat::from_path(&a.output)?;
    super::checks::output(&a.output, "the merged image")?;
    let merged = merge_tiles(&a.tiles, super::checks::MAX_PIXELS)?;
    write_merged(&merged, &a.output)?;
    eprintln!(
        "merged {} tile(s) into {} ({} × {})",
        a.tiles.len(),
        a.output.display(),
        merged.info.width,
        merged.info.height
    );
    Ok(())
}
