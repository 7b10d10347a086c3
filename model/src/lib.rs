//! The plain scene data of patchtrace.
//!
//! Rational Bézier patches and NURBS surfaces as plain numbers, materials,
//! objects, triangle meshes, a camera and punctual lights: what the format
//! converters and scene generators (crate `patchtrace-converters`) produce,
//! what the renderer (crate `patchtrace`) writes as a patch file or glTF and
//! reads back from a patch file. The types carry no invariants of their own;
//! they are plain data, with public fields.
//!
//! ```
//! use patchtrace_model::{ObjectData, PatchData, SceneData, SurfaceData, IDENTITY};
//! // The unit square in the z = 0 plane, as a bilinear patch, u fastest.
//! let square = PatchData {
//!     degree: (1, 1),
//!     points: vec![[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0],
//!                  [0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 1.0]],
//! };
//! let scene = SceneData {
//!     objects: vec![ObjectData {
//!         name: "square".into(),
//!         surfaces: vec![SurfaceData::Bezier(square)],
//!         material: 0,
//!         transform: IDENTITY,
//!     }],
//!     ..SceneData::default()
//! };
//! assert_eq!(scene.objects[0].surfaces.len(), 1);
//! ```
#![deny(missing_docs)]

mod data;

pub use data::{
    CameraData, LightData, LightKind, MaterialData, MeshData, NurbsData, ObjectData, PatchData,
    SceneData, SurfaceData, IDENTITY,
};
