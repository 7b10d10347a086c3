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
