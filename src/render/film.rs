//! The rendered image: linear colour plus depth, normal and surface-id
//! channels, row by row from the top.

use super::tonemap::ToneMap;

/// A rendered image with its auxiliary channels, all `width × height`, row
/// major from the top-left pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear RGB radiance, the mean over the pixel's samples.
    pub rgb: Vec<[f32; 3]>,
    /// Distance from the eye to the first hit of the pixel's centre-most
    /// sample; `+∞` where that sample missed everything.
    pub depth: Vec<f32>,
    /// World-space unit shading normal at that hit, turned to face the
    /// camera; zero for a miss.
    pub normal: Vec<[f32; 3]>,
    /// Input surface index at that hit; −1 for a miss or a triangle mesh.
    pub surface_id: Vec<f32>,
}

/// One pixel's values, as the integrator hands them to the film.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelValue {
    /// Mean linear radiance.
    pub rgb: [f32; 3],
    /// See [`Film::depth`].
    pub depth: f32,
    /// See [`Film::normal`].
    pub normal: [f32; 3],
    /// See [`Film::surface_id`].
    pub surface_id: f32,
}

impl PixelValue {
    /// A background pixel: no hit.
    pub const MISS: PixelValue = PixelValue {
        rgb: [0.0; 3],
        depth: f32::INFINITY,
        normal: [0.0; 3],
        surface_id: -1.0,
    };
}

impl Film {
    /// A film from rows of pixel values (top row first).
    ///
    /// # Panics
    /// If the rows do not hold `width × height` values.
    pub fn from_pixels(
        width: u32,
        height: u32,
        pixels: impl IntoIterator<Item = PixelValue>,
    ) -> Self {
        let n = width as usize * height as usize;
        let mut f = Film {
            width,
            height,
            rgb: Vec::with_capacity(n),
            depth: Vec::with_capacity(n),
            normal: Vec::with_capacity(n),
            surface_id: Vec::with_capacity(n),
        };
        for p in pixels {
            f.rgb.push(p.rgb);
            f.depth.push(p.depth);
            f.normal.push(p.normal);
            f.surface_id.push(p.surface_id);
        }
        assert_eq!(
            f.rgb.len(),
            n,
            "film of {width}x{height} got {} pixels",
            f.rgb.len()
        );
        f
    }

    /// Index of pixel `(x, y)` in the channel vectors.
    #[inline]
    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// The colour as 8-bit sRGB, 3 bytes per pixel (clamped to `[0, 1]`
    /// before encoding; NaN becomes 0).
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.to_srgb8_with(1.0, ToneMap::Clamp)
    }

    /// The colour as 8-bit sRGB after scaling by `scale` (an exposure,
    /// [`super::exposure_scale`]) and tone mapping: per channel,
    /// `encode_srgb8(tonemap(scale · v))`.
    pub fn to_srgb8_with(&self, scale: f64, tonemap: ToneMap) -> Vec<u8> {
        self.rgb
            .iter()
            .flat_map(|c| c.map(|v| encode_srgb8(tonemap.apply(scale * v as f64))))
            .collect()
    }
}

/// The sRGB transfer function of a linear value, clamped to `[0, 1]`.
pub fn linear_to_srgb(v: f64) -> f64 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// A linear value as an 8-bit sRGB code (rounded to nearest): the code
/// `⌊255 · linear_to_srgb(v) + ½⌋`, found among the 255 linear values where
/// that formula steps up (a binary search: a 1024² image is 3M channels,
/// and `powf` for each took longer than the rest of writing the PNG).
pub fn encode_srgb8(v: f64) -> u8 {
    // NaN, negatives and zero are code 0.
    if !(v > 0.0) {
        return 0;
    }
    srgb8_steps().partition_point(|&s| s <= v) as u8
}

/// The formula [`encode_srgb8`] follows, one `powf` per value.
fn encode_srgb8_by_formula(v: f64) -> u8 {
    (linear_to_srgb(v) * 255.0 + 0.5).floor() as u8
}

/// For code `k` in 1..=255, at index `k − 1`: the least `f64` in `(0, 1]`
/// that the formula maps to `k` or above (it is non-decreasing, so the code
/// of `v` is the number of steps at or below `v`). Found once by bisection
/// over the bit patterns of positive doubles, which order as the values do.
fn srgb8_steps() -> &'static [f64; 255] {
    static STEPS: std::sync::OnceLock<[f64; 255]> = std::sync::OnceLock::new();
    STEPS.get_or_init(|| {
        let mut steps = [1.0; 255];
        for (k, step) in (1..=255u8).zip(steps.iter_mut()) {
            // encode(lo) < k ≤ encode(hi).
            let (mut lo, mut hi) = (0u64, 1f64.to_bits());
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                if encode_srgb8_by_formula(f64::from_bits(mid)) >= k {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            *step = f64::from_bits(hi);
        }
        steps
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_end_points_and_midpoint() {
        assert_eq!(encode_srgb8(0.0), 0);
        assert_eq!(encode_srgb8(1.0), 255);
        assert_eq!(encode_srgb8(7.0), 255);
        assert_eq!(encode_srgb8(-1.0), 0);
        assert_eq!(encode_srgb8(f64::NAN), 0);
        // Linear 0.214 is about sRGB 0.5; the two pieces meet continuously.
        assert!((linear_to_srgb(0.214) - 0.5).abs() < 1e-3);
        let k = 0.003_130_8;
        assert!((12.92 * k - (1.055 * f64::powf(k, 1.0 / 2.4) - 0.055)).abs() < 1e-6);
    }

    /// The searched code equals the formula's on every value near each step
    /// (a thousand doubles either side), on random values over the whole
    /// range and past it, and on the special values.
    #[test]
    fn searched_srgb_codes_equal_the_formula() {
        let mut values = vec![0.0, -0.0, 1.0, 1.5, f64::INFINITY, -f64::INFINITY];
        values.extend([f64::MIN_POSITIVE, 5e-324, 0.003_130_8, f64::NAN]);
        for &s in srgb8_steps() {
            let b = s.to_bits();
            values.extend((b - 1000..=b + 1000).map(f64::from_bits));
        }
        let mut rng = crate::test_rng::Lcg(8);
        values.extend((0..200_000).map(|_| 1.3 * rng.next() - 0.1));
        values.extend((0..50_000).map(|_| 0.01 * rng.next()));
        for v in values {
            assert_eq!(encode_srgb8(v), encode_srgb8_by_formula(v), "v = {v:e}");
        }
        // Every code is reached, in order.
        let steps = srgb8_steps();
        assert!(steps.windows(2).all(|w| w[0] < w[1]));
        for (k, &s) in (1..=255u8).zip(steps.iter()) {
            assert_eq!(encode_srgb8_by_formula(s), k);
        }
    }
}
