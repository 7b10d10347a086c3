//! Accelerators: one interface (closest hit, occluded) with interchangeable
//! backends. The integrator never knows which one it has.

mod bvh;
mod exact;

pub use bvh::{Bvh, BvhNode};
pub use exact::{ExactAccel, ExactOptions, Method};

use crate::geometry::{Aabb, Ray};
use crate::intersect::ClipStats;
use glam::DVec3;

/// What a hit struck.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prim {
    /// A Bézier piece: index into `Scene::patches`.
    Patch(u32),
    /// A triangle of a plain mesh.
    Triangle {
        /// Index into `Scene::meshes`.
        mesh: u32,
        /// Triangle index within the mesh.
        tri: u32,
    },
}

/// The cheap hit record kept during traversal (pbrt's two-phase design):
/// only the closest hit is turned into a [`SurfaceInteraction`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter.
    pub t: f64,
    /// What was hit.
    pub prim: Prim,
    /// Patch parameters (piece-local, `[0, 1]`) or barycentrics `(b1, b2)`.
    pub u: f64,
    /// See `u`.
    pub v: f64,
}

/// Full surface data at the closest hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceInteraction {
    /// Hit point.
    pub p: DVec3,
    /// Unit geometric normal (`∂P/∂u × ∂P/∂v` for patches, the winding normal
    /// for triangles); not flipped towards the ray.
    pub ng: DVec3,
    /// Unit shading normal (exact surface normal; interpolated for meshes).
    pub ns: DVec3,
    /// Material index into `Scene::materials`.
    pub material: usize,
    /// Input surface index for patches, `None` for meshes.
    pub surface: Option<usize>,
    /// Parameters in the input surface's own domain (barycentrics for meshes).
    pub uv: (f64, f64),
    /// Conservative bound on the absolute error of `p` per coordinate, for
    /// spawning secondary rays without world-space epsilons.
    pub p_error: f64,
}

/// Counters of the tracing work, mergeable across threads.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceStats {
    /// Rays traced (closest-hit and occlusion).
    pub rays: u64,
    /// Ray/patch tests (after box culling).
    pub patch_tests: u64,
    /// Ray/triangle tests.
    pub triangle_tests: u64,
    /// Bézier clipping counters.
    pub clip: ClipStats,
}

impl TraceStats {
    /// Add another set of counters.
    pub fn add(&mut self, o: &TraceStats) {
        self.rays += o.rays;
        self.patch_tests += o.patch_tests;
        self.triangle_tests += o.triangle_tests;
        self.clip.add(&o.clip);
    }
}

/// Per-thread state: scratch buffers and counters.
#[derive(Debug, Default)]
pub struct TraceContext {
    /// Clipping buffers.
    pub clip: crate::intersect::ClipScratch,
    /// Counters since the context was made.
    pub stats: TraceStats,
}

/// The one interface every backend implements.
pub trait Accelerator: Send + Sync {
    /// The closest hit in `(ray.tmin, ray.tmax)`.
    fn closest_hit(&self, ray: &Ray, ctx: &mut TraceContext) -> Option<Hit>;

    /// Whether anything lies in `(ray.tmin, ray.tmax)`.
    fn occluded(&self, ray: &Ray, ctx: &mut TraceContext) -> bool;

    /// Closest hits of a scanline of coherent rays, in order. Backends that
    /// exploit coherence (the paper's hybrid) override this; the result is the
    /// same as calling [`Accelerator::closest_hit`] on each.
    fn closest_hits(&self, rays: &[Ray], hits: &mut [Option<Hit>], ctx: &mut TraceContext) {
        for (r, h) in rays.iter().zip(hits.iter_mut()) {
            *h = self.closest_hit(r, ctx);
        }
    }

    /// The closest hit of a secondary ray leaving the surface at `origin` (a
    /// hit this backend returned). Backends may use the origin to skip
    /// needless self-intersection tests (the paper's §5); the answer is the
    /// same as [`Accelerator::closest_hit`].
    fn closest_hit_from(&self, ray: &Ray, origin: &Hit, ctx: &mut TraceContext) -> Option<Hit> {
        let _ = origin;
        self.closest_hit(ray, ctx)
    }

    /// Occlusion of a shadow ray leaving the surface at `origin`; see
    /// [`Accelerator::closest_hit_from`].
    fn occluded_from(&self, ray: &Ray, origin: &Hit, ctx: &mut TraceContext) -> bool {
        let _ = origin;
        self.occluded(ray, ctx)
    }

    /// Full surface data for a hit this backend returned for `ray`.
    fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction;

    /// Bounds of everything in the accelerator.
    fn bounds(&self) -> Aabb;

    /// Bytes of memory held by the backend's geometry and acceleration data.
    fn memory_bytes(&self) -> usize;
}
