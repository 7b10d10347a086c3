//! Exact surfaces: rational Bézier patches and NURBS surfaces.

mod bernstein;
mod bezier;
mod nurbs;

pub use bernstein::{restrict_strided, split_strided, BernsteinBasis, MAX_DEGREE, MAX_ORDER};
pub use bezier::{RationalBezierPatch, SurfaceDerivatives};
pub use nurbs::{BezierPiece, NurbsSurface};

/// Check that every homogeneous point is finite with a positive weight.
fn check_net(pts: &[glam::DVec4]) -> Result<(), SurfaceError> {
    for (k, p) in pts.iter().enumerate() {
        if !p.is_finite() {
            return Err(SurfaceError::NonFinite { index: k });
        }
        if !(p.w > 0.0) {
            return Err(SurfaceError::Weight {
                index: k,
                weight: p.w,
            });
        }
    }
    Ok(())
}

/// Premultiply Euclidean `[x, y, z, w]` points by their weights, checking
/// finiteness and the weight before multiplying (so `w = 0` is named, not
/// hidden in a zero point).
fn homogenize(points: &[[f64; 4]]) -> Result<Vec<glam::DVec4>, SurfaceError> {
    let mut h = Vec::with_capacity(points.len());
    for (k, p) in points.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite()) {
            return Err(SurfaceError::NonFinite { index: k });
        }
        if !(p[3] > 0.0) {
            return Err(SurfaceError::Weight {
                index: k,
                weight: p[3],
            });
        }
        h.push(glam::DVec4::new(
            p[0] * p[3],
            p[1] * p[3],
            p[2] * p[3],
            p[3],
        ));
    }
    Ok(h)
}

/// What is wrong with a surface's numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SurfaceError {
    /// A degree outside `1..=15`.
    #[error("degree {degree} is outside the supported range 1..=15")]
    Degree {
        /// The offending degree.
        degree: usize,
    },
    /// The number of control points disagrees with the degrees or counts.
    #[error("expected {expected} control points, found {found}")]
    PointCount {
        /// How many the degrees/counts call for.
        expected: usize,
        /// How many were given.
        found: usize,
    },
    /// A coordinate or weight is NaN or infinite.
    #[error("control point {index} has a NaN or infinite coordinate")]
    NonFinite {
        /// 0-based control-point index.
        index: usize,
    },
    /// A weight is zero or negative.
    #[error("control point {index} has weight {weight}; weights must be > 0")]
    Weight {
        /// 0-based control-point index.
        index: usize,
        /// The weight found.
        weight: f64,
    },
    /// A knot vector is malformed.
    #[error("knot vector in {dir}: {what}")]
    Knots {
        /// `"u"` or `"v"`.
        dir: &'static str,
        /// What is wrong.
        what: String,
    },
}
