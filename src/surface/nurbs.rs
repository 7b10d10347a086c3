//! NURBS surfaces and their exact split into rational Bézier pieces.

use super::{RationalBezierPatch, SurfaceError};
use glam::DVec4;
use patchtrace_model::check;

/// A NURBS surface of degree `(p, q)` over `count = (nu, nv)` control points.
///
/// Control points are homogeneous `(w·x, w·y, w·z, w)`, u fastest (index
/// `j·nu + i`). The parameter domain is `[U_p, U_nu] × [V_q, V_nv]`.
/// Unclamped knot vectors are clamped on construction by knot insertion, which
/// leaves the surface over its domain unchanged.
#[derive(Clone, Debug, PartialEq)]
pub struct NurbsSurface {
    degree: (usize, usize),
    count: (usize, usize),
    knots_u: Vec<f64>,
    knots_v: Vec<f64>,
    pts: Vec<DVec4>,
}

/// One rational Bézier piece of a NURBS surface with the NURBS parameter
/// rectangle it covers: piece parameter `s ∈ [0, 1]` maps to
/// `u = u_range.0 + s·(u_range.1 − u_range.0)`, likewise in v.
#[derive(Clone, Debug, PartialEq)]
pub struct BezierPiece {
    /// The piece as a Bézier patch over `[0, 1]²`.
    pub patch: RationalBezierPatch,
    /// Its u interval in the NURBS domain.
    pub u_range: (f64, f64),
    /// Its v interval in the NURBS domain.
    pub v_range: (f64, f64),
}

impl NurbsSurface {
    /// A NURBS surface from homogeneous control points.
    ///
    /// # Errors
    /// [`SurfaceError`] for a degree outside `1..=15`, fewer than `degree + 1`
    /// control points in a direction, a point count other than `nu·nv`, a knot
    /// vector of the wrong length, decreasing, non-finite, with a knot of
    /// multiplicity above `degree + 1` or an empty domain, and for non-finite
    /// points or weights ≤ 0.
    pub fn new(
        degree: (usize, usize),
        count: (usize, usize),
        knots_u: Vec<f64>,
        knots_v: Vec<f64>,
        homogeneous: Vec<DVec4>,
    ) -> Result<Self, SurfaceError> {
        let (p, q) = degree;
        let (nu, nv) = count;
        check::degree(p)?;
        check::degree(q)?;
        check::knots("u", &knots_u, p, nu)?;
        check::knots("v", &knots_v, q, nv)?;
        let want = nu.saturating_mul(nv);
        if homogeneous.len() != want {
            return Err(SurfaceError::PointCount {
                expected: want,
                found: homogeneous.len(),
            });
        }
        super::check_net(&homogeneous)?;
        let mut s = NurbsSurface {
            degree,
            count,
            knots_u,
            knots_v,
            pts: homogeneous,
        };
        s.clamp();
        Ok(s)
    }

    /// A NURBS surface from Euclidean points `[x, y, z, w]`.
    ///
    /// # Errors
    /// As [`NurbsSurface::new`].
    pub fn from_euclidean(
        degree: (usize, usize),
        count: (usize, usize),
        knots_u: Vec<f64>,
        knots_v: Vec<f64>,
        points: &[[f64; 4]],
    ) -> Result<Self, SurfaceError> {
        let h = super::homogenize(points)?;
        Self::new(degree, count, knots_u, knots_v, h)
    }

    /// Degrees `(p, q)`.
    pub fn degree(&self) -> (usize, usize) {
        self.degree
    }

    /// Control-point counts `(nu, nv)` (after clamping).
    pub fn count(&self) -> (usize, usize) {
        self.count
    }

    /// Knot vector in u (clamped).
    pub fn knots_u(&self) -> &[f64] {
        &self.knots_u
    }

    /// Knot vector in v (clamped).
    pub fn knots_v(&self) -> &[f64] {
        &self.knots_v
    }

    /// Homogeneous control points, u fastest.
    pub fn homogeneous_points(&self) -> &[DVec4] {
        &self.pts
    }

    /// The parameter domain `((u0, u1), (v0, v1))`.
    pub fn domain(&self) -> ((f64, f64), (f64, f64)) {
        let (p, q) = self.degree;
        let (nu, nv) = self.count;
        (
            (self.knots_u[p], self.knots_u[nu]),
            (self.knots_v[q], self.knots_v[nv]),
        )
    }

    /// Split into rational Bézier pieces by inserting every interior knot until
    /// its multiplicity equals the degree; pieces come v-span outer, u-span
    /// inner, each with its parameter rectangle in the NURBS domain.
    pub fn to_bezier(&self) -> Vec<BezierPiece> {
        let (p, q) = self.degree;
        let mut grid = Grid {
            nu: self.count.0,
            nv: self.count.1,
            pts: self.pts.clone(),
        };
        let mut ku = self.knots_u.clone();
        let mut kv = self.knots_v.clone();
        saturate_interior(&mut grid, &mut ku, p);
        grid.transpose();
        saturate_interior(&mut grid, &mut kv, q);
        grid.transpose();
        // With interior multiplicity ≥ degree, span [U_k, U_k+1) is the Bézier
        // segment on control points k−p ..= k.
        let spans = |k: &[f64], deg: usize, n: usize| -> Vec<usize> {
            (deg..n).filter(|&s| k[s] < k[s + 1]).collect()
        };
        let su = spans(&ku, p, grid.nu);
        let sv = spans(&kv, q, grid.nv);
        let mut out = Vec::with_capacity(su.len() * sv.len());
        for &b in &sv {
            for &a in &su {
                let mut pts = Vec::with_capacity((p + 1) * (q + 1));
                for j in (b - q)..=b {
                    for i in (a - p)..=a {
                        pts.push(grid.pts[j * grid.nu + i]);
                    }
                }
                let patch = RationalBezierPatch::new(p, q, pts)
                    .expect("knot insertion keeps weights positive and points finite");
                out.push(BezierPiece {
                    patch,
                    u_range: (ku[a], ku[a + 1]),
                    v_range: (kv[b], kv[b + 1]),
                });
            }
        }
        out
    }

    /// Clamp both knot vectors (no-op when already clamped).
    fn clamp(&mut self) {
        let (p, q) = self.degree;
        let mut grid = Grid {
            nu: self.count.0,
            nv: self.count.1,
            pts: std::mem::take(&mut self.pts),
        };
        clamp_both_ends(&mut grid, &mut self.knots_u, p);
        grid.transpose();
        clamp_both_ends(&mut grid, &mut self.knots_v, q);
        grid.transpose();
        self.count = (grid.nu, grid.nv);
        self.pts = grid.pts;
    }
}

/// Control points of a surface as rows of `nu` points, one row per v index;
/// knot insertion works along u and `transpose` turns v into u.
struct Grid {
    nu: usize,
    nv: usize,
    pts: Vec<DVec4>,
}

impl Grid {
    fn transpose(&mut self) {
        let mut t = Vec::with_capacity(self.pts.len());
        for i in 0..self.nu {
            for j in 0..self.nv {
                t.push(self.pts[j * self.nu + i]);
            }
        }
        self.pts = t;
        std::mem::swap(&mut self.nu, &mut self.nv);
    }

    /// Boehm's insertion of knot `t` (once) along u in every row.
    fn insert_knot(&mut self, knots: &mut Vec<f64>, deg: usize, t: f64) {
        let n = self.nu;
        // Span k with U_k ≤ t < U_k+1, kept inside [deg, n−1].
        let mut k = deg;
        while k + 1 < n && knots[k + 1] <= t {
            k += 1;
        }
        let mut out = Vec::with_capacity((n + 1) * self.nv);
        for j in 0..self.nv {
            let row = &self.pts[j * n..(j + 1) * n];
            for i in 0..=n {
                let q = if i + deg <= k {
                    row[i]
                } else if i > k {
                    row[i - 1]
                } else {
                    let a = (t - knots[i]) / (knots[i + deg] - knots[i]);
                    (1.0 - a) * row[i - 1] + a * row[i]
                };
                out.push(q);
            }
        }
        knots.insert(k + 1, t);
        self.pts = out;
        self.nu = n + 1;
    }
}

/// Insert every interior knot of the domain until its multiplicity is `deg`.
fn saturate_interior(g: &mut Grid, knots: &mut Vec<f64>, deg: usize) {
    let (a, b) = (knots[deg], knots[g.nu]);
    let mut interior: Vec<f64> = knots.iter().copied().filter(|&x| x > a && x < b).collect();
    interior.dedup();
    for t in interior {
        let m = knots.iter().filter(|&&x| x == t).count();
        for _ in m..deg {
            g.insert_knot(knots, deg, t);
        }
    }
}

/// Clamp the start of the knot vector, then the end (by reversing).
fn clamp_both_ends(g: &mut Grid, knots: &mut Vec<f64>, deg: usize) {
    clamp_start(g, knots, deg);
    reverse(g, knots);
    clamp_start(g, knots, deg);
    reverse(g, knots);
}

fn reverse(g: &mut Grid, knots: &mut [f64]) {
    knots.reverse();
    for k in knots.iter_mut() {
        *k = -*k;
    }
    for j in 0..g.nv {
        g.pts[j * g.nu..(j + 1) * g.nu].reverse();
    }
}

/// Make the first `deg + 1` knots equal to the domain start `U_deg`,
/// dropping the control points and knots before it.
fn clamp_start(g: &mut Grid, knots: &mut Vec<f64>, deg: usize) {
    let a = knots[deg];
    if knots[..=deg].iter().all(|&x| x == a) {
        return;
    }
    // Raise the multiplicity of a to deg: then the curve passes through the
    // control point just before the first copy of a.
    let m = knots.iter().filter(|&&x| x == a).count();
    for _ in m..deg {
        g.insert_knot(knots, deg, a);
    }
    let f = knots.iter().position(|&x| x == a).expect("a is a knot");
    let m = knots.iter().filter(|&&x| x == a).count();
    // With a of multiplicity m ≥ deg at positions f..f+m, the curve from a on
    // starts at control point f + m − deg − 1.
    let first = f + m - deg - 1;
    let after = f + m;
    let mut nk = vec![a; deg + 1];
    nk.extend_from_slice(&knots[after..]);
    let n_new = g.nu - first;
    let mut pts = Vec::with_capacity(n_new * g.nv);
    for j in 0..g.nv {
        pts.extend_from_slice(&g.pts[j * g.nu + first..(j + 1) * g.nu]);
    }
    g.pts = pts;
    g.nu = n_new;
    *knots = nk;
}
