//! A placement of an instanced object as a backend traces it: the maps
//! between world and object space, for rays going in and surface data
//! coming out (both backends use it).

use super::SurfaceInteraction;
use crate::geometry::{Aabb, Ray};
use crate::scene::Placement;
use glam::{DAffine3, DMat3, DVec3};

/// One placement of an instanced object, as the accelerator traces it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Instance {
    /// Index of the object in the accelerator's list.
    pub object: u32,
    /// The number of the placement's first surface (see
    /// [`Placement::first_surface`]).
    pub first_surface: usize,
    /// Object to world.
    pub to_world: DAffine3,
    /// World to object.
    pub to_object: DAffine3,
    /// The object's box, placed.
    pub world_box: Aabb,
}

impl Instance {
    /// Placement `pl` of object `object`, whose own box is `object_box`.
    pub fn new(object: u32, pl: &Placement, object_box: &Aabb) -> Self {
        Instance {
            object,
            first_surface: pl.first_surface,
            to_world: pl.to_world,
            to_object: pl.to_world.inverse(),
            world_box: object_box.transformed(&pl.to_world),
        }
    }

    /// `ray` in the object's space: the same `t` reaches the same point
    /// (its direction is mapped, not normalised).
    #[inline]
    pub fn object_ray(&self, ray: &Ray) -> Ray {
        Ray {
            o: self.to_object.transform_point3(ray.o),
            d: self.to_object.transform_vector3(ray.d),
            ..*ray
        }
    }

    /// Surface data found in the object's space, in the world's: the point
    /// placed, normals by the inverse transpose (turned over by a mirroring
    /// placement, as the placed patch's own `∂P/∂u × ∂P/∂v` would be), the
    /// error bound grown by the map's norm and its own rounding, and the
    /// surface numbered among the scene's.
    pub fn world_interaction(
        &self,
        ray: &Ray,
        t: f64,
        si: SurfaceInteraction,
    ) -> SurfaceInteraction {
        let l: DMat3 = self.to_world.matrix3;
        let p = self.to_world.transform_point3(si.p);
        let normals = self.to_object.matrix3.transpose();
        let flip = if l.determinant() < 0.0 { -1.0 } else { 1.0 };
        let ng = (flip * (normals * si.ng)).normalize_or(si.ng);
        let ns = (flip * (normals * si.ns)).normalize_or(ng);
        // |L e|∞ ≤ ‖L‖∞ |e|∞; each placed coordinate is three products and a
        // translation, rounded.
        let norm = row_sum_norm(&l);
        let translation = self.to_world.translation.abs().max_element();
        let p_error = norm * si.p_error
            + 8.0 * f64::EPSILON * (norm * si.p.abs().max_element() + translation)
            + (ray.at(t) - p).length();
        SurfaceInteraction {
            p,
            ng,
            ns,
            surface: si.surface.map(|s| self.first_surface + s),
            p_error,
            dpds: l * si.dpds,
            dpdt: l * si.dpdt,
            ..si
        }
    }
}

/// The largest absolute row sum of `m` (its ∞-norm).
fn row_sum_norm(m: &DMat3) -> f64 {
    let t = m.transpose();
    [t.x_axis, t.y_axis, t.z_axis]
        .iter()
        .map(|r| r.abs().dot(DVec3::ONE))
        .fold(0.0, f64::max)
}

/// An upper bound on how much `m` stretches any vector (its largest
/// singular value, from the largest eigenvalue of `mᵀm` in closed form,
/// rounded up by a margin far above its rounding error).
#[cfg_attr(not(feature = "embree"), allow(dead_code))]
pub(crate) fn largest_stretch(m: &DMat3) -> f64 {
    let a = m.transpose() * *m;
    let (a00, a11, a22) = (a.x_axis.x, a.y_axis.y, a.z_axis.z);
    let (a01, a02, a12) = (a.y_axis.x, a.z_axis.x, a.z_axis.y);
    let off = a01 * a01 + a02 * a02 + a12 * a12;
    let largest = if off == 0.0 {
        a00.max(a11).max(a22)
    } else {
        // The trigonometric solution of the characteristic cubic.
        let q = (a00 + a11 + a22) / 3.0;
        let p2 = (a00 - q).powi(2) + (a11 - q).powi(2) + (a22 - q).powi(2) + 2.0 * off;
        let p = (p2 / 6.0).sqrt();
        let b = (a - DMat3::from_diagonal(DVec3::splat(q))) * (1.0 / p);
        let r = (0.5 * b.determinant()).clamp(-1.0, 1.0);
        q + 2.0 * p * (r.acos() / 3.0).cos()
    };
    largest.max(0.0).sqrt() * (1.0 + 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against the stretch found by sampling directions densely: the bound
    /// holds and is tight.
    #[test]
    fn largest_stretch_bounds_every_direction_tightly() {
        let maps = [
            DMat3::IDENTITY,
            DMat3::from_diagonal(DVec3::new(3.0, -0.5, 2.0)),
            DMat3::from_cols(
                DVec3::new(1.0, 0.2, 0.0),
                DVec3::new(0.3, 2.0, -1.0),
                DVec3::new(0.0, 0.5, 0.7),
            ),
            DMat3::from_quat(glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, 1.1, -0.4)) * 1.7,
        ];
        for m in maps {
            let bound = largest_stretch(&m);
            let mut seen = 0.0f64;
            let n = 200;
            for i in 0..=n {
                for j in 0..2 * n {
                    let theta = std::f64::consts::PI * i as f64 / n as f64;
                    let phi = std::f64::consts::PI * j as f64 / n as f64;
                    let d = DVec3::new(
                        theta.sin() * phi.cos(),
                        theta.sin() * phi.sin(),
                        theta.cos(),
                    );
                    seen = seen.max((m * d).length());
                }
            }
            assert!(seen <= bound, "{m}: seen {seen} > bound {bound}");
            assert!(
                bound <= seen * (1.0 + 1e-3),
                "{m}: bound {bound} loose against {seen}"
            );
        }
    }
}
