//! Newton's method on the projected 2D system (the paper's §2.3, Eq. 6–9).
//!
//! The ray is the intersection of two orthogonal planes; a root of
//! `F(u, v) = (n₁·(P(u,v) − o), n₂·(P(u,v) − o))` is an intersection. Full
//! Newton updates the Jacobian every step (quadratic convergence); simple
//! Newton keeps the first one (linear). Termination follows §4 exactly:
//! (a) `|Δu| + |Δv| ≤ Cv` within `Mn` iterations: converged;
//! (b) more than `Mn` iterations, (c) an ill-conditioned Jacobian, or
//! (d) `u` or `v` leaving `[0, 1]`: no solution from Newton, and the caller
//! falls back to Bézier clipping.

use super::{PatchHit, RayFrame};
use crate::surface::RationalBezierPatch;
use glam::DVec2;

/// Which Newton iteration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NewtonVariant {
    /// Jacobian recomputed every step (the paper's "original" Newton).
    Full,
    /// Jacobian fixed at the starting point ("simple" Newton).
    Simple,
}

/// Newton's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NewtonOptions {
    /// Full or simple Newton.
    pub variant: NewtonVariant,
    /// Mn: the most iterations allowed.
    pub max_iterations: u32,
    /// Cv: convergence tolerance on `|Δu| + |Δv|`.
    pub tolerance: f64,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        NewtonOptions {
            variant: NewtonVariant::Full,
            max_iterations: 8,
            tolerance: 1e-4,
        }
    }
}

/// How a Newton run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum NewtonOutcome {
    /// (a) converged to a root after this many iterations.
    Converged(PatchHit, u32),
    /// (b) no convergence within `Mn` iterations.
    MaxIterations,
    /// (c) ill-conditioned Jacobian.
    IllConditioned,
    /// (d) the iterate left `[0, 1]²`; `(u, v)` is where it went (outside),
    /// from which a neighbouring patch may carry on.
    LeftDomain {
        /// The iterate's `u`.
        u: f64,
        /// The iterate's `v`.
        v: f64,
    },
}

/// Run Newton from `start = (u, v)` on `patch` for the ray whose frame is `frame`.
///
/// A step that lands the iterate on the domain boundary by rounding is
/// clamped; one that leaves it by more than the tolerance ends the run (d).
/// Convergence (a) also requires the residual to be consistent with the
/// parameter tolerance, so a stall at a near-miss is never reported as a hit.
pub fn newton(
    patch: &RationalBezierPatch,
    frame: &RayFrame,
    start: (f64, f64),
    opts: &NewtonOptions,
) -> NewtonOutcome {
    let (mut u, mut v) = start;
    if !(u.is_finite() && v.is_finite()) {
        return NewtonOutcome::LeftDomain { u, v };
    }
    u = u.clamp(0.0, 1.0);
    v = v.clamp(0.0, 1.0);
    let cv = opts.tolerance;
    let mut fixed: Option<(DVec2, DVec2, f64)> = None;
    for k in 1..=opts.max_iterations {
        let (p, pu, pv) = patch.first_derivatives(u, v);
        let q = p - frame.o;
        let f = DVec2::new(frame.n1.dot(q), frame.n2.dot(q));
        let (fu, fv, det) = match (opts.variant, fixed) {
            (NewtonVariant::Simple, Some(j)) => j,
            _ => {
                let fu = DVec2::new(frame.n1.dot(pu), frame.n2.dot(pu));
                let fv = DVec2::new(frame.n1.dot(pv), frame.n2.dot(pv));
                let det = fu.x * fv.y - fu.y * fv.x;
                // (c) relative to the tangents' own lengths: singular at
                // silhouettes (ray in the tangent plane) and at poles.
                // (Squared, so no square roots in the loop; the squares stay
                // in range for coordinates between about 1e-70 and 1e70, and
                // beyond that Newton only hands every ray to clipping.)
                if !(det * det > 1e-16 * fu.length_squared() * fv.length_squared()) {
                    return NewtonOutcome::IllConditioned;
                }
                fixed = Some((fu, fv, det));
                (fu, fv, det)
            }
        };
        let inv_det = 1.0 / det;
        let du = -(fv.y * f.x - fv.x * f.y) * inv_det;
        let dv = -(fu.x * f.y - fu.y * f.x) * inv_det;
        let (nu, nv) = (u + du, v + dv);
        // (d) outside the parametric interval (rounding onto the edge is fine).
        let slack = 1e-12;
        if !(nu >= -slack && nu <= 1.0 + slack && nv >= -slack && nv <= 1.0 + slack) {
            return NewtonOutcome::LeftDomain { u: nu, v: nv };
        }
        u = nu.clamp(0.0, 1.0);
        v = nv.clamp(0.0, 1.0);
        // (a) converged: the step is within Cv, and the residual before it
        // was no larger than what such a step can remove.
        if du.abs() + dv.abs() <= cv {
            let reach = (fu.length() + fv.length()) * (du.abs() + dv.abs()) * 4.0;
            if f.length() > reach.max(1e-12 * (fu.length() + fv.length())) {
                return NewtonOutcome::MaxIterations;
            }
            // Beyond the paper: polish the accepted point with full-Jacobian
            // steps (for both variants: simple Newton converges only
            // linearly, so its last step of ≤ Cv can leave an error of order
            // Cv), until the step stops shrinking or reaches the rounding
            // floor; at most three evaluations, not counted as iterations.
            // A polished point that rounds just outside the domain (a root on
            // an edge or a seam) is clamped like the iterates above; one that
            // leaves it by more is a root of the neighbour, not of this patch.
            let mut last = f64::INFINITY;
            // The evaluation at the final point, when the last polish step
            // was too small to move it (saves evaluating it again), or its
            // expansion from the point before, off by at most `remainder`.
            let mut settled = None;
            let mut remainder = 0.0;
            for _ in 0..3 {
                let (p, pu, pv) = patch.first_derivatives(u, v);
                let q = p - frame.o;
                let f = DVec2::new(frame.n1.dot(q), frame.n2.dot(q));
                let fu = DVec2::new(frame.n1.dot(pu), frame.n2.dot(pu));
                let fv = DVec2::new(frame.n1.dot(pv), frame.n2.dot(pv));
                let det = fu.x * fv.y - fu.y * fv.x;
                if !(det.abs() > 0.0) {
                    break;
                }
                let inv_det = 1.0 / det;
                let su = -(fv.y * f.x - fv.x * f.y) * inv_det;
                let sv = -(fu.x * f.y - fu.y * f.x) * inv_det;
                let s = su.abs() + sv.abs();
                if !(s < last) {
                    break; // no progress: keep the current point
                }
                if s <= 4.0 * f64::EPSILON {
                    // Converged to the rounding of the parameters: this
                    // evaluation is the final one.
                    settled = Some((q, f));
                    break;
                }
                let (ru, rv) = (u + su, v + sv);
                if !(ru >= -slack && ru <= 1.0 + slack && rv >= -slack && rv <= 1.0 + slack) {
                    // The root itself lies outside the patch (the iterate
                    // converged towards it from inside, near an edge): (d).
                    return NewtonOutcome::LeftDomain { u: ru, v: rv };
                }
                let (ru, rv) = (ru.clamp(0.0, 1.0), rv.clamp(0.0, 1.0));
                if s <= QUADRATIC_LAST_STEP {
                    // Newton converges quadratically here: the step after
                    // this one would be of order s² (below the rounding of
                    // the parameters), so the position check below is all
                    // that is left, without the derivatives. On a
                    // polynomial patch the expansion from this point gives
                    // that position, its remainder (at most c·s², about
                    // 1e-17 of the patch's size) added to the residual.
                    if let Some(c) = patch.taylor_bound() {
                        let (a, b) = (ru - u, rv - v);
                        let q = q + pu * a + pv * b;
                        settled = Some((q, DVec2::new(frame.n1.dot(q), frame.n2.dot(q))));
                        remainder = c * (a.abs() + b.abs()) * (a.abs() + b.abs());
                    }
                    (u, v) = (ru, rv);
                    break;
                }
                (u, v) = (ru, rv);
                last = s;
            }
            // The polished point must be a root to the rounding floor of the
            // evaluation (a few ulps of the coordinates per de Casteljau
            // level, as in `interaction`'s p_error): a stall near a
            // near-miss or short of a near-tangent root leaves a residual r
            // that would move t by r / sin(grazing angle). Such a run is no
            // solution (b), and clipping decides.
            let (q, f) = settled.unwrap_or_else(|| {
                let q = patch.eval(u, v) - frame.o;
                (q, DVec2::new(frame.n1.dot(q), frame.n2.dot(q)))
            });
            let (dn, dm) = patch.degree();
            let mag = patch.magnitude_bound() + frame.o.abs().max_element();
            if !(f.length() + remainder <= 4.0 * (dn + dm + 2) as f64 * f64::EPSILON * mag) {
                return NewtonOutcome::MaxIterations;
            }
            let t = frame.dt.dot(q);
            return NewtonOutcome::Converged(PatchHit { t, u, v }, k);
        }
    }
    NewtonOutcome::MaxIterations
}

/// A polish step this small ends the polish: the next would be of order its
/// square, below `f64::EPSILON` for any reasonably conditioned root (and the
/// residual check that follows rejects a point that is not a root to the
/// rounding floor, whatever the conditioning).
const QUADRATIC_LAST_STEP: f64 = 1e-9;
