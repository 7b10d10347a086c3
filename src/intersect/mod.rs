//! Ray/patch intersection: Bézier clipping, Newton's method, triangles.

pub mod clip;
pub mod frame;
pub mod newton;
pub mod triangle;

pub use clip::{clip_patch, clip_patch_region, ClipScratch, ClipStats, Query};
pub use frame::RayFrame;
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
