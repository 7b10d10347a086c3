//! Rendered images: golden images, shadows and silhouettes, cameras and
//! their overrides, the picture options (exposure, tone mapping,
//! backgrounds), and tiles and crop windows merged back (with the merge's
//! refusals).

#[path = "../common/mod.rs"]
mod common;

mod cameras;
mod merge_errors;
mod picture;
mod render;
mod tiles;
