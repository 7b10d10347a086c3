//! Textured materials: sampling images (wrap modes, nearest or bilinear
//! filtering, sRGB decoding) and the material inputs at a shading point.
//!
//! Texture coordinates come with the hit ([`SurfaceInteraction::st`]): a
//! mesh's `TEXCOORD_0`, or an exact surface's `(u, v)` normalised to its
//! domain and mapped by its `texcoord` map (see `docs/formats.md`). Each
//! texture reference then applies its `KHR_texture_transform`.
//!
//! [`SurfaceInteraction::st`]: crate::accel::SurfaceInteraction::st

mod sample;
mod shading;

pub use sample::{sample, srgb_to_linear, Encoding};
pub use shading::{perturbed_normal, textured_inputs, TexturedInputs};
