//! Textures as a loaded scene holds them: decoded images, their samplers,
//! and the references materials make to them.
//!
//! Texture coordinates `(s, t)` follow glTF: `(0, 0)` is the top-left corner
//! of the image, `s` runs right and `t` down, one image per unit square.
//! Sampling (wrap modes, filtering, sRGB decoding) is the renderer's
//! ([`crate::render::texture`]).

use glam::DAffine2;
pub use patchtrace_model::{FilterData as Filter, WrapData as Wrap};
use std::fmt;
use std::sync::Arc;

/// The texels of a decoded image, row by row from the top, RGBA.
#[derive(Clone, PartialEq)]
pub enum Texels {
    /// 8 bits per channel.
    Bits8(Vec<[u8; 4]>),
    /// 16 bits per channel.
    Bits16(Vec<[u16; 4]>),
}

/// A decoded image: `width × height` texels, stored as encoded (sRGB or
/// linear is decided by the use, see [`TextureRef`]).
#[derive(Clone, PartialEq)]
pub struct TextureImage {
    /// Width in texels (≥ 1).
    pub width: u32,
    /// Height in texels (≥ 1).
    pub height: u32,
    /// `width · height` texels, row 0 the top row.
    pub texels: Texels,
}

impl TextureImage {
    /// Channel values of texel `(x, y)` (both in range) as stored, in `[0, 1]`.
    #[inline]
    pub fn texel(&self, x: u32, y: u32) -> [f64; 4] {
        let k = y as usize * self.width as usize + x as usize;
        match &self.texels {
            Texels::Bits8(t) => t[k].map(|c| f64::from(c) / 255.0),
            Texels::Bits16(t) => t[k].map(|c| f64::from(c) / 65535.0),
        }
    }

    /// Bytes held by the texels.
    pub fn bytes(&self) -> usize {
        match &self.texels {
            Texels::Bits8(t) => t.len() * 4,
            Texels::Bits16(t) => t.len() * 8,
        }
    }
}

impl fmt::Debug for TextureImage {
    /// The size only: a texel dump helps nobody.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let bits = match self.texels {
            Texels::Bits8(_) => 8,
            Texels::Bits16(_) => 16,
        };
        write!(
            f,
            "TextureImage({}×{}, {bits}-bit)",
            self.width, self.height
        )
    }
}

/// How an image is sampled (a glTF sampler).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sampler {
    /// Wrap mode along `s` and along `t`.
    pub wrap: [Wrap; 2],
    /// Filtering (glTF's `magFilter`; without mip-maps minification filters
    /// the same way).
    pub filter: Filter,
}

/// A material's use of a texture.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// The decoded image (shared by every reference to the same glTF image).
    pub image: Arc<TextureImage>,
    /// Its sampler.
    pub sampler: Sampler,
    /// Texture coordinates to image coordinates: the reference's
    /// `KHR_texture_transform` (the identity without one).
    pub transform: DAffine2,
    /// The normal texture's `scale` (1 for other textures).
    pub scale: f64,
}

/// The textures of a [`super::Material`], each optional.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MaterialTexturing {
    /// `baseColorTexture`: sRGB, multiplies the base colour.
    pub base_color: Option<TextureRef>,
    /// `metallicRoughnessTexture`: linear, blue multiplies metallic, green
    /// roughness.
    pub metallic_roughness: Option<TextureRef>,
    /// `normalTexture`: linear, a tangent-space normal.
    pub normal: Option<TextureRef>,
    /// `emissiveTexture`: sRGB, multiplies the emissive colour.
    pub emissive: Option<TextureRef>,
}

impl MaterialTexturing {
    /// Whether any texture is present.
    pub fn any(&self) -> bool {
        self.base_color.is_some()
            || self.metallic_roughness.is_some()
            || self.normal.is_some()
            || self.emissive.is_some()
    }
}
