//! What a rendered image file says about itself: the size of the whole
//! image, where the file's pixels lie in it, and what was rendered. Tiles of
//! one render carry the same description but for their window, so that
//! `patchtrace merge` can put them together and refuse tiles of different
//! renders.
//!
//! The description is one ASCII JSON text, in a PNG `tEXt` chunk and an EXR
//! header attribute, both named [`INFO_KEY`]:
//!
//! ```json
//! {"image":[640,480],"render":{"scene":"teapot.gltf","spp":4,...},"version":1,"window":[0,120,640,120]}
//! ```
//!
//! ```
//! use patchtrace::render::{ImageInfo, PixelWindow};
//! let mut render = serde_json::Map::new();
//! render.insert("spp".into(), 4.into());
//! let info = ImageInfo { width: 8, height: 6, window: PixelWindow::tile(1, 2, 8, 6).unwrap(), render };
//! assert_eq!(ImageInfo::from_text(&info.to_text()).unwrap(), info);
//! ```

use super::window::PixelWindow;
use serde_json::{json, Map, Value};

/// The PNG text keyword and EXR attribute name of the description.
pub const INFO_KEY: &str = "patchtrace";

/// The version of the description's layout.
const INFO_VERSION: u64 = 1;

/// A rendered image's description of itself.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageInfo {
    /// Width of the whole image, in pixels.
    pub width: u32,
    /// Height of the whole image.
    pub height: u32,
    /// The pixels this file holds (the whole image, or a tile).
    pub window: PixelWindow,
    /// What was rendered: the scene and every option that changes the
    /// pixels. Tiles merge only when these are equal.
    pub render: Map<String, Value>,
}

impl ImageInfo {
    /// The description as ASCII JSON text (keys sorted; characters beyond
    /// ASCII escaped, as PNG `tEXt` and EXR text want).
    pub fn to_text(&self) -> String {
        let w = &self.window;
        let v = json!({
            "version": INFO_VERSION,
            "image": [self.width, self.height],
            "window": [w.x0, w.y0, w.width, w.height],
            "render": self.render,
        });
        ascii_json(&v.to_string())
    }

    /// Read a description written by [`ImageInfo::to_text`].
    ///
    /// # Errors
    /// What is wrong with the text, naming the field: not JSON, another
    /// version, a missing or malformed field, or a window outside the image.
    pub fn from_text(text: &str) -> Result<Self, String> {
        let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON ({e})"))?;
        let version = v["version"].as_u64();
        if version != Some(INFO_VERSION) {
            return Err(format!(
                "version {} (this patchtrace reads version {INFO_VERSION})",
                v["version"]
            ));
        }
        let numbers = |key: &str, n: usize| -> Result<Vec<u32>, String> {
            let a = v[key].as_array().filter(|a| a.len() == n).ok_or_else(|| {
                format!(
                    "\"{key}\": expected an array of {n} integers, found {}",
                    v[key]
                )
            })?;
            a.iter()
                .map(|x| {
                    x.as_u64()
                        .and_then(|x| u32::try_from(x).ok())
                        .ok_or_else(|| format!("\"{key}\": {x} is not a pixel count"))
                })
                .collect()
        };
        let image = numbers("image", 2)?;
        let w = numbers("window", 4)?;
        let window = PixelWindow {
            x0: w[0],
            y0: w[1],
            width: w[2],
            height: w[3],
        };
        if !window.fits(image[0], image[1]) {
            return Err(format!(
                "\"window\": {:?} is empty or not within the {} × {} image",
                w, image[0], image[1]
            ));
        }
        let render = v["render"]
            .as_object()
            .cloned()
            .ok_or_else(|| "\"render\": expected an object".to_string())?;
        Ok(ImageInfo {
            width: image[0],
            height: image[1],
            window,
            render,
        })
    }
}

/// JSON text with every character beyond ASCII written as `\uXXXX` (such
/// characters occur only inside strings, where the escape means the same).
fn ascii_json(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_ascii() {
            out.push(c);
        } else {
            let mut units = [0u16; 2];
            for u in c.encode_utf16(&mut units) {
                out.push_str(&format!("\\u{u:04x}"));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_ascii_names_round_trip_as_ascii() {
        let mut render = Map::new();
        render.insert("scene".into(), "théière 🫖.gltf".into());
        let info = ImageInfo {
            width: 3,
            height: 2,
            window: PixelWindow::full(3, 2),
            render,
        };
        let text = info.to_text();
        assert!(text.is_ascii(), "{text}");
        assert_eq!(ImageInfo::from_text(&text).unwrap(), info);
    }

    #[test]
    fn malformed_descriptions_name_the_field() {
        let e = ImageInfo::from_text("{").unwrap_err();
        assert!(e.starts_with("not JSON"), "{e}");
        let e = ImageInfo::from_text(r#"{"version":2}"#).unwrap_err();
        assert!(e.contains("version 2"), "{e}");
        let e = ImageInfo::from_text(r#"{"version":1,"image":[4],"window":[0,0,1,1],"render":{}}"#)
            .unwrap_err();
        assert!(e.contains("\"image\""), "{e}");
        let e =
            ImageInfo::from_text(r#"{"version":1,"image":[4,4],"window":[3,0,2,1],"render":{}}"#)
                .unwrap_err();
        assert!(e.contains("not within the 4 × 4 image"), "{e}");
        let e =
            ImageInfo::from_text(r#"{"version":1,"image":[4,4],"window":[0,0,1,1],"render":3}"#)
                .unwrap_err();
        assert!(e.contains("\"render\""), "{e}");
    }
}
