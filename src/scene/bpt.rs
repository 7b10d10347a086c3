//! The patch file format `.bpt`: reader and writer.
//!
//! Text; numbers are separated by whitespace and/or commas; `#` starts a
//! comment that runs to the end of the line; blank lines are ignored. The
//! first number is the surface count `N`, followed by `N` records, each
//!
//! * a Bézier patch: a line `n m` (degrees in u and v), then `(n+1)(m+1)`
//!   control-point lines `x y z` or `x y z w` in `m+1` rows (`v = 0..m`) of
//!   `n+1` points (`u = 0..n`); or
//! * a NURBS surface: a line `nurbs p q nu nv`, a line of `nu+p+1` u knots, a
//!   line of `nv+q+1` v knots, then `nu·nv` control-point lines (v outer,
//!   u inner).
//!
//! Points are Euclidean (not premultiplied by the weight); the weight `w`
//! defaults to 1 and must be > 0. The classic 32-patch teapot `.bpt` (`3 3`
//! then 16 `x y z` lines per patch) is a valid patch file. See
//! `docs/formats.md` for a worked example.
//!
//! The parser never reserves memory from a declared count: a file declaring
//! 10¹⁵ surfaces, or a NURBS net of 10⁸ × 10⁸ points, fails with a
//! "truncated" error at the end of the text it actually has.
//!
//! Reading is fast (over 100 MB/s): the text is taken a block of whole
//! lines at a time (a file is read a megabyte at a time, so that its text is
//! never all in memory beside the surfaces); each block's lines are split
//! into tokens in one pass over its bytes and their numbers parsed (by
//! `str::parse`, correctly rounded), the costly part, which needs nothing
//! from the lines before and so is done on all threads at once, a piece of
//! the block each; then the grammar walks the prepared lines in file
//! order, so the error reported is the first in the file, as a reader going
//! line by line finds it.
mod parser;
#[cfg(test)]
mod reference;
mod source;
#[cfg(test)]
mod tests;
mod tokens;
mod write;

use super::error::{LoadError, LoadErrorKind};
use patchtrace_model::SurfaceData;
use source::{ReadLines, Sizes, TextLines};
use std::path::Path;
pub use write::{bpt_to_string, write_bpt};

/// Bytes read from a patch file at a time by [`read_bpt`].
const READ_CHUNK: usize = 1 << 20;

/// Parse the text of a patch file; `file` only names it in errors.
///
/// ```
/// use patchtrace::scene::parse_bpt;
/// use patchtrace_model::SurfaceData;
/// let text = "1  # one bilinear patch\n1 1\n0 0 0\n1 0 0\n0 1 0\n1 1 0 2\n";
/// let s = parse_bpt(text, "square.bpt").unwrap();
/// let SurfaceData::Bezier(p) = &s[0] else { panic!() };
/// assert_eq!(p.points[3], [1.0, 1.0, 0.0, 2.0]);
/// ```
///
/// # Errors
/// A [`LoadError`] naming `file`, the 1-based line and what is wrong: a
/// truncated file, a malformed or non-numeric token, a non-finite number, a
/// weight ≤ 0, a degree outside `1..=15`, too few control points for a NURBS
/// degree, knot vectors of the wrong length or decreasing (every rule of
/// [`SurfaceData::validate`]: each surface is validated as it is read), a
/// point that overflows when premultiplied by its weight, and data after the
/// last declared surface.
pub fn parse_bpt(text: &str, file: impl AsRef<Path>) -> Result<Vec<SurfaceData>, LoadError> {
    parse_text(text, file.as_ref(), Sizes::DEFAULT)
}

/// [`parse_bpt`], preparing blocks of `sizes`.
fn parse_text(text: &str, file: &Path, sizes: Sizes) -> Result<Vec<SurfaceData>, LoadError> {
    parser::parse(TextLines::new(text, sizes), file)
}

/// Read and parse a patch file.
///
/// The file is read a megabyte at a time and parsed as it comes, so the
/// whole text is never in memory beside the surfaces.
///
/// # Errors
/// As [`parse_bpt`], and [`LoadErrorKind::Io`] when the file cannot be read
/// or is not UTF-8 (that error, at the line of the first invalid byte, takes
/// precedence over any other in the file).
pub fn read_bpt(path: &Path) -> Result<Vec<SurfaceData>, LoadError> {
    read_file(path, READ_CHUNK, Sizes::DEFAULT)
}

/// [`read_bpt`], reading `chunk` bytes at a time and preparing blocks of
/// `sizes`.
fn read_file(path: &Path, chunk: usize, sizes: Sizes) -> Result<Vec<SurfaceData>, LoadError> {
    let f = std::fs::File::open(path).map_err(|e| {
        LoadError::new(
            path,
            super::Location::File,
            LoadErrorKind::Io(e.to_string()),
        )
    })?;
    parser::parse(ReadLines::new(f, path, chunk, sizes), path)
}
