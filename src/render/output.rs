//! Writing rendered images: 8-bit sRGB PNG or linear float OpenEXR, always
//! through a temporary file renamed into place, so the output path never
//! holds a truncated image.

use super::film::Film;
use super::image_info::{ImageInfo, INFO_KEY};
use super::tonemap::{exposure_scale, ToneMap};
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// An image file format, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// PNG, 8-bit sRGB RGB.
    Png,
    /// OpenEXR, 32-bit float: `R`, `G`, `B` (linear), `Z` (distance to the
    /// first hit, `+∞` for misses), `N.x`, `N.y`, `N.z` (world-space shading
    /// normal facing the camera) and `surface_id` (input surface index, −1 for
    /// a miss or a triangle mesh).
    Exr,
}

impl ImageFormat {
    /// The format for `path`'s extension (`.png` or `.exr`, any case).
    ///
    /// # Errors
    /// [`OutputError::UnknownFormat`] for any other extension.
    pub fn from_path(path: &Path) -> Result<Self, OutputError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "png" => Ok(ImageFormat::Png),
            "exr" => Ok(ImageFormat::Exr),
            _ => Err(OutputError::UnknownFormat(path.to_path_buf())),
        }
    }
}

/// Why an output file could not be written.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Neither `.png` nor `.exr`.
    #[error("{0}: unknown image format (use .png or .exr)")]
    UnknownFormat(PathBuf),
    /// The image could not be encoded.
    #[error("{path}: cannot encode the image: {message}")]
    Encode {
        /// The output path.
        path: PathBuf,
        /// The encoder's message.
        message: String,
    },
    /// The file could not be written or moved into place.
    // The cause is part of the message, not a `source()` too: a report of
    // the error chain would print it twice.
    #[error("{path}: {error}")]
    Io {
        /// The output path.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
}

/// How the film's linear colour becomes an image file's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ImageOptions {
    /// Exposure in stops: colours are scaled by `2^exposure` in both
    /// formats (EXR values too).
    pub exposure: f64,
    /// PNG only: how values above 1 reach `[0, 1]` (EXR keeps them).
    pub tonemap: ToneMap,
}

/// Write `film` to `path` in the format of its extension, as it is (no
/// exposure, clamped PNG, no description).
///
/// # Errors
/// [`OutputError`] for an unknown extension, an encoder failure or an I/O
/// failure; the file at `path` is then left as it was.
pub fn write_image(film: &Film, path: &Path) -> Result<(), OutputError> {
    write_image_with(film, path, &ImageOptions::default(), None)
}

/// Write `film` to `path` in the format of its extension, described by
/// `info` (a PNG `tEXt` chunk, an EXR header attribute; see
/// [`ImageInfo`]), with no exposure and clamped PNG.
///
/// # Errors
/// As [`write_image_with`].
pub fn write_image_with_info(
    film: &Film,
    info: Option<&ImageInfo>,
    path: &Path,
) -> Result<(), OutputError> {
    write_image_with(film, path, &ImageOptions::default(), info)
}

/// Write `film` to `path` in the format of its extension, with `opts`'
/// exposure and tone mapping, described by `info` (see [`encode_image`]).
///
/// # Errors
/// As [`write_image`]; [`OutputError::Encode`] too when the film's size is
/// not the window's.
pub fn write_image_with(
    film: &Film,
    path: &Path,
    opts: &ImageOptions,
    info: Option<&ImageInfo>,
) -> Result<(), OutputError> {
    let format = ImageFormat::from_path(path)?;
    let bytes = encode_image(film, format, opts, info).map_err(|message| OutputError::Encode {
        path: path.to_path_buf(),
        message,
    })?;
    write_atomically(path, &bytes)
}

/// The bytes of `film` as an image file of `format`, with `opts`' exposure
/// and tone mapping (what [`write_image_with`] writes; for a stream, such
/// as standard output), described by `info`. The film holds the pixels of
/// `info.window`: an EXR's data window is that window, its display window
/// the whole image.
///
/// # Errors
/// The encoder's message, or a film whose size is not its window's.
pub fn encode_image(
    film: &Film,
    format: ImageFormat,
    opts: &ImageOptions,
    info: Option<&ImageInfo>,
) -> Result<Vec<u8>, String> {
    if let Some(i) = info {
        if (i.window.width, i.window.height) != (film.width, film.height) {
            return Err(format!(
                "the film is {} × {} but its window {:?} is not",
                film.width, film.height, i.window
            ));
        }
    }
    let scale = exposure_scale(opts.exposure);
    match format {
        ImageFormat::Png => png_bytes(
            film.width,
            film.height,
            &film.to_srgb8_with(scale, opts.tonemap),
            info,
        ),
        ImageFormat::Exr if scale == 1.0 => encode_exr(film, info),
        ImageFormat::Exr => {
            let mut f = film.clone();
            for c in &mut f.rgb {
                *c = c.map(|v| (scale * v as f64) as f32);
            }
            encode_exr(&f, info)
        }
    }
}

/// 8-bit RGB pixels (3 bytes each, rows from the top) as PNG bytes, with
/// `info` in a `tEXt` chunk before the image data.
pub(crate) fn png_bytes(
    width: u32,
    height: u32,
    rgb8: &[u8],
    info: Option<&ImageInfo>,
) -> Result<Vec<u8>, String> {
    let mut out = Vec::new();
    let mut encoder = png::Encoder::new(&mut out, width, height);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // fdeflate: several times faster than the default zlib level, files a
    // little larger (a render's first image waits for this on one core).
    encoder.set_compression(png::Compression::Fast);
    if let Some(i) = info {
        encoder
            .add_text_chunk(INFO_KEY.to_string(), i.to_text())
            .map_err(|e| e.to_string())?;
    }
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(rgb8).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// The film as OpenEXR bytes (one layer, 32-bit float channels), placed by
/// `info`: data window its window, display window the whole image.
pub(crate) fn encode_exr(film: &Film, info: Option<&ImageInfo>) -> Result<Vec<u8>, String> {
    use exr::prelude::*;
    let size = (film.width as usize, film.height as usize);
    let ch = |name: &str, v: Vec<f32>| AnyChannel::new(name, FlatSamples::F32(v));
    let comp = |k: usize, src: &[[f32; 3]]| src.iter().map(|c| c[k]).collect::<Vec<f32>>();
    let channels: SmallVec<[AnyChannel<FlatSamples>; 4]> = vec![
        ch("R", comp(0, &film.rgb)),
        ch("G", comp(1, &film.rgb)),
        ch("B", comp(2, &film.rgb)),
        ch("Z", film.depth.clone()),
        ch("N.x", comp(0, &film.normal)),
        ch("N.y", comp(1, &film.normal)),
        ch("N.z", comp(2, &film.normal)),
        ch("surface_id", film.surface_id.clone()),
    ]
    .into();
    let mut attributes = LayerAttributes::named("patchtrace");
    let mut display = IntegerBounds::from_dimensions(size);
    if let Some(i) = info {
        let at = |v: u32| i32::try_from(v).map_err(|_| format!("offset {v} is too large for EXR"));
        attributes.layer_position = Vec2(at(i.window.x0)?, at(i.window.y0)?);
        display = IntegerBounds::from_dimensions((i.width as usize, i.height as usize));
        let text = Text::new_or_none(i.to_text())
            .ok_or_else(|| "the image description is not EXR text".to_string())?;
        attributes
            .other
            .insert(Text::from(INFO_KEY), AttributeValue::Text(text));
    }
    let layer = Layer::new(
        size,
        attributes,
        Encoding::SMALL_LOSSLESS,
        AnyChannels::sort(channels),
    );
    let mut out = Cursor::new(Vec::new());
    Image::new(ImageAttributes::new(display), layer)
        .write()
        .to_buffered(&mut out)
        .map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}

/// Write `bytes` to a temporary file next to `path`, then rename it over
/// `path` ([`crate::scene::write_atomically`], with this module's error type).
///
/// # Errors
/// [`OutputError::Io`] when creating, writing or renaming fails.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    crate::scene::write_atomically(path, bytes).map_err(|e| match e {
        crate::scene::WriteError::Io { path, error } => OutputError::Io { path, error },
        other => OutputError::Io {
            path: path.to_path_buf(),
            error: std::io::Error::other(other.to_string()),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::film::PixelValue;

    fn film() -> Film {
        Film::from_pixels(
            3,
            2,
            (0..6).map(|k| PixelValue {
                rgb: [k as f32 / 5.0, 0.5, 2.0],
                depth: if k == 0 { f32::INFINITY } else { k as f32 },
                normal: [0.0, 1.0, 0.0],
                surface_id: k as f32 - 1.0,
            }),
        )
    }

    #[test]
    fn formats_by_extension() {
        assert_eq!(
            ImageFormat::from_path(Path::new("a/b.PNG")).unwrap(),
            ImageFormat::Png
        );
        assert_eq!(
            ImageFormat::from_path(Path::new("b.exr")).unwrap(),
            ImageFormat::Exr
        );
        assert!(ImageFormat::from_path(Path::new("b.jpg")).is_err());
        assert!(ImageFormat::from_path(Path::new("b")).is_err());
    }

    #[test]
    fn png_and_exr_round_trip() {
        let f = film();
        let png = png_bytes(f.width, f.height, &f.to_srgb8(), None).unwrap();
        let img = image::load_from_memory(&png).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (3, 2));
        assert_eq!(img.into_raw(), f.to_srgb8());

        let exr_bytes = encode_exr(&f, None).unwrap();
        use exr::prelude::{read, ReadChannels, ReadLayers};
        let img = read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .from_buffered(Cursor::new(exr_bytes))
            .unwrap();
        let layer = &img.layer_data;
        let get = |name: &str| -> Vec<f32> {
            let c = layer
                .channel_data
                .list
                .iter()
                .find(|c| c.name.to_string() == name)
                .unwrap_or_else(|| panic!("no channel {name}"));
            c.sample_data.values_as_f32().collect()
        };
        assert_eq!(get("Z"), f.depth);
        assert_eq!(get("surface_id"), f.surface_id);
        assert_eq!(get("R"), f.rgb.iter().map(|c| c[0]).collect::<Vec<_>>());
        assert_eq!(get("N.y"), vec![1.0; 6]);
    }

    #[test]
    fn atomic_write_replaces_and_cleans_up() {
        let dir = std::env::temp_dir().join(format!("patchtrace-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x.png");
        write_image(&film(), &p).unwrap();
        assert!(p.exists());
        // A missing folder fails without leaving anything behind.
        let bad = dir.join("missing").join("y.png");
        assert!(write_image(&film(), &bad).is_err());
        let left: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
        assert_eq!(left.len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
