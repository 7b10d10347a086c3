//! Ray/patch intersection: the paper's algorithm, section by section.
//!
//! | paper | module |
//! |---|---|
//! | §2.1 projection of the patch into the ray's frame | [`frame`] |
//! | §2.2 Bézier clipping (with Campagna et al.'s corrections) | [`clip`] |
//! | §2.3 Newton's method on the projected system | [`newton`](mod@newton) |
//! | §3 obstruction detection: per-patch grids of flat pieces with oriented-slab boxes | [`obstruction`] |
//! | §4 the hybrid: coherent Newton verified by obstruction detection, clipping as fallback | [`hybrid`] |
//! | §5 secondary rays skipping needless self-intersection tests | [`hybrid`] |
//!
//! Plain triangles (floors, walls) are intersected by [`triangle`].

pub mod clip;
pub mod frame;
pub mod hybrid;
pub mod newton;
pub mod obstruction;
pub mod triangle;

pub use clip::{
    clip_patch, clip_patch_leaving, clip_patch_region, clip_patch_trimmed, ClipScratch, ClipStats,
    Query,
};
pub use frame::RayFrame;
pub use hybrid::{Coherence, Hybrid, HybridScratch, HybridStats};
pub use newton::{newton, NewtonOptions, NewtonOutcome, NewtonVariant};

/// A cheap hit record on one patch: ray parameter and patch parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchHit {
    /// Ray parameter: the point is `o + t·d`.
    pub t: f64,
    /// Patch parameter u in `[0, 1]`.
    pub u: f64,
    /// Patch parameter v in `[0, 1]`.
    pub v: f64,
}
