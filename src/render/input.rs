//! Reading rendered images back (PNG or EXR, as [`super::write_image_with_info`]
//! writes them) with their [`ImageInfo`]: the tiles `patchtrace merge` puts
//! together.
//!
//! Sizes are checked against the description before any pixel buffer is
//! allocated, so a file declaring a huge image fails at once.

use super::film::Film;
use super::image_info::{ImageInfo, INFO_KEY};
use super::output::ImageFormat;
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// Pixels of a rendered image file.
#[derive(Clone, Debug, PartialEq)]
pub enum Pixels {
    /// From a PNG: 8-bit sRGB, 3 bytes a pixel, rows from the top.
    Srgb8(Vec<u8>),
    /// From an EXR: every channel the renderer writes.
    Float(Film),
}

/// A rendered image read back.
#[derive(Clone, Debug, PartialEq)]
pub struct ImageFile {
    /// Where it was read from.
    pub path: PathBuf,
    /// Its description; its pixels are those of `info.window`.
    pub info: ImageInfo,
    /// The pixels.
    pub pixels: Pixels,
}

impl ImageFile {
    /// The format the pixels came in.
    pub fn format(&self) -> ImageFormat {
        match self.pixels {
            Pixels::Srgb8(_) => ImageFormat::Png,
            Pixels::Float(_) => ImageFormat::Exr,
        }
    }
}

/// Why an image file could not be read back.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct ReadImageError {
    /// The file.
    pub path: PathBuf,
    /// What is wrong with it.
    pub message: String,
}

/// Read a PNG or EXR that `patchtrace render` wrote (by extension), with
/// its description. `max_pixels` bounds the whole image it may describe.
///
/// # Errors
/// The file cannot be read or decoded; it has no patchtrace description
/// (another program's image) or a malformed one; its pixels are not its
/// window's size or its whole image is larger than `max_pixels`; an EXR
/// lacks one of the renderer's channels or places its data elsewhere than
/// its description says.
pub fn read_image_file(path: &Path, max_pixels: u64) -> Result<ImageFile, ReadImageError> {
    let err = |message: String| ReadImageError {
        path: path.to_path_buf(),
        message,
    };
    let format = ImageFormat::from_path(path)
        .map_err(|_| err("unknown image format (tiles are .png or .exr)".into()))?;
    let bytes = std::fs::read(path).map_err(|e| err(e.to_string()))?;
    let (info, pixels) = match format {
        ImageFormat::Png => read_png(&bytes, max_pixels),
        ImageFormat::Exr => read_exr(&bytes, max_pixels),
    }
    .map_err(err)?;
    Ok(ImageFile {
        path: path.to_path_buf(),
        info,
        pixels,
    })
}

/// Check a description read from a file whose pixels are `width × height`.
fn check_info(text: &str, width: u32, height: u32, max_pixels: u64) -> Result<ImageInfo, String> {
    let info =
        ImageInfo::from_text(text).map_err(|e| format!("malformed patchtrace description: {e}"))?;
    let pixels = info.width as u64 * info.height as u64;
    if pixels > max_pixels {
        return Err(format!(
            "describes a {} × {} image, more than the {max_pixels} pixels allowed",
            info.width, info.height
        ));
    }
    if (info.window.width, info.window.height) != (width, height) {
        return Err(format!(
            "holds {width} × {height} pixels, but its description says {} × {}",
            info.window.width, info.window.height
        ));
    }
    Ok(info)
}

const NO_INFO: &str = "no patchtrace description (not an image written by `patchtrace render`)";

fn read_png(bytes: &[u8], max_pixels: u64) -> Result<(ImageInfo, Pixels), String> {
    let decoder = png::Decoder::new(Cursor::new(bytes));
    let mut reader = decoder.read_info().map_err(|e| format!("not a PNG: {e}"))?;
    let head = reader.info();
    let (width, height) = (head.width, head.height);
    if (head.color_type, head.bit_depth) != (png::ColorType::Rgb, png::BitDepth::Eight) {
        return Err(format!(
            "a {:?} {:?}-bit PNG; patchtrace writes 8-bit RGB",
            head.color_type, head.bit_depth as u8
        ));
    }
    let text = head
        .uncompressed_latin1_text
        .iter()
        .find(|t| t.keyword == INFO_KEY)
        .map(|t| t.text.clone())
        .ok_or_else(|| NO_INFO.to_string())?;
    // The pixel buffer only once the size is known to be the description's.
    let info = check_info(&text, width, height, max_pixels)?;
    let size = reader
        .output_buffer_size()
        .ok_or_else(|| "the PNG's size overflows".to_string())?;
    let mut rgb = vec![0u8; size];
    let frame = reader
        .next_frame(&mut rgb)
        .map_err(|e| format!("cannot decode the PNG: {e}"))?;
    rgb.truncate(frame.buffer_size());
    Ok((info, Pixels::Srgb8(rgb)))
}

/// The channels the renderer writes, in the film's order.
const EXR_CHANNELS: [&str; 8] = ["R", "G", "B", "Z", "N.x", "N.y", "N.z", "surface_id"];

fn read_exr(bytes: &[u8], max_pixels: u64) -> Result<(ImageInfo, Pixels), String> {
    use exr::prelude::*;
    // The headers first: one layer, a description, sizes that fit.
    let meta = exr::meta::MetaData::read_from_buffered(Cursor::new(bytes), false)
        .map_err(|e| format!("not an OpenEXR file: {e}"))?;
    let [header] = meta.headers.as_slice() else {
        return Err(format!(
            "{} layers; patchtrace writes one",
            meta.headers.len()
        ));
    };
    let text = match header.own_attributes.other.get(&Text::from(INFO_KEY)) {
        Some(AttributeValue::Text(t)) => t.to_string(),
        _ => return Err(NO_INFO.to_string()),
    };
    let size = header.layer_size;
    let (width, height) = (
        u32::try_from(size.0).map_err(|_| "the EXR is too wide".to_string())?,
        u32::try_from(size.1).map_err(|_| "the EXR is too tall".to_string())?,
    );
    let info = check_info(&text, width, height, max_pixels)?;
    let position = header.own_attributes.layer_position;
    if (position.0 as i64, position.1 as i64) != (info.window.x0 as i64, info.window.y0 as i64) {
        return Err(format!(
            "its data window starts at ({}, {}), but its description says ({}, {})",
            position.0, position.1, info.window.x0, info.window.y0
        ));
    }
    let display = header.shared_attributes.display_window;
    if display.position != Vec2(0, 0)
        || display.size != Vec2(info.width as usize, info.height as usize)
    {
        return Err(format!(
            "its display window is {:?} at {:?}, but its description says a {} × {} image",
            display.size, display.position, info.width, info.height
        ));
    }
    let image = read()
        .no_deep_data()
        .largest_resolution_level()
        .all_channels()
        .first_valid_layer()
        .all_attributes()
        .from_buffered(Cursor::new(bytes))
        .map_err(|e| format!("cannot decode the EXR: {e}"))?;
    let channels = &image.layer_data.channel_data.list;
    let get = |name: &str| -> std::result::Result<Vec<f32>, String> {
        let c = channels
            .iter()
            .find(|c| c.name.to_string() == name)
            .ok_or_else(|| format!("no channel {name} (patchtrace writes {EXR_CHANNELS:?})"))?;
        match &c.sample_data {
            FlatSamples::F32(v) => Ok(v.clone()),
            _ => Err(format!("channel {name} is not 32-bit float")),
        }
    };
    let [r, g, b, z, nx, ny, nz, id] = EXR_CHANNELS.map(get);
    let (r, g, b, nx, ny, nz) = (r?, g?, b?, nx?, ny?, nz?);
    let rgb = r
        .iter()
        .zip(&g)
        .zip(&b)
        .map(|((r, g), b)| [*r, *g, *b])
        .collect();
    let normal = nx
        .iter()
        .zip(&ny)
        .zip(&nz)
        .map(|((x, y), z)| [*x, *y, *z])
        .collect();
    let film = Film {
        width,
        height,
        rgb,
        depth: z?,
        normal,
        surface_id: id?,
    };
    Ok((info, Pixels::Float(film)))
}
