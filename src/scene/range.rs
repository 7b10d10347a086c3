//! The range of world coordinates patchtrace traces.
//!
//! The tracer multiplies coordinates together: squared lengths, cross
//! products, the determinants of Newton's Jacobian and of ray/triangle
//! tests. Within ±[`MAX_COORDINATE`] a product of three coordinates is at
//! most about 1e300, finite, and so is the scene's squared diagonal; beyond
//! it such products overflow to infinity and tolerances relative to the
//! scene's size stop meaning anything. The readers refuse what lies outside
//! (naming the JSON path or surface), rather than trace a blank image.

use crate::geometry::Aabb;
use glam::DVec3;

/// The largest absolute world coordinate of any control point, mesh vertex,
/// camera or light position: 1e100.
pub const MAX_COORDINATE: f64 = 1e100;

/// The largest absolute coordinate of `b` when it lies beyond
/// ±[`MAX_COORDINATE`] (or is not finite), `None` when it is in range.
pub(crate) fn box_beyond(b: &Aabb) -> Option<f64> {
    if b.is_empty() {
        return None;
    }
    let m = b.max_abs();
    (!(m <= MAX_COORDINATE)).then_some(m)
}

/// Whether point `p` is finite and within ±[`MAX_COORDINATE`].
pub(crate) fn point_in_range(p: DVec3) -> bool {
    p.abs().max_element() <= MAX_COORDINATE && !p.is_nan()
}

/// The message for something that reaches `value` in world space.
pub(crate) fn beyond_message(what: &str, value: f64) -> String {
    format!(
        "{what} reaches {value:e} in world space; patchtrace traces coordinates within \
         ±{MAX_COORDINATE:e} (products of three coordinates must stay finite)"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn boxes_and_points_in_and_out_of_range() {
        let b = |lo: f64, hi: f64| Aabb::from_points([DVec3::splat(lo), DVec3::splat(hi)]);
        assert_eq!(box_beyond(&b(-1e100, 1e100)), None);
        assert_eq!(box_beyond(&b(0.0, 2e100)), Some(2e100));
        assert_eq!(box_beyond(&b(-3e200, 0.0)), Some(3e200));
        assert_eq!(box_beyond(&Aabb::EMPTY), None);
        assert!(point_in_range(DVec3::new(1e100, -1e100, 0.0)));
        assert!(!point_in_range(DVec3::new(0.0, 1.1e100, 0.0)));
        assert!(!point_in_range(DVec3::new(f64::NAN, 0.0, 0.0)));
        assert!(!point_in_range(DVec3::new(0.0, 0.0, f64::INFINITY)));
    }
}
