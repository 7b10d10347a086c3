//! Looking up a texture at a texture coordinate.

use crate::scene::texture::{Filter, Texels, TextureImage, TextureRef, Wrap};
use glam::{DVec2, DVec4};
use std::sync::OnceLock;

/// How a texture's colour channels are encoded (alpha is always linear).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// sRGB transfer function (base colour, emission).
    Srgb,
    /// Linear values (metallic-roughness, normals).
    Linear,
}

/// The sRGB electro-optical transfer function: encoded `c ∈ [0, 1]` to
/// linear.
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear values of the 256 8-bit sRGB codes.
fn srgb8_table() -> &'static [f64; 256] {
    static TABLE: OnceLock<[f64; 256]> = OnceLock::new();
    TABLE.get_or_init(|| std::array::from_fn(|k| srgb_to_linear(k as f64 / 255.0)))
}

/// Texel `(x, y)` of `img` decoded to linear RGBA.
#[inline]
fn texel(img: &TextureImage, x: u32, y: u32, enc: Encoding) -> DVec4 {
    let k = y as usize * img.width as usize + x as usize;
    match (&img.texels, enc) {
        (Texels::Bits8(t), Encoding::Srgb) => {
            let lut = srgb8_table();
            let [r, g, b, a] = t[k];
            DVec4::new(
                lut[r as usize],
                lut[g as usize],
                lut[b as usize],
                f64::from(a) / 255.0,
            )
        }
        (_, Encoding::Linear) => DVec4::from_array(img.texel(x, y)),
        (Texels::Bits16(_), Encoding::Srgb) => {
            let [r, g, b, a] = img.texel(x, y);
            DVec4::new(srgb_to_linear(r), srgb_to_linear(g), srgb_to_linear(b), a)
        }
    }
}

/// Integer texel coordinate `i` (any integer) wrapped into `0..n`.
#[inline]
fn wrap(i: i64, n: u32, mode: Wrap) -> u32 {
    let n = i64::from(n);
    let k = match mode {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let k = i.rem_euclid(2 * n);
            if k < n {
                k
            } else {
                2 * n - 1 - k
            }
        }
    };
    k as u32
}

/// Texel coordinate `x` (a float, any size; NaN counts as 0) as an integer.
#[inline]
fn floor_i64(x: f64) -> i64 {
    // `as` saturates, and wrapping folds the saturated value into range.
    x.floor() as i64
}

/// The linear RGBA value of `tex` at texture coordinate `st` (before its
/// `KHR_texture_transform`, which this applies).
///
/// Texel `(i, j)` covers `[i/W, (i+1)/W] × [j/H, (j+1)/H]`, row 0 at the
/// top; nearest filtering takes the texel containing the point, linear
/// filtering interpolates the four texels whose centres surround it, each
/// decoded first (so sRGB textures are interpolated in linear space).
pub fn sample(tex: &TextureRef, st: DVec2, enc: Encoding) -> DVec4 {
    let img = &*tex.image;
    let p = tex.transform.transform_point2(st);
    let (w, h) = (f64::from(img.width), f64::from(img.height));
    let [ws, wt] = tex.sampler.wrap;
    match tex.sampler.filter {
        Filter::Nearest => {
            let x = wrap(floor_i64(p.x * w), img.width, ws);
            let y = wrap(floor_i64(p.y * h), img.height, wt);
            texel(img, x, y, enc)
        }
        Filter::Linear => {
            let (x, y) = (p.x * w - 0.5, p.y * h - 0.5);
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = (x - x0, y - y0);
            let (fx, fy) = (
                if fx.is_finite() { fx } else { 0.0 },
                if fy.is_finite() { fy } else { 0.0 },
            );
            let (i, j) = (floor_i64(x0), floor_i64(y0));
            let xa = wrap(i, img.width, ws);
            let xb = wrap(i.saturating_add(1), img.width, ws);
            let ya = wrap(j, img.height, wt);
            let yb = wrap(j.saturating_add(1), img.height, wt);
            let top = texel(img, xa, ya, enc).lerp(texel(img, xb, ya, enc), fx);
            let bottom = texel(img, xa, yb, enc).lerp(texel(img, xb, yb, enc), fx);
            top.lerp(bottom, fy)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_modes_fold_indices_as_glsl_does() {
        // Repeat: period n; clamp: edge; mirrored: period 2n, reflected.
        let n = 4;
        let repeat: Vec<u32> = (-5..9).map(|i| wrap(i, n, Wrap::Repeat)).collect();
        assert_eq!(repeat, [3, 0, 1, 2, 3, 0, 1, 2, 3, 0, 1, 2, 3, 0]);
        let clamp: Vec<u32> = (-2..6).map(|i| wrap(i, n, Wrap::ClampToEdge)).collect();
        assert_eq!(clamp, [0, 0, 0, 1, 2, 3, 3, 3]);
        let mirror: Vec<u32> = (-5..9).map(|i| wrap(i, n, Wrap::MirroredRepeat)).collect();
        assert_eq!(mirror, [3, 3, 2, 1, 0, 0, 1, 2, 3, 3, 2, 1, 0, 0]);
        // Saturated extremes stay in range.
        for m in [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat] {
            assert!(wrap(i64::MAX, n, m) < n && wrap(i64::MIN, n, m) < n);
        }
    }

    #[test]
    fn srgb_decoding_matches_the_standard_at_known_codes() {
        // IEC 61966-2-1: code 0 and 255 are 0 and 1; 0.5 encodes 0.2140.
        assert_eq!(srgb_to_linear(0.0), 0.0);
        assert!((srgb_to_linear(1.0) - 1.0).abs() < 1e-15);
        assert!((srgb_to_linear(0.5) - 0.214_041_140_482_232_6).abs() < 1e-12);
        // The linear segment below the knee.
        assert!((srgb_to_linear(0.04) - 0.04 / 12.92).abs() < 1e-15);
        assert!((srgb8_table()[128] - srgb_to_linear(128.0 / 255.0)).abs() < 1e-15);
    }
}
