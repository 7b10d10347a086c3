//! The textures of a written glTF: images (a `data:` URI in `.gltf`, a
//! buffer view in `.glb`), samplers and textures, each written once however
//! many materials share it, and the texture references of materials
//! (with `KHR_texture_transform` where they transform).

use super::*;
use patchtrace_model::{FilterData, TextureData, TextureTransformData, WrapData};

const NEAREST: u32 = 9728;
const LINEAR: u32 = 9729;
const REPEAT: u32 = 10497;
const CLAMP_TO_EDGE: u32 = 33071;
const MIRRORED_REPEAT: u32 = 33648;

impl Writer {
    /// The material's texture references, into `mat` (its
    /// `pbrMetallicRoughness` already there) and `pbr`.
    pub(super) fn material_textures(
        &mut self,
        what: &str,
        m: &MaterialData,
        mat: &mut Map<String, Value>,
        pbr: &mut Map<String, Value>,
    ) -> Result<(), WriteError> {
        let t = &m.textures;
        if let Some(tex) = &t.base_color {
            let info = self.texture_info(&format!("{what}.base_color_texture"), tex)?;
            pbr.insert("baseColorTexture".into(), info);
        }
        if let Some(tex) = &t.metallic_roughness {
            let info = self.texture_info(&format!("{what}.metallic_roughness_texture"), tex)?;
            pbr.insert("metallicRoughnessTexture".into(), info);
        }
        if let Some((tex, scale)) = &t.normal {
            let w = format!("{what}.normal_texture");
            finite(&w, [scale])?;
            let mut info = self.texture_info(&w, tex)?;
            if *scale != 1.0 {
                info["scale"] = json!(scale);
            }
            mat.insert("normalTexture".into(), info);
        }
        if let Some(tex) = &t.emissive {
            let info = self.texture_info(&format!("{what}.emissive_texture"), tex)?;
            mat.insert("emissiveTexture".into(), info);
        }
        Ok(())
    }

    /// A `textureInfo` for `tex`, its image, sampler and texture written
    /// once.
    fn texture_info(&mut self, what: &str, tex: &TextureData) -> Result<Value, WriteError> {
        let image = self.image(what, tex)?;
        let sampler = self.sampler(tex.wrap, tex.filter);
        let texture = json!({"sampler": sampler, "source": image});
        let index = match self.textures.iter().position(|t| *t == texture) {
            Some(k) => k,
            None => {
                self.textures.push(texture);
                self.textures.len() - 1
            }
        };
        let mut info = json!({"index": index});
        if let Some(TextureTransformData {
            offset,
            rotation,
            scale,
        }) = tex.transform
        {
            finite(
                &format!("{what}.transform"),
                offset.iter().chain(&scale).chain([&rotation]),
            )?;
            self.used.insert("KHR_texture_transform");
            info["extensions"] = json!({"KHR_texture_transform": {
                "offset": nums(&offset), "rotation": rotation, "scale": nums(&scale)
            }});
        }
        Ok(info)
    }

    /// The index of `tex`'s image, written on first use.
    fn image(&mut self, what: &str, tex: &TextureData) -> Result<usize, WriteError> {
        let img = &tex.image;
        if !matches!(img.mime_type.as_str(), "image/png" | "image/jpeg") {
            return Err(WriteError::Invalid(format!(
                "{what}: image MIME type {:?} is neither image/png nor image/jpeg",
                img.mime_type
            )));
        }
        if let Some(k) = self.image_data.iter().position(|d| *d == *img) {
            return Ok(k);
        }
        let mut json = Map::new();
        put_name(&mut json, &img.name);
        if self.binary {
            let offset = self.bin.len();
            self.bin.extend_from_slice(&img.bytes);
            let length = img.bytes.len();
            // Later blocks stay 4-byte aligned.
            self.bin.resize(self.bin.len().next_multiple_of(4), 0);
            self.views
                .push(json!({"buffer": 0, "byteOffset": offset, "byteLength": length}));
            json.insert("bufferView".into(), json!(self.views.len() - 1));
            json.insert("mimeType".into(), json!(img.mime_type));
        } else {
            let uri = format!(
                "data:{};base64,{}",
                img.mime_type,
                base64::engine::general_purpose::STANDARD.encode(&img.bytes)
            );
            json.insert("uri".into(), json!(uri));
        }
        self.images.push(Value::Object(json));
        self.image_data.push(img.clone());
        Ok(self.images.len() - 1)
    }

    /// The index of the sampler with these modes, written on first use.
    fn sampler(&mut self, wrap: [WrapData; 2], filter: FilterData) -> usize {
        let code = |w: WrapData| match w {
            WrapData::Repeat => REPEAT,
            WrapData::ClampToEdge => CLAMP_TO_EDGE,
            WrapData::MirroredRepeat => MIRRORED_REPEAT,
        };
        let f = match filter {
            FilterData::Linear => LINEAR,
            FilterData::Nearest => NEAREST,
        };
        let s =
            json!({"magFilter": f, "minFilter": f, "wrapS": code(wrap[0]), "wrapT": code(wrap[1])});
        match self.samplers.iter().position(|x| *x == s) {
            Some(k) => k,
            None => {
                self.samplers.push(s);
                self.samplers.len() - 1
            }
        }
    }
}
