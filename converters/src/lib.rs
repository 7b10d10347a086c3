//! Format converters and scene generators for patchtrace.
//!
//! This crate turns foreign data (Newell's teaset format) and procedural
//! descriptions (the paper's test scenes) into *plain patch data*: the types in
//! [`data`]. It depends on nothing of the renderer, so the renderer crate can
//! depend on it and write the data out as `.bpt` or glTF.
#![deny(missing_docs)]

pub mod data;
pub mod generate;
pub mod newell;

pub use data::{
    CameraData, LightData, LightKind, MaterialData, MeshData, NurbsData, ObjectData, PatchData,
    SceneData, SurfaceData,
};
