//! Curves: `LINE`, `CIRCLE`, `ELLIPSE` and B-spline curves (rational or
//! not, `BEZIER_CURVE` too), in 3D for edges and in 2D (z = 0) for the
//! PCURVEs in a surface's parameters; evaluation, the parameter of a point,
//! and exact rational Bézier segments over a parameter range.

use super::error::{EResult, EntityError};
use super::graph::Graph;
use super::placement::{axis2, point, vector, Frame};
use super::spline::{bezier_range, euclid, expand_knots, homogeneous, Spline, H};
use glam::DVec3;
use std::f64::consts::{FRAC_PI_2, TAU};

/// A curve in its own parametrisation (angles in radians).
#[derive(Clone, Debug, PartialEq)]
pub enum Curve {
    /// `p + t·d`.
    Line {
        /// A point.
        p: DVec3,
        /// The vector per unit parameter.
        d: DVec3,
    },
    /// `origin + a·cos t·x + b·sin t·y` (a circle when `a = b`).
    Conic {
        /// The placement.
        frame: Frame,
        /// Semi-axis along x.
        a: f64,
        /// Semi-axis along y.
        b: f64,
    },
    /// A B-spline curve.
    Spline(Spline),
}

/// A curve, or why it is not supported.
pub type Parsed<T> = Result<T, String>;

/// The curve `#id`; `Ok(Err(reason))` for a curve type not supported.
///
/// # Errors
/// A supported curve whose data is wrong (missing or mistyped parameters,
/// bad knots, weights ≤ 0, a radius ≤ 0).
pub fn curve(g: &Graph, id: u64, from: u64) -> EResult<Parsed<Curve>> {
    let kind = g.kind(id, from)?;
    if let Some(a) = g.try_args(id, "LINE") {
        let p = point(g, a.reference(1)?, id)?;
        let d = vector(g, a.reference(2)?, id)?;
        if !(d.length() > 0.0) {
            return Err(EntityError::new(id, "a line with a zero vector"));
        }
        return Ok(Ok(Curve::Line { p, d }));
    }
    if let Some(a) = g.try_args(id, "CIRCLE") {
        let frame = axis2(g, a.reference(1)?, id)?;
        let r = positive(a.real(2)?, id, "radius")?;
        return Ok(Ok(Curve::Conic { frame, a: r, b: r }));
    }
    if let Some(a) = g.try_args(id, "ELLIPSE") {
        let frame = axis2(g, a.reference(1)?, id)?;
        let ra = positive(a.real(2)?, id, "semi-axis 1")?;
        let rb = positive(a.real(3)?, id, "semi-axis 2")?;
        return Ok(Ok(Curve::Conic {
            frame,
            a: ra,
            b: rb,
        }));
    }
    if g.is(id, "B_SPLINE_CURVE_WITH_KNOTS")
        || g.is(id, "BEZIER_CURVE")
        || g.is(id, "B_SPLINE_CURVE")
    {
        return spline_curve(g, id, from).map(|s| s.map(Curve::Spline));
    }
    Ok(Err(format!("{kind} curves are not supported")))
}

fn positive(x: f64, id: u64, what: &str) -> EResult<f64> {
    if x > 0.0 {
        Ok(x)
    } else {
        Err(EntityError::new(id, format!("{what} {x} must be > 0")))
    }
}

/// A B-spline curve, simple (`B_SPLINE_CURVE_WITH_KNOTS(name, degree,
/// points, form, closed, self_intersect, mults, knots, spec)`) or complex
/// (`B_SPLINE_CURVE` + `B_SPLINE_CURVE_WITH_KNOTS` or `BEZIER_CURVE`,
/// optionally `RATIONAL_B_SPLINE_CURVE`).
fn spline_curve(g: &Graph, id: u64, from: u64) -> EResult<Parsed<Spline>> {
    let (degree, point_ids, mults, knots) = if let Some(base) = g.try_args(id, "B_SPLINE_CURVE") {
        // Complex: the base record has no name parameter.
        let degree = base.int(0)?;
        let pts = base.references(1)?;
        if let Some(k) = g.try_args(id, "B_SPLINE_CURVE_WITH_KNOTS") {
            (degree, pts, k.ints(0)?, k.reals(1)?)
        } else if g.is(id, "BEZIER_CURVE") {
            let m = degree.clamp(0, 15) + 1;
            (degree, pts, vec![m, m], vec![0.0, 1.0])
        } else {
            return Ok(Err(format!(
                "{} curves are not supported (uniform and quasi-uniform knots are not read)",
                g.kind(id, from)?
            )));
        }
    } else if let Some(a) = g.try_args(id, "B_SPLINE_CURVE_WITH_KNOTS") {
        (a.int(1)?, a.references(2)?, a.ints(6)?, a.reals(7)?)
    } else if let Some(a) = g.try_args(id, "BEZIER_CURVE") {
        let degree = a.int(1)?;
        let m = degree.clamp(0, 15) + 1;
        (degree, a.references(2)?, vec![m, m], vec![0.0, 1.0])
    } else {
        return Ok(Err(format!(
            "{} curves are not supported",
            g.kind(id, from)?
        )));
    };
    let n = point_ids.len();
    let knots = expand_knots(id, degree, &mults, &knots, n)?;
    let weights = match g.try_args(id, "RATIONAL_B_SPLINE_CURVE") {
        Some(r) => {
            let w = r.reals(0)?;
            if w.len() != n {
                return Err(EntityError::new(
                    id,
                    format!("{} weights for {n} control points", w.len()),
                ));
            }
            w
        }
        None => vec![1.0; n],
    };
    let mut points = Vec::with_capacity(n);
    for (k, (&p, &w)) in point_ids.iter().zip(&weights).enumerate() {
        if !(w > 0.0) {
            return Err(EntityError::new(
                id,
                format!("weight {w} of control point {} must be > 0", k + 1),
            ));
        }
        points.push(homogeneous(point(g, p, id)?.to_array(), w));
    }
    Ok(Ok(Spline {
        degree: degree as usize,
        knots,
        points,
    }))
}

impl Curve {
    /// The point at `t`.
    pub fn eval(&self, t: f64) -> DVec3 {
        match self {
            Curve::Line { p, d } => *p + *d * t,
            Curve::Conic { frame, a, b } => {
                frame.origin + frame.x * (a * t.cos()) + frame.y * (b * t.sin())
            }
            Curve::Spline(s) => DVec3::from_array(euclid(s.eval(t))),
        }
    }

    /// The parameter of the curve's point nearest `q` (for a conic in
    /// `(−π, π]`; for a spline, in its domain).
    pub fn param_of(&self, q: DVec3) -> f64 {
        match self {
            Curve::Line { p, d } => (q - *p).dot(*d) / d.length_squared(),
            Curve::Conic { frame, a, b } => {
                let r = q - frame.origin;
                (r.dot(frame.y) / b).atan2(r.dot(frame.x) / a)
            }
            Curve::Spline(s) => {
                let (t0, t1) = s.domain();
                let n = 16 * s.points.len().clamp(4, 64);
                let mut best = (f64::INFINITY, t0);
                for k in 0..=n {
                    let t = t0 + (t1 - t0) * k as f64 / n as f64;
                    let d = (self.eval(t) - q).length_squared();
                    if d < best.0 {
                        best = (d, t);
                    }
                }
                // Newton on (C(t) − q)·C'(t) = 0, derivatives by differences.
                let h = 1e-7 * (t1 - t0);
                let mut t = best.1;
                for _ in 0..30 {
                    let f = |t: f64| {
                        let c = self.eval(t);
                        let dc = (self.eval((t + h).min(t1)) - self.eval((t - h).max(t0)))
                            / ((t + h).min(t1) - (t - h).max(t0));
                        ((c - q).dot(dc), dc)
                    };
                    let (g0, dc) = f(t);
                    let (g1, _) = f((t + h).min(t1));
                    let (g2, _) = f((t - h).max(t0));
                    let dg = (g1 - g2) / ((t + h).min(t1) - (t - h).max(t0));
                    if !(dg.abs() > 0.0) || dc.length_squared() == 0.0 {
                        break;
                    }
                    let next = (t - g0 / dg).clamp(t0, t1);
                    if (next - t).abs() <= 1e-15 * (t1 - t0) {
                        t = next;
                        break;
                    }
                    t = next;
                }
                if (self.eval(t) - q).length_squared() <= best.0 {
                    t
                } else {
                    best.1
                }
            }
        }
    }

    /// The curve from `t0` to `t1` (either order) as exact rational Bézier
    /// segments, homogeneous, in travel order: a line as one segment, a
    /// conic as quadratic arcs of at most 90°, a spline by its knots.
    pub fn beziers(&self, t0: f64, t1: f64) -> Vec<Vec<H>> {
        match self {
            Curve::Line { .. } => vec![vec![
                homogeneous(self.eval(t0).to_array(), 1.0),
                homogeneous(self.eval(t1).to_array(), 1.0),
            ]],
            Curve::Conic { frame, a, b } => {
                let k = ((t1 - t0).abs() / FRAC_PI_2).ceil().max(1.0) as usize;
                let step = (t1 - t0) / k as f64;
                (0..k)
                    .map(|i| {
                        let ta = t0 + step * i as f64;
                        let tb = if i + 1 == k { t1 } else { ta + step };
                        let half = 0.5 * (tb - ta);
                        let w = half.cos();
                        let tm = ta + half;
                        let mid = frame.origin
                            + frame.x * (a * tm.cos() / w)
                            + frame.y * (b * tm.sin() / w);
                        vec![
                            homogeneous(self.eval(ta).to_array(), 1.0),
                            homogeneous(mid.to_array(), w),
                            homogeneous(self.eval(tb).to_array(), 1.0),
                        ]
                    })
                    .collect()
            }
            Curve::Spline(s) => bezier_range(&s.beziers(), t0, t1),
        }
    }
}

/// The parameter range of an edge on `curve` from `start` to `end`: in the
/// curve's direction (`same_sense`) or against it; a closed edge (one
/// vertex) goes once round a conic or over a spline's whole domain.
///
/// # Errors
/// A spline edge whose vertices do not lie in the order its sense says.
pub fn edge_range(
    curve: &Curve,
    start: DVec3,
    end: DVec3,
    same_sense: bool,
    closed: bool,
    id: u64,
) -> EResult<(f64, f64)> {
    let a0 = curve.param_of(start);
    let a1 = curve.param_of(end);
    let sign = if same_sense { 1.0 } else { -1.0 };
    match curve {
        Curve::Conic { .. } => {
            let span = if closed {
                TAU
            } else {
                let d = (sign * (a1 - a0)).rem_euclid(TAU);
                if d == 0.0 {
                    TAU
                } else {
                    d
                }
            };
            Ok((a0, a0 + sign * span))
        }
        Curve::Spline(s) if closed => {
            let (d0, d1) = s.domain();
            Ok(if same_sense { (d0, d1) } else { (d1, d0) })
        }
        _ => {
            if closed || (a1 - a0) * sign <= 0.0 {
                return Err(EntityError::new(
                    id,
                    format!(
                        "the edge's vertices lie at parameters {a0} and {a1} of its curve, which disagrees with its sense (same_sense {same_sense})"
                    ),
                ));
            }
            Ok((a0, a1))
        }
    }
}
