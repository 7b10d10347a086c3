//! Accelerators: one interface (closest hit, occluded) with interchangeable
//! backends. The integrator never knows which one it has.

mod bvh;
#[cfg(feature = "embree")]
pub mod embree;
mod exact;
mod fan;
mod instance;
mod texcoord;

pub use crate::intersect::HybridStats;
pub use bvh::Bvh;
pub use exact::{
    ExactAccel, ExactOptions, GridBuild, MemoryReport, Method, FAN_RAYS, GRID_MIN_RAYS,
};

#[cfg(feature = "embree")]
pub use embree::{EmbreeAccel, EmbreeError, TESSELLATION_MESH};

/// Whether this build has the Embree baseline (the `embree` cargo feature).
pub fn embree_available() -> bool {
    cfg!(feature = "embree")
}

/// What the CLI says when `--method embree` is asked of a build without it.
pub const EMBREE_MISSING: &str = "--method embree needs the `embree` cargo feature: \
apt-get install libembree-dev, then cargo build --release --features embree";

use crate::geometry::{Aabb, CameraView, Ray};
use crate::intersect::obstruction::GridCounters;
use crate::intersect::{ClipStats, Coherence};
use glam::{DVec2, DVec3};

/// What a hit struck.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Prim {
    /// A Bézier piece: index into `Scene::patches`.
    Patch(u32),
    /// A primitive of an instanced object, in one of its placements.
    Placed {
        /// The placement: instanced objects' placements numbered object by
        /// object ([`crate::scene::Scene::instanced`]), placement by
        /// placement.
        instance: u32,
        /// The primitive within the object: for the exact backend the
        /// Bézier piece's index in [`crate::scene::InstancedObject::patches`],
        /// for Embree the triangle of the object's tessellation.
        prim: u32,
    },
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
    /// Texture coordinates `(s, t)`: a mesh's `TEXCOORD_0` (zero without),
    /// an exact surface's by [`crate::scene::SurfaceInfo::uv_to_st`] (zero
    /// when the scene has no textured surface).
    pub st: DVec2,
    /// `∂P/∂s`: with [`SurfaceInteraction::dpdt`] the tangent frame of
    /// normal textures (zero where there are no texture coordinates).
    pub dpds: DVec3,
    /// `∂P/∂t` (see [`SurfaceInteraction::dpds`]).
    pub dpdt: DVec3,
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
    /// The hybrid's counters (the paper's Table 1).
    pub hybrid: HybridStats,
    /// Grid walks of obstruction detection and self-skip.
    pub grid: GridCounters,
    /// Secondary rays tested against their own patch (Table 3's calls).
    pub self_calls: u64,
    /// Of those, how many needed no intersection test at all (Table 3's
    /// "Avoid/Call" numerator).
    pub self_avoided: u64,
    /// Rays that tested the primitive the previous ray of their scanline hit
    /// before walking the BVH (the hybrid's traversal coherence).
    pub lead_tests: u64,
    /// Of those, rays whose closest hit was on that primitive again.
    pub lead_kept: u64,
    /// Shadow rays that tried Newton on the patch that blocked the previous
    /// shadow ray of their scanline before walking the BVH.
    pub shadow_lead_tests: u64,
    /// Of those, rays Newton proved blocked there (no walk at all).
    pub shadow_lead_kept: u64,
    /// Tests of patches without a grid that the patch's slab box decided
    /// (the ray misses it: no clipping).
    pub slab_culled: u64,
    /// Shadow-ray tests of patches without a grid that Newton from the
    /// patch's centre settled (a root on the segment proves the ray
    /// blocked), so they were not clipped.
    pub newton_blocked: u64,
    /// Rays traced as part of a fan (a scanline from one origin): the BVH
    /// was walked once for the fan, and each ray tested only the leaves it
    /// reached.
    pub fan_rays: u64,
    /// Leaves the fans reached, summed over their rays (each ray tests the
    /// boxes of its fan's leaves).
    pub fan_leaves: u64,
    /// Of those, the leaves whose boxes a ray tested: the others lie
    /// beside the ray's plane among the planes through the fan's origin
    /// that contain its normal (two comparisons instead of a box test).
    pub fan_box_tests: u64,
}

impl TraceStats {
    /// Add another set of counters.
    pub fn add(&mut self, o: &TraceStats) {
        self.rays += o.rays;
        self.patch_tests += o.patch_tests;
        self.triangle_tests += o.triangle_tests;
        self.clip.add(&o.clip);
        self.hybrid.add(&o.hybrid);
        self.grid.add(&o.grid);
        self.self_calls += o.self_calls;
        self.self_avoided += o.self_avoided;
        self.lead_tests += o.lead_tests;
        self.lead_kept += o.lead_kept;
        self.shadow_lead_tests += o.shadow_lead_tests;
        self.shadow_lead_kept += o.shadow_lead_kept;
        self.slab_culled += o.slab_culled;
        self.newton_blocked += o.newton_blocked;
        self.fan_rays += o.fan_rays;
        self.fan_leaves += o.fan_leaves;
        self.fan_box_tests += o.fan_box_tests;
    }
}

/// Per-thread state: scratch buffers and counters.
#[derive(Debug, Default)]
pub struct TraceContext {
    /// Clipping buffers.
    pub clip: crate::intersect::ClipScratch,
    /// Counters since the context was made.
    pub stats: TraceStats,
    /// The hybrid's coherent Newton seeds (§4), from ray to ray.
    pub(crate) coherence: Coherence,
    /// The primitive (an index into the backend's list) the previous ray of
    /// the scanline hit, tested first by the next ray.
    pub(crate) prev_lead: Option<u32>,
    /// The primitive the current ray hit.
    pub(crate) cur_lead: Option<u32>,
    /// The BVH leaves the current fan of rays may enter.
    pub(crate) fan_leaves: Vec<bvh::FanLeaf>,
    /// The current fan's pencil of planes (the leaves' ranges are in it).
    pub(crate) fan_pencil: Option<fan::Pencil>,
    /// The scene's own patch that blocked the previous shadow ray of the
    /// scanline, and the root there: where the next one tries Newton first.
    pub(crate) shadow_lead: Option<(u32, f64, f64)>,
    /// The scene's own patch and root that blocked the current shadow ray.
    pub(crate) shadow_found: Option<(u32, f64, f64)>,
}

impl TraceContext {
    /// Forget the Newton seeds of earlier rays: what follows starts a new
    /// scanline. Callers that trace secondary rays coherently (see
    /// [`ExactOptions::secondary_coherence`]) call this at the start of each
    /// image row, so a row's result never depends on the rows a thread
    /// traced before it.
    pub fn start_scanline(&mut self) {
        self.coherence.start_scanline();
        self.prev_lead = None;
        self.cur_lead = None;
        self.shadow_lead = None;
    }

    /// What the current ray found becomes what the next ray starts from.
    pub(crate) fn next_ray(&mut self) {
        self.coherence.next_ray();
        self.prev_lead = self.cur_lead.take();
    }

    /// This context's buffers and counters as a grid walk takes them.
    pub(crate) fn walk_scratch(&mut self) -> crate::intersect::obstruction::WalkScratch<'_> {
        crate::intersect::obstruction::WalkScratch {
            clip: &mut self.clip,
            clip_stats: &mut self.stats.clip,
            counters: &mut self.stats.grid,
        }
    }

    /// This context's seeds, buffers and counters as the hybrid takes them.
    pub(crate) fn hybrid_scratch(&mut self) -> crate::intersect::HybridScratch<'_> {
        crate::intersect::HybridScratch {
            coherence: &mut self.coherence,
            walk: crate::intersect::obstruction::WalkScratch {
                clip: &mut self.clip,
                clip_stats: &mut self.stats.clip,
                counters: &mut self.stats.grid,
            },
            stats: &mut self.stats.hybrid,
        }
    }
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

    /// Told the view of the frame about to be traced, so the backend may plan
    /// its work for it (the exact backend builds obstruction grids only for
    /// patches enough camera rays will meet). For one view the answers are
    /// deterministic; across views they agree to the intersector's
    /// tolerance. The default does nothing.
    fn plan_view(&self, view: &CameraView) {
        let _ = view;
    }

    /// Full surface data for a hit this backend returned for `ray`.
    fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction;

    /// Bounds of everything in the accelerator.
    fn bounds(&self) -> Aabb;

    /// Bytes of memory held by the backend's geometry and acceleration data.
    fn memory_bytes(&self) -> usize;
}
