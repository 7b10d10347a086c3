//! The plain scene data of patchtrace.
//!
//! Rational Bézier patches and NURBS surfaces as plain numbers, materials,
//! objects, triangle meshes, a camera and punctual lights: what the format
//! converters and scene generators (crate `patchtrace-converters`) produce,
//! what the renderer (crate `patchtrace`) writes as a patch file or glTF and
//! reads back from a patch file. The types are plain data with public fields;
//! what makes a surface valid is defined once, in [`check`], and the
//! `validate` methods ([`SurfaceData::validate`]) apply it without building
//! or splitting anything. The renderer's surface constructors use the same
//! checks, so data that validates builds.
//!
//! Camera placement lives here too, as pure geometry ([`ViewFrame`],
//! [`framing_eye`], [`CameraData::fit`]), so the renderer and the generators
//! share one implementation of each.
//!
//! ```
//! use patchtrace_model::{ObjectData, PatchData, SceneData, SurfaceData, IDENTITY};
//! // The unit square in the z = 0 plane, as a bilinear patch, u fastest.
//! let square = PatchData {
//!     degree: (1, 1),
//!     points: vec![[0.0, 0.0, 0.0, 1.0], [1.0, 0.0, 0.0, 1.0],
//!                  [0.0, 1.0, 0.0, 1.0], [1.0, 1.0, 0.0, 1.0]],
//!     trim: Vec::new(),
//! };
//! let scene = SceneData {
//!     objects: vec![ObjectData {
//!         name: "square".into(),
//!         surfaces: vec![SurfaceData::Bezier(square)],
//!         material: 0,
//!         transform: IDENTITY,
//!         instances: Vec::new(),
//!     }],
//!     ..SceneData::default()
//! };
//! assert_eq!(scene.objects[0].surfaces.len(), 1);
//! assert_eq!(scene.objects[0].surfaces[0].validate(), Ok(()));
//! ```
#![deny(missing_docs)]

mod animation;
mod camera;
pub mod check;
mod data;
pub mod trim;

pub use animation::{AnimatedProperty, AnimationData, AnimationTarget, ChannelData, Interpolation};
pub use camera::{framing_eye, ViewFrame};
pub use check::{SurfaceError, MAX_DEGREE};
pub use data::{
    CameraData, FilterData, ImageData, LightData, LightKind, MaterialData, MaterialTextures,
    MeshData, NurbsData, ObjectData, PatchData, SceneData, SurfaceData, TextureData,
    TextureTransformData, WrapData, IDENTITY, Z_UP_TO_Y_UP,
};
pub use trim::{TrimCurveData, TrimError, TrimLoopData, TrimPlace};
