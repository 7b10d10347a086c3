//! Parser for Newell's teaset format (teapot, teacup, teaspoon).
//!
//! The format (Juhana Kouhia's 1991 package) is plain ASCII:
//!
//! 1. `N`, the number of patches;
//! 2. `N` lines of 16 **1-based** vertex indices: a 4×4 control net, 4 rows of 4;
//! 3. `M`, the number of vertices;
//! 4. `M` lines `x,y,z`.
//!
//! Fields are separated by commas and/or whitespace; blank lines are ignored.
//! The 16 indices of a patch line are taken in file order as control points
//! `j * 4 + i`: `i` (the column within a row of 4) runs along u and `j` (the
//! row) along v. With this convention ∂P/∂u × ∂P/∂v points outward on all 32
//! teapot patches.
//!
//! The parser reads line by line and never reserves memory from a declared
//! count, so a file that claims 10¹² patches but holds three lines fails with
//! a "truncated" error instead of exhausting memory.

use patchtrace_model::PatchData;

/// Longest token quoted verbatim in an error message (longer ones are cut).
const MAX_QUOTED: usize = 40;

/// What is wrong with a teaset file (the reason part of a [`NewellError`]).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum NewellErrorKind {
    /// The file ends before the declared content.
    #[error("unexpected end of file: expected {expected}")]
    Truncated {
        /// What was still expected, e.g. "patch line 3 of 32".
        expected: String,
    },
    /// An empty field between commas (or a line starting with a comma).
    #[error("empty field (two separators with nothing between them)")]
    EmptyField,
    /// A count or index that is not a non-negative integer.
    #[error("expected a non-negative integer, found `{token}`")]
    InvalidInteger {
        /// The offending token (possibly shortened).
        token: String,
    },
    /// A coordinate that is not a number.
    #[error("expected a number, found `{token}`")]
    InvalidNumber {
        /// The offending token (possibly shortened).
        token: String,
    },
    /// A coordinate that parses but is infinite or NaN.
    #[error("coordinate `{token}` is not finite")]
    NonFinite {
        /// The offending token (possibly shortened).
        token: String,
    },
    /// A line with the wrong number of fields.
    #[error("expected {expected} {what}, found {found} field(s)")]
    FieldCount {
        /// What the line should hold, e.g. "vertex indices".
        what: &'static str,
        /// How many fields the line should have.
        expected: usize,
        /// How many it has.
        found: usize,
    },
    /// A vertex index of 0 (indices are 1-based).
    #[error("vertex index 0 (indices are 1-based)")]
    IndexZero,
    /// A vertex index larger than the number of vertices.
    #[error("vertex index {index} is out of range (the file has {count} vertices)")]
    IndexOutOfRange {
        /// The 1-based index found.
        index: u64,
        /// The number of vertices declared (and read).
        count: usize,
    },
    /// Non-blank content after the last declared vertex.
    #[error(
        "unexpected content after the last vertex (the declared counts disagree with the content)"
    )]
    TrailingData,
}

/// An error reading a teaset file: which file, which line and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{file}:{line}: {kind}")]
pub struct NewellError {
    /// The file name given to the parser.
    pub file: String,
    /// 1-based line number (one past the last line for a truncated file).
    pub line: usize,
    /// What is wrong.
    pub kind: NewellErrorKind,
}

/// A teaset file as read: vertex-indexed control nets.
///
/// Invariant (established by [`parse_newell_net`]): every index is a valid
/// 0-based index into the vertices.
#[derive(Clone, Debug, PartialEq)]
pub struct NewellNet {
    patches: Vec<[usize; 16]>,
    vertices: Vec<[f64; 3]>,
}

impl NewellNet {
    /// The control nets as 0-based vertex indices, in file order.
    pub fn patches(&self) -> &[[usize; 16]] {
        &self.patches
    }

    /// The vertices, in file order.
    pub fn vertices(&self) -> &[[f64; 3]] {
        &self.vertices
    }

    /// 0-based indices of the vertices no patch refers to, ascending.
    pub fn unused_vertices(&self) -> Vec<usize> {
        let mut used = vec![false; self.vertices.len()];
        for &k in self.patches.iter().flatten() {
            if let Some(u) = used.get_mut(k) {
                *u = true;
            }
        }
        (0..used.len()).filter(|&k| !used[k]).collect()
    }

    /// The bicubic Bézier patches (degree (3, 3), weights 1), in file order.
    pub fn to_patches(&self) -> Vec<PatchData> {
        self.patches
            .iter()
            .map(|net| PatchData {
                degree: (3, 3),
                points: net
                    .iter()
                    .map(|&k| {
                        // Indices were validated when parsing; the fallback is unreachable.
                        let [x, y, z] = self.vertices.get(k).copied().unwrap_or([0.0; 3]);
                        [x, y, z, 1.0]
                    })
                    .collect(),
                trim: Vec::new(),
            })
            .collect()
    }
}

/// Parses a teaset file into bicubic Bézier patches (degree (3, 3), w = 1).
///
/// Control point `j * 4 + i` is the `i`-th index of row `j`, i.e. the file's
/// own order of the 16 indices (u along a row, v across rows).
/// `file_name` is only used in error messages.
///
/// # Errors
///
/// A [`NewellError`] naming the file, the 1-based line and the problem when the
/// text is not a well-formed teaset file: truncated content, a non-numeric
/// token, an empty field, a patch line without exactly 16 indices, a vertex
/// line without exactly 3 coordinates, an index of 0 or above the vertex
/// count, a non-finite coordinate, or non-blank lines after the last vertex.
pub fn parse_newell(text: &str, file_name: &str) -> Result<Vec<PatchData>, NewellError> {
    Ok(parse_newell_net(text, file_name)?.to_patches())
}

/// Newell's teapot in the teaset format, as shipped in `data/newell/teapot`
/// (see `data/newell/README.md` for its provenance), compiled in so that
/// scenes holding the teapot need no file at run time.
pub const TEAPOT_TEXT: &str = include_str!("../../../data/newell/teapot");

/// Newell's teapot as 32 bicubic Bézier patches (z up), parsed from
/// [`TEAPOT_TEXT`].
///
/// # Panics
/// Never: the shipped file is well formed (a unit test parses it).
///
/// ```
/// let teapot = patchtrace_converters::newell::teapot();
/// assert_eq!(teapot.len(), 32);
/// assert_eq!(teapot[0].degree, (3, 3));
/// ```
pub fn teapot() -> Vec<PatchData> {
    parse_newell(TEAPOT_TEXT, "data/newell/teapot").expect("the shipped teapot parses")
}

/// Parses a teaset file, keeping the vertex-indexed form (for checks such as
/// unused or shared vertices).
///
/// # Errors
///
/// As for [`parse_newell`].
pub fn parse_newell_net(text: &str, file_name: &str) -> Result<NewellNet, NewellError> {
    let mut reader = Reader {
        lines: text.lines().enumerate(),
        file: file_name,
        last_line: 0,
    };

    let declared_patches = reader.count("patch count")?;
    // Grows by push only: the declared count is not trusted for allocation.
    let mut raw_patches: Vec<(usize, [u64; 16])> = Vec::new();
    for k in 0..declared_patches {
        let (line, fields) =
            reader.next_fields(|| format!("patch line {} of {declared_patches}", k + 1))?;
        if fields.len() != 16 {
            return Err(reader.error_at(
                line,
                NewellErrorKind::FieldCount {
                    what: "vertex indices",
                    expected: 16,
                    found: fields.len(),
                },
            ));
        }
        let mut net = [0u64; 16];
        for (slot, token) in net.iter_mut().zip(&fields) {
            let index = parse_integer(token).map_err(|kind| reader.error_at(line, kind))?;
            if index == 0 {
                return Err(reader.error_at(line, NewellErrorKind::IndexZero));
            }
            *slot = index;
        }
        raw_patches.push((line, net));
    }

    let declared_vertices = reader.count("vertex count")?;
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    for k in 0..declared_vertices {
        let (line, fields) =
            reader.next_fields(|| format!("vertex line {} of {declared_vertices}", k + 1))?;
        if fields.len() != 3 {
            return Err(reader.error_at(
                line,
                NewellErrorKind::FieldCount {
                    what: "coordinates",
                    expected: 3,
                    found: fields.len(),
                },
            ));
        }
        let mut xyz = [0.0; 3];
        for (slot, token) in xyz.iter_mut().zip(&fields) {
            *slot = parse_coordinate(token).map_err(|kind| reader.error_at(line, kind))?;
        }
        vertices.push(xyz);
    }

    // Anything non-blank left over means the counts disagree with the content.
    if let Some((line, _)) = reader.next_nonblank() {
        return Err(reader.error_at(line, NewellErrorKind::TrailingData));
    }

    let count = vertices.len();
    let mut patches = Vec::with_capacity(raw_patches.len());
    for (line, raw) in raw_patches {
        let mut net = [0usize; 16];
        for (slot, &index) in net.iter_mut().zip(&raw) {
            // 1 <= index here; usize::try_from only fails beyond any real count.
            *slot = match usize::try_from(index) {
                Ok(i) if i <= count => i - 1,
                _ => {
                    return Err(
                        reader.error_at(line, NewellErrorKind::IndexOutOfRange { index, count })
                    )
                }
            };
        }
        patches.push(net);
    }
    Ok(NewellNet { patches, vertices })
}

/// Line-by-line reader over the non-blank lines of a file.
struct Reader<'a, I: Iterator<Item = (usize, &'a str)>> {
    lines: I,
    file: &'a str,
    /// 1-based number of the last line read (0 before the first).
    last_line: usize,
}

impl<'a, I: Iterator<Item = (usize, &'a str)>> Reader<'a, I> {
    fn error_at(&self, line: usize, kind: NewellErrorKind) -> NewellError {
        NewellError {
            file: self.file.to_string(),
            line,
            kind,
        }
    }

    /// The next non-blank line and its 1-based number, or `None` at the end.
    fn next_nonblank(&mut self) -> Option<(usize, &'a str)> {
        for (k, text) in self.lines.by_ref() {
            self.last_line = k + 1;
            if !text.trim().is_empty() {
                return Some((k + 1, text));
            }
        }
        None
    }

    /// The fields of the next non-blank line; `expected` describes it for the
    /// "truncated" error.
    fn next_fields(
        &mut self,
        expected: impl FnOnce() -> String,
    ) -> Result<(usize, Vec<&'a str>), NewellError> {
        match self.next_nonblank() {
            Some((line, text)) => {
                let fields = split_fields(text).map_err(|kind| self.error_at(line, kind))?;
                Ok((line, fields))
            }
            None => Err(self.error_at(
                self.last_line + 1,
                NewellErrorKind::Truncated {
                    expected: expected(),
                },
            )),
        }
    }

    /// A line holding a single count.
    fn count(&mut self, what: &'static str) -> Result<u64, NewellError> {
        let (line, fields) = self.next_fields(|| format!("the {what}"))?;
        match fields.as_slice() {
            [token] => parse_integer(token).map_err(|kind| self.error_at(line, kind)),
            _ => Err(self.error_at(
                line,
                NewellErrorKind::FieldCount {
                    what,
                    expected: 1,
                    found: fields.len(),
                },
            )),
        }
    }
}

/// Splits a line into fields separated by commas and/or whitespace.
///
/// An empty field between two commas (or before a leading comma) is an error;
/// a single trailing comma is tolerated.
fn split_fields(text: &str) -> Result<Vec<&str>, NewellErrorKind> {
    let mut fields = Vec::new();
    let parts: Vec<&str> = text.split(',').collect();
    let last = parts.len().saturating_sub(1);
    for (k, part) in parts.iter().enumerate() {
        let before = fields.len();
        fields.extend(part.split_whitespace());
        if fields.len() == before && !(k == last && k > 0) {
            return Err(NewellErrorKind::EmptyField);
        }
    }
    Ok(fields)
}

/// Shortens a token for quoting in an error message.
fn quote(token: &str) -> String {
    match token.char_indices().nth(MAX_QUOTED) {
        Some((cut, _)) => format!("{}…", &token[..cut]),
        None => token.to_string(),
    }
}

fn parse_integer(token: &str) -> Result<u64, NewellErrorKind> {
    token
        .parse::<u64>()
        .map_err(|_| NewellErrorKind::InvalidInteger {
            token: quote(token),
        })
}

fn parse_coordinate(token: &str) -> Result<f64, NewellErrorKind> {
    let value = token
        .parse::<f64>()
        .map_err(|_| NewellErrorKind::InvalidNumber {
            token: quote(token),
        })?;
    if value.is_finite() {
        Ok(value)
    } else {
        Err(NewellErrorKind::NonFinite {
            token: quote(token),
        })
    }
}

#[cfg(test)]
mod tests;
