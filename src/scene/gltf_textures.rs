//! The textures of glTF materials: texture references (with
//! `KHR_texture_transform`), samplers, and images decoded from `data:` URIs,
//! buffer views or files beside the scene; and the optional texture mapping
//! of an exact surface (`"texcoord"` in its `extras.patchtrace` entry).
//!
//! Only images a material uses are read, each once, however many textures
//! share it. A missing, unsafe or undecodable image is an error naming the
//! JSON path of the reference that needs it and, for files, the file. Image
//! sizes are checked from the header before any texel is decoded
//! ([`MAX_TEXTURE_SIDE`], [`MAX_TEXTURE_PIXELS`], [`MAX_SCENE_TEXTURE_PIXELS`]).

use super::error::{LoadError, LoadErrorKind, Location};
use super::gltf_buffers::{decode_data_uri, Buffer, Context};
use super::texture::{Filter, MaterialTexturing, Sampler, Texels, TextureImage, TextureRef, Wrap};
use super::types::Material;
use glam::{DAffine2, DMat2, DVec2, DVec3};
use serde_json::Value;
use std::collections::HashMap;
use std::io::Cursor;
use std::sync::Arc;

/// Largest width or height of a texture image, in texels.
pub const MAX_TEXTURE_SIDE: u32 = 16_384;

/// Most texels in one texture image (64 Mi: 256 MiB of 8-bit RGBA).
pub const MAX_TEXTURE_PIXELS: u64 = 1 << 26;

/// Most texels in all the texture images of a scene together (128 Mi).
pub const MAX_SCENE_TEXTURE_PIXELS: u64 = 1 << 27;

/// glTF sampler enums.
const NEAREST: u64 = 9728;
const REPEAT: u64 = 10497;
const CLAMP_TO_EDGE: u64 = 33071;
const MIRRORED_REPEAT: u64 = 33648;

/// Reads the textures of materials, caching decoded images.
pub(crate) struct TextureReader<'a> {
    cx: &'a Context<'a>,
    raw: &'a Value,
    buffers: &'a [Buffer<'a>],
    images: HashMap<usize, Arc<TextureImage>>,
    /// Texels decoded so far, against [`MAX_SCENE_TEXTURE_PIXELS`].
    texels: u64,
}

impl<'a> TextureReader<'a> {
    /// A reader of the document `raw` (its loaded `buffers`).
    pub fn new(cx: &'a Context<'a>, raw: &'a Value, buffers: &'a [Buffer<'a>]) -> Self {
        TextureReader {
            cx,
            raw,
            buffers,
            images: HashMap::new(),
            texels: 0,
        }
    }

    /// Complete `m`, read from glTF material `k`, with its emission and
    /// textures.
    ///
    /// # Errors
    /// A malformed value or an image that cannot be used, at its JSON path.
    pub fn complete(&mut self, k: usize, m: &mut Material) -> Result<(), LoadError> {
        let json = &self.raw["materials"][k];
        let path = format!("materials[{k}]");
        // Emission: the factor times KHR_materials_emissive_strength.
        if let Some(v) = json.get("emissiveFactor") {
            let e = numbers::<3>(v).ok_or_else(|| {
                self.cx.invalid(
                    format!("{path}.emissiveFactor"),
                    "expected 3 finite numbers",
                )
            })?;
            m.emissive = DVec3::from_array(e);
        }
        let strength = &json["extensions"]["KHR_materials_emissive_strength"]["emissiveStrength"];
        if !strength.is_null() {
            let s = strength.as_f64().filter(|s| s.is_finite() && *s >= 0.0);
            let s = s.ok_or_else(|| {
                self.cx.invalid(
                    format!("{path}.extensions.KHR_materials_emissive_strength.emissiveStrength"),
                    "expected a finite number ≥ 0",
                )
            })?;
            m.emissive *= s;
        }
        let pbr = format!("{path}.pbrMetallicRoughness");
        m.textures = MaterialTexturing {
            base_color: self.reference(
                &json["pbrMetallicRoughness"]["baseColorTexture"],
                &format!("{pbr}.baseColorTexture"),
                None,
            )?,
            metallic_roughness: self.reference(
                &json["pbrMetallicRoughness"]["metallicRoughnessTexture"],
                &format!("{pbr}.metallicRoughnessTexture"),
                None,
            )?,
            normal: self.reference(
                &json["normalTexture"],
                &format!("{path}.normalTexture"),
                Some("scale"),
            )?,
            emissive: self.reference(
                &json["emissiveTexture"],
                &format!("{path}.emissiveTexture"),
                None,
            )?,
        };
        Ok(())
    }

    /// The texture a `textureInfo` at `path` refers to, or `None` when it is
    /// absent; `scale_key` names its scale factor (`normalTexture.scale`).
    fn reference(
        &mut self,
        info: &Value,
        path: &str,
        scale_key: Option<&str>,
    ) -> Result<Option<TextureRef>, LoadError> {
        if info.is_null() {
            return Ok(None);
        }
        let index = info["index"].as_u64().ok_or_else(|| {
            self.cx
                .invalid(format!("{path}.index"), "expected a texture index")
        })?;
        let transform_json = &info["extensions"]["KHR_texture_transform"];
        let tpath = format!("{path}.extensions.KHR_texture_transform");
        // texCoord, which the transform may override: only set 0 is read.
        for (v, p) in [
            (&info["texCoord"], format!("{path}.texCoord")),
            (&transform_json["texCoord"], format!("{tpath}.texCoord")),
        ] {
            if !v.is_null() && v.as_u64() != Some(0) {
                return Err(self.cx.invalid(
                    p,
                    format!("texture coordinate set {v} is not supported (only TEXCOORD_0)"),
                ));
            }
        }
        let transform = if transform_json.is_null() {
            DAffine2::IDENTITY
        } else {
            texture_transform(transform_json, &tpath)
                .map_err(|(p, what)| self.cx.invalid(p, what))?
        };
        let scale = match scale_key.map(|k| (k, &info[k])) {
            Some((k, v)) if !v.is_null() => {
                v.as_f64().filter(|s| s.is_finite()).ok_or_else(|| {
                    self.cx
                        .invalid(format!("{path}.{k}"), "expected a finite number")
                })?
            }
            _ => 1.0,
        };
        let texture = &self.raw["textures"][index as usize];
        let xpath = format!("textures[{index}]");
        if !texture.is_object() {
            return Err(self.cx.invalid(
                format!("{path}.index"),
                format!("texture {index} does not exist"),
            ));
        }
        let source = texture["source"].as_u64().ok_or_else(|| {
            self.cx.invalid(
                format!("{xpath}.source"),
                "no image source (only PNG and JPEG images are read)",
            )
        })?;
        let sampler = match texture.get("sampler") {
            None => Sampler::default(),
            Some(s) => {
                let s = s.as_u64().ok_or_else(|| {
                    self.cx
                        .invalid(format!("{xpath}.sampler"), "expected a sampler index")
                })?;
                self.sampler(s)?
            }
        };
        let image = self.image(source, &format!("{xpath}.source"))?;
        Ok(Some(TextureRef {
            image,
            sampler,
            transform,
            scale,
        }))
    }

    /// glTF sampler `k`.
    fn sampler(&self, k: u64) -> Result<Sampler, LoadError> {
        let s = &self.raw["samplers"][k as usize];
        let path = format!("samplers[{k}]");
        if !s.is_object() {
            return Err(self.cx.invalid(path, "no such sampler"));
        }
        let wrap = |key: &str| -> Result<Wrap, LoadError> {
            match s.get(key).map(Value::as_u64) {
                None | Some(Some(REPEAT)) => Ok(Wrap::Repeat),
                Some(Some(CLAMP_TO_EDGE)) => Ok(Wrap::ClampToEdge),
                Some(Some(MIRRORED_REPEAT)) => Ok(Wrap::MirroredRepeat),
                Some(_) => Err(self.cx.invalid(
                    format!("{path}.{key}"),
                    "expected 10497 (REPEAT), 33071 (CLAMP_TO_EDGE) or 33648 (MIRRORED_REPEAT)",
                )),
            }
        };
        let filter = match s.get("magFilter").map(Value::as_u64) {
            Some(Some(NEAREST)) => Filter::Nearest,
            _ => Filter::Linear,
        };
        Ok(Sampler {
            wrap: [wrap("wrapS")?, wrap("wrapT")?],
            filter,
        })
    }

    /// glTF image `k`, decoded once; `path` is the reference that needs it.
    fn image(&mut self, k: u64, path: &str) -> Result<Arc<TextureImage>, LoadError> {
        let key = usize::try_from(k).unwrap_or(usize::MAX);
        if let Some(img) = self.images.get(&key) {
            return Ok(img.clone());
        }
        let json = &self.raw["images"][key];
        let ipath = format!("images[{k}]");
        if !json.is_object() {
            return Err(self.cx.invalid(path, format!("image {k} does not exist")));
        }
        let (bytes, file): (std::borrow::Cow<'_, [u8]>, _) = if let Some(uri) = json["uri"].as_str()
        {
            let upath = format!("{ipath}.uri");
            if uri.starts_with("data:") {
                let b = decode_data_uri(uri).map_err(|what| self.cx.invalid(&upath, what))?;
                (b.into(), None)
            } else {
                let file = self.cx.resolve(&upath, uri)?;
                let b = std::fs::read(&file).map_err(|e| {
                    self.cx.err(
                        &upath,
                        LoadErrorKind::Referenced(Box::new(LoadError::new(
                            &file,
                            Location::File,
                            LoadErrorKind::Io(e.to_string()),
                        ))),
                    )
                })?;
                (b.into(), Some(file))
            }
        } else if let Some(view) = json["bufferView"].as_u64() {
            let b = self
                .view_bytes(view)
                .map_err(|what| self.cx.invalid(format!("{ipath}.bufferView"), what))?;
            (b.into(), None)
        } else {
            return Err(self.cx.invalid(&ipath, "neither a uri nor a bufferView"));
        };
        let image = self.decode(&bytes).map_err(|what| match &file {
            Some(f) => self.cx.err(
                format!("{ipath}.uri"),
                LoadErrorKind::Referenced(Box::new(LoadError::new(
                    f,
                    Location::File,
                    LoadErrorKind::Invalid(what),
                ))),
            ),
            None => self.cx.invalid(&ipath, what),
        })?;
        let image = Arc::new(image);
        self.images.insert(key, image.clone());
        Ok(image)
    }

    /// The bytes of buffer view `k`, checked against the loaded buffer.
    fn view_bytes(&self, k: u64) -> Result<&'a [u8], String> {
        let view = &self.raw["bufferViews"][k as usize];
        if !view.is_object() {
            return Err(format!("buffer view {k} does not exist"));
        }
        let num = |key: &str, default: u64| view.get(key).map_or(Some(default), Value::as_u64);
        let (Some(buffer), Some(offset), Some(length)) = (
            num("buffer", u64::MAX),
            num("byteOffset", 0),
            num("byteLength", u64::MAX),
        ) else {
            return Err(format!("buffer view {k} is malformed"));
        };
        let data = usize::try_from(buffer)
            .ok()
            .and_then(|b| self.buffers.get(b))
            .ok_or_else(|| {
                format!("buffer view {k} refers to buffer {buffer}, which does not exist")
            })?;
        offset
            .checked_add(length)
            .and_then(|end| data.get(usize::try_from(offset).ok()?..usize::try_from(end).ok()?))
            .ok_or_else(|| {
                format!(
                    "buffer view {k} (bytes {offset}..{}) runs past the end of buffer {buffer} ({} bytes)",
                    offset.saturating_add(length),
                    data.len()
                )
            })
    }

    /// Decode a PNG or JPEG, its size checked from the header first.
    fn decode(&mut self, bytes: &[u8]) -> Result<TextureImage, String> {
        let reader = || -> Result<image::ImageReader<Cursor<&[u8]>>, String> {
            let r = image::ImageReader::new(Cursor::new(bytes))
                .with_guessed_format()
                .map_err(|e| format!("cannot read the image: {e}"))?;
            match r.format() {
                Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => Ok(r),
                _ => Err("not a PNG or JPEG image".into()),
            }
        };
        let (w, h) = reader()?
            .into_dimensions()
            .map_err(|e| format!("cannot read the image's header: {e}"))?;
        let pixels = u64::from(w) * u64::from(h);
        if w == 0
            || h == 0
            || w > MAX_TEXTURE_SIDE
            || h > MAX_TEXTURE_SIDE
            || pixels > MAX_TEXTURE_PIXELS
        {
            return Err(format!(
                "the image is {w} × {h} texels; at most {MAX_TEXTURE_SIDE} a side and \
                 {MAX_TEXTURE_PIXELS} in all are read"
            ));
        }
        if self.texels + pixels > MAX_SCENE_TEXTURE_PIXELS {
            return Err(format!(
                "the scene's images would hold more than {MAX_SCENE_TEXTURE_PIXELS} texels in all"
            ));
        }
        let mut r = reader()?;
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(w);
        limits.max_image_height = Some(h);
        // The decoded image (at most 16-bit RGBA) and one conversion.
        limits.max_alloc = Some(2 * 8 * pixels + (1 << 20));
        r.limits(limits);
        let img = r
            .decode()
            .map_err(|e| format!("cannot decode the image: {e}"))?;
        let texels = match img.color() {
            image::ColorType::L8
            | image::ColorType::La8
            | image::ColorType::Rgb8
            | image::ColorType::Rgba8 => {
                Texels::Bits8(img.into_rgba8().pixels().map(|p| p.0).collect())
            }
            _ => Texels::Bits16(img.into_rgba16().pixels().map(|p| p.0).collect()),
        };
        self.texels += pixels;
        Ok(TextureImage {
            width: w,
            height: h,
            texels,
        })
    }
}

/// A `KHR_texture_transform` object as the affine map it stands for:
/// scale, then rotation counter-clockwise as seen on the image (`t` down),
/// then offset: `s' = cos r·sx·s + sin r·sy·t + ox`,
/// `t' = −sin r·sx·s + cos r·sy·t + oy`.
fn texture_transform(v: &Value, path: &str) -> Result<DAffine2, (String, String)> {
    let pair = |key: &str, default: [f64; 2]| match v.get(key) {
        None => Ok(default),
        Some(x) => numbers::<2>(x).ok_or_else(|| {
            (
                format!("{path}.{key}"),
                "expected 2 finite numbers".to_string(),
            )
        }),
    };
    let offset = pair("offset", [0.0, 0.0])?;
    let scale = pair("scale", [1.0, 1.0])?;
    let rotation = match v.get("rotation") {
        None => 0.0,
        Some(x) => x.as_f64().filter(|r| r.is_finite()).ok_or_else(|| {
            (
                format!("{path}.rotation"),
                "expected a finite number".to_string(),
            )
        })?,
    };
    Ok(khr_texture_transform(
        DVec2::from_array(offset),
        rotation,
        DVec2::from_array(scale),
    ))
}

/// The map of `KHR_texture_transform` with these values (see
/// [`texture_transform`]).
pub(crate) fn khr_texture_transform(offset: DVec2, rotation: f64, scale: DVec2) -> DAffine2 {
    let (sin, cos) = rotation.sin_cos();
    let rotate = DMat2::from_cols(DVec2::new(cos, -sin), DVec2::new(sin, cos));
    DAffine2::from_mat2_translation(rotate * DMat2::from_diagonal(scale), offset)
}

/// The optional `"texcoord"` of an `extras.patchtrace.surfaces` entry at
/// `path`: `[[a, b, c], [d, e, f]]`, the map `s = a·u + b·v + c`,
/// `t = d·u + e·v + f` of the surface's normalised `(u, v)`; the identity
/// when absent. The map must be invertible (normal maps need its inverse).
pub(crate) fn surface_texcoord(entry: &Value, path: &str) -> Result<DAffine2, (String, String)> {
    let Some(v) = entry.get("texcoord") else {
        return Ok(DAffine2::IDENTITY);
    };
    let path = format!("{path}.texcoord");
    let rows = v.as_array().filter(|r| r.len() == 2).ok_or_else(|| {
        (
            path.clone(),
            "expected two rows [[a, b, c], [d, e, f]] (s = a·u + b·v + c, t = d·u + e·v + f)"
                .to_string(),
        )
    })?;
    let mut m = [[0.0; 3]; 2];
    for (k, row) in rows.iter().enumerate() {
        m[k] = numbers::<3>(row).ok_or_else(|| {
            (
                format!("{path}[{k}]"),
                "expected 3 finite numbers".to_string(),
            )
        })?;
    }
    let map = DAffine2::from_cols_array(&[m[0][0], m[1][0], m[0][1], m[1][1], m[0][2], m[1][2]]);
    let det = map.matrix2.determinant();
    if !(det != 0.0 && det.is_finite() && map.inverse().is_finite()) {
        return Err((
            path,
            "the map is not invertible (its 2 × 2 part is singular)".to_string(),
        ));
    }
    Ok(map)
}

/// A JSON array of exactly `N` finite numbers.
fn numbers<const N: usize>(v: &Value) -> Option<[f64; N]> {
    let a = v.as_array().filter(|a| a.len() == N)?;
    let mut out = [0.0; N];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64().filter(|x| x.is_finite())?;
    }
    Some(out)
}
