//! B-spline curves of STEP as homogeneous splines: knots from
//! multiplicities (checked before anything is allocated from them),
//! evaluation, and the split into rational Bézier segments the trims are
//! made of. Points are homogeneous `[w·x, w·y, w·z, w]`; 2D curves have
//! `z = 0`.

use super::error::{EResult, EntityError};
use patchtrace_model::MAX_DEGREE;

/// A homogeneous point.
pub type H = [f64; 4];

/// A B-spline curve with homogeneous control points.
#[derive(Clone, Debug, PartialEq)]
pub struct Spline {
    /// Degree, `1..=15`.
    pub degree: usize,
    /// `points.len() + degree + 1` non-decreasing knots.
    pub knots: Vec<f64>,
    /// Homogeneous control points.
    pub points: Vec<H>,
}

/// A rational Bézier segment: homogeneous control points over a parameter
/// interval of its curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Bezier {
    /// The curve's parameter at the segment's start and end.
    pub range: (f64, f64),
    /// `degree + 1` homogeneous points.
    pub points: Vec<H>,
}

/// The full knot vector from STEP's distinct knots and multiplicities,
/// checked against `n` control points of degree `p` before it is built.
///
/// # Errors
/// A degree outside `1..=15`, lists of different lengths, a multiplicity
/// below 1 or above `p + 1`, knots that do not increase, or multiplicities
/// that do not add up to `n + p + 1`.
pub fn expand_knots(id: u64, p: i64, mults: &[i64], knots: &[f64], n: usize) -> EResult<Vec<f64>> {
    let err = |w: String| EntityError::new(id, w);
    if !(1..=MAX_DEGREE as i64).contains(&p) {
        return Err(err(format!(
            "degree {p} is outside the supported range 1..={MAX_DEGREE}"
        )));
    }
    let p = p as usize;
    if mults.len() != knots.len() {
        return Err(err(format!(
            "{} knot multiplicities for {} knots",
            mults.len(),
            knots.len()
        )));
    }
    let mut total: u64 = 0;
    for (k, &m) in mults.iter().enumerate() {
        if !(1..=p as i64 + 1).contains(&m) {
            return Err(err(format!(
                "knot multiplicity {m} (knot {}) is outside 1..={}",
                k + 1,
                p + 1
            )));
        }
        total += m as u64;
        if k > 0 && !(knots[k] > knots[k - 1]) {
            return Err(err(format!(
                "knots must increase: knot {} ({}) follows {}",
                k + 1,
                knots[k],
                knots[k - 1]
            )));
        }
    }
    if n < p + 1 {
        return Err(err(format!(
            "{n} control points are too few for degree {p} (at least {})",
            p + 1
        )));
    }
    if total != (n + p + 1) as u64 {
        return Err(err(format!(
            "the knot multiplicities add up to {total}, expected {} ({n} control points + degree {p} + 1)",
            n + p + 1
        )));
    }
    let mut out = Vec::with_capacity(n + p + 1);
    for (&m, &k) in mults.iter().zip(knots) {
        out.extend(std::iter::repeat_n(k, m as usize));
    }
    Ok(out)
}

/// `a + s·(b − a)` for homogeneous points.
pub fn lerp(a: H, b: H, s: f64) -> H {
    [
        a[0] + s * (b[0] - a[0]),
        a[1] + s * (b[1] - a[1]),
        a[2] + s * (b[2] - a[2]),
        a[3] + s * (b[3] - a[3]),
    ]
}

/// The Euclidean point of a homogeneous one.
pub fn euclid(h: H) -> [f64; 3] {
    [h[0] / h[3], h[1] / h[3], h[2] / h[3]]
}

/// Homogeneous form of a Euclidean point with weight `w`.
pub fn homogeneous(p: [f64; 3], w: f64) -> H {
    [p[0] * w, p[1] * w, p[2] * w, w]
}

impl Spline {
    /// The parameter range `[U_p, U_n]`.
    pub fn domain(&self) -> (f64, f64) {
        (self.knots[self.degree], self.knots[self.points.len()])
    }

    /// The homogeneous point at `t` (clamped to the domain), by de Boor.
    pub fn eval(&self, t: f64) -> H {
        let p = self.degree;
        let n = self.points.len();
        let (a, b) = self.domain();
        let t = t.clamp(a, b);
        // The span: knots[k] <= t < knots[k + 1], k in p..n.
        let mut k = p;
        while k + 1 < n && self.knots[k + 1] <= t {
            k += 1;
        }
        let mut d: Vec<H> = (0..=p).map(|j| self.points[k - p + j]).collect();
        for r in 1..=p {
            for j in (r..=p).rev() {
                let i = k - p + j;
                let lo = self.knots[i];
                let hi = self.knots[i + p + 1 - r];
                let s = if hi > lo { (t - lo) / (hi - lo) } else { 0.0 };
                d[j] = lerp(d[j - 1], d[j], s);
            }
        }
        d[p]
    }

    /// The curve as rational Bézier segments over its domain, in order
    /// (every interior knot inserted to multiplicity `p`).
    pub fn beziers(&self) -> Vec<Bezier> {
        let p = self.degree;
        let mut knots = self.knots.clone();
        let mut points = self.points.clone();
        let (a, b) = self.domain();
        // Distinct knot values strictly inside the domain, and the ends.
        let mut values: Vec<f64> = knots
            .iter()
            .copied()
            .filter(|&k| k >= a && k <= b)
            .collect();
        values.dedup();
        for &u in &values {
            let target = if u == a || u == b { p + 1 } else { p };
            loop {
                let mult = knots.iter().filter(|&&k| k == u).count();
                if mult >= target {
                    break;
                }
                insert_knot(&mut knots, &mut points, p, u);
            }
        }
        // Each segment starts at the last copy of its start knot's run.
        let mut out = Vec::new();
        for w in values.windows(2) {
            let (u0, u1) = (w[0], w[1]);
            // Index of the last knot equal to u0: the segment's points
            // start p before it.
            let last = knots.iter().rposition(|&k| k == u0).unwrap_or(p);
            let first_point = last.saturating_sub(p);
            if first_point + p < points.len() {
                out.push(Bezier {
                    range: (u0, u1),
                    points: points[first_point..=first_point + p].to_vec(),
                });
            }
        }
        out
    }
}

/// Insert knot `u` once (Boehm), in the domain's interior or at an end.
fn insert_knot(knots: &mut Vec<f64>, points: &mut Vec<H>, p: usize, u: f64) {
    // The span k: knots[k] <= u < knots[k + 1] (u at the end: the last
    // non-empty span).
    let n = points.len();
    let mut k = p;
    while k + 1 < n && knots[k + 1] <= u {
        k += 1;
    }
    let mut new_points = Vec::with_capacity(n + 1);
    for i in 0..=n {
        let q = if i + p <= k {
            points[i]
        } else if i > k {
            points[i - 1]
        } else {
            let lo = knots[i];
            let hi = knots[i + p];
            let s = if hi > lo { (u - lo) / (hi - lo) } else { 0.0 };
            lerp(points[i - 1], points[i], s)
        };
        new_points.push(q);
    }
    knots.insert(k + 1, u);
    *points = new_points;
}

/// A Bézier segment's homogeneous point at local `s ∈ [0, 1]`.
#[cfg(test)]
pub fn bezier_eval(points: &[H], s: f64) -> H {
    let mut d = points.to_vec();
    for r in 1..d.len() {
        for j in 0..d.len() - r {
            d[j] = lerp(d[j], d[j + 1], s);
        }
    }
    d[0]
}

/// The part of a Bézier segment over local `[s0, s1]` (`s1 < s0`
/// reverses it), by two de Casteljau splits.
pub fn bezier_sub(points: &[H], s0: f64, s1: f64) -> Vec<H> {
    let (lo, hi, rev) = if s0 <= s1 {
        (s0, s1, false)
    } else {
        (s1, s0, true)
    };
    // Right part from lo, then its left part up to hi.
    let right = split(points, lo).1;
    let t = if lo < 1.0 {
        (hi - lo) / (1.0 - lo)
    } else {
        0.0
    };
    let mut mid = split(&right, t.clamp(0.0, 1.0)).0;
    if rev {
        mid.reverse();
    }
    mid
}

/// Split at `s`: the left and right control points.
fn split(points: &[H], s: f64) -> (Vec<H>, Vec<H>) {
    let n = points.len();
    let mut d = points.to_vec();
    let mut left = vec![d[0]];
    let mut right = vec![d[n - 1]];
    for r in 1..n {
        for j in 0..n - r {
            d[j] = lerp(d[j], d[j + 1], s);
        }
        left.push(d[0]);
        right.push(d[n - 1 - r]);
    }
    right.reverse();
    (left, right)
}

/// The segments of `beziers` (consecutive, increasing ranges) covering the
/// curve from `t0` to `t1`, in travel order (reversed when `t1 < t0`).
pub fn bezier_range(beziers: &[Bezier], t0: f64, t1: f64) -> Vec<Vec<H>> {
    let (lo, hi) = if t0 <= t1 { (t0, t1) } else { (t1, t0) };
    let mut out = Vec::new();
    for b in beziers {
        let (a, c) = b.range;
        if c <= lo || a >= hi || c <= a {
            continue;
        }
        let s0 = ((lo.max(a) - a) / (c - a)).clamp(0.0, 1.0);
        let s1 = ((hi.min(c) - a) / (c - a)).clamp(0.0, 1.0);
        if s1 > s0 {
            out.push(bezier_sub(&b.points, s0, s1));
        }
    }
    if t1 < t0 {
        out.reverse();
        for seg in &mut out {
            seg.reverse();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_spline() -> Spline {
        // A cubic with an interior double knot, rational.
        Spline {
            degree: 3,
            knots: vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 2.5, 2.5, 2.5, 2.5],
            points: vec![
                homogeneous([0.0, 0.0, 0.0], 1.0),
                homogeneous([1.0, 2.0, 0.5], 2.0),
                homogeneous([2.0, -1.0, 1.0], 0.5),
                homogeneous([3.0, 1.0, 0.0], 1.0),
                homogeneous([4.0, 3.0, 2.0], 1.5),
                homogeneous([5.0, 0.0, 1.0], 1.0),
            ],
        }
    }

    #[test]
    fn bezier_segments_trace_the_spline() {
        let s = sample_spline();
        let segs = s.beziers();
        assert_eq!(segs.len(), 2);
        for b in &segs {
            for k in 0..=10 {
                let f = k as f64 / 10.0;
                let t = b.range.0 + f * (b.range.1 - b.range.0);
                let (p, q) = (euclid(s.eval(t)), euclid(bezier_eval(&b.points, f)));
                for i in 0..3 {
                    assert!((p[i] - q[i]).abs() < 1e-12, "{t}: {p:?} {q:?}");
                }
            }
        }
        // A sub-range, reversed, starts and ends where the spline is.
        let part = bezier_range(&segs, 2.0, 0.5);
        assert_eq!(part.len(), 2);
        let start = euclid(part[0][0]);
        let end = euclid(*part[1].last().unwrap());
        let (a, b) = (euclid(s.eval(2.0)), euclid(s.eval(0.5)));
        for i in 0..3 {
            assert!((start[i] - a[i]).abs() < 1e-12 && (end[i] - b[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn knots_are_checked_before_they_are_built() {
        assert_eq!(
            expand_knots(1, 2, &[3, 3], &[0.0, 1.0], 3).unwrap(),
            vec![0.0, 0.0, 0.0, 1.0, 1.0, 1.0]
        );
        let e = expand_knots(7, 2, &[3, 1_000_000_000_000], &[0.0, 1.0], 3).unwrap_err();
        assert_eq!(e.id, 7);
        assert!(e.what.contains("outside 1..=3"), "{}", e.what);
        assert!(expand_knots(7, 2, &[3, 2], &[0.0, 1.0], 3)
            .unwrap_err()
            .what
            .contains("add up to 5"));
        assert!(expand_knots(7, 2, &[3, 3], &[1.0, 1.0], 3)
            .unwrap_err()
            .what
            .contains("increase"));
        assert!(expand_knots(7, 0, &[1], &[1.0], 3)
            .unwrap_err()
            .what
            .contains("degree 0"));
    }
}
