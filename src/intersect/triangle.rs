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
    intersect_triangle_edges(ray, &TriangleEdges::new(p0, p1, p2), tmax)
}

/// A triangle as Möller–Trumbore reads it: its first vertex and the edges
/// to the other two, computed once instead of on every test (the same
/// differences, so the same answers bit for bit).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleEdges {
    /// The first vertex.
    pub p0: DVec3,
    /// Second vertex minus the first.
    pub e1: DVec3,
    /// Third vertex minus the first.
    pub e2: DVec3,
}

impl TriangleEdges {
    /// The triangle `(p0, p1, p2)`.
    #[inline]
    pub fn new(p0: DVec3, p1: DVec3, p2: DVec3) -> Self {
        TriangleEdges {
            p0,
            e1: p1 - p0,
            e2: p2 - p0,
        }
    }
}

/// [`intersect_triangle`] for a triangle given by its edges.
#[inline]
pub fn intersect_triangle_edges(
    ray: &Ray,
    tri: &TriangleEdges,
    tmax: f64,
) -> Option<(f64, f64, f64)> {
    let TriangleEdges { p0, e1, e2 } = *tri;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_rng::Lcg;

    fn point(rng: &mut Lcg) -> DVec3 {
        DVec3::new(rng.next(), rng.next(), rng.next()) * 4.0 - 2.0
    }

    /// Rays from random origins towards chosen barycentrics of random
    /// triangles: inside, the hit is the aimed-at point (to rounding) with
    /// its barycentrics; outside (a negative barycentric), no hit. The
    /// stored-edge form answers bit for bit as the vertex form.
    #[test]
    fn hits_the_aimed_point_and_edges_agree() {
        let mut rng = Lcg(7);
        for k in 0..2000 {
            let (p0, p1, p2) = (point(&mut rng), point(&mut rng), point(&mut rng));
            let (mut b1, mut b2) = (rng.next(), rng.next());
            if b1 + b2 > 1.0 {
                (b1, b2) = (1.0 - b1, 1.0 - b2);
            }
            let inside = k % 3 != 0;
            if !inside {
                b1 = -0.05 - b1;
            }
            let target = p0 + b1 * (p1 - p0) + b2 * (p2 - p0);
            let o = point(&mut rng) * 3.0;
            let ray = Ray::new(o, target - o);
            let got = intersect_triangle(&ray, p0, p1, p2, f64::INFINITY);
            let edges =
                intersect_triangle_edges(&ray, &TriangleEdges::new(p0, p1, p2), f64::INFINITY);
            assert_eq!(
                got.map(|(t, u, v)| (t.to_bits(), u.to_bits(), v.to_bits())),
                edges.map(|(t, u, v)| (t.to_bits(), u.to_bits(), v.to_bits()))
            );
            // Nearly edge-on triangles decide by rounding; skip them.
            let n = (p1 - p0).cross(p2 - p0).normalize();
            if n.dot(ray.d.normalize()).abs() < 1e-3 {
                continue;
            }
            match got {
                Some((t, u, v)) if inside => {
                    assert!((ray.at(t) - target).length() < 1e-9, "case {k}");
                    assert!((u - b1).abs() < 1e-9 && (v - b2).abs() < 1e-9, "case {k}");
                }
                None if !inside => {}
                other => panic!("case {k}: {other:?}, inside {inside}"),
            }
        }
    }
}
