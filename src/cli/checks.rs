//! The limits every command applies to its options, one rule each, checked
//! before any work starts.

use anyhow::{bail, Result};

/// Most worker threads asked for, per core: more only costs memory (each
/// thread has its stack) and, far beyond, exhausts the system.
const THREADS_PER_CORE: usize = 16;

/// Most pixels of an image: 8192 × 8192. The film holds about 40 bytes a
/// pixel (radiance, depth, normal, surface id), so this is under 3 GB.
pub const MAX_PIXELS: u64 = 8192 * 8192;

/// `--threads`: at least 1, and at most 16 per core of this machine.
///
/// # Errors
/// Outside that range.
pub fn threads(t: Option<usize>) -> Result<()> {
    let Some(t) = t else {
        return Ok(());
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if t == 0 {
        bail!("--threads must be at least 1");
    }
    if t > THREADS_PER_CORE * cores {
        bail!(
            "--threads {t} is more than {} ({THREADS_PER_CORE} per core of the {cores} here)",
            THREADS_PER_CORE * cores
        );
    }
    Ok(())
}

/// `--tolerance`, the convergence tolerance Cv on |Δu| + |Δv| of the unit
/// parameter square: a number in (0, 1).
///
/// # Errors
/// Outside (0, 1) or not a number.
pub fn tolerance(t: f64) -> Result<()> {
    if !(t > 0.0 && t < 1.0) {
        bail!("--tolerance must be in (0, 1) (Cv on |Δu| + |Δv|), not {t}");
    }
    Ok(())
}

/// An image of `width × height`: each at least 1, together at most
/// [`MAX_PIXELS`].
///
/// # Errors
/// Outside those limits.
pub fn image(width: u64, height: u64) -> Result<()> {
    if width == 0 || height == 0 {
        bail!("--width and --height must be at least 1");
    }
    let pixels = width.saturating_mul(height);
    if pixels > MAX_PIXELS {
        bail!("an image of {width} × {height} ({pixels} pixels) is larger than the {MAX_PIXELS} pixels (8192 × 8192) allowed");
    }
    Ok(())
}

/// Whether `path` is `-`: standard input or output, where a command
/// supports it.
pub fn is_stdio(path: &std::path::Path) -> bool {
    path.as_os_str() == "-"
}

/// An output file the command will write at the end (`what` names the
/// option): its folder must exist already, so a long run does not fail
/// only when it is done. `-` is refused: commands that can write to
/// standard output check for it before calling this.
///
/// # Errors
/// When the path is `-`, or the folder is missing or is not a folder.
pub fn output(path: &std::path::Path, what: &str) -> Result<()> {
    if is_stdio(path) {
        bail!("-: cannot write {what} to standard output; name a file");
    }
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => std::path::Path::new("."),
    };
    if !folder.is_dir() {
        bail!(
            "{}: cannot write {what} there: the folder {} does not exist",
            path.display(),
            folder.display()
        );
    }
    if path.is_dir() {
        bail!("{}: cannot write {what}: it is a folder", path.display());
    }
    Ok(())
}
