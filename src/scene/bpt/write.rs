//! The patch-file writer: lossless, every number in its shortest
//! round-trip form.

use crate::scene::atomic::write_atomically;
use crate::scene::error::WriteError;
use patchtrace_model::{SurfaceData, TrimLoopData};
use std::fmt::Write as _;
use std::path::Path;

/// The patch file text for `surfaces`: lossless (every number in its
/// shortest round-trip form), with a header comment. Polynomial surfaces are
/// written `x y z`, so a bicubic polynomial set reads as the classic `.bpt`.
///
/// ```
/// use patchtrace::scene::{bpt_to_string, parse_bpt};
/// use patchtrace_model::{PatchData, SurfaceData};
/// let s = vec![SurfaceData::Bezier(PatchData {
///     degree: (1, 1),
///     points: vec![[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0],
///                  [0.0, 1.0, 0.1, 1.0], [1.0, 1.0, 1e-300, 0.5]],
///     trim: Vec::new(),
/// })];
/// assert_eq!(parse_bpt(&bpt_to_string(&s).unwrap(), "x.bpt").unwrap(), s);
/// ```
///
/// # Errors
/// [`WriteError::Surface`] when a surface is invalid (it would not read back).
pub fn bpt_to_string(surfaces: &[SurfaceData]) -> Result<String, WriteError> {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# patchtrace patch file (.bpt): {} surface(s)",
        surfaces.len()
    );
    out.push_str("# Bézier: `n m`, then (n+1)(m+1) lines `x y z [w]`, u fastest.\n");
    out.push_str("# NURBS: `nurbs p q nu nv`, u knots, v knots, then nu·nv lines `x y z [w]`.\n");
    if surfaces.iter().any(|s| !s.trim().is_empty()) {
        out.push_str(
            "# `trim L` ending a header: L loops follow the points, each `loop C`, then C curves\n",
        );
        out.push_str("# `curve p n [knots]`, their knots (if any) and n lines `u v [w]`.\n");
    }
    let _ = writeln!(out, "{}", surfaces.len());
    for (k, s) in surfaces.iter().enumerate() {
        s.validate().map_err(|error| WriteError::Surface {
            what: format!("surface {k}"),
            error,
        })?;
        let _ = writeln!(out, "# surface {k}");
        let (points, trim) = match s {
            SurfaceData::Bezier(b) => (&b.points, &b.trim),
            SurfaceData::Nurbs(n) => (&n.points, &n.trim),
        };
        // A trim record is announced at the end of the header.
        let announce = if trim.is_empty() {
            String::new()
        } else {
            format!(" trim {}", trim.len())
        };
        match s {
            SurfaceData::Bezier(b) => {
                let _ = writeln!(out, "{} {}{announce}", b.degree.0, b.degree.1);
            }
            SurfaceData::Nurbs(n) => {
                let _ = writeln!(
                    out,
                    "nurbs {} {} {} {}{announce}",
                    n.degree.0, n.degree.1, n.count.0, n.count.1
                );
                for knots in [&n.knots_u, &n.knots_v] {
                    let line: Vec<String> = knots.iter().map(|&x| fmt_f64(x)).collect();
                    let _ = writeln!(out, "{}", line.join(" "));
                }
            }
        }
        let rational = points.iter().any(|p| p[3] != 1.0);
        for p in points {
            let n = if rational { 4 } else { 3 };
            let line: Vec<String> = p[..n].iter().map(|&x| fmt_f64(x)).collect();
            let _ = writeln!(out, "{}", line.join(" "));
        }
        write_trim(&mut out, trim);
    }
    Ok(out)
}

/// The trim record of a surface (nothing for no loops): `loop C`, then per
/// curve `curve p n [knots]`, its knots, its points `u v [w]`.
fn write_trim(out: &mut String, trim: &[TrimLoopData]) {
    for lp in trim {
        let _ = writeln!(out, "loop {}", lp.len());
        for c in lp {
            let flag = if c.knots.is_some() { " knots" } else { "" };
            let _ = writeln!(out, "curve {} {}{flag}", c.degree, c.points.len());
            if let Some(k) = &c.knots {
                let line: Vec<String> = k.iter().map(|&x| fmt_f64(x)).collect();
                let _ = writeln!(out, "{}", line.join(" "));
            }
            let rational = c.points.iter().any(|p| p[2] != 1.0);
            for p in &c.points {
                let n = if rational { 3 } else { 2 };
                let line: Vec<String> = p[..n].iter().map(|&x| fmt_f64(x)).collect();
                let _ = writeln!(out, "{}", line.join(" "));
            }
        }
    }
}

/// Write `surfaces` as a patch file (via a temporary file and a rename, so a
/// failed write never leaves a half-written output).
///
/// # Errors
/// As [`bpt_to_string`], and [`WriteError::Io`].
pub fn write_bpt(path: &Path, surfaces: &[SurfaceData]) -> Result<(), WriteError> {
    write_atomically(path, bpt_to_string(surfaces)?.as_bytes())
}

/// Shortest text that parses back to exactly `x`: plain decimals for
/// moderate magnitudes (`1`, `0.25`), exponent form otherwise (`1e-300`).
pub(super) fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}
