//! The optional trim record of a patch-file surface: announced by `trim L`
//! at the end of the surface's header, it follows the control points.
//!
//! ```text
//! loop C               a loop of C curves (L of these)
//! curve p n [knots]    a curve of degree p with n points; with `knots`, a
//! K_0 … K_{n+p}        clamped knot vector on the next line; without, one
//! u v [w]    × n       Bézier segment (n = p + 1); then its points
//! ```

use super::{expect_line, fields, integer, number, syntax, Parser};
use crate::scene::bpt::source::Source;
use crate::scene::bpt::tokens::{first_tokens, Tokens};
use crate::scene::error::LoadError;
use patchtrace_model::{TrimCurveData, TrimLoopData, TrimPlace};

/// The line of each part of a trim record, for errors found later (by the
/// model's validation).
#[derive(Default)]
pub(super) struct TrimLines {
    loops: Vec<usize>,
    curves: Vec<Vec<usize>>,
    knots: Vec<Vec<usize>>,
    points: Vec<Vec<Vec<usize>>>,
}

impl TrimLines {
    /// The line of `place`.
    pub(super) fn line(&self, place: TrimPlace) -> usize {
        let get = |v: Option<&usize>| v.copied().unwrap_or(0);
        match place {
            TrimPlace::Loop(l) => get(self.loops.get(l)),
            TrimPlace::Curve(l, c) | TrimPlace::Degree(l, c) | TrimPlace::Points(l, c) => {
                get(self.curves.get(l).and_then(|v| v.get(c)))
            }
            TrimPlace::Knots(l, c) => get(self.knots.get(l).and_then(|v| v.get(c))),
            TrimPlace::Point(l, c, k) => get(self
                .points
                .get(l)
                .and_then(|v| v.get(c))
                .and_then(|v| v.get(k))),
        }
    }
}

/// The number of trim loops a header announces with its trailing
/// `trim L`: `tokens` are `["trim", L]`.
pub(super) fn announced(
    tokens: &[&str],
    file: &std::path::Path,
    line: usize,
) -> Result<u64, LoadError> {
    integer(tokens[1]).map_err(|k| LoadError::at_line(file, line, k))
}

impl<S: Source> Parser<'_, S> {
    /// The `loops` loops of the trim record of surface `of`.
    pub(super) fn trim(
        &mut self,
        loops: u64,
        of: &str,
    ) -> Result<(Vec<TrimLoopData>, TrimLines), LoadError> {
        let file = self.file;
        let mut out = Vec::new();
        let mut lines = TrimLines::default();
        for l in 0..loops {
            let what = || format!("loop {} of {loops} of the trim of {of}", l + 1);
            let ln = expect_line(&mut self.src, file, what)?;
            let (line, text) = (ln.number, ln.text);
            let (t, n) = first_tokens::<2>(text);
            if n != 2 || !t[0].eq_ignore_ascii_case("loop") {
                return Err(LoadError::at_line(
                    file,
                    line,
                    syntax(&format!("`loop C` ({})", what()), fields(n)),
                ));
            }
            let curves = integer(t[1]).map_err(|k| LoadError::at_line(file, line, k))?;
            lines.loops.push(line);
            let (mut lp, mut cl, mut kl, mut pl) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            for c in 0..curves {
                let what = || {
                    format!(
                        "curve {} of {curves} of loop {} of the trim of {of}",
                        c + 1,
                        l + 1
                    )
                };
                let ln = expect_line(&mut self.src, file, what)?;
                let (line, text) = (ln.number, ln.text);
                let (t, n) = first_tokens::<4>(text);
                let with_knots = n == 4 && t[3].eq_ignore_ascii_case("knots");
                if !(n == 3 || with_knots) || !t[0].eq_ignore_ascii_case("curve") {
                    return Err(LoadError::at_line(
                        file,
                        line,
                        syntax(
                            &format!("`curve p n` or `curve p n knots` ({})", what()),
                            fields(n),
                        ),
                    ));
                }
                let int = |s| integer(s).map_err(|k| LoadError::at_line(file, line, k));
                let (p, np) = (int(t[1])?, int(t[2])?);
                let degree = super::degree(file, line, p)?;
                cl.push(line);
                let knots = if with_knots {
                    let want = np.saturating_add(p).saturating_add(1);
                    let ln =
                        expect_line(&mut self.src, file, || format!("the knots of {}", what()))?;
                    let (kline, text) = (ln.number, ln.text);
                    let count = Tokens::new(text).count() as u64;
                    if count != want {
                        return Err(LoadError::at_line(
                            file,
                            kline,
                            syntax(
                                &format!("{want} knots ({})", what()),
                                format!("{count} number(s)"),
                            ),
                        ));
                    }
                    kl.push(kline);
                    Some(
                        Tokens::new(text)
                            .map(number)
                            .collect::<Result<Vec<f64>, _>>()
                            .map_err(|e| LoadError::at_line(file, kline, e))?,
                    )
                } else {
                    kl.push(line);
                    None
                };
                // Grows with the lines read, never with the declared count.
                let (mut points, mut plines) = (Vec::new(), Vec::new());
                for k in 0..np {
                    let what = || format!("point {} of {np} of {}", k + 1, what());
                    let ln = expect_line(&mut self.src, file, what)?;
                    let (line, text) = (ln.number, ln.text);
                    let (t, n) = first_tokens::<3>(text);
                    if !(2..=3).contains(&n) {
                        return Err(LoadError::at_line(
                            file,
                            line,
                            syntax(&format!("`u v` or `u v w` ({})", what()), fields(n)),
                        ));
                    }
                    let mut q = [0.0, 0.0, 1.0];
                    for (slot, s) in q.iter_mut().zip(&t[..n]) {
                        *slot = number(s).map_err(|e| LoadError::at_line(file, line, e))?;
                    }
                    points.push(q);
                    plines.push(line);
                }
                pl.push(plines);
                lp.push(TrimCurveData {
                    degree,
                    points,
                    knots,
                });
            }
            out.push(lp);
            lines.curves.push(cl);
            lines.knots.push(kl);
            lines.points.push(pl);
        }
        Ok((out, lines))
    }
}
