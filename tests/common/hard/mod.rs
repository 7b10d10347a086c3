//! The hard cases of exact closest-hit tracing: the harness shared by the
//! integration tests `tests/hard/hard_*.rs` (the test binary `hard`), one
//! file per family:
//!
//! - `hard_grazing.rs`: grazing rays and silhouettes;
//! - `hard_poles.rs`: poles and collapsed edges;
//! - `hard_seams.rs`: roots on patch boundaries, seams and corners (sphere,
//!   torus, teapot), and rays from inside a closed surface;
//! - `hard_roots.rs`: double and near-double roots (tangent rays, close root
//!   pairs) and a folded patch;
//! - `hard_windows.rs`: any-hit queries on ray windows around the first root;
//! - `hard_scale.rs`: scale and translation invariance, and hit points on the
//!   analytic surface at a tight tolerance;
//! - `hard_degrees.rs`: degree extremes (planar and bilinear patches, degree
//!   15 by exact elevation, a NURBS sphere with double interior knots).
//!
//! Across the families: rational weights (the sphere, torus and NURBS sphere
//! nets, random weights on the folded patch); Newton converging to a farther
//! root (the hybrid traces every case again along scanlines, Newton seeded by
//! the previous ray's hit; the folded patch stacks three layers); and
//! self-intersection of secondary rays (windows starting just past the first
//! root, rays from inside a closed surface). Each is checked against an
//! independent answer: the ray/sphere quadratic, the ray/torus quartic (all
//! real roots isolated by the recursive derivative method; tangency measured
//! by the exact signed distance at its critical points), or the brute-force
//! quadtree finder (`tests/common/brute.rs`), its root taken to ulps by an
//! independent 3×3 Newton. Nothing expected comes from the code under test.
//! Each case is three tests, one per method (`case::clip`,
//! `case::hybrid_full`, `case::hybrid_simple`; see `hard_case!`). Every ray
//! goes through both `ExactAccel` with that method (`closest_hit`,
//! `occluded`, `interaction`; for the hybrid also `closest_hits` along
//! scanlines) and `clip_patch` on every patch (Query::Closest and
//! Query::Any).
//!
//! This folder, by concept: `method` (the methods every case runs through,
//! running one case with one of them, and `hard_case!`), `reference`
//! (independent answers), `scenes` (scenes built from plain patch data, and
//! the standard sphere and torus setups), `rays` (ray builders several
//! families share), `rules` (what "correct" means: the bounds, and the tally
//! of what went wrong) and `engine` (the engine under test, run both ways
//! and checked against a reference).
//!
//! Figures (max errors, leak counts, timings, and per test the scanline
//! Newton counters) are printed with
//! `cargo test --test hard -- --nocapture`.
#![allow(dead_code)]

mod engine;
mod method;
mod rays;
mod reference;
mod rules;
mod scenes;

// A hard-case file takes everything from `common::hard::*` (test binaries
// that use other parts of `common` leave these unused).
#[allow(unused_imports)]
pub use {engine::*, method::*, rays::*, reference::*, rules::*, scenes::*};

/// Deterministic random numbers.
#[allow(unused_imports)]
pub use super::rng::Rng;

pub const EPS: f64 = f64::EPSILON;
