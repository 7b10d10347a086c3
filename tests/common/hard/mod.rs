//! The harness of the hard-case tests (`tests/clip_hard_cases.rs`), by
//! concept: `method` (the methods every case runs through, and running one
//! case with one of them), `reference` (independent answers: the
//! ray/sphere quadratic, the ray/torus quartic, the brute-force finder),
//! `scenes` (scenes built from plain patch data), `rules` (what "correct"
//! means: the bounds, and the tally of what went wrong) and `engine` (the
//! engine under test, run both ways and checked against a reference).
#![allow(dead_code)]

mod engine;
mod method;
mod reference;
mod rules;
mod scenes;

// A hard-case file takes everything from `common::hard::*` (test binaries
// that use other parts of `common` leave these unused).
#[allow(unused_imports)]
pub use {engine::*, method::*, reference::*, rules::*, scenes::*};

/// Deterministic random numbers.
#[allow(unused_imports)]
pub use super::rng::Rng;

pub const EPS: f64 = f64::EPSILON;
