//! The Embree baseline against the exact tracer (hits, error against the
//! tessellation tolerance, textures). Built only with `--features embree`
//! (`required-features` in Cargo.toml).

#[path = "../common/mod.rs"]
mod common;

mod embree;
mod texture_embree;
