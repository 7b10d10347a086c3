//! # patchtrace
//!
//! Exact ray tracing of rational Bézier and NURBS surfaces, after "An efficient
//! and stable ray tracing algorithm for parametric surfaces" (Bézier clipping
//! combined with coherent Newton iteration and obstruction detection).
#![deny(missing_docs)]

/// The plain scene data the writers take and the patch-file reader gives
/// (crate `patchtrace-model`), re-exported so callers name the very types
/// this crate's API uses.
pub use patchtrace_model as model;

pub mod accel;
pub mod compare;
pub mod geometry;
pub mod intersect;
pub mod render;
pub mod scene;
pub mod surface;
pub mod tessellate;
#[cfg(test)]
mod test_rng;
pub mod trim;
