//! Textures seen head-on against texels computed in the test (mapping,
//! wrap modes, sRGB, transforms, metallic), normal maps against glTF's frame,
//! image sources and their errors, and the writer's textures read back.

#[path = "../common/mod.rs"]
mod common;

mod texture_images;
mod texture_mapping;
mod texture_normal_map;
mod texture_writer;
