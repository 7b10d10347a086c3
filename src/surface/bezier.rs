//! Rational tensor-product Bézier patches.

use super::bernstein::{restrict_strided, split_strided, BernsteinBasis, MAX_ORDER};
use super::SurfaceError;
use crate::geometry::Aabb;
use glam::{DVec3, DVec4};
use patchtrace_model::check;

/// A rational tensor-product Bézier patch of degree `(n, m)`, `1 ≤ n, m ≤ 15`.
///
/// Control points are stored homogeneous, `(w·x, w·y, w·z, w)`, with every
/// weight `w > 0`; point `(i, j)` (i along u, j along v) is at index
/// `j·(n+1) + i`, the order of the patch file and of glTF `extras`.
///
/// ```
/// use glam::DVec3;
/// use patchtrace::surface::RationalBezierPatch;
/// // A bilinear patch: the unit square in the z = 0 plane.
/// let p = RationalBezierPatch::from_points(1, 1, &[
///     DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0),
///     DVec3::new(0.0, 1.0, 0.0), DVec3::new(1.0, 1.0, 0.0),
/// ]).unwrap();
/// assert_eq!(p.eval(0.5, 0.25), DVec3::new(0.5, 0.25, 0.0));
/// assert_eq!(p.normal(0.3, 0.3), DVec3::Z);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct RationalBezierPatch {
    nu: usize,
    nv: usize,
    pts: Vec<DVec4>,
    /// All weights are the same number (a polynomial patch): evaluation can
    /// skip the weight lane and the quotient rule.
    equal_weights: bool,
    /// [`RationalBezierPatch::magnitude_bound`] of `pts`.
    magnitude: f64,
}

/// The largest homogeneous coordinate over the smallest weight.
fn magnitude_bound(pts: &[DVec4]) -> f64 {
    let (mut x, mut w) = (0.0f64, f64::INFINITY);
    for h in pts {
        x = x.max(h.truncate().abs().max_element());
        w = w.min(h.w);
    }
    x / w
}

/// Whether every weight of a net is the first one, exactly.
fn equal_weights(pts: &[DVec4]) -> bool {
    pts.iter().all(|h| h.w == pts[0].w)
}

/// Position and partial derivatives of a surface at one parameter point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceDerivatives {
    /// `P(u, v)`.
    pub p: DVec3,
    /// `∂P/∂u`.
    pub du: DVec3,
    /// `∂P/∂v`.
    pub dv: DVec3,
    /// `∂²P/∂u²`.
    pub duu: DVec3,
    /// `∂²P/∂u∂v`.
    pub duv: DVec3,
    /// `∂²P/∂v²`.
    pub dvv: DVec3,
}

impl RationalBezierPatch {
    /// A patch from homogeneous control points `(w·x, w·y, w·z, w)`.
    ///
    /// # Errors
    /// [`SurfaceError`] when a degree is outside `1..=15`, the point count is not
    /// `(n+1)(m+1)`, a coordinate is not finite, or a weight is not positive.
    pub fn new(
        degree_u: usize,
        degree_v: usize,
        homogeneous: Vec<DVec4>,
    ) -> Result<Self, SurfaceError> {
        check::degree(degree_u)?;
        check::degree(degree_v)?;
        let want = (degree_u + 1) * (degree_v + 1);
        if homogeneous.len() != want {
            return Err(SurfaceError::PointCount {
                expected: want,
                found: homogeneous.len(),
            });
        }
        super::check_net(&homogeneous)?;
        Ok(RationalBezierPatch {
            nu: degree_u,
            nv: degree_v,
            equal_weights: equal_weights(&homogeneous),
            magnitude: magnitude_bound(&homogeneous),
            pts: homogeneous,
        })
    }

    /// A patch from Euclidean points `[x, y, z, w]` (not premultiplied), the
    /// form used by the file formats.
    ///
    /// # Errors
    /// As [`RationalBezierPatch::new`]; the weight is checked before it is
    /// multiplied in.
    pub fn from_euclidean(
        degree_u: usize,
        degree_v: usize,
        points: &[[f64; 4]],
    ) -> Result<Self, SurfaceError> {
        let h = super::homogenize(points)?;
        Self::new(degree_u, degree_v, h)
    }

    /// A polynomial (all weights 1) patch.
    ///
    /// # Errors
    /// As [`RationalBezierPatch::new`].
    pub fn from_points(
        degree_u: usize,
        degree_v: usize,
        points: &[DVec3],
    ) -> Result<Self, SurfaceError> {
        Self::new(
            degree_u,
            degree_v,
            points.iter().map(|p| p.extend(1.0)).collect(),
        )
    }

    /// Degrees `(n, m)`.
    #[inline]
    pub fn degree(&self) -> (usize, usize) {
        (self.nu, self.nv)
    }

    /// The homogeneous control points, u fastest.
    #[inline]
    pub fn homogeneous_points(&self) -> &[DVec4] {
        &self.pts
    }

    /// Homogeneous control point `(i, j)`.
    ///
    /// # Panics
    /// When `i > n` or `j > m`.
    #[inline]
    pub fn control_point(&self, i: usize, j: usize) -> DVec4 {
        assert!(
            i <= self.nu && j <= self.nv,
            "control point index out of range"
        );
        self.pts[j * (self.nu + 1) + i]
    }

    /// Euclidean position of control point `(i, j)`.
    ///
    /// # Panics
    /// When `i > n` or `j > m`.
    #[inline]
    pub fn euclidean_point(&self, i: usize, j: usize) -> DVec3 {
        let h = self.control_point(i, j);
        h.truncate() / h.w
    }

    /// Euclidean positions and weights of all control points, `[x, y, z, w]`.
    pub fn euclidean_points(&self) -> Vec<[f64; 4]> {
        self.pts
            .iter()
            .map(|h| {
                let p = h.truncate() / h.w;
                [p.x, p.y, p.z, h.w]
            })
            .collect()
    }

    /// Smallest and largest weight.
    pub fn weight_range(&self) -> (f64, f64) {
        self.pts
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), p| {
                (lo.min(p.w), hi.max(p.w))
            })
    }

    /// Homogeneous point `Σ B_i(u) B_j(v) P_ij`.
    #[inline]
    pub fn eval_homogeneous(&self, u: f64, v: f64) -> DVec4 {
        // The common degrees get loops unrolled for their size.
        match (self.nu, self.nv) {
            (1, 1) => return self.eval_homogeneous_fixed::<2, 2>(u, v),
            (2, 2) => return self.eval_homogeneous_fixed::<3, 3>(u, v),
            (3, 3) => return self.eval_homogeneous_fixed::<4, 4>(u, v),
            _ => {}
        }
        let bu = BernsteinBasis::values(self.nu, u);
        let bv = BernsteinBasis::values(self.nv, v);
        let mut h = DVec4::ZERO;
        for j in 0..=self.nv {
            let row = &self.pts[j * (self.nu + 1)..(j + 1) * (self.nu + 1)];
            let mut r = DVec4::ZERO;
            for i in 0..=self.nu {
                r += bu[i] * row[i];
            }
            h += bv[j] * r;
        }
        h
    }

    /// [`RationalBezierPatch::eval_homogeneous`] for orders known at compile
    /// time: the same sums in the same order.
    #[inline(always)]
    fn eval_homogeneous_fixed<const OU: usize, const OV: usize>(&self, u: f64, v: f64) -> DVec4 {
        let bu = BernsteinBasis::values_fixed::<OU>(u);
        let bv = BernsteinBasis::values_fixed::<OV>(v);
        let pts = &self.pts[..OU * OV];
        let mut h = DVec4::ZERO;
        for j in 0..OV {
            let mut r = DVec4::ZERO;
            for i in 0..OU {
                r += bu[i] * pts[j * OU + i];
            }
            h += bv[j] * r;
        }
        h
    }

    /// The surface point `P(u, v)`.
    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> DVec3 {
        let h = self.eval_homogeneous(u, v);
        h.truncate() / h.w
    }

    /// Position with first and second partial derivatives (quotient rule on the
    /// homogeneous form).
    pub fn derivatives(&self, u: f64, v: f64) -> SurfaceDerivatives {
        let bu = BernsteinBasis::new(self.nu, u);
        let bv = BernsteinBasis::new(self.nv, v);
        // Homogeneous sums H, H_u, H_v, H_uu, H_uv, H_vv.
        let (mut h, mut hu, mut hv, mut huu, mut huv, mut hvv) = (
            DVec4::ZERO,
            DVec4::ZERO,
            DVec4::ZERO,
            DVec4::ZERO,
            DVec4::ZERO,
            DVec4::ZERO,
        );
        for j in 0..=self.nv {
            let row = &self.pts[j * (self.nu + 1)..(j + 1) * (self.nu + 1)];
            let (mut r0, mut r1, mut r2) = (DVec4::ZERO, DVec4::ZERO, DVec4::ZERO);
            for i in 0..=self.nu {
                r0 += bu.b[i] * row[i];
                r1 += bu.d1[i] * row[i];
                r2 += bu.d2[i] * row[i];
            }
            h += bv.b[j] * r0;
            hu += bv.b[j] * r1;
            huu += bv.b[j] * r2;
            hv += bv.d1[j] * r0;
            huv += bv.d1[j] * r1;
            hvv += bv.d2[j] * r0;
        }
        let w = h.w;
        let p = h.truncate() / w;
        let du = (hu.truncate() - hu.w * p) / w;
        let dv = (hv.truncate() - hv.w * p) / w;
        let duu = (huu.truncate() - 2.0 * hu.w * du - huu.w * p) / w;
        let dvv = (hvv.truncate() - 2.0 * hv.w * dv - hvv.w * p) / w;
        let duv = (huv.truncate() - hu.w * dv - hv.w * du - huv.w * p) / w;
        SurfaceDerivatives {
            p,
            du,
            dv,
            duu,
            duv,
            dvv,
        }
    }

    /// Position and first derivatives only (what Newton's method needs).
    #[inline]
    pub fn first_derivatives(&self, u: f64, v: f64) -> (DVec3, DVec3, DVec3) {
        // The common degrees get loops unrolled for their size.
        match (self.nu, self.nv) {
            (1, 1) => return self.first_derivatives_fixed::<2, 2>(u, v),
            (2, 2) => return self.first_derivatives_fixed::<3, 3>(u, v),
            (3, 3) => return self.first_derivatives_fixed::<4, 4>(u, v),
            _ => {}
        }
        let (bu, du) = BernsteinBasis::values_and_derivatives(self.nu, u);
        let (bv, dv) = BernsteinBasis::values_and_derivatives(self.nv, v);
        let (mut h, mut hu, mut hv) = (DVec4::ZERO, DVec4::ZERO, DVec4::ZERO);
        for (j, row) in self.pts.chunks_exact(self.nu + 1).enumerate() {
            let (mut r0, mut r1) = (DVec4::ZERO, DVec4::ZERO);
            for (i, q) in row.iter().enumerate() {
                r0 += bu[i] * *q;
                r1 += du[i] * *q;
            }
            h += bv[j] * r0;
            hu += bv[j] * r1;
            hv += dv[j] * r0;
        }
        let w = h.w;
        let p = h.truncate() / w;
        (
            (p),
            (hu.truncate() - hu.w * p) / w,
            (hv.truncate() - hv.w * p) / w,
        )
    }

    /// [`RationalBezierPatch::first_derivatives`] for orders known at
    /// compile time: the same sums in the same order.
    #[inline(always)]
    fn first_derivatives_fixed<const OU: usize, const OV: usize>(
        &self,
        u: f64,
        v: f64,
    ) -> (DVec3, DVec3, DVec3) {
        let (bu, du) = BernsteinBasis::values_and_derivatives_fixed::<OU>(u);
        let (bv, dv) = BernsteinBasis::values_and_derivatives_fixed::<OV>(v);
        let pts = &self.pts[..OU * OV];
        let basis = (&bu, &du, &bv, &dv);
        if self.equal_weights {
            // A polynomial patch: P = Σ B·x / w with one w, and the weight
            // sums are w·Σ B = w (derivatives: 0), so no quotient rule.
            let (h, hu, hv) = tensor_sums::<OU, OV, 3>(pts, basis, |q| [q.x, q.y, q.z]);
            let inv_w = 1.0 / pts[0].w;
            return (
                DVec3::from(h) * inv_w,
                DVec3::from(hu) * inv_w,
                DVec3::from(hv) * inv_w,
            );
        }
        let (h, hu, hv) = tensor_sums::<OU, OV, 4>(pts, basis, |q| q.to_array());
        let (h, hu, hv) = (DVec4::from(h), DVec4::from(hu), DVec4::from(hv));
        let w = h.w;
        let p = h.truncate() / w;
        (
            p,
            (hu.truncate() - hu.w * p) / w,
            (hv.truncate() - hv.w * p) / w,
        )
    }

    /// The unit normal `∂P/∂u × ∂P/∂v / |…|`, defined everywhere.
    ///
    /// Where the cross product vanishes (a collapsed edge or a pole, like the
    /// teapot's knob and bottom) the normal is its limit from inside the patch:
    /// first-order expansion `N(u, v + s) ≈ s·∂N/∂v` across a collapsed u-edge
    /// (and likewise in u), then, for doubly degenerate points, the normal a
    /// short step towards the patch centre.
    pub fn normal(&self, u: f64, v: f64) -> DVec3 {
        self.point_and_normal(u, v).3
    }

    /// The surface point, its first derivatives and the unit normal
    /// ([`RationalBezierPatch::normal`]) from one evaluation where the
    /// surface is regular (nearly everywhere): what a hit's shading needs.
    ///
    /// ```
    /// use glam::DVec3;
    /// use patchtrace::surface::RationalBezierPatch;
    /// let p = RationalBezierPatch::from_points(1, 1, &[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 0.0)]).unwrap();
    /// let (x, du, dv, n) = p.point_and_normal(0.5, 0.25);
    /// assert!((x - DVec3::new(0.5, 0.25, 0.0)).length() < 1e-15);
    /// assert_eq!((du, dv, n), (DVec3::X, DVec3::Y, DVec3::Z));
    /// ```
    pub fn point_and_normal(&self, u: f64, v: f64) -> (DVec3, DVec3, DVec3, DVec3) {
        // Regular points need only first derivatives, and no bounds: the
        // patch's squared size is at most 12·magnitude², so a cross product
        // past that test passes the exact one below.
        let (p, du, dv) = self.first_derivatives(u, v);
        let n = du.cross(dv);
        let big2 = 12.0 * self.magnitude * self.magnitude;
        if n.length_squared() > 1e-20 * big2 * big2 {
            return (p, du, dv, n.normalize());
        }
        (p, du, dv, self.degenerate_normal(u, v))
    }

    /// [`RationalBezierPatch::normal`] where `∂P/∂u × ∂P/∂v` is too small to
    /// trust (rare, out of line).
    #[cold]
    #[inline(never)]
    fn degenerate_normal(&self, u: f64, v: f64) -> DVec3 {
        let d = self.derivatives(u, v);
        let n = d.du.cross(d.dv);
        let scale2 = self.size_squared();
        // Degenerate when the cross product is negligible against the patch's
        // own size; the threshold is relative, never a world-space epsilon.
        let tiny = 1e-20 * scale2 * scale2;
        if n.length_squared() > tiny {
            return n.normalize();
        }
        // Limit across a collapsed edge: sign chosen so s points inwards.
        let su = if u < 0.5 { 1.0 } else { -1.0 };
        let sv = if v < 0.5 { 1.0 } else { -1.0 };
        let nv = sv * (d.duv.cross(d.dv) + d.du.cross(d.dvv));
        let nu = su * (d.duu.cross(d.dv) + d.du.cross(d.duv));
        let lim = nu + nv;
        if lim.length_squared() > tiny {
            return lim.normalize();
        }
        // Last resort: step towards the centre until the normal is regular.
        for step in [1e-7, 1e-5, 1e-3, 1e-1, 0.5] {
            let uu = u + step * (0.5 - u);
            let vv = v + step * (0.5 - v);
            let (_, a, b) = self.first_derivatives(uu, vv);
            let m = a.cross(b);
            if m.length_squared() > tiny {
                return m.normalize();
            }
        }
        // A patch collapsed to a curve or point has no normal; any unit vector
        // keeps shading finite.
        DVec3::Z
    }

    /// Squared diagonal of the control-net bounds (the patch's own scale).
    fn size_squared(&self) -> f64 {
        let e = self.bounds().extent();
        e.length_squared().max(f64::MIN_POSITIVE)
    }

    /// An upper bound on every coordinate's magnitude over the patch: the
    /// largest homogeneous coordinate over the smallest weight, computed
    /// when the patch is made (Newton's residual test reads it on every
    /// converged root).
    ///
    /// ```
    /// use patchtrace::surface::RationalBezierPatch;
    /// let p = RationalBezierPatch::from_euclidean(1, 1, &[
    ///     [0.0, 0.0, 0.0, 1.0], [2.0, 0.0, 0.0, 1.0],
    ///     [0.0, -3.0, 0.0, 1.0], [2.0, 1.0, 0.0, 1.0],
    /// ]).unwrap();
    /// assert!(p.magnitude_bound() >= p.bounds().max_abs());
    /// ```
    pub fn magnitude_bound(&self) -> f64 {
        self.magnitude
    }

    /// Whether every weight is the same (a polynomial patch, whose second
    /// derivatives are bounded by its net: see
    /// [`RationalBezierPatch::taylor_bound`]).
    ///
    /// ```
    /// use patchtrace::surface::RationalBezierPatch;
    /// let flat = [[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0],
    ///             [0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 2.0]];
    /// assert!(!RationalBezierPatch::from_euclidean(1, 1, &flat).unwrap().is_polynomial());
    /// ```
    pub fn is_polynomial(&self) -> bool {
        self.equal_weights
    }

    /// For a polynomial patch, a bound `c` on the remainder of its first-order
    /// Taylor expansion: `|P(u + a, v + b) − P(u, v) − a·∂P/∂u − b·∂P/∂v| ≤
    /// c·(|a| + |b|)²` over the patch. Each second partial derivative is a
    /// Bézier net of second differences of the control points scaled by
    /// `n(n−1)`, `nm` or `m(m−1)`, each difference at most `4·√3·magnitude`
    /// long (the magnitude bounds coordinates, not lengths), so the integral
    /// form of the remainder is at most `½·4·√3·magnitude·max(n(n−1), nm,
    /// m(m−1))·(|a| + |b|)²`. `None` for a rational patch, whose weights can
    /// make the second derivatives far larger.
    ///
    /// ```
    /// use patchtrace::surface::RationalBezierPatch;
    /// // A bilinear saddle P = (u, v, uv): the remainder is a·b exactly.
    /// let p = RationalBezierPatch::from_euclidean(1, 1, &[
    ///     [0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0],
    ///     [0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 1.0, 1.0],
    /// ]).unwrap();
    /// let c = p.taylor_bound().unwrap();
    /// let (a, b) = (0.25, 0.5);
    /// let (x, du, dv) = p.first_derivatives(0.25, 0.25);
    /// let r = (p.eval(0.5, 0.75) - x - a * du - b * dv).length();
    /// assert!(r <= c * (a + b) * (a + b));
    /// ```
    pub fn taylor_bound(&self) -> Option<f64> {
        let (n, m) = (self.nu as f64, self.nv as f64);
        let k = (n * (n - 1.0)).max(n * m).max(m * (m - 1.0));
        self.equal_weights
            .then_some(2.0 * 3f64.sqrt() * self.magnitude * k)
    }

    /// Axis-aligned bounds of the Euclidean control points; they contain the
    /// patch because all weights are positive.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(self.pts.iter().map(|h| h.truncate() / h.w))
    }

    /// De Casteljau split at `u = t`: the pieces over `[0, t]` and `[t, 1]`,
    /// each reparametrised to `[0, 1]`.
    pub fn split_u(&self, t: f64) -> (Self, Self) {
        let mut left = self.pts.clone();
        let mut right = self.pts.clone();
        let mut tmp = [DVec4::ZERO; MAX_ORDER];
        let w = self.nu + 1;
        for j in 0..=self.nv {
            split_strided(&mut left, j * w, 1, self.nu, t, &mut tmp);
            right[j * w..(j + 1) * w].copy_from_slice(&tmp[..w]);
        }
        (self.with_points(left), self.with_points(right))
    }

    /// De Casteljau split at `v = t`.
    pub fn split_v(&self, t: f64) -> (Self, Self) {
        let mut left = self.pts.clone();
        let mut right = self.pts.clone();
        let mut tmp = [DVec4::ZERO; MAX_ORDER];
        let w = self.nu + 1;
        for i in 0..=self.nu {
            split_strided(&mut left, i, w, self.nv, t, &mut tmp);
            for j in 0..=self.nv {
                right[j * w + i] = tmp[j];
            }
        }
        (self.with_points(left), self.with_points(right))
    }

    /// The sub-patch over `[u0, u1] × [v0, v1]`, reparametrised to `[0, 1]²`.
    ///
    /// ```
    /// # use glam::DVec3;
    /// # use patchtrace::surface::RationalBezierPatch;
    /// # let p = RationalBezierPatch::from_points(1, 1, &[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(1.0, 1.0, 1.0)]).unwrap();
    /// let s = p.sub_patch(0.25, 0.75, 0.5, 1.0);
    /// assert!((s.eval(0.0, 0.0) - p.eval(0.25, 0.5)).length() < 1e-15);
    /// ```
    pub fn sub_patch(&self, u0: f64, u1: f64, v0: f64, v1: f64) -> Self {
        let mut p = self.clone();
        p.restrict_u(u0, u1);
        p.restrict_v(v0, v1);
        p.magnitude = magnitude_bound(&p.pts);
        p
    }

    /// Restrict in place to `[u0, u1]` in u.
    fn restrict_u(&mut self, u0: f64, u1: f64) {
        if u0 <= 0.0 && u1 >= 1.0 {
            return;
        }
        let w = self.nu + 1;
        for j in 0..=self.nv {
            restrict_strided(&mut self.pts, j * w, 1, self.nu, u0, u1);
        }
    }

    /// Restrict in place to `[v0, v1]` in v.
    fn restrict_v(&mut self, v0: f64, v1: f64) {
        if v0 <= 0.0 && v1 >= 1.0 {
            return;
        }
        let w = self.nu + 1;
        for i in 0..=self.nu {
            restrict_strided(&mut self.pts, i, w, self.nv, v0, v1);
        }
    }

    /// The patch with every control point mapped by an affine (or projective)
    /// 4×4 matrix. Rational patches are closed under such maps, so this is
    /// exact, which is how node transforms are baked into world space.
    ///
    /// # Errors
    /// [`SurfaceError::Weight`] when a projective map makes a weight ≤ 0, and
    /// [`SurfaceError::NonFinite`] when it overflows.
    pub fn transformed(&self, m: &glam::DMat4) -> Result<Self, SurfaceError> {
        Self::new(self.nu, self.nv, self.pts.iter().map(|p| *m * *p).collect())
    }

    /// Whether the control points of edge `v = 0` (`edge = 0`), `u = 1` (1),
    /// `v = 1` (2) or `u = 0` (3) all coincide: a collapsed edge (pole).
    pub fn edge_collapsed(&self, edge: usize) -> bool {
        let pts: Vec<DVec3> = match edge {
            0 => (0..=self.nu).map(|i| self.euclidean_point(i, 0)).collect(),
            1 => (0..=self.nv)
                .map(|j| self.euclidean_point(self.nu, j))
                .collect(),
            2 => (0..=self.nu)
                .map(|i| self.euclidean_point(i, self.nv))
                .collect(),
            _ => (0..=self.nv).map(|j| self.euclidean_point(0, j)).collect(),
        };
        // Relative to the patch size: equal up to rounding of the data.
        let tol = 1e-12 * self.size_squared().sqrt();
        pts.iter().all(|p| (*p - pts[0]).length() <= tol)
    }

    /// Edges that are collapsed to a point, as `[v=0, u=1, v=1, u=0]` flags.
    pub fn collapsed_edges(&self) -> [bool; 4] {
        [0, 1, 2, 3].map(|e| self.edge_collapsed(e))
    }

    fn with_points(&self, pts: Vec<DVec4>) -> Self {
        RationalBezierPatch {
            nu: self.nu,
            nv: self.nv,
            equal_weights: equal_weights(&pts),
            magnitude: magnitude_bound(&pts),
            pts,
        }
    }
}

/// `Σ B_j(v) Σ B_i(u) q_ij` and its u and v derivatives over `L` lanes of
/// the net's points (`lanes` picks them), for orders known at compile time.
/// Lanes are plain arrays so the sums vectorise (two at a time on any
/// x86-64).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn tensor_sums<const OU: usize, const OV: usize, const L: usize>(
    pts: &[DVec4],
    (bu, du, bv, dv): (&[f64; OU], &[f64; OU], &[f64; OV], &[f64; OV]),
    lanes: impl Fn(DVec4) -> [f64; L],
) -> ([f64; L], [f64; L], [f64; L]) {
    let (mut h, mut hu, mut hv) = ([0.0f64; L], [0.0f64; L], [0.0f64; L]);
    for j in 0..OV {
        let (mut r0, mut r1) = ([0.0f64; L], [0.0f64; L]);
        for i in 0..OU {
            let q = lanes(pts[j * OU + i]);
            for c in 0..L {
                r0[c] += bu[i] * q[c];
                r1[c] += du[i] * q[c];
            }
        }
        for c in 0..L {
            h[c] += bv[j] * r0[c];
            hu[c] += bv[j] * r1[c];
            hv[c] += dv[j] * r0[c];
        }
    }
    (h, hu, hv)
}
