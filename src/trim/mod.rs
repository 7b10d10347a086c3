//! Trimmed surfaces: the region of a surface's `(u, v)` domain its trim
//! loops enclose (even-odd rule), the fast point test the tracer asks at
//! every root it would accept, and the view of it from one Bézier piece.
//!
//! The data and its validation are the model's
//! ([`patchtrace_model::trim`]); here they become a [`Trim`] (per surface,
//! shared by its pieces) and, per piece, a [`TrimTest`]: the map from the
//! piece's local `(s, t) ∈ [0, 1]²` (or a sub-rectangle of it) to the
//! surface's domain, where the loops live. See `docs/trims.md` for the
//! boundary rule and why faces sharing an edge leave no crack.
//!
//! ```
//! use patchtrace::trim::Trim;
//! use patchtrace_model::TrimCurveData;
//! // A hole: the unit square minus the circle of radius ¼ about its centre,
//! // as an outer boundary and four rational quarter circles.
//! let line = |a: [f64; 2], b: [f64; 2]| TrimCurveData {
//!     degree: 1, points: vec![[a[0], a[1], 1.0], [b[0], b[1], 1.0]], knots: None };
//! let outer = vec![line([0.0, 0.0], [1.0, 0.0]), line([1.0, 0.0], [1.0, 1.0]),
//!                  line([1.0, 1.0], [0.0, 1.0]), line([0.0, 1.0], [0.0, 0.0])];
//! let w = std::f64::consts::FRAC_1_SQRT_2;
//! let quarter = |a: [f64; 2], c: [f64; 2], b: [f64; 2]| TrimCurveData {
//!     degree: 2, points: vec![[a[0], a[1], 1.0], [c[0], c[1], w], [b[0], b[1], 1.0]], knots: None };
//! let hole = vec![quarter([0.75, 0.5], [0.75, 0.75], [0.5, 0.75]),
//!                 quarter([0.5, 0.75], [0.25, 0.75], [0.25, 0.5]),
//!                 quarter([0.25, 0.5], [0.25, 0.25], [0.5, 0.25]),
//!                 quarter([0.5, 0.25], [0.75, 0.25], [0.75, 0.5])];
//! let trim = Trim::new(&[outer, hole], ((0.0, 1.0), (0.0, 1.0)));
//! assert!(trim.contains(0.1, 0.1));
//! assert!(!trim.contains(0.5, 0.5));
//! // Just inside the circle, by far more than the boundary band: out.
//! assert!(!trim.contains(0.5 + 0.25 - 1e-7, 0.5));
//! // On the circle (to rounding): in, by the boundary rule.
//! let a = 0.3f64;
//! assert!(trim.contains(0.5 + 0.25 * a.cos(), 0.5 + 0.25 * a.sin()));
//! ```

mod curve;
mod region;

pub use region::{RectClass, Trim, BOUNDARY};

/// The trim as one Bézier piece (or a sub-rectangle of it) sees it: its
/// local `(s, t) ∈ [0, 1]²` mapped affinely into the surface's domain.
#[derive(Clone, Copy, Debug)]
pub struct TrimTest<'a> {
    trim: &'a Trim,
    /// `u = u0 + s·du`, `v = v0 + t·dv`.
    u0: f64,
    du: f64,
    v0: f64,
    dv: f64,
}

impl<'a> TrimTest<'a> {
    /// The view of `trim` from a piece over `u_range × v_range` of the
    /// surface's domain.
    #[inline]
    pub fn new(trim: &'a Trim, u_range: (f64, f64), v_range: (f64, f64)) -> Self {
        TrimTest {
            trim,
            u0: u_range.0,
            du: u_range.1 - u_range.0,
            v0: v_range.0,
            dv: v_range.1 - v_range.0,
        }
    }

    /// The view from the sub-rectangle `region = (s0, s1, t0, t1)` of this
    /// view's `[0, 1]²`, which `[0, 1]²` then spans.
    #[inline]
    pub fn restricted(&self, region: (f64, f64, f64, f64)) -> Self {
        let (s0, s1, t0, t1) = region;
        TrimTest {
            trim: self.trim,
            u0: self.u0 + s0 * self.du,
            du: (s1 - s0) * self.du,
            v0: self.v0 + t0 * self.dv,
            dv: (t1 - t0) * self.dv,
        }
    }

    /// The surface parameters of local `(s, t)`.
    #[inline]
    pub fn surface_uv(&self, s: f64, t: f64) -> (f64, f64) {
        (self.u0 + s * self.du, self.v0 + t * self.dv)
    }

    /// Whether local `(s, t)` is on the trimmed surface ([`Trim::contains`]).
    #[inline]
    pub fn contains(&self, s: f64, t: f64) -> bool {
        let (u, v) = self.surface_uv(s, t);
        self.trim.contains(u, v)
    }

    /// The trim loops as closed polylines in local `(s, t)` (see
    /// [`Trim::polylines`]; `tol_uv` in the surface's units).
    pub fn local_polylines(&self, tol_uv: f64) -> Vec<Vec<glam::DVec2>> {
        self.trim
            .polylines(tol_uv)
            .into_iter()
            .map(|poly| {
                poly.into_iter()
                    .map(|p| glam::DVec2::new((p.x - self.u0) / self.du, (p.y - self.v0) / self.dv))
                    .collect()
            })
            .collect()
    }

    /// Where the local rectangle `[s0, s1] × [t0, t1]` lies against the
    /// region ([`Trim::classify_rect`]).
    pub fn classify(&self, s0: f64, s1: f64, t0: f64, t1: f64) -> RectClass {
        let (a, c) = self.surface_uv(s0, t0);
        let (b, d) = self.surface_uv(s1, t1);
        self.trim
            .classify_rect(a.min(b), a.max(b), c.min(d), c.max(d))
    }
}

#[cfg(test)]
pub(crate) mod tests;
