//! What makes a surface valid: the one definition shared by the data's
//! [`validate`](crate::SurfaceData::validate) methods and the renderer's
//! surface constructors.
//!
//! The rules: degrees in `1..=`[`MAX_DEGREE`]; `(n + 1)(m + 1)` control points
//! for a Bézier patch, `nu · nv` for a NURBS surface; every coordinate and
//! weight finite, every weight > 0, and the weight-premultiplied point
//! `(w·x, w·y, w·z, w)` finite too; NURBS knot vectors of `count + degree + 1`
//! finite, non-decreasing knots, no knot of multiplicity above `degree + 1`,
//! and a non-empty domain `[U_degree, U_count]` (which needs at least
//! `degree + 1` control points).

use glam::DVec4;

/// Highest supported degree in either parameter direction.
pub const MAX_DEGREE: usize = 15;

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
    /// The trim loops are malformed (see [`crate::trim`]).
    #[error("trim: {0}")]
    Trim(crate::trim::TrimError),
}

/// Check a degree.
///
/// # Errors
/// [`SurfaceError::Degree`] when `degree` is outside `1..=`[`MAX_DEGREE`].
pub fn degree(degree: usize) -> Result<(), SurfaceError> {
    if (1..=MAX_DEGREE).contains(&degree) {
        Ok(())
    } else {
        Err(SurfaceError::Degree { degree })
    }
}

/// Check control point `index`, Euclidean `[x, y, z, w]` (not premultiplied).
///
/// # Errors
/// [`SurfaceError::NonFinite`] when a number is NaN or infinite, then
/// [`SurfaceError::Weight`] when `w ≤ 0` (checked before any multiplication,
/// so a zero weight is named as such).
pub fn euclidean_point(index: usize, p: &[f64; 4]) -> Result<(), SurfaceError> {
    if !p.iter().all(|c| c.is_finite()) {
        return Err(SurfaceError::NonFinite { index });
    }
    // Finite, so this also holds for what is not > 0.
    if p[3] <= 0.0 {
        return Err(SurfaceError::Weight {
            index,
            weight: p[3],
        });
    }
    Ok(())
}

/// Check control point `index`, homogeneous `(w·x, w·y, w·z, w)`.
///
/// # Errors
/// [`SurfaceError::NonFinite`] when a coordinate is NaN or infinite (also when
/// premultiplying a finite Euclidean point overflowed), then
/// [`SurfaceError::Weight`] when `w ≤ 0`.
pub fn homogeneous_point(index: usize, h: DVec4) -> Result<(), SurfaceError> {
    if !h.is_finite() {
        return Err(SurfaceError::NonFinite { index });
    }
    // Finite, so this also holds for what is not > 0.
    if h.w <= 0.0 {
        return Err(SurfaceError::Weight { index, weight: h.w });
    }
    Ok(())
}

/// The homogeneous form `(w·x, w·y, w·z, w)` of Euclidean `[x, y, z, w]`.
#[inline]
pub fn premultiply(p: &[f64; 4]) -> DVec4 {
    DVec4::new(p[0] * p[3], p[1] * p[3], p[2] * p[3], p[3])
}

/// Check the knot vector `knots` in direction `dir` (`"u"` or `"v"`) of a
/// NURBS surface with `count` control points of degree `degree` in that
/// direction (the degree itself is checked by [`degree`]).
///
/// # Errors
/// [`SurfaceError::Knots`], saying what is wrong, in this order: fewer than
/// `degree + 1` control points, a length other than `count + degree + 1`, a
/// non-finite knot, a decrease, a knot of multiplicity above `degree + 1`, an
/// empty domain `[U_degree, U_count]`.
pub fn knots(
    dir: &'static str,
    knots: &[f64],
    degree: usize,
    count: usize,
) -> Result<(), SurfaceError> {
    let (k, deg, n) = (knots, degree, count);
    let err = |what: String| Err(SurfaceError::Knots { dir, what });
    if n < deg + 1 {
        return err(format!(
            "{n} control points is too few for degree {deg} (need at least {})",
            deg + 1
        ));
    }
    if k.len() != n + deg + 1 {
        return err(format!(
            "has {} knots; {n} control points of degree {deg} need {}",
            k.len(),
            n + deg + 1
        ));
    }
    if let Some(i) = k.iter().position(|x| !x.is_finite()) {
        return err(format!("knot {i} is not finite"));
    }
    if let Some(i) = (1..k.len()).find(|&i| k[i] < k[i - 1]) {
        return err(format!("decreases at knot {i} ({} < {})", k[i], k[i - 1]));
    }
    let mut run = 1;
    for i in 1..k.len() {
        run = if k[i] == k[i - 1] { run + 1 } else { 1 };
        if run > deg + 1 {
            return err(format!(
                "knot {} has multiplicity above degree + 1 = {}",
                k[i],
                deg + 1
            ));
        }
    }
    // Finite (checked above), so this is "not k[deg] < k[n]".
    if k[deg] >= k[n] {
        return err(format!("the domain [{}, {}] is empty", k[deg], k[n]));
    }
    Ok(())
}

/// Check every Euclidean point ([`euclidean_point`]), first to last.
fn euclidean_points(points: &[[f64; 4]]) -> Result<(), SurfaceError> {
    for (k, p) in points.iter().enumerate() {
        euclidean_point(k, p)?;
    }
    Ok(())
}

/// Check every point's premultiplied form ([`homogeneous_point`]), first to
/// last, without storing it.
fn premultiplied_points(points: &[[f64; 4]]) -> Result<(), SurfaceError> {
    for (k, p) in points.iter().enumerate() {
        homogeneous_point(k, premultiply(p))?;
    }
    Ok(())
}

fn point_count(expected: usize, found: usize) -> Result<(), SurfaceError> {
    if expected == found {
        Ok(())
    } else {
        Err(SurfaceError::PointCount { expected, found })
    }
}

impl crate::PatchData {
    /// Check that this is a valid rational Bézier patch (see the
    /// [module rules](self)), without building it.
    ///
    /// ```
    /// use patchtrace_model::{PatchData, SurfaceError};
    /// let mut p = PatchData { degree: (1, 1), points: vec![[0.0, 0.0, 0.0, 1.0]; 4], trim: Vec::new() };
    /// assert_eq!(p.validate(), Ok(()));
    /// p.points[2][3] = -1.0;
    /// assert_eq!(p.validate(), Err(SurfaceError::Weight { index: 2, weight: -1.0 }));
    /// ```
    ///
    /// # Errors
    /// The first problem, in the order the renderer's constructor
    /// (`RationalBezierPatch::from_euclidean`) finds it: a non-finite number or
    /// a weight ≤ 0 in the points ([`SurfaceError::NonFinite`],
    /// [`SurfaceError::Weight`]), a degree outside `1..=15`
    /// ([`SurfaceError::Degree`], u first), a point count other than
    /// `(n + 1)(m + 1)` ([`SurfaceError::PointCount`]), a premultiplied point
    /// that overflows ([`SurfaceError::NonFinite`]), then the trim
    /// ([`SurfaceError::Trim`], see [`crate::trim::validate_trim`]).
    pub fn validate(&self) -> Result<(), SurfaceError> {
        let (n, m) = self.degree;
        euclidean_points(&self.points)?;
        degree(n)?;
        degree(m)?;
        point_count((n + 1) * (m + 1), self.points.len())?;
        premultiplied_points(&self.points)?;
        crate::trim::validate_trim(&self.trim, ((0.0, 1.0), (0.0, 1.0))).map_err(SurfaceError::Trim)
    }
}

impl crate::NurbsData {
    /// Check that this is a valid NURBS surface (see the
    /// [module rules](self)), without building or splitting it.
    ///
    /// ```
    /// use patchtrace_model::{NurbsData, SurfaceError};
    /// let mut s = NurbsData {
    ///     degree: (1, 1),
    ///     count: (3, 2),
    ///     knots_u: vec![0.0, 0.0, 0.5, 1.0, 1.0],
    ///     knots_v: vec![0.0, 0.0, 1.0, 1.0],
    ///     points: vec![[0.0, 0.0, 0.0, 1.0]; 6],
    ///     trim: Vec::new(),
    /// };
    /// assert_eq!(s.validate(), Ok(()));
    /// s.knots_v = vec![0.0, 0.0, 0.0, 1.0];
    /// assert!(matches!(s.validate(), Err(SurfaceError::Knots { dir: "v", .. })));
    /// ```
    ///
    /// # Errors
    /// The first problem, in the order the renderer's constructor
    /// (`NurbsSurface::from_euclidean`) finds it: a non-finite number or a
    /// weight ≤ 0 in the points, a degree outside `1..=15` (u first), a
    /// malformed knot vector ([`SurfaceError::Knots`], u first; see
    /// [`knots`]), a point count other than `nu · nv`, a premultiplied point
    /// that overflows, then the trim ([`SurfaceError::Trim`]).
    pub fn validate(&self) -> Result<(), SurfaceError> {
        let ((p, q), (nu, nv)) = (self.degree, self.count);
        euclidean_points(&self.points)?;
        degree(p)?;
        degree(q)?;
        knots("u", &self.knots_u, p, nu)?;
        knots("v", &self.knots_v, q, nv)?;
        point_count(nu.saturating_mul(nv), self.points.len())?;
        premultiplied_points(&self.points)?;
        let domain = (
            (self.knots_u[p], self.knots_u[nu]),
            (self.knots_v[q], self.knots_v[nv]),
        );
        crate::trim::validate_trim(&self.trim, domain).map_err(SurfaceError::Trim)
    }
}

impl crate::SurfaceData {
    /// Check that this is a valid surface: [`PatchData::validate`] or
    /// [`NurbsData::validate`].
    ///
    /// [`PatchData::validate`]: crate::PatchData::validate
    /// [`NurbsData::validate`]: crate::NurbsData::validate
    ///
    /// # Errors
    /// As those.
    pub fn validate(&self) -> Result<(), SurfaceError> {
        match self {
            crate::SurfaceData::Bezier(b) => b.validate(),
            crate::SurfaceData::Nurbs(n) => n.validate(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{NurbsData, PatchData, SurfaceData};

    /// A flat polynomial Bézier net of degree `(n, m)`.
    fn patch(n: usize, m: usize) -> PatchData {
        let mut points = Vec::new();
        for j in 0..=m {
            for i in 0..=n {
                points.push([i as f64, j as f64, 0.0, 1.0]);
            }
        }
        PatchData {
            degree: (n, m),
            points,
            trim: Vec::new(),
        }
    }

    /// A valid biquadratic NURBS surface over 4 × 3 points, one interior
    /// knot in u, unclamped in v.
    fn nurbs() -> NurbsData {
        let mut points = Vec::new();
        for j in 0..3 {
            for i in 0..4 {
                points.push([i as f64, j as f64, (i * j) as f64, 1.0 + 0.25 * i as f64]);
            }
        }
        NurbsData {
            degree: (2, 2),
            count: (4, 3),
            knots_u: vec![0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0],
            knots_v: vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
            points,
            trim: Vec::new(),
        }
    }

    fn knot_error(s: &NurbsData) -> (&'static str, String) {
        match s.validate() {
            Err(SurfaceError::Knots { dir, what }) => (dir, what),
            other => panic!("expected a knot error, got {other:?}"),
        }
    }

    #[test]
    fn valid_surfaces_are_accepted() {
        for (n, m) in [(1, 1), (3, 3), (1, 15), (15, 1), (15, 15), (2, 7)] {
            assert_eq!(patch(n, m).validate(), Ok(()), "({n}, {m})");
        }
        assert_eq!(nurbs().validate(), Ok(()));
        // Interior multiplicity up to degree + 1 (a C⁻¹ joint) is allowed,
        // as are negative and huge but finite coordinates and tiny weights.
        let joint = NurbsData {
            degree: (1, 1),
            count: (4, 2),
            knots_u: vec![0.0, 0.0, 0.5, 0.5, 1.0, 1.0],
            knots_v: vec![0.0, 0.0, 1.0, 1.0],
            points: vec![[1.0, 2.0, 3.0, 1.0]; 8],
            trim: Vec::new(),
        };
        assert_eq!(joint.validate(), Ok(()));
        let mut p = patch(1, 1);
        p.points[0] = [-1e300, 1e-300, 5e-324, 1e-300];
        assert_eq!(p.validate(), Ok(()));
        assert_eq!(SurfaceData::Nurbs(nurbs()).validate(), Ok(()));
        assert_eq!(SurfaceData::Bezier(patch(2, 3)).validate(), Ok(()));
    }

    #[test]
    fn degrees_outside_1_to_15_are_rejected() {
        for (n, m, bad) in [(0, 1, 0), (1, 0, 0), (16, 2, 16), (2, 16, 16), (0, 16, 0)] {
            let mut p = patch(1, 1);
            p.degree = (n, m);
            assert_eq!(
                p.validate(),
                Err(SurfaceError::Degree { degree: bad }),
                "({n}, {m})"
            );
        }
        let mut s = nurbs();
        s.degree = (2, 16);
        assert_eq!(s.validate(), Err(SurfaceError::Degree { degree: 16 }));
        assert_eq!(degree(1), Ok(()));
        assert_eq!(degree(MAX_DEGREE), Ok(()));
        assert_eq!(
            degree(MAX_DEGREE + 1).unwrap_err().to_string(),
            "degree 16 is outside the supported range 1..=15"
        );
    }

    #[test]
    fn point_counts_must_match() {
        let mut p = patch(2, 1);
        p.points.pop();
        assert_eq!(
            p.validate(),
            Err(SurfaceError::PointCount {
                expected: 6,
                found: 5
            })
        );
        let mut s = nurbs();
        s.points.push([0.0, 0.0, 0.0, 1.0]);
        assert_eq!(
            s.validate(),
            Err(SurfaceError::PointCount {
                expected: 12,
                found: 13
            })
        );
        assert_eq!(
            s.validate().unwrap_err().to_string(),
            "expected 12 control points, found 13"
        );
    }

    #[test]
    fn non_finite_numbers_are_rejected() {
        for (c, x) in [(0, f64::NAN), (1, f64::INFINITY), (2, f64::NEG_INFINITY)] {
            let mut p = patch(1, 1);
            p.points[3][c] = x;
            assert_eq!(p.validate(), Err(SurfaceError::NonFinite { index: 3 }));
        }
        // A NaN weight is non-finite before it is a bad weight.
        let mut s = nurbs();
        s.points[5][3] = f64::NAN;
        assert_eq!(s.validate(), Err(SurfaceError::NonFinite { index: 5 }));
        assert_eq!(
            s.validate().unwrap_err().to_string(),
            "control point 5 has a NaN or infinite coordinate"
        );
    }

    #[test]
    fn premultiplying_must_not_overflow() {
        // Finite as written, infinite as (w·x, w·y, w·z, w).
        let mut p = patch(1, 1);
        p.points[1] = [1e300, 0.0, 0.0, 1e10];
        assert_eq!(p.validate(), Err(SurfaceError::NonFinite { index: 1 }));
        let mut s = nurbs();
        s.points[7] = [0.0, 0.0, -1e200, 1e200];
        assert_eq!(s.validate(), Err(SurfaceError::NonFinite { index: 7 }));
        // The overflow is found only once the structure is known good.
        p.degree = (0, 1);
        assert_eq!(p.validate(), Err(SurfaceError::Degree { degree: 0 }));
    }

    #[test]
    fn weights_must_be_positive() {
        for w in [0.0, -0.0, -2.5] {
            let mut p = patch(1, 2);
            p.points[4][3] = w;
            let e = p.validate().unwrap_err();
            assert!(
                matches!(e, SurfaceError::Weight { index: 4, weight } if weight.to_bits() == w.to_bits()),
                "{e:?}"
            );
        }
        let mut s = nurbs();
        s.points[0][3] = 0.0;
        assert_eq!(
            s.validate().unwrap_err().to_string(),
            "control point 0 has weight 0; weights must be > 0"
        );
        assert_eq!(
            homogeneous_point(2, DVec4::new(0.0, 0.0, 0.0, -1.0)),
            Err(SurfaceError::Weight {
                index: 2,
                weight: -1.0
            })
        );
    }

    #[test]
    fn point_errors_come_before_structure_errors() {
        // As the constructors find them: points first, then degrees.
        let mut p = patch(1, 1);
        p.degree = (16, 1);
        p.points[2][3] = 0.0;
        assert_eq!(
            p.validate(),
            Err(SurfaceError::Weight {
                index: 2,
                weight: 0.0
            })
        );
        let mut s = nurbs();
        s.knots_u.reverse();
        s.points[1][0] = f64::NAN;
        assert_eq!(s.validate(), Err(SurfaceError::NonFinite { index: 1 }));
    }

    #[test]
    fn too_few_control_points_for_the_degree() {
        let mut s = nurbs();
        s.count = (2, 6);
        s.knots_u = vec![0.0, 0.0, 0.0, 1.0, 1.0];
        assert_eq!(
            knot_error(&s),
            (
                "u",
                "2 control points is too few for degree 2 (need at least 3)".to_string()
            )
        );
    }

    #[test]
    fn knot_vectors_must_have_count_plus_degree_plus_one_knots() {
        let mut s = nurbs();
        s.knots_v.push(6.0);
        assert_eq!(
            knot_error(&s),
            (
                "v",
                "has 7 knots; 3 control points of degree 2 need 6".to_string()
            )
        );
        assert_eq!(
            s.validate().unwrap_err().to_string(),
            "knot vector in v: has 7 knots; 3 control points of degree 2 need 6"
        );
    }

    #[test]
    fn knots_must_be_finite() {
        let mut s = nurbs();
        s.knots_u[6] = f64::INFINITY;
        assert_eq!(knot_error(&s), ("u", "knot 6 is not finite".to_string()));
        let mut s = nurbs();
        s.knots_v[0] = f64::NAN;
        assert_eq!(knot_error(&s), ("v", "knot 0 is not finite".to_string()));
    }

    #[test]
    fn knots_must_not_decrease() {
        let mut s = nurbs();
        s.knots_v[3] = 1.5;
        assert_eq!(
            knot_error(&s),
            ("v", "decreases at knot 3 (1.5 < 2)".to_string())
        );
    }

    #[test]
    fn knot_multiplicity_is_at_most_degree_plus_one() {
        let mut s = nurbs();
        s.count.0 = 5;
        s.knots_u = vec![0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0];
        s.points.extend([[0.0, 0.0, 0.0, 1.0]; 3]);
        assert_eq!(
            knot_error(&s),
            (
                "u",
                "knot 0 has multiplicity above degree + 1 = 3".to_string()
            )
        );
    }

    #[test]
    fn the_domain_must_not_be_empty() {
        let mut s = nurbs();
        s.knots_u = vec![0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0];
        assert_eq!(
            knot_error(&s),
            ("u", "the domain [1, 1] is empty".to_string())
        );
    }

    #[test]
    fn premultiply_is_w_times_the_point() {
        assert_eq!(
            premultiply(&[1.0, -2.0, 0.5, 4.0]),
            DVec4::new(4.0, -8.0, 2.0, 4.0)
        );
        assert_eq!(euclidean_point(0, &[1.0, 2.0, 3.0, 0.5]), Ok(()));
        assert_eq!(homogeneous_point(0, DVec4::new(1.0, 2.0, 3.0, 0.5)), Ok(()));
    }
}
