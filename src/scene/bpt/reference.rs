//! The patch-file parser as it was before the fast one (one `Vec<&str>` per
//! line, `str::lines`): kept for the tests, which check that the fast parser
//! gives the same surfaces and exactly the same errors.
#![allow(dead_code)]

use crate::scene::error::{LoadError, LoadErrorKind};
use crate::surface::{SurfaceError, MAX_DEGREE};
use patchtrace_model::{NurbsData, PatchData, SurfaceData};
use std::path::Path;

/// Longest token quoted verbatim in an error message.
const MAX_QUOTED: usize = 40;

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
pub(super) fn parse_bpt(text: &str, file: impl AsRef<Path>) -> Result<Vec<SurfaceData>, LoadError> {
    Parser {
        lines: Lines::new(text),
        file: file.as_ref(),
    }
    .parse()
}

/// Non-blank lines of the file as tokens, with their 1-based line numbers.
struct Lines<'a> {
    iter: std::iter::Enumerate<std::str::Lines<'a>>,
    /// Line number just past the last line read (where "end of file" is).
    end_line: usize,
}

impl<'a> Lines<'a> {
    fn new(text: &'a str) -> Self {
        Lines {
            iter: text.lines().enumerate(),
            end_line: 1,
        }
    }

    fn next(&mut self) -> Option<(usize, Vec<&'a str>)> {
        for (i, line) in self.iter.by_ref() {
            self.end_line = i + 2;
            let content = line.split('#').next().unwrap_or("");
            let tokens: Vec<&str> = content
                .split(|c: char| c == ',' || c.is_whitespace())
                .filter(|t| !t.is_empty())
                .collect();
            if !tokens.is_empty() {
                return Some((i + 1, tokens));
            }
        }
        None
    }
}

struct Parser<'a> {
    lines: Lines<'a>,
    file: &'a Path,
}

impl<'a> Parser<'a> {
    fn err(&self, line: usize, kind: LoadErrorKind) -> LoadError {
        LoadError::at_line(self.file, line, kind)
    }

    /// The next non-blank line, or a "truncated" error saying what was due.
    fn expect_line(
        &mut self,
        what: impl FnOnce() -> String,
    ) -> Result<(usize, Vec<&'a str>), LoadError> {
        match self.lines.next() {
            Some(l) => Ok(l),
            None => Err(self.err(self.lines.end_line, LoadErrorKind::Truncated(what()))),
        }
    }

    fn parse(mut self) -> Result<Vec<SurfaceData>, LoadError> {
        let (line, tokens) = self.expect_line(|| "the number of surfaces".into())?;
        if tokens.len() != 1 {
            return Err(self.err(
                line,
                syntax("a single number, the surface count", fields(tokens.len())),
            ));
        }
        let count = integer(tokens[0]).map_err(|k| self.err(line, k))?;
        // Grows with the surfaces actually read, never with the declared count.
        let mut out = Vec::new();
        for k in 0..count {
            out.push(self.surface(k, count)?);
        }
        if let Some((line, _)) = self.lines.next() {
            return Err(self.err(line, LoadErrorKind::TrailingData(count)));
        }
        Ok(out)
    }

    fn surface(&mut self, k: u64, count: u64) -> Result<SurfaceData, LoadError> {
        let of = format!("surface {} of {count}", k + 1);
        let (line, t) = self.expect_line(|| format!("the header of {of}"))?;
        let header = format!("a surface header `n m` or `nurbs p q nu nv` ({of})");
        if t[0].eq_ignore_ascii_case("nurbs") {
            if t.len() != 5 {
                return Err(self.err(
                    line,
                    syntax(&header, format!("`nurbs` and {} number(s)", t.len() - 1)),
                ));
            }
            let int = |s| integer(s).map_err(|e| self.err(line, e));
            let (p, q, nu, nv) = (int(t[1])?, int(t[2])?, int(t[3])?, int(t[4])?);
            let (p, q) = (self.degree(line, p)?, self.degree(line, q)?);
            return self.nurbs(line, &of, (p, q), (nu, nv));
        }
        if t.len() != 2 {
            let looks_like_point =
                (3..=4).contains(&t.len()) && t.iter().all(|s| s.parse::<f64>().is_ok());
            let found = if looks_like_point {
                format!(
                    "{} numbers (more control points than the previous surface's degrees call for?)",
                    t.len()
                )
            } else {
                fields(t.len())
            };
            return Err(self.err(line, syntax(&header, found)));
        }
        let n = integer(t[0]).map_err(|e| self.err(line, e))?;
        let m = integer(t[1]).map_err(|e| self.err(line, e))?;
        let (n, m) = (self.degree(line, n)?, self.degree(line, m)?);
        let total = (n + 1) * (m + 1);
        let mut points = Vec::with_capacity(total);
        let mut first_point_line = 0;
        for i in 0..total {
            let (line, pt) =
                self.point(|| format!("control point {} of {total} of {of}", i + 1))?;
            if i == 0 {
                first_point_line = line;
            }
            points.push(pt);
        }
        let data = PatchData {
            degree: (n, m),
            points,
            trim: Vec::new(),
        };
        // The per-token checks above leave only a point whose premultiplied
        // form overflows.
        data.validate()
            .map_err(|e| self.err(first_point_line, LoadErrorKind::Surface(e)))?;
        Ok(SurfaceData::Bezier(data))
    }

    fn nurbs(
        &mut self,
        header_line: usize,
        of: &str,
        (p, q): (usize, usize),
        (nu, nv): (u64, u64),
    ) -> Result<SurfaceData, LoadError> {
        for (dir, n, d) in [("u", nu, p), ("v", nv, q)] {
            if n < d as u64 + 1 {
                return Err(self.err(
                    header_line,
                    LoadErrorKind::Invalid(format!(
                        "{n} control points in {dir} is too few for degree {d} (need at least {})",
                        d + 1
                    )),
                ));
            }
        }
        let total = nu.checked_mul(nv);
        let sizes = (
            usize::try_from(nu),
            usize::try_from(nv),
            total.map(usize::try_from),
        );
        let (Ok(nu), Ok(nv), Some(Ok(total))) = sizes else {
            return Err(self.err(
                header_line,
                LoadErrorKind::Invalid(format!("a net of {nu} × {nv} control points is too large")),
            ));
        };
        // nu, nv ≤ usize::MAX / 2 here (their product fits), so no overflow.
        let (lu, knots_u) = self.knots(of, "u", nu + p + 1)?;
        let (lv, knots_v) = self.knots(of, "v", nv + q + 1)?;
        let mut points = Vec::new();
        let mut first_point_line = 0;
        for i in 0..total {
            let (line, pt) =
                self.point(|| format!("control point {} of {total} of {of}", i + 1))?;
            if i == 0 {
                first_point_line = line;
            }
            points.push(pt);
        }
        let data = NurbsData {
            degree: (p, q),
            count: (nu, nv),
            knots_u,
            knots_v,
            points,
            trim: Vec::new(),
        };
        // Per-token checks above leave knot-vector shape (and premultiplied
        // overflow) to the model's validation.
        if let Err(e) = data.validate() {
            let line = match &e {
                SurfaceError::Knots { dir: "u", .. } => lu,
                SurfaceError::Knots { .. } => lv,
                _ => first_point_line,
            };
            return Err(self.err(line, LoadErrorKind::Surface(e)));
        }
        Ok(SurfaceData::Nurbs(data))
    }

    fn knots(&mut self, of: &str, dir: &str, want: usize) -> Result<(usize, Vec<f64>), LoadError> {
        let (line, t) = self.expect_line(|| format!("the {dir} knot vector of {of}"))?;
        if t.len() != want {
            return Err(self.err(
                line,
                syntax(
                    &format!("{want} knots in {dir} ({of})"),
                    format!("{} number(s)", t.len()),
                ),
            ));
        }
        let knots = t
            .iter()
            .map(|s| number(s))
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| self.err(line, e))?;
        Ok((line, knots))
    }

    fn point(&mut self, what: impl FnOnce() -> String) -> Result<(usize, [f64; 4]), LoadError> {
        let what = what();
        let (line, t) = self.expect_line(|| what.clone())?;
        if !(3..=4).contains(&t.len()) {
            return Err(self.err(
                line,
                syntax(&format!("`x y z` or `x y z w` ({what})"), fields(t.len())),
            ));
        }
        let mut p = [0.0, 0.0, 0.0, 1.0];
        for (c, s) in p.iter_mut().zip(&t) {
            *c = number(s).map_err(|e| self.err(line, e))?;
        }
        if p[3] <= 0.0 {
            return Err(self.err(line, LoadErrorKind::Weight(p[3])));
        }
        Ok((line, p))
    }

    fn degree(&self, line: usize, d: u64) -> Result<usize, LoadError> {
        if (1..=MAX_DEGREE as u64).contains(&d) {
            Ok(d as usize)
        } else {
            Err(self.err(line, LoadErrorKind::Degree(d)))
        }
    }
}

fn syntax(expected: &str, found: String) -> LoadErrorKind {
    LoadErrorKind::Syntax {
        expected: expected.to_string(),
        found,
    }
}

fn fields(n: usize) -> String {
    format!("{n} field(s)")
}

/// A token for an error message, backquoted and cut to a readable length.
fn quoted(s: &str) -> String {
    if s.chars().count() > MAX_QUOTED {
        let cut: String = s.chars().take(MAX_QUOTED).collect();
        format!("`{cut}…`")
    } else {
        format!("`{s}`")
    }
}

fn integer(s: &str) -> Result<u64, LoadErrorKind> {
    s.parse::<u64>()
        .map_err(|_| syntax("a non-negative integer", quoted(s)))
}

fn number(s: &str) -> Result<f64, LoadErrorKind> {
    let x: f64 = s.parse().map_err(|_| syntax("a number", quoted(s)))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(LoadErrorKind::NonFinite(quoted(s)))
    }
}

/// The old `read_bpt`: the whole file read, checked to be UTF-8, then parsed.
pub(super) fn read_bpt(path: &Path) -> Result<Vec<SurfaceData>, LoadError> {
    let bytes = std::fs::read(path).map_err(|e| {
        LoadError::new(
            path,
            crate::scene::Location::File,
            LoadErrorKind::Io(e.to_string()),
        )
    })?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let line = 1 + e.as_bytes()[..e.utf8_error().valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        LoadError::at_line(
            path,
            line,
            LoadErrorKind::Io("the file is not valid UTF-8 text".into()),
        )
    })?;
    parse_bpt(&text, path)
}
