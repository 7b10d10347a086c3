//! An environment seen by rays that leave the scene: an equirectangular
//! (latitude–longitude) image of linear radiance, read from OpenEXR.
//!
//! The mapping, for a unit direction `d` in the scene's frame (y up, as in
//! glTF): longitude `φ = atan2(d.x, −d.z)`, so the image's centre column
//! looks down −Z and the column a quarter of the width to its right looks
//! along +X; colatitude `θ = acos(d.y)`, the top row looking straight up.
//! Image coordinates are `u = ½ + φ / 2π` across and `v = θ / π` down,
//! both in `[0, 1]`; texels are filtered bilinearly, wrapping across the
//! left and right edges and clamped at the poles.

use glam::DVec3;
use std::path::Path;

/// Most texels of an environment image: 16384 × 8192 (a 1.5 GB image of
/// three f32 channels, read after its header is checked).
pub const MAX_ENVIRONMENT_TEXELS: usize = 16384 * 8192;

/// An equirectangular environment image of linear RGB radiance.
#[derive(Clone, Debug, PartialEq)]
pub struct Environment {
    width: usize,
    height: usize,
    /// Row-major from the top row, `width × height` texels.
    texels: Vec<[f32; 3]>,
}

/// Why an environment image cannot be used.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot use it as an environment: {what}")]
pub struct EnvironmentError {
    /// The image file.
    pub path: std::path::PathBuf,
    /// What is wrong.
    pub what: String,
}

impl Environment {
    /// An environment of `width × height` texels, row-major from the top.
    ///
    /// # Errors
    /// A message when the size is zero, the texel count is not
    /// `width × height`, or a texel is not finite.
    pub fn new(width: usize, height: usize, texels: Vec<[f32; 3]>) -> Result<Self, String> {
        if width == 0 || height == 0 {
            return Err(format!("the image is empty ({width} × {height})"));
        }
        if width.checked_mul(height) != Some(texels.len()) {
            return Err(format!(
                "{} texels for an image of {width} × {height}",
                texels.len()
            ));
        }
        if let Some(k) = texels.iter().position(|t| !t.iter().all(|c| c.is_finite())) {
            return Err(format!(
                "texel ({}, {}) is not finite",
                k % width,
                k / width
            ));
        }
        Ok(Environment {
            width,
            height,
            texels,
        })
    }

    /// Read the R, G and B channels of an OpenEXR file's first layer.
    ///
    /// # Errors
    /// [`EnvironmentError`] naming the file: unreadable, not an EXR with R,
    /// G and B, larger than [`MAX_ENVIRONMENT_TEXELS`] (checked from the
    /// header, before the pixels are read), or holding non-finite texels.
    pub fn read_exr(path: &Path) -> Result<Self, EnvironmentError> {
        let err = |what: String| EnvironmentError {
            path: path.to_path_buf(),
            what,
        };
        let meta =
            exr::meta::MetaData::read_from_file(path, false).map_err(|e| err(e.to_string()))?;
        let header = meta
            .headers
            .first()
            .ok_or_else(|| err("the file has no layers".into()))?;
        let size = header.layer_size;
        if size.0.saturating_mul(size.1) > MAX_ENVIRONMENT_TEXELS {
            return Err(err(format!(
                "{} × {} texels is more than the {MAX_ENVIRONMENT_TEXELS} (16384 × 8192) allowed",
                size.0, size.1
            )));
        }
        let image = exr::prelude::read_first_rgba_layer_from_file(
            path,
            |size, _| (size.0, vec![[0.0f32; 3]; size.0 * size.1]),
            |(w, texels): &mut (usize, Vec<[f32; 3]>), at, (r, g, b, _a): (f32, f32, f32, f32)| {
                if let Some(t) = texels.get_mut(at.1 * *w + at.0) {
                    *t = [r, g, b];
                }
            },
        )
        .map_err(|e| err(e.to_string()))?;
        let layer = image.layer_data;
        let (w, h) = (layer.size.0, layer.size.1);
        Environment::new(w, h, layer.channel_data.pixels.1).map_err(err)
    }

    /// Width in texels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The radiance seen along direction `d` (any non-zero length; zero or
    /// non-finite gives black).
    pub fn eval(&self, d: DVec3) -> DVec3 {
        let d = d.normalize_or_zero();
        if d == DVec3::ZERO {
            return DVec3::ZERO;
        }
        let u = 0.5 + d.x.atan2(-d.z) / std::f64::consts::TAU;
        let v = d.y.clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
        self.lookup(u, v)
    }

    /// The bilinear filtered value at image coordinates `(u, v) ∈ [0, 1]²`
    /// (`u` wraps, `v` clamps), texel `(i, j)` centred at
    /// `((i + ½) / width, (j + ½) / height)`.
    pub fn lookup(&self, u: f64, v: f64) -> DVec3 {
        let (w, h) = (self.width as f64, self.height as f64);
        let x = u * w - 0.5;
        let y = (v * h - 0.5).clamp(0.0, h - 1.0);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let col = |k: f64| (k.rem_euclid(w) as usize).min(self.width - 1);
        let (c0, c1) = (col(x0), col(x0 + 1.0));
        let r0 = y0 as usize;
        let r1 = (r0 + 1).min(self.height - 1);
        let t = |c: usize, r: usize| DVec3::from(self.texels[r * self.width + c].map(f64::from));
        let top = t(c0, r0).lerp(t(c1, r0), fx);
        let bottom = t(c0, r1).lerp(t(c1, r1), fx);
        top.lerp(bottom, fy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An image whose red is its column centre and green its row centre
    /// (in texels): bilinear filtering reproduces `u · width` and
    /// `v · height` exactly inside, so directions map to known values.
    fn ramp(w: usize, h: usize) -> Environment {
        let texels = (0..w * h)
            .map(|k| [(k % w) as f32 + 0.5, (k / w) as f32 + 0.5, 1.0])
            .collect();
        Environment::new(w, h, texels).unwrap()
    }

    #[test]
    fn directions_map_to_the_documented_coordinates() {
        let e = ramp(16, 8);
        let at = |d: DVec3| e.eval(d);
        // Down −Z: the centre column, the equator.
        let c = at(-DVec3::Z);
        assert!(
            (c.x - 8.0).abs() < 1e-12 && (c.y - 4.0).abs() < 1e-12,
            "{c}"
        );
        // +X: a quarter further right; 45° up: a quarter of the height.
        let c = at(DVec3::new(1.0, 1.0, 0.0));
        assert!(
            (c.x - 12.0).abs() < 1e-12 && (c.y - 2.0).abs() < 1e-12,
            "{c}"
        );
        // −X: a quarter to the left.
        let c = at(-DVec3::X);
        assert!((c.x - 4.0).abs() < 1e-12, "{c}");
        // Straight up and down: the clamped first and last rows.
        assert!((at(DVec3::Y).y - 0.5).abs() < 1e-12);
        assert!((at(-DVec3::Y).y - 7.5).abs() < 1e-12);
        // Across the seam behind (+Z) the columns wrap: halfway between the
        // last column (15.5) and the first (0.5).
        let c = at(DVec3::Z);
        assert!((c.x - 8.0).abs() < 1e-12, "{c}");
        assert_eq!(at(DVec3::ZERO), DVec3::ZERO);
    }

    #[test]
    fn bad_images_are_refused() {
        assert!(Environment::new(0, 4, vec![]).is_err());
        assert!(Environment::new(2, 2, vec![[0.0; 3]; 3]).is_err());
        let e = Environment::new(2, 1, vec![[0.0; 3], [f32::NAN, 0.0, 0.0]]).unwrap_err();
        assert!(e.contains("texel (1, 0)"), "{e}");
    }
}
