//! Ray/triangle intersection for plain meshes (floors, walls).

use crate::geometry::Ray;
use glam::DVec3;

/// Möller–Trumbore in f64 with inclusive edges: returns `(t, b1, b2)`, the
/// barycentrics of the second and third vertices, for `tmin < t < tmax`.
///
/// Edges are inclusive so that a ray through a shared edge hits at least one
/// of the two triangles.
#[inline]
pub fn intersect_triangle(
    ray: &Ray,
    p0: DVec3,
    p1: DVec3,
    p2: DVec3,
    tmax: f64,
) -> Option<(f64, f64, f64)> {
    let e1 = p1 - p0;
    let e2 = p2 - p0;
    let pv = ray.d.cross(e2);
    let det = e1.dot(pv);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let tv = ray.o - p0;
    let b1 = tv.dot(pv) * inv;
    if !(0.0..=1.0).contains(&b1) {
        return None;
    }
    let qv = tv.cross(e1);
    let b2 = ray.d.dot(qv) * inv;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return None;
    }
    let t = e2.dot(qv) * inv;
    if t > ray.tmin && t < tmax {
        Some((t, b1, b2))
    } else {
        None
    }
}
