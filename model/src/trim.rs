//! Trim loops: closed curves in a surface's own `(u, v)` domain that cut the
//! surface down to the part they enclose (CAD faces: holes, a cylinder cut
//! by a plane), and what makes them valid.
//!
//! A point `(u, v)` of the domain belongs to the trimmed surface when a
//! half-line from it crosses the loops an odd number of times (the even-odd
//! rule: an outer boundary plus holes, orientation free). A surface without
//! loops is the whole domain.
//!
//! The rules: every loop has at least one curve; every curve a degree in
//! `1..=`[`MAX_DEGREE`], finite coordinates and weights
//! `> 0`, and either no knots (one Bézier segment of `degree + 1` points) or
//! a clamped knot vector of `points + degree + 1` knots (first and last knot
//! each `degree + 1` times, non-decreasing, a non-empty range); control
//! points inside the domain (so the curve is, by the convex-hull property),
//! and each curve starting where the one before it ends, the last back to
//! the first. Both the domain test and the joints allow
//! [`TRIM_JOIN_TOLERANCE`] times the domain's size. Loops must not cross
//! themselves or each other; that is the writer's to ensure (it is not
//! checked: the even-odd rule still gives every point a definite answer).

use crate::check::{knots as check_knots, SurfaceError, MAX_DEGREE};

/// Joints of a loop's curves, and control points at the domain's edge, may
/// be off by this much times the domain's size (its larger side).
pub const TRIM_JOIN_TOLERANCE: f64 = 1e-9;

/// One curve of a trim loop: a rational B-spline (one Bézier segment when
/// `knots` is `None`) in the surface's `(u, v)` domain.
#[derive(Clone, Debug, PartialEq)]
pub struct TrimCurveData {
    /// Degree, `1..=15`.
    pub degree: usize,
    /// Control points `[u, v, w]`, Euclidean (not premultiplied), `w > 0`.
    pub points: Vec<[f64; 3]>,
    /// A clamped knot vector of `points.len() + degree + 1` knots, or `None`
    /// for one Bézier segment (`degree + 1` points).
    pub knots: Option<Vec<f64>>,
}

/// A closed loop of curves, each starting where the one before ends.
pub type TrimLoopData = Vec<TrimCurveData>;

/// Where in the trim a problem is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrimPlace {
    /// Loop `0` as a whole (empty, open).
    Loop(usize),
    /// Curve `.1` of loop `.0` as a whole (its start, which does not meet
    /// the previous curve's end).
    Curve(usize, usize),
    /// The degree of curve `.1` of loop `.0`.
    Degree(usize, usize),
    /// The points of curve `.1` of loop `.0` (their count).
    Points(usize, usize),
    /// Point `.2` of curve `.1` of loop `.0`.
    Point(usize, usize, usize),
    /// The knots of curve `.1` of loop `.0`.
    Knots(usize, usize),
}

/// What is wrong with a trim, and where.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{what}")]
pub struct TrimError {
    /// Where.
    pub place: TrimPlace,
    /// What is wrong (the location is not repeated).
    pub what: String,
}

impl TrimError {
    fn at(place: TrimPlace, what: String) -> Self {
        TrimError { place, what }
    }
}

/// Check `trim` (the loops of a surface over `domain`, `((u0, u1), (v0,
/// v1))`) against the [module rules](self).
///
/// ```
/// use patchtrace_model::trim::{validate_trim, TrimCurveData};
/// // A square hole's boundary as four line segments.
/// let line = |a: [f64; 2], b: [f64; 2]| TrimCurveData {
///     degree: 1, points: vec![[a[0], a[1], 1.0], [b[0], b[1], 1.0]], knots: None };
/// let square = vec![line([0.2, 0.2], [0.8, 0.2]), line([0.8, 0.2], [0.8, 0.8]),
///                   line([0.8, 0.8], [0.2, 0.8]), line([0.2, 0.8], [0.2, 0.2])];
/// let unit = ((0.0, 1.0), (0.0, 1.0));
/// assert!(validate_trim(&[square.clone()], unit).is_ok());
/// let open = &square[..3];
/// assert!(validate_trim(&[open.to_vec()], unit).is_err());
/// ```
///
/// # Errors
/// The first problem found, loop by loop and curve by curve: a curve's
/// degree, point count, numbers, weights, knots, a point outside the domain,
/// then a joint that does not close (named at the curve that starts there),
/// or an empty loop.
pub fn validate_trim(
    trim: &[TrimLoopData],
    domain: ((f64, f64), (f64, f64)),
) -> Result<(), TrimError> {
    let ((u0, u1), (v0, v1)) = domain;
    let size = (u1 - u0).max(v1 - v0);
    let tol = TRIM_JOIN_TOLERANCE * size;
    for (l, lp) in trim.iter().enumerate() {
        if lp.is_empty() {
            return Err(TrimError::at(
                TrimPlace::Loop(l),
                "a loop needs at least one curve".into(),
            ));
        }
        for (c, curve) in lp.iter().enumerate() {
            validate_curve(curve, l, c, domain, tol)?;
        }
        // Each curve starts where the previous one ends (cyclically).
        for c in 0..lp.len() {
            let prev = &lp[(c + lp.len() - 1) % lp.len()];
            let end = euclid(prev.points[prev.points.len() - 1]);
            let start = euclid(lp[c].points[0]);
            let gap = (end[0] - start[0]).abs().max((end[1] - start[1]).abs());
            if !(gap <= tol) {
                let before = if lp.len() == 1 {
                    "its own end".to_string()
                } else {
                    format!("the end of curve {}", (c + lp.len() - 1) % lp.len())
                };
                return Err(TrimError::at(
                    TrimPlace::Curve(l, c),
                    format!(
                        "the loop is open: this curve starts at ({}, {}), {gap:e} away from {before} at ({}, {}) (at most {tol:e} allowed)",
                        start[0], start[1], end[0], end[1]
                    ),
                ));
            }
        }
    }
    Ok(())
}

fn euclid(p: [f64; 3]) -> [f64; 2] {
    [p[0], p[1]]
}

fn validate_curve(
    curve: &TrimCurveData,
    l: usize,
    c: usize,
    domain: ((f64, f64), (f64, f64)),
    tol: f64,
) -> Result<(), TrimError> {
    let p = curve.degree;
    if !(1..=MAX_DEGREE).contains(&p) {
        return Err(TrimError::at(
            TrimPlace::Degree(l, c),
            format!("degree {p} is outside the supported range 1..={MAX_DEGREE}"),
        ));
    }
    let n = curve.points.len();
    match &curve.knots {
        None if n != p + 1 => {
            return Err(TrimError::at(
                TrimPlace::Points(l, c),
                format!(
                    "expected {} points for one Bézier segment of degree {p} (no knots), found {n}",
                    p + 1
                ),
            ))
        }
        None => {}
        Some(k) => {
            check_knots("u", k, p, n).map_err(|e| {
                let what = match e {
                    SurfaceError::Knots { what, .. } => what,
                    other => other.to_string(),
                };
                TrimError::at(TrimPlace::Knots(l, c), what)
            })?;
            let clamped = k[..=p].iter().all(|&x| x == k[0])
                && k[k.len() - 1 - p..].iter().all(|&x| x == k[k.len() - 1]);
            if !clamped {
                return Err(TrimError::at(
                    TrimPlace::Knots(l, c),
                    format!(
                        "not clamped: the first and the last knot must each appear {} times (degree + 1)",
                        p + 1
                    ),
                ));
            }
        }
    }
    let ((u0, u1), (v0, v1)) = domain;
    for (k, q) in curve.points.iter().enumerate() {
        if !q.iter().all(|x| x.is_finite()) {
            return Err(TrimError::at(
                TrimPlace::Point(l, c, k),
                "has a NaN or infinite number".into(),
            ));
        }
        if q[2] <= 0.0 {
            return Err(TrimError::at(
                TrimPlace::Point(l, c, k),
                format!("weight {} must be > 0", q[2]),
            ));
        }
        let inside = q[0] >= u0 - tol && q[0] <= u1 + tol && q[1] >= v0 - tol && q[1] <= v1 + tol;
        if !inside {
            return Err(TrimError::at(
                TrimPlace::Point(l, c, k),
                format!(
                    "({}, {}) is outside the surface's domain [{u0}, {u1}] × [{v0}, {v1}]",
                    q[0], q[1]
                ),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(a: [f64; 2], b: [f64; 2]) -> TrimCurveData {
        TrimCurveData {
            degree: 1,
            points: vec![[a[0], a[1], 1.0], [b[0], b[1], 1.0]],
            knots: None,
        }
    }

    fn triangle() -> TrimLoopData {
        vec![
            line([0.1, 0.1], [0.9, 0.1]),
            line([0.9, 0.1], [0.5, 0.9]),
            line([0.5, 0.9], [0.1, 0.1]),
        ]
    }

    const UNIT: ((f64, f64), (f64, f64)) = ((0.0, 1.0), (0.0, 1.0));

    fn place(trim: &[TrimLoopData]) -> TrimPlace {
        validate_trim(trim, UNIT).unwrap_err().place
    }

    #[test]
    fn each_rule_is_named_where_it_fails() {
        assert_eq!(validate_trim(&[triangle()], UNIT), Ok(()));
        assert_eq!(place(&[vec![]]), TrimPlace::Loop(0));
        let mut t = triangle();
        t[1].points[0][0] += 1e-6;
        assert_eq!(place(&[triangle(), t.clone()]), TrimPlace::Curve(1, 1));
        // Within the join tolerance is closed.
        let mut t = triangle();
        t[1].points[0][0] += 1e-10;
        assert_eq!(validate_trim(&[t], UNIT), Ok(()));
        let mut t = triangle();
        t[2].degree = 0;
        assert_eq!(place(&[t]), TrimPlace::Degree(0, 2));
        let mut t = triangle();
        t[0].points.push([0.9, 0.1, 1.0]);
        assert_eq!(place(&[t]), TrimPlace::Points(0, 0));
        let mut t = triangle();
        t[0].points[1][2] = 0.0;
        assert_eq!(place(&[t]), TrimPlace::Point(0, 0, 1));
        let mut t = triangle();
        t[0].points[1][1] = f64::NAN;
        assert_eq!(place(&[t]), TrimPlace::Point(0, 0, 1));
        let mut t = triangle();
        t[0].points[1] = [1.5, 0.1, 1.0];
        t[1].points[0] = [1.5, 0.1, 1.0];
        assert_eq!(place(&[t]), TrimPlace::Point(0, 0, 1));
        let mut t = triangle();
        t[0].knots = Some(vec![0.0, 0.0, 1.0]);
        assert_eq!(place(&[t]), TrimPlace::Knots(0, 0));
        let mut t = triangle();
        t[0].knots = Some(vec![0.0, 0.5, 1.0, 1.0]);
        let e = validate_trim(&[t], UNIT).unwrap_err();
        assert_eq!(e.place, TrimPlace::Knots(0, 0));
        assert!(e.what.contains("clamped"), "{}", e.what);
    }

    #[test]
    fn a_clamped_spline_loop_of_one_curve_is_valid() {
        let t = vec![TrimCurveData {
            degree: 1,
            points: vec![
                [0.2, 0.2, 1.0],
                [0.8, 0.2, 1.0],
                [0.5, 0.8, 2.0],
                [0.2, 0.2, 1.0],
            ],
            knots: Some(vec![0.0, 0.0, 1.0, 2.0, 3.0, 3.0]),
        }];
        assert_eq!(validate_trim(&[t], UNIT), Ok(()));
    }
}
