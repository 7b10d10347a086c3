//! Scenes: exact surfaces, triangle meshes, materials, camera and lights, in
//! world space, as loaded from a patch file (`.bpt`) or glTF 2.0.
//!
//! Surfaces are numbered in one documented order (see `docs/formats.md`): for
//! a patch file, file order; for glTF, the order in which the default scene's
//! nodes are visited depth first (children in array order), and within a node's
//! mesh, primitives in order and their `extras.patchtrace.surfaces` in order.
//! `patchtrace info` lists them in that order.

mod types;

pub use types::{
    Camera, Light, LightKind, Material, Scene, ScenePatch, SurfaceInfo, SurfaceKind, TriangleMesh,
};
