//! The ray's own coordinate frame (the paper's §2.1 projection).
//!
//! The ray is the intersection of two orthogonal planes through it (Eq. 2).
//! A homogeneous control point `(w·x, w·y, w·z, w)` maps to
//! `(w·d₁, w·d₂, w·t, w)`: its signed distances to the two planes and its ray
//! parameter, all premultiplied by the weight. The map is linear in the
//! homogeneous point, so a Bézier patch maps to a Bézier patch with the same
//! Bernstein structure (Eq. 3–5), and a root of the first two coordinates is a
//! ray/surface intersection whatever the denominator (weights are positive).

use crate::geometry::Ray;
use glam::{DVec3, DVec4};

/// An orthonormal frame `(n₁, n₂)` perpendicular to the ray, plus the scaled
/// direction that reads off `t`.
#[derive(Clone, Copy, Debug)]
pub struct RayFrame {
    /// Ray origin.
    pub o: DVec3,
    /// First plane normal (unit, ⟂ d).
    pub n1: DVec3,
    /// Second plane normal (unit, ⟂ d and n₁).
    pub n2: DVec3,
    /// `d / |d|²`: dotting a vector from the origin with it gives `t`.
    pub dt: DVec3,
}

impl RayFrame {
    /// The frame of `ray` (direction must be non-zero and finite).
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let len2 = ray.d.length_squared();
        let dn = ray.d / len2.sqrt();
        let (n1, n2) = orthonormal_basis(dn);
        RayFrame {
            o: ray.o,
            n1,
            n2,
            dt: ray.d / len2,
        }
    }

    /// Map a homogeneous point into the ray frame.
    #[inline]
    pub fn project(&self, h: DVec4) -> DVec4 {
        let q = h.truncate() - h.w * self.o;
        DVec4::new(self.n1.dot(q), self.n2.dot(q), self.dt.dot(q), h.w)
    }
}

/// Two unit vectors completing `n` (unit) to an orthonormal basis
/// (Duff et al. 2017, branchless and continuous except at one pole).
#[inline]
pub fn orthonormal_basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}
