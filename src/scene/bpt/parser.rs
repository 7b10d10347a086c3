//! The patch-file grammar: a surface count, then each surface's header,
//! knots and control points, checked in file order, so the error reported
//! is always the first one in the file.

use super::source::{LineRef, Next, Source};
use super::tokens::{first_tokens, Tokens};
use crate::scene::error::{LoadError, LoadErrorKind};
use crate::surface::{SurfaceError, MAX_DEGREE};
use patchtrace_model::{NurbsData, PatchData, SurfaceData};
use std::path::Path;

mod trim;

/// Longest token quoted verbatim in an error message.
const MAX_QUOTED: usize = 40;

/// The next non-blank line of `src`, or a "truncated" error saying what
/// was due (at the line just past the end).
#[inline]
fn expect_line<'s, S: Source>(
    src: &'s mut S,
    file: &Path,
    what: impl FnOnce() -> String,
) -> Result<LineRef<'s>, LoadError> {
    match src.next_line()? {
        Next::Line(l) => Ok(l),
        Next::End(lines) => Err(LoadError::at_line(
            file,
            lines + 1,
            LoadErrorKind::Truncated(what()),
        )),
    }
}

/// Parse the lines of `src` (from the file named `file`) into surfaces.
///
/// # Errors
/// The first error in the file (see `parse_bpt`); a UTF-8 error anywhere
/// in a file read from disk comes first.
pub(super) fn parse<S: Source>(src: S, file: &Path) -> Result<Vec<SurfaceData>, LoadError> {
    let mut p = Parser { src, file };
    match p.parse() {
        Ok(s) => Ok(s),
        Err(e) if matches!(e.kind, LoadErrorKind::Io(_)) => Err(e),
        Err(e) => {
            p.src.finish()?;
            Err(e)
        }
    }
}

/// The lines still to read and the file they are from.
struct Parser<'f, S> {
    src: S,
    file: &'f Path,
}

impl<S: Source> Parser<'_, S> {
    fn err(&self, line: usize, kind: LoadErrorKind) -> LoadError {
        LoadError::at_line(self.file, line, kind)
    }

    fn parse(&mut self) -> Result<Vec<SurfaceData>, LoadError> {
        let file = self.file;
        let l = expect_line(&mut self.src, file, || "the number of surfaces".into())?;
        let (line, text) = (l.number, l.text);
        let ([first], n) = first_tokens::<1>(text);
        if n != 1 {
            return Err(LoadError::at_line(
                file,
                line,
                syntax("a single number, the surface count", fields(n)),
            ));
        }
        let count = integer(first).map_err(|k| LoadError::at_line(file, line, k))?;
        // Grows with the surfaces actually read, never with the declared count.
        let mut out = Vec::new();
        for k in 0..count {
            out.push(self.surface(k, count)?);
        }
        match self.src.next_line()? {
            Next::End(_) => Ok(out),
            Next::Line(l) => Err(LoadError::at_line(
                file,
                l.number,
                LoadErrorKind::TrailingData(count),
            )),
        }
    }

    fn surface(&mut self, k: u64, count: u64) -> Result<SurfaceData, LoadError> {
        let file = self.file;
        let err = |line, kind| LoadError::at_line(file, line, kind);
        let of = || format!("surface {} of {count}", k + 1);
        let l = expect_line(&mut self.src, file, || format!("the header of {}", of()))?;
        let (line, text) = (l.number, l.text);
        let header = || format!("a surface header `n m` or `nurbs p q nu nv` ({})", of());
        let (t, n_tokens) = first_tokens::<7>(text);
        if t[0].eq_ignore_ascii_case("nurbs") {
            // An optional `trim L` after the numbers announces a trim record.
            let trimmed = n_tokens == 7 && t[5].eq_ignore_ascii_case("trim");
            let loops = if trimmed {
                trim::announced(&t[5..], file, line)?
            } else {
                0
            };
            if n_tokens != 5 && !trimmed {
                return Err(err(
                    line,
                    syntax(&header(), format!("`nurbs` and {} number(s)", n_tokens - 1)),
                ));
            }
            let int = |s| integer(s).map_err(|e| err(line, e));
            let (p, q, nu, nv) = (int(t[1])?, int(t[2])?, int(t[3])?, int(t[4])?);
            let (p, q) = (degree(file, line, p)?, degree(file, line, q)?);
            return self.nurbs(line, &of(), (p, q), (nu, nv), loops);
        }
        let trimmed = n_tokens == 4 && t[2].eq_ignore_ascii_case("trim");
        let loops = if trimmed {
            trim::announced(&t[2..], file, line)?
        } else {
            0
        };
        if n_tokens != 2 && !trimmed {
            let looks_like_point = (3..=4).contains(&n_tokens)
                && t[..n_tokens].iter().all(|s| s.parse::<f64>().is_ok());
            let found = if looks_like_point {
                format!(
                    "{n_tokens} numbers (more control points than the previous surface's degrees call for?)"
                )
            } else {
                fields(n_tokens)
            };
            return Err(err(line, syntax(&header(), found)));
        }
        let n = integer(t[0]).map_err(|e| err(line, e))?;
        let m = integer(t[1]).map_err(|e| err(line, e))?;
        let (n, m) = (degree(file, line, n)?, degree(file, line, m)?);
        let total = (n + 1) * (m + 1);
        let mut points = Vec::with_capacity(total);
        let mut first_point_line = 0;
        for i in 0..total {
            let (line, pt) =
                self.point(|| format!("control point {} of {total} of {}", i + 1, of()))?;
            if i == 0 {
                first_point_line = line;
            }
            points.push(pt);
        }
        let (trim, lines) = self.trim(loops, &of())?;
        let data = PatchData {
            degree: (n, m),
            points,
            trim,
        };
        // The per-token checks above leave only a point whose premultiplied
        // form overflows, and the trim's rules.
        data.validate().map_err(|e| {
            let line = match &e {
                SurfaceError::Trim(t) => lines.line(t.place),
                _ => first_point_line,
            };
            err(line, LoadErrorKind::Surface(e))
        })?;
        Ok(SurfaceData::Bezier(data))
    }

    fn nurbs(
        &mut self,
        header_line: usize,
        of: &str,
        (p, q): (usize, usize),
        (nu, nv): (u64, u64),
        loops: u64,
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
        let (trim, lines) = self.trim(loops, of)?;
        let data = NurbsData {
            degree: (p, q),
            count: (nu, nv),
            knots_u,
            knots_v,
            points,
            trim,
        };
        // Per-token checks above leave knot-vector shape (and premultiplied
        // overflow) to the model's validation.
        if let Err(e) = data.validate() {
            let line = match &e {
                SurfaceError::Knots { dir: "u", .. } => lu,
                SurfaceError::Knots { .. } => lv,
                SurfaceError::Trim(t) => lines.line(t.place),
                _ => first_point_line,
            };
            return Err(self.err(line, LoadErrorKind::Surface(e)));
        }
        Ok(SurfaceData::Nurbs(data))
    }

    fn knots(&mut self, of: &str, dir: &str, want: usize) -> Result<(usize, Vec<f64>), LoadError> {
        let file = self.file;
        let l = expect_line(&mut self.src, file, || {
            format!("the {dir} knot vector of {of}")
        })?;
        let (line, text) = (l.number, l.text);
        // Counted before any token is read, so a wrong count is the error
        // reported even when a token is bad too.
        let n = Tokens::new(text).count();
        if n != want {
            return Err(LoadError::at_line(
                file,
                line,
                syntax(
                    &format!("{want} knots in {dir} ({of})"),
                    format!("{n} number(s)"),
                ),
            ));
        }
        let knots = Tokens::new(text)
            .map(number)
            .collect::<Result<Vec<f64>, _>>()
            .map_err(|e| LoadError::at_line(file, line, e))?;
        Ok((line, knots))
    }

    /// The next control point; `what` (formatted only for an error) names it.
    #[inline]
    fn point(&mut self, what: impl Fn() -> String) -> Result<(usize, [f64; 4]), LoadError> {
        let file = self.file;
        let l = expect_line(&mut self.src, file, &what)?;
        if let Some(p) = l.point {
            // Prepared: read as below, with nothing wrong.
            return Ok((l.number, p));
        }
        let (line, text) = (l.number, l.text);
        let (t, n) = first_tokens::<4>(text);
        if !(3..=4).contains(&n) {
            return Err(LoadError::at_line(
                file,
                line,
                syntax(&format!("`x y z` or `x y z w` ({})", what()), fields(n)),
            ));
        }
        let mut p = [0.0, 0.0, 0.0, 1.0];
        for (c, s) in p.iter_mut().zip(&t[..n]) {
            *c = number(s).map_err(|e| LoadError::at_line(file, line, e))?;
        }
        if p[3] <= 0.0 {
            return Err(LoadError::at_line(file, line, LoadErrorKind::Weight(p[3])));
        }
        Ok((line, p))
    }
}

/// A degree in `1..=MAX_DEGREE`, or an error at `line`.
fn degree(file: &Path, line: usize, d: u64) -> Result<usize, LoadError> {
    if (1..=MAX_DEGREE as u64).contains(&d) {
        Ok(d as usize)
    } else {
        Err(LoadError::at_line(file, line, LoadErrorKind::Degree(d)))
    }
}

/// A syntax error: what was expected, what was found.
fn syntax(expected: &str, found: String) -> LoadErrorKind {
    LoadErrorKind::Syntax {
        expected: expected.to_string(),
        found,
    }
}

/// "n field(s)", for a syntax error.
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

/// A non-negative integer token.
fn integer(s: &str) -> Result<u64, LoadErrorKind> {
    s.parse::<u64>()
        .map_err(|_| syntax("a non-negative integer", quoted(s)))
}

/// A finite number token (parsed by `str::parse`, correctly rounded).
fn number(s: &str) -> Result<f64, LoadErrorKind> {
    let x: f64 = s.parse().map_err(|_| syntax("a number", quoted(s)))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(LoadErrorKind::NonFinite(quoted(s)))
    }
}
