//! The part of an image a render covers: a rectangle of pixels, from a crop
//! window in pbrt's convention (fractions of the image) or as the I-th of N
//! tiles of a fixed split.
//!
//! ```
//! use patchtrace::render::PixelWindow;
//! // pbrt-v4: pixels ceil(W·x0)..ceil(W·x1) by ceil(H·y0)..ceil(H·y1), from the top left.
//! let w = PixelWindow::from_crop([0.25, 0.75, 0.0, 0.5], 100, 60).unwrap();
//! assert_eq!((w.x0, w.y0, w.width, w.height), (25, 0, 50, 30));
//! // Tiles 0..4 of a 100 × 60 image: strips of 15 rows.
//! let t = PixelWindow::tile(1, 4, 100, 60).unwrap();
//! assert_eq!((t.x0, t.y0, t.width, t.height), (0, 15, 100, 15));
//! ```

/// A rectangle of pixels: columns `x0 .. x0 + width`, rows `y0 .. y0 +
/// height` of an image, counted from its top-left pixel.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct PixelWindow {
    /// First column.
    pub x0: u32,
    /// First row (from the top).
    pub y0: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

/// Why a crop window or tile is not a part of the image.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct WindowError(pub String);

impl PixelWindow {
    /// The whole of a `width × height` image.
    pub fn full(width: u32, height: u32) -> Self {
        PixelWindow {
            x0: 0,
            y0: 0,
            width,
            height,
        }
    }

    /// One past the last column.
    pub fn x1(&self) -> u32 {
        self.x0 + self.width
    }

    /// One past the last row.
    pub fn y1(&self) -> u32 {
        self.y0 + self.height
    }

    /// Pixels in the window.
    pub fn pixel_count(&self) -> u64 {
        self.width as u64 * self.height as u64
    }

    /// Whether the window is non-empty and lies within a `width × height`
    /// image.
    pub fn fits(&self, width: u32, height: u32) -> bool {
        self.width > 0
            && self.height > 0
            && self.x0 as u64 + self.width as u64 <= width as u64
            && self.y0 as u64 + self.height as u64 <= height as u64
    }

    /// The crop window `[x0, x1, y0, y1]` (fractions of the image, `(0, 0)`
    /// its top-left corner, as pbrt's `--cropwindow`) of a `width × height`
    /// image: columns `⌈width·x0⌉ .. ⌈width·x1⌉` and rows `⌈height·y0⌉ ..
    /// ⌈height·y1⌉`, as pbrt-v4 rounds them, so that crop windows sharing
    /// an edge share no pixel and leave none out.
    ///
    /// # Errors
    /// A value outside `[0, 1]` or not a number, `x0 ≥ x1` or `y0 ≥ y1`, or
    /// a window that holds no pixel of this image.
    pub fn from_crop(crop: [f64; 4], width: u32, height: u32) -> Result<Self, WindowError> {
        let [x0, x1, y0, y1] = crop;
        if let Some(v) = crop.iter().find(|v| !(0.0..=1.0).contains(*v)) {
            return Err(WindowError(format!(
                "crop window {x0},{x1},{y0},{y1}: {v} is not a fraction in [0, 1]"
            )));
        }
        if !(x0 < x1 && y0 < y1) {
            return Err(WindowError(format!(
                "crop window {x0},{x1},{y0},{y1}: expected x0 < x1 and y0 < y1"
            )));
        }
        // In [0, 1] (checked), so the products are in [0, size].
        let edge = |f: f64, n: u32| (n as f64 * f).ceil() as u32;
        let (px0, px1) = (edge(x0, width), edge(x1, width));
        let (py0, py1) = (edge(y0, height), edge(y1, height));
        if px0 >= px1 || py0 >= py1 {
            return Err(WindowError(format!(
                "crop window {x0},{x1},{y0},{y1} holds no pixel of the {width} × {height} image"
            )));
        }
        Ok(PixelWindow {
            x0: px0,
            y0: py0,
            width: px1 - px0,
            height: py1 - py0,
        })
    }

    /// Tile `index` (from 0) of `count` tiles of a `width × height` image.
    ///
    /// The split depends only on `count` and the image size:
    /// * `count ≤ height`: strips of whole rows, tile `i` rows
    ///   `⌊i·height/count⌋ .. ⌊(i+1)·height/count⌋`;
    /// * `height < count ≤ width·height`: row `r` is cut into
    ///   `⌊(r+1)·count/height⌋ − ⌊r·count/height⌋` pieces (at least one),
    ///   piece `j` of `k` columns `⌊j·width/k⌋ .. ⌊(j+1)·width/k⌋`, tiles
    ///   numbered row by row, left to right (`count = width·height` gives
    ///   one pixel a tile).
    ///
    /// Strips render fastest: a tile that starts right of the left edge
    /// also traces its rows' pixels left of it (see [`crate::render::render`]).
    ///
    /// # Errors
    /// `count` zero or more than `width·height`, or `index ≥ count`.
    pub fn tile(index: u64, count: u64, width: u32, height: u32) -> Result<Self, WindowError> {
        let (w, h) = (width as u64, height as u64);
        if count == 0 || count > w * h {
            return Err(WindowError(format!(
                "tile count {count}: a {width} × {height} image splits into 1 to {} tiles",
                w * h
            )));
        }
        if index >= count {
            return Err(WindowError(format!(
                "tile {index}/{count}: the index must be below {count} (tiles are numbered from 0)"
            )));
        }
        // u128: index · height and the like stay exact for any u64 count.
        let split = |i: u64, n: u64, len: u64| (i as u128 * len as u128 / n as u128) as u64;
        if count <= h {
            let (a, b) = (split(index, count, h), split(index + 1, count, h));
            return Ok(PixelWindow {
                x0: 0,
                y0: a as u32,
                width,
                height: (b - a) as u32,
            });
        }
        // The row holding tile `index`: the last r with ⌊r·count/h⌋ ≤ index.
        let first_of = |r: u64| split(r, h, count);
        let (mut lo, mut hi) = (0u64, h - 1);
        while lo < hi {
            let mid = (lo + hi).div_ceil(2);
            if first_of(mid) <= index {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        let row = lo;
        let pieces = first_of(row + 1) - first_of(row);
        let j = index - first_of(row);
        let (a, b) = (split(j, pieces, w), split(j + 1, pieces, w));
        Ok(PixelWindow {
            x0: a as u32,
            y0: row as u32,
            width: (b - a) as u32,
            height: 1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pixel of the image is in exactly one of the `count` tiles.
    fn assert_partition(count: u64, w: u32, h: u32) {
        let mut owner = vec![u64::MAX; (w * h) as usize];
        for i in 0..count {
            let t = PixelWindow::tile(i, count, w, h).unwrap();
            assert!(t.fits(w, h), "{t:?}");
            for y in t.y0..t.y1() {
                for x in t.x0..t.x1() {
                    let o = &mut owner[(y * w + x) as usize];
                    assert_eq!(*o, u64::MAX, "pixel ({x}, {y}) in tiles {o} and {i}");
                    *o = i;
                }
            }
        }
        assert!(
            owner.iter().all(|&o| o != u64::MAX),
            "{count} tiles leave a gap"
        );
    }

    #[test]
    fn tiles_partition_the_image() {
        for (w, h) in [(1, 1), (7, 5), (16, 3), (3, 16)] {
            for count in 1..=(w * h) as u64 {
                assert_partition(count, w, h);
            }
        }
    }

    #[test]
    fn one_pixel_tiles_go_row_by_row() {
        let t = PixelWindow::tile(7, 12, 4, 3).unwrap();
        assert_eq!(
            t,
            PixelWindow {
                x0: 3,
                y0: 1,
                width: 1,
                height: 1
            }
        );
        assert!(PixelWindow::tile(0, 13, 4, 3).is_err());
        assert!(PixelWindow::tile(12, 12, 4, 3).is_err());
        assert!(PixelWindow::tile(0, 0, 4, 3).is_err());
    }

    #[test]
    fn crop_windows_follow_pbrt_rounding() {
        // pbrt-v4: ceil(10 · 0.15) = 2, ceil(10 · 0.55) = 6.
        let w = PixelWindow::from_crop([0.15, 0.55, 0.0, 1.0], 10, 4).unwrap();
        assert_eq!(
            w,
            PixelWindow {
                x0: 2,
                y0: 0,
                width: 4,
                height: 4
            }
        );
        // Adjacent windows share their edge and no pixel.
        let a = PixelWindow::from_crop([0.0, 1.0, 0.0, 1.0 / 3.0], 5, 7).unwrap();
        let b = PixelWindow::from_crop([0.0, 1.0, 1.0 / 3.0, 1.0], 5, 7).unwrap();
        assert_eq!((a.y1(), b.y0, b.y1()), (3, 3, 7));
        assert_eq!(
            PixelWindow::from_crop([0.0, 1.0, 0.0, 1.0], 5, 7).unwrap(),
            PixelWindow::full(5, 7)
        );
    }

    #[test]
    fn bad_crop_windows_say_why() {
        let e = PixelWindow::from_crop([0.5, 0.2, 0.0, 1.0], 10, 10).unwrap_err();
        assert!(e.0.contains("x0 < x1"), "{e}");
        let e = PixelWindow::from_crop([0.0, 1.5, 0.0, 1.0], 10, 10).unwrap_err();
        assert!(e.0.contains("1.5 is not a fraction"), "{e}");
        let e = PixelWindow::from_crop([0.0, f64::NAN, 0.0, 1.0], 10, 10).unwrap_err();
        assert!(e.0.contains("NaN"), "{e}");
        let e = PixelWindow::from_crop([0.01, 0.02, 0.0, 1.0], 10, 10).unwrap_err();
        assert!(e.0.contains("no pixel"), "{e}");
    }
}
