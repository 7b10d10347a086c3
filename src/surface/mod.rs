//! Exact surfaces: rational Bézier patches and NURBS surfaces.
//!
//! What makes a surface valid is defined once, in the model crate
//! ([`patchtrace_model::check`]): the constructors here and the data's
//! `validate` methods apply the same checks in the same order, so data that
//! validates builds, with the same error when it does not.

mod bernstein;
mod bezier;
mod nurbs;

pub(crate) use bernstein::restrict_fixed;
pub use bernstein::{
    restrict_points, restrict_strided, split_strided, BernsteinBasis, MAX_DEGREE, MAX_ORDER,
};
pub use bezier::{RationalBezierPatch, SurfaceDerivatives};
pub use nurbs::{BezierPiece, NurbsSurface};

pub use patchtrace_model::SurfaceError;

use patchtrace_model::check;

/// Check that every homogeneous point is finite with a positive weight.
fn check_net(pts: &[glam::DVec4]) -> Result<(), SurfaceError> {
    for (k, p) in pts.iter().enumerate() {
        check::homogeneous_point(k, *p)?;
    }
    Ok(())
}

/// Premultiply Euclidean `[x, y, z, w]` points by their weights, checking
/// finiteness and the weight before multiplying (so `w = 0` is named, not
/// hidden in a zero point).
fn homogenize(points: &[[f64; 4]]) -> Result<Vec<glam::DVec4>, SurfaceError> {
    let mut h = Vec::with_capacity(points.len());
    for (k, p) in points.iter().enumerate() {
        check::euclidean_point(k, p)?;
        h.push(check::premultiply(p));
    }
    Ok(h)
}

#[cfg(test)]
mod tests {
    use super::{NurbsSurface, RationalBezierPatch};
    use patchtrace_model::{NurbsData, PatchData};

    /// A bicubic-by-quadratic NURBS net over 5 × 4 points.
    fn nurbs() -> NurbsData {
        let mut points = Vec::new();
        for j in 0..4 {
            for i in 0..5 {
                points.push([i as f64, j as f64, (i + j) as f64, 1.0 + 0.1 * j as f64]);
            }
        }
        NurbsData {
            degree: (3, 2),
            count: (5, 4),
            knots_u: vec![0.0, 0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 1.0],
            knots_v: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            points,
            trim: Vec::new(),
        }
    }

    /// Every way of breaking a surface, and none: the model's `validate`
    /// gives exactly the constructor's answer, error for error.
    #[test]
    fn validate_agrees_with_the_constructors() {
        let mut patches = Vec::new();
        let square = PatchData {
            degree: (1, 1),
            points: vec![[0.0, 0.0, 0.0, 1.0]; 4],
            trim: Vec::new(),
        };
        patches.push(square.clone());
        for edit in [
            |p: &mut PatchData| p.degree = (0, 1),
            |p: &mut PatchData| p.degree = (1, 16),
            |p: &mut PatchData| p.degree = (2, 1),
            |p: &mut PatchData| p.points[1][2] = f64::NAN,
            |p: &mut PatchData| p.points[3][3] = 0.0,
            |p: &mut PatchData| p.points[2] = [1e300, 0.0, 0.0, 1e10],
            |p: &mut PatchData| {
                p.points[2] = [1e300, 0.0, 0.0, 1e10];
                p.points[3][3] = -1.0;
            },
            |p: &mut PatchData| {
                p.points[0][3] = -1.0;
                p.degree = (16, 16);
            },
        ] {
            let mut p = square.clone();
            edit(&mut p);
            patches.push(p);
        }
        for p in &patches {
            let built = RationalBezierPatch::from_euclidean(p.degree.0, p.degree.1, &p.points);
            assert_eq!(p.validate(), built.map(|_| ()), "{p:?}");
        }
        let mut surfaces = vec![nurbs()];
        for edit in [
            |s: &mut NurbsData| s.degree = (0, 2),
            |s: &mut NurbsData| s.degree = (3, 16),
            |s: &mut NurbsData| s.count = (3, 4),
            |s: &mut NurbsData| s.count = (5, 2),
            |s: &mut NurbsData| {
                s.knots_u.pop();
            },
            |s: &mut NurbsData| s.knots_v[2] = 0.5,
            |s: &mut NurbsData| s.knots_u[4] = f64::INFINITY,
            |s: &mut NurbsData| s.knots_u = vec![0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0],
            |s: &mut NurbsData| s.knots_v = vec![0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 2.0],
            |s: &mut NurbsData| s.knots_v = vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            |s: &mut NurbsData| s.points.truncate(19),
            |s: &mut NurbsData| s.points[7][3] = 0.0,
            |s: &mut NurbsData| s.points[7][0] = f64::NEG_INFINITY,
            |s: &mut NurbsData| s.points[9] = [0.0, -1e300, 0.0, 1e300],
            |s: &mut NurbsData| {
                s.points[9] = [0.0, -1e300, 0.0, 1e300];
                s.knots_u.reverse();
            },
            |s: &mut NurbsData| {
                s.points[1][3] = f64::NAN;
                s.degree = (16, 0);
            },
        ] {
            let mut s = nurbs();
            edit(&mut s);
            surfaces.push(s);
        }
        for s in &surfaces {
            let built = NurbsSurface::from_euclidean(
                s.degree,
                s.count,
                s.knots_u.clone(),
                s.knots_v.clone(),
                &s.points,
            );
            assert_eq!(s.validate(), built.map(|_| ()), "{s:?}");
        }
        // The edits above did break something each.
        assert!(patches[1..].iter().all(|p| p.validate().is_err()));
        assert!(surfaces[1..].iter().all(|s| s.validate().is_err()));
        assert!(patches[0].validate().is_ok() && surfaces[0].validate().is_ok());
    }
}
