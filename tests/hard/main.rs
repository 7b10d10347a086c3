//! The hard numerical cases, one family per module (degrees, grazing rays,
//! poles, double roots and folds, scale, seams, ray windows), each run with
//! clipping and with the hybrid's full and simple Newton against a reference
//! that does not use the code under test (`common/hard/`). Figures are
//! printed with `cargo test --test hard -- --nocapture`.

#[path = "../common/mod.rs"]
mod common;

mod hard_degrees;
mod hard_grazing;
mod hard_poles;
mod hard_roots;
mod hard_scale;
mod hard_seams;
mod hard_windows;
