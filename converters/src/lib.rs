//! Format converters and scene generators for patchtrace.
//!
//! This crate turns foreign data (Newell's teaset format) and procedural
//! descriptions (the paper's test scenes) into plain scene data, the types of
//! the `patchtrace-model` crate. It depends on nothing of the renderer, so the
//! renderer crate can depend on it and write the data out as `.bpt` or glTF.
#![deny(missing_docs)]

pub mod generate;
pub mod newell;
pub mod step;
