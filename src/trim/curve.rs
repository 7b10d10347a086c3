//! Trim curves as rational Bézier segments in the `(u, v)` plane: the split
//! of a clamped B-spline into its segments, de Casteljau halving, and
//! evaluation.
//!
//! Points are homogeneous `(w·u, w·v, w)` with `w > 0`, so every segment and
//! every half of one lies in the convex hull of its Euclidean control
//! points: the bound the flattening rests on.

use glam::{DVec2, DVec3};
use patchtrace_model::TrimCurveData;

/// One rational Bézier segment of a trim curve.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Segment {
    /// `degree + 1` homogeneous points `(w·u, w·v, w)`.
    pub points: Vec<DVec3>,
}

impl Segment {
    /// The Euclidean control point `i`.
    #[inline]
    pub fn euclid(&self, i: usize) -> DVec2 {
        euclid(self.points[i])
    }

    /// The first point of the segment (its first control point).
    pub fn start(&self) -> DVec2 {
        self.euclid(0)
    }

    /// The last point of the segment (its last control point).
    pub fn end(&self) -> DVec2 {
        self.euclid(self.points.len() - 1)
    }
}

/// The Euclidean point of homogeneous `h`.
#[inline]
pub(super) fn euclid(h: DVec3) -> DVec2 {
    DVec2::new(h.x / h.z, h.y / h.z)
}

/// The point at `t` of the segment with homogeneous points `pts` (de
/// Casteljau; exact at `t = 0` and `t = 1`).
#[cfg(test)]
pub(super) fn eval(pts: &[DVec3], t: f64) -> DVec2 {
    if t == 0.0 {
        return euclid(pts[0]);
    }
    if t == 1.0 {
        return euclid(pts[pts.len() - 1]);
    }
    let mut b: Vec<DVec3> = pts.to_vec();
    let n = b.len();
    for r in 1..n {
        for i in 0..n - r {
            b[i] = b[i].lerp(b[i + 1], t);
        }
    }
    euclid(b[0])
}

/// Split `pts` at `t = ½` into its two halves, written to `left` and
/// `right` (both `pts.len()` long). The halves share their joint bit for
/// bit.
pub(super) fn halve(pts: &[DVec3], left: &mut [DVec3], right: &mut [DVec3]) {
    let n = pts.len();
    let mut level = [DVec3::ZERO; MAX_POINTS];
    level[..n].copy_from_slice(pts);
    // Level r of the pyramid has n − r points: its first is left[r], its
    // last right[n − 1 − r].
    for r in 0..n {
        left[r] = level[0];
        right[n - 1 - r] = level[n - 1 - r];
        for i in 0..n - 1 - r {
            level[i] = 0.5 * (level[i] + level[i + 1]);
        }
    }
}

/// Most control points of a segment: degree 15.
pub(super) const MAX_POINTS: usize = patchtrace_model::MAX_DEGREE + 1;

/// The rational Bézier segments of `curve` (one for a curve without knots),
/// in order. `curve` must be valid (see
/// [`patchtrace_model::trim::validate_trim`]): clamped knots, weights > 0.
pub(super) fn segments(curve: &TrimCurveData) -> Vec<Segment> {
    let p = curve.degree;
    let mut pts: Vec<DVec3> = curve
        .points
        .iter()
        .map(|q| DVec3::new(q[0] * q[2], q[1] * q[2], q[2]))
        .collect();
    let Some(knots) = &curve.knots else {
        return vec![Segment { points: pts }];
    };
    let mut knots = knots.clone();
    // Insert every interior knot until its multiplicity is the degree: then
    // span k's Bézier points are P[k−p ..= k].
    let interior: Vec<f64> = {
        let mut v: Vec<f64> = knots[p + 1..knots.len() - p - 1].to_vec();
        v.dedup();
        v
    };
    for t in interior {
        loop {
            let mult = knots.iter().filter(|&&x| x == t).count();
            if mult >= p {
                break;
            }
            insert_knot(&mut knots, &mut pts, p, t);
        }
    }
    let n = pts.len();
    let mut out = Vec::new();
    for k in p..n {
        if knots[k] < knots[k + 1] {
            out.push(Segment {
                points: pts[k - p..=k].to_vec(),
            });
        }
    }
    out
}

/// Boehm's insertion of knot `t` (inside the domain) once.
fn insert_knot(knots: &mut Vec<f64>, pts: &mut Vec<DVec3>, p: usize, t: f64) {
    // The span: knots[k] <= t < knots[k + 1].
    let k = (p..pts.len()).rev().find(|&k| knots[k] <= t).unwrap_or(p);
    let mut q = Vec::with_capacity(pts.len() + 1);
    for i in 0..=pts.len() {
        let point = if i + p <= k {
            pts[i]
        } else if i > k {
            pts[i - 1]
        } else {
            let a = (t - knots[i]) / (knots[i + p] - knots[i]);
            pts[i - 1].lerp(pts[i], a)
        };
        q.push(point);
    }
    *pts = q;
    knots.insert(k + 1, t);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A quarter circle, rational quadratic, from (1, 0) to (0, 1).
    fn quarter() -> Vec<DVec3> {
        let w = std::f64::consts::FRAC_1_SQRT_2;
        vec![
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(w, w, w),
            DVec3::new(0.0, 1.0, 1.0),
        ]
    }

    #[test]
    fn halves_stay_on_the_curve() {
        let q = quarter();
        let (mut l, mut r) = (vec![DVec3::ZERO; 3], vec![DVec3::ZERO; 3]);
        halve(&q, &mut l, &mut r);
        assert_eq!(l[0], q[0]);
        assert_eq!(r[2], q[2]);
        assert_eq!(l[2], r[0]);
        for t in [0.0, 0.3, 0.5, 0.9] {
            for half in [&l, &r] {
                let p = eval(half, t);
                assert!((p.length() - 1.0).abs() < 1e-15, "{p}");
            }
        }
        // The joint is the middle of the whole curve.
        assert!((euclid(l[2]) - eval(&q, 0.5)).length() < 1e-15);
    }

    #[test]
    fn splines_split_into_segments_that_agree_with_de_boor() {
        // A cubic with interior knots, evaluated by de Boor at many t, must
        // lie on one of its Bézier segments at the matching parameter.
        let curve = TrimCurveData {
            degree: 3,
            points: vec![
                [0.1, 0.1, 1.0],
                [0.5, 0.0, 2.0],
                [0.9, 0.2, 1.0],
                [0.8, 0.7, 0.5],
                [0.4, 0.9, 1.0],
                [0.1, 0.6, 1.5],
            ],
            knots: Some(vec![0.0, 0.0, 0.0, 0.0, 0.4, 0.7, 1.0, 1.0, 1.0, 1.0]),
        };
        let segs = segments(&curve);
        assert_eq!(segs.len(), 3);
        let spans = [(0.0, 0.4), (0.4, 0.7), (0.7, 1.0)];
        for (s, &(a, b)) in segs.iter().zip(&spans) {
            for k in 0..=10 {
                let t = a + (b - a) * k as f64 / 10.0;
                let want = de_boor(&curve, t);
                let got = eval(&s.points, (t - a) / (b - a));
                assert!((want - got).length() < 1e-13, "t {t}: {want} vs {got}");
            }
        }
        assert!((segs[0].start() - DVec2::new(0.1, 0.1)).length() < 1e-16);
        assert!((segs[2].end() - DVec2::new(0.1, 0.6)).length() < 1e-16);
    }

    /// Rational de Boor, independent of knot insertion.
    fn de_boor(c: &TrimCurveData, t: f64) -> DVec2 {
        let p = c.degree;
        let u = c.knots.as_ref().unwrap();
        let n = c.points.len();
        let k = if t >= u[n] {
            n - 1
        } else {
            (p..n).rev().find(|&k| u[k] <= t).unwrap()
        };
        let mut d: Vec<DVec3> = (0..=p)
            .map(|j| {
                let q = c.points[j + k - p];
                DVec3::new(q[0] * q[2], q[1] * q[2], q[2])
            })
            .collect();
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = j + k - p;
                let a = (t - u[i]) / (u[i + p + 1 - r] - u[i]);
                d[j] = d[j - 1].lerp(d[j], a);
            }
        }
        euclid(d[p])
    }
}
