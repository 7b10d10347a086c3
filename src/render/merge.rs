//! Putting tiles back together: the files of one render's windows (PNG or
//! EXR, with their [`ImageInfo`]) become the whole image, bit for bit what
//! one process rendering it whole writes.
//!
//! Tiles must be of one render (equal descriptions but for the window, and
//! one format), must not overlap and must leave no pixel out; each of these
//! is an error naming the files and a pixel.

use super::film::Film;
use super::image_info::ImageInfo;
use super::input::{read_image_file, ImageFile, Pixels};
use super::output::{png_bytes, write_atomically, write_image_with_info, ImageFormat};
use super::window::PixelWindow;
use std::path::{Path, PathBuf};

/// The whole image merged from tiles.
#[derive(Clone, Debug, PartialEq)]
pub struct Merged {
    /// The tiles' description, its window the whole image.
    pub info: ImageInfo,
    /// The whole image's pixels.
    pub pixels: Pixels,
}

/// Why tiles could not be merged (the message names the files).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct MergeError(pub String);

/// Merge the tiles in `paths` (read by [`read_image_file`] with
/// `max_pixels`). Holds the whole image and one tile at a time.
///
/// # Errors
/// No tiles; a tile that cannot be read; tiles of different renders
/// (another scene, option or image size), of different formats, or that
/// overlap; pixels no tile holds.
pub fn merge_tiles(paths: &[PathBuf], max_pixels: u64) -> Result<Merged, MergeError> {
    let read = |p: &PathBuf| read_image_file(p, max_pixels).map_err(|e| MergeError(e.to_string()));
    let Some(first_path) = paths.first() else {
        return Err(MergeError("no tiles to merge".into()));
    };
    let first = read(first_path)?;
    let (width, height) = (first.info.width, first.info.height);
    let mut info = first.info.clone();
    info.window = PixelWindow::full(width, height);
    let mut pixels = match &first.pixels {
        Pixels::Srgb8(_) => Pixels::Srgb8(vec![0; 3 * width as usize * height as usize]),
        Pixels::Float(_) => Pixels::Float(Film::from_pixels(
            width,
            height,
            std::iter::repeat_n(
                super::film::PixelValue::MISS,
                width as usize * height as usize,
            ),
        )),
    };
    let mut covered = Coverage::new(width, height);
    // The tiles placed so far, to name the one a pixel is already in.
    let mut placed: Vec<(PathBuf, PixelWindow)> = Vec::with_capacity(paths.len());
    let mut tile = Some(first);
    for (k, path) in paths.iter().enumerate() {
        let t = match tile.take() {
            Some(t) => t,
            None => read(path)?,
        };
        if k > 0 {
            same_render(&placed[0].0, &info, &pixels, &t)?;
        }
        let w = t.info.window;
        if let Some((x, y)) = covered.claim(w) {
            let (other, ow) = placed
                .iter()
                .find(|(_, ow)| (ow.x0..ow.x1()).contains(&x) && (ow.y0..ow.y1()).contains(&y))
                .cloned()
                .unwrap_or_else(|| (path.clone(), w));
            return Err(MergeError(format!(
                "{}: overlaps {}: both hold pixel ({x}, {y}) ({} and {})",
                path.display(),
                other.display(),
                describe(w),
                describe(ow)
            )));
        }
        paste(&mut pixels, width, &t);
        placed.push((path.clone(), w));
    }
    if let Some((x, y, missing)) = covered.first_gap() {
        return Err(MergeError(format!(
            "the {} tile(s) leave {missing} of the {width} × {height} pixels uncovered, \
             the first at ({x}, {y}) (tiles given: {})",
            paths.len(),
            placed
                .iter()
                .map(|(p, w)| format!("{} {}", p.display(), describe(*w)))
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(Merged { info, pixels })
}

/// Write a merged image to `out` (by extension): PNG from either kind of
/// tile, EXR from EXR tiles only.
///
/// # Errors
/// EXR asked of PNG tiles (8-bit sRGB has no float radiance, depth or
/// normals); an unknown extension; encoding or writing fails (the file at
/// `out` is then left as it was).
pub fn write_merged(merged: &Merged, out: &Path) -> Result<(), MergeError> {
    let fail = |e: super::output::OutputError| MergeError(e.to_string());
    let format = ImageFormat::from_path(out).map_err(fail)?;
    match (&merged.pixels, format) {
        (Pixels::Float(film), _) => {
            write_image_with_info(film, Some(&merged.info), out).map_err(fail)
        }
        (Pixels::Srgb8(rgb), ImageFormat::Png) => {
            let bytes = png_bytes(
                merged.info.width,
                merged.info.height,
                rgb,
                Some(&merged.info),
            )
            .map_err(|message| {
                MergeError(format!(
                    "{}: cannot encode the image: {message}",
                    out.display()
                ))
            })?;
            write_atomically(out, &bytes).map_err(fail)
        }
        (Pixels::Srgb8(_), ImageFormat::Exr) => Err(MergeError(format!(
            "{}: cannot write EXR from PNG tiles (8-bit sRGB holds no float radiance, depth or \
             normals): render the tiles as .exr, or merge to .png",
            out.display()
        ))),
    }
}

/// `columns a..b, rows c..d`.
fn describe(w: PixelWindow) -> String {
    format!("columns {}..{}, rows {}..{}", w.x0, w.x1(), w.y0, w.y1())
}

/// Tile `t` is of the render the first tile (`first`) set out: same image,
/// same description, same format.
fn same_render(
    first: &Path,
    info: &ImageInfo,
    pixels: &Pixels,
    t: &ImageFile,
) -> Result<(), MergeError> {
    let here = t.path.display();
    let there = first.display();
    if (t.info.width, t.info.height) != (info.width, info.height) {
        return Err(MergeError(format!(
            "{here}: a tile of a {} × {} image, but {there} is of a {} × {} image",
            t.info.width, t.info.height, info.width, info.height
        )));
    }
    let name = |f: ImageFormat| {
        if f == ImageFormat::Png {
            "a PNG"
        } else {
            "an EXR"
        }
    };
    let first_format = match pixels {
        Pixels::Srgb8(_) => ImageFormat::Png,
        Pixels::Float(_) => ImageFormat::Exr,
    };
    if t.format() != first_format {
        return Err(MergeError(format!(
            "{here}: {} tile, but {there} is {} tile: the tiles of one image are of one format",
            name(t.format()),
            name(first_format)
        )));
    }
    let keys: std::collections::BTreeSet<&String> =
        info.render.keys().chain(t.info.render.keys()).collect();
    for key in keys {
        let (a, b) = (info.render.get(key), t.info.render.get(key));
        if a != b {
            let show =
                |v: Option<&serde_json::Value>| v.map_or("absent".to_string(), |v| v.to_string());
            return Err(MergeError(format!(
                "{here}: a tile of another render than {there}: {key} is {} here, {} there",
                show(b),
                show(a)
            )));
        }
    }
    Ok(())
}

/// Copy tile `t`'s pixels into the whole image (`width` wide).
fn paste(pixels: &mut Pixels, width: u32, t: &ImageFile) {
    let w = t.info.window;
    let (tw, row0) = (w.width as usize, |y: u32| {
        (y as usize) * width as usize + w.x0 as usize
    });
    match (pixels, &t.pixels) {
        (Pixels::Srgb8(dst), Pixels::Srgb8(src)) => {
            for (r, y) in (w.y0..w.y1()).enumerate() {
                let d = 3 * row0(y);
                dst[d..d + 3 * tw].copy_from_slice(&src[3 * r * tw..3 * (r + 1) * tw]);
            }
        }
        (Pixels::Float(dst), Pixels::Float(src)) => {
            for (r, y) in (w.y0..w.y1()).enumerate() {
                let (d, s) = (row0(y), r * tw);
                dst.rgb[d..d + tw].copy_from_slice(&src.rgb[s..s + tw]);
                dst.depth[d..d + tw].copy_from_slice(&src.depth[s..s + tw]);
                dst.normal[d..d + tw].copy_from_slice(&src.normal[s..s + tw]);
                dst.surface_id[d..d + tw].copy_from_slice(&src.surface_id[s..s + tw]);
            }
        }
        // Formats were checked equal before.
        _ => {}
    }
}

/// Which pixels of the whole image a tile holds, one bit each.
struct Coverage {
    width: u32,
    height: u32,
    bits: Vec<u64>,
}

impl Coverage {
    fn new(width: u32, height: u32) -> Self {
        let n = width as usize * height as usize;
        Coverage {
            width,
            height,
            bits: vec![0; n.div_ceil(64)],
        }
    }

    /// Mark the window's pixels; the first already marked, if any (then
    /// nothing is marked further).
    fn claim(&mut self, w: PixelWindow) -> Option<(u32, u32)> {
        for y in w.y0..w.y1() {
            for x in w.x0..w.x1() {
                let i = y as usize * self.width as usize + x as usize;
                let (word, bit) = (i / 64, 1u64 << (i % 64));
                if self.bits[word] & bit != 0 {
                    return Some((x, y));
                }
                self.bits[word] |= bit;
            }
        }
        None
    }

    /// The first pixel not marked, and how many are not.
    fn first_gap(&self) -> Option<(u32, u32, u64)> {
        let n = self.width as u64 * self.height as u64;
        let marked: u64 = self.bits.iter().map(|b| b.count_ones() as u64).sum();
        let missing = n - marked;
        if missing == 0 {
            return None;
        }
        let i = (0..n).find(|&i| self.bits[(i / 64) as usize] & (1 << (i % 64)) == 0)?;
        Some((
            (i % self.width as u64) as u32,
            (i / self.width as u64) as u32,
            missing,
        ))
    }
}
