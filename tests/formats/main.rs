//! The scene formats: the readers, writers and path rules of patch files
//! and glTF (trims, instances, external files, binary buffers), the
//! coordinate range refused at load, glTF animations at a scene time, and the
//! checked-in scenes reproduced from their generators.

#[path = "../common/mod.rs"]
mod common;

mod animation;
mod format_bpt;
mod format_cli;
mod format_external_files;
mod format_gltf;
mod format_gltf_binary;
mod format_gltf_scene;
mod format_instances;
mod format_load_scene;
mod format_trims;
mod format_writers;
mod scene_range;
mod scenes;
