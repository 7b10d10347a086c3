//! Errors of reading and writing scene files.
//!
//! A [`LoadError`] always names the file, where in it the problem is (a
//! 1-based line in a patch file, a JSON path in glTF) and what is wrong, in the
//! form `FILE:LINE: WHAT` or `FILE: JSON.PATH: WHAT`, so the message alone is
//! enough to find and fix the input.

use crate::surface::SurfaceError;
use std::fmt;
use std::path::{Path, PathBuf};

/// Where in a file a problem is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Location {
    /// The file as a whole (it cannot be read, or has an unknown extension).
    File,
    /// A 1-based line of a text file.
    Line(usize),
    /// A JSON path in a glTF document, like
    /// `meshes[0].primitives[1].extras.patchtrace.surfaces[3].points[7][3]`.
    JsonPath(String),
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Location::File => Ok(()),
            Location::Line(l) => write!(f, "{l}"),
            Location::JsonPath(p) => f.write_str(p),
        }
    }
}

/// What is wrong with a scene file.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LoadErrorKind {
    /// The file cannot be read.
    #[error("cannot read the file: {0}")]
    Io(String),
    /// The extension is none of `.bpt`, `.gltf`, `.glb`.
    #[error("unknown scene file extension {0:?} (expected .bpt, .gltf or .glb)")]
    UnknownExtension(String),
    /// The file ends before its declared content.
    #[error("unexpected end of file: expected {0}")]
    Truncated(String),
    /// A token or value of the wrong form.
    #[error("expected {expected}, found {found}")]
    Syntax {
        /// What should be there.
        expected: String,
        /// What is there (quoted token or a description).
        found: String,
    },
    /// A number that is NaN or infinite.
    #[error("{0} is not a finite number")]
    NonFinite(String),
    /// A weight that is zero or negative.
    #[error("weight {0} must be > 0")]
    Weight(f64),
    /// A degree outside `1..=15`.
    #[error("degree {0} is outside the supported range 1..=15")]
    Degree(u64),
    /// Content after the last declared surface.
    #[error("unexpected data after the last declared surface ({0} declared)")]
    TrailingData(u64),
    /// The surface's numbers are inconsistent (knots, counts).
    #[error("{0}")]
    Surface(SurfaceError),
    /// The JSON cannot be parsed, or violates the glTF schema.
    #[error("invalid glTF: {0}")]
    Gltf(String),
    /// A value the format allows but whose meaning is wrong or unsupported.
    #[error("{0}")]
    Invalid(String),
    /// A referenced file outside the scene's folder, an absolute path or a URL.
    #[error(
        "refusing to read {uri:?}: {why} (use --allow-external-files, \
         LoadOptions::allow_external_files, to allow it)"
    )]
    UnsafePath {
        /// The URI as written.
        uri: String,
        /// Why it is refused.
        why: String,
    },
    /// An error inside a file referenced from this one (a `.bpt` named by a
    /// glTF `file` surface, or an external buffer).
    #[error("in the referenced file: {0}")]
    Referenced(Box<LoadError>),
}

/// An error reading a scene: which file, where in it, and what is wrong.
///
/// ```
/// use patchtrace::scene::{parse_bpt, Location};
/// let e = parse_bpt("1\n3 3\n0 0 0\n", "t.bpt").unwrap_err();
/// assert_eq!(e.location, Location::Line(4));
/// assert!(e.to_string().starts_with("t.bpt:4: unexpected end of file"));
/// ```
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", self.render())]
pub struct LoadError {
    /// The file, as it was named.
    pub file: PathBuf,
    /// Where in the file.
    pub location: Location,
    /// What is wrong.
    pub kind: LoadErrorKind,
}

impl LoadError {
    /// An error at `location` in `file`.
    pub fn new(file: impl AsRef<Path>, location: Location, kind: LoadErrorKind) -> Self {
        LoadError {
            file: file.as_ref().to_path_buf(),
            location,
            kind,
        }
    }

    /// An error at 1-based `line` of `file`.
    pub fn at_line(file: impl AsRef<Path>, line: usize, kind: LoadErrorKind) -> Self {
        Self::new(file, Location::Line(line), kind)
    }

    /// An error at JSON path `path` of `file`.
    pub fn at_path(file: impl AsRef<Path>, path: impl Into<String>, kind: LoadErrorKind) -> Self {
        Self::new(file, Location::JsonPath(path.into()), kind)
    }

    /// The innermost error, following [`LoadErrorKind::Referenced`].
    pub fn innermost(&self) -> &LoadError {
        match &self.kind {
            LoadErrorKind::Referenced(e) => e.innermost(),
            _ => self,
        }
    }

    fn render(&self) -> String {
        let file = self.file.display();
        match &self.location {
            Location::File => format!("{file}: {}", self.kind),
            Location::Line(l) => format!("{file}:{l}: {}", self.kind),
            Location::JsonPath(p) => format!("{file}: {p}: {}", self.kind),
        }
    }
}

/// An error writing a scene file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    /// The data to write is not a valid surface (bad degree, counts, knots,
    /// non-finite numbers, weights ≤ 0); `what` says which one, like
    /// `objects[1].surfaces[0]`.
    // The cause is part of the message, not a `source()` too: a report of
    // the error chain would print it twice.
    #[error("{what}: {error}")]
    Surface {
        /// Which surface.
        what: String,
        /// What is wrong with it.
        error: SurfaceError,
    },
    /// Other invalid data (an index out of range, a non-finite number).
    #[error("{0}")]
    Invalid(String),
    /// The output extension is not one this writer produces.
    #[error("{path}: unknown output extension (expected {expected})")]
    UnknownExtension {
        /// The output path.
        path: PathBuf,
        /// The extensions accepted.
        expected: &'static str,
    },
    /// Writing or renaming the file failed.
    #[error("{path}: {error}")]
    Io {
        /// The file being written.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
}
