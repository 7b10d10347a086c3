//! Error metrics against a reference: primary hit-point and normal errors,
//! and the image metrics LDR-FLIP and PSNR.
//!
//! # FLIP
//! [`flip_mean`] implements LDR-FLIP (Andersson, Nilsson, Akenine-Möller,
//! Oskarsson, Åström and Fairchild, "FLIP: A Difference Evaluator for
//! Alternating Images", HPG 2020), written from the paper's description:
//!
//! * **Colour pipeline.** Both images (linear RGB, clamped to `[0, 1]`, i.e.
//!   the displayed LDR image before 8-bit quantisation) go to the opponent
//!   space YCxCz (a linearised L\*a\*b\*: `Y = 116 y − 16`, `Cx = 500 (x − y)`,
//!   `Cz = 200 (y − z)` with `x, y, z` the D65-normalised XYZ). Each channel is
//!   convolved with the spatial form of its contrast sensitivity function
//!   (sums of Gaussians, `a·π/b·exp(−π²r²/b)` with `r` in degrees, the paper's
//!   constants; achromatic `a=1, b=0.0047`; red–green `a=1, b=0.0053`;
//!   blue–yellow `a₁=34.1, b₁=0.04, a₂=13.5, b₂=0.025`), for the given
//!   pixels per degree. The filtered images go back to linear RGB, are
//!   clamped to `[0, 1]` and become L\*a\*b\* with the Hunt adjustment
//!   (`a ← 0.01 L a`, `b ← 0.01 L b`). Their HyAB distance
//!   `|ΔL| + √(Δa² + Δb²)`, raised to `q_c = 0.7`, is mapped to `[0, 1]`:
//!   linearly to `p_t = 0.95` up to `p_c = 0.4` of the largest difference
//!   `c_max` (Hunt-adjusted green against blue, to the power `q_c`), then
//!   linearly from `p_t` to 1 up to `c_max`.
//! * **Feature pipeline.** On the achromatic channel normalised to `[0, 1]`
//!   (`(Y + 16) / 116`, unfiltered), edges (first Gaussian derivatives) and
//!   points (second derivatives) are detected with `σ = ½ · 0.082° · ppd`
//!   (radius `⌈3σ⌉`); the derivative kernels are normalised so their positive
//!   weights sum to 1 (and negative to −1). The feature difference is
//!   `ΔE_f = (max(|‖e_r‖ − ‖e_t‖|, |‖p_r‖ − ‖p_t‖|) / √2)^{q_f}`, `q_f = ½`.
//! * Per pixel, `ΔE = ΔE_c^{1 − ΔE_f}`; [`flip_mean`] is the mean over pixels.
//!
//! Borders are handled by clamping to the edge.
//!
//! # PSNR
//! [`psnr_db`] is over the 8-bit sRGB codes of the images (what the PNG
//! holds), all three channels: `10 log₁₀(255² / MSE)`; identical images give
//! `+∞` (serialised as `null` in the report).

use glam::DVec3;

/// Default viewing condition of FLIP: a 0.7 m distance from a 24" 4K
/// monitor, about 67 pixels per degree.
pub const DEFAULT_PPD: f64 = 67.0;

/// What a primary ray saw: the hit point and the unit shading normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrimarySample {
    /// Hit point.
    pub p: DVec3,
    /// Unit shading normal (not turned towards the ray).
    pub ns: DVec3,
    /// What was hit: the input surface index, or `-1 - material` for a mesh.
    pub key: i64,
}

/// Errors of primary hits against the reference's.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HitErrors {
    /// Pixels both hit.
    pub both_hit: usize,
    /// Pixels where one hit and the other missed.
    pub silhouette_mismatch: usize,
    /// Pixels both hit, but on different surfaces (silhouettes against a
    /// background object).
    pub surface_mismatch: usize,
    /// Largest hit-point distance over pixels both hit on the same surface.
    pub max_same_surface: f64,
    /// Largest hit-point distance over pixels both hit, relative to the
    /// scene's bounding-box diagonal.
    pub max: f64,
    /// Mean of the same.
    pub mean: f64,
    /// 99th percentile of the same (nearest rank).
    pub p99: f64,
    /// Largest shading-normal angle, degrees.
    pub normal_max_deg: f64,
    /// Mean shading-normal angle, degrees.
    pub normal_mean_deg: f64,
}

impl HitErrors {
    /// Compare `test` with `reference` pixel by pixel; distances are divided by
    /// `diagonal`.
    ///
    /// # Panics
    /// If the two have different lengths.
    pub fn compute(
        reference: &[Option<PrimarySample>],
        test: &[Option<PrimarySample>],
        diagonal: f64,
    ) -> Self {
        assert_eq!(reference.len(), test.len(), "different pixel counts");
        let mut d = Vec::with_capacity(reference.len());
        let mut e = HitErrors::default();
        let mut nsum = 0.0;
        for (r, t) in reference.iter().zip(test) {
            match (r, t) {
                (Some(r), Some(t)) => {
                    let dist = r.p.distance(t.p) / diagonal;
                    d.push(dist);
                    if r.key == t.key {
                        e.max_same_surface = e.max_same_surface.max(dist);
                    } else {
                        e.surface_mismatch += 1;
                    }
                    let c = r.ns.dot(t.ns).clamp(-1.0, 1.0);
                    let a = c.acos().to_degrees();
                    let a = if a.is_nan() { 180.0 } else { a };
                    e.normal_max_deg = e.normal_max_deg.max(a);
                    nsum += a;
                }
                (None, None) => {}
                _ => e.silhouette_mismatch += 1,
            }
        }
        e.both_hit = d.len();
        if !d.is_empty() {
            d.sort_by(f64::total_cmp);
            e.max = d[d.len() - 1];
            e.mean = d.iter().sum::<f64>() / d.len() as f64;
            let k = ((0.99 * d.len() as f64).ceil() as usize).clamp(1, d.len()) - 1;
            e.p99 = d[k];
            e.normal_mean_deg = nsum / d.len() as f64;
        }
        e
    }
}

/// PSNR in dB between two images of linear RGB, over their 8-bit sRGB codes
/// (see the module notes); `+∞` when they are identical.
///
/// # Panics
/// If the images have different sizes.
pub fn psnr_db(a: &[[f32; 3]], b: &[[f32; 3]]) -> f64 {
    assert_eq!(a.len(), b.len(), "different image sizes");
    let mut sse = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        for c in 0..3 {
            let d = crate::render::encode_srgb8(x[c] as f64) as f64
                - crate::render::encode_srgb8(y[c] as f64) as f64;
            sse += d * d;
        }
    }
    if sse == 0.0 {
        return f64::INFINITY;
    }
    let mse = sse / (3 * a.len().max(1)) as f64;
    10.0 * (255.0f64 * 255.0 / mse).log10()
}

// ---------------------------------------------------------------- FLIP ----

/// D65 white of linear sRGB (XYZ of RGB (1, 1, 1)).
const WHITE: [f64; 3] = [0.950_428_5, 1.0, 1.088_900];

fn rgb_to_xyz(c: [f64; 3]) -> [f64; 3] {
    let [r, g, b] = c;
    [
        0.412_390_8 * r + 0.357_584_3 * g + 0.180_480_8 * b,
        0.212_639_0 * r + 0.715_168_7 * g + 0.072_192_3 * b,
        0.019_330_8 * r + 0.119_194_8 * g + 0.950_532_2 * b,
    ]
}

fn xyz_to_rgb(c: [f64; 3]) -> [f64; 3] {
    let [x, y, z] = c;
    [
        3.240_969_9 * x - 1.537_383_2 * y - 0.498_610_8 * z,
        -0.969_243_6 * x + 1.875_967_5 * y + 0.041_555_1 * z,
        0.055_630_1 * x - 0.203_977_0 * y + 1.056_971_5 * z,
    ]
}

fn xyz_to_ycxcz(c: [f64; 3]) -> [f64; 3] {
    let (x, y, z) = (c[0] / WHITE[0], c[1] / WHITE[1], c[2] / WHITE[2]);
    [116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)]
}

fn ycxcz_to_xyz(c: [f64; 3]) -> [f64; 3] {
    let y = (c[0] + 16.0) / 116.0;
    let x = y + c[1] / 500.0;
    let z = y - c[2] / 200.0;
    [x * WHITE[0], y * WHITE[1], z * WHITE[2]]
}

fn xyz_to_lab(c: [f64; 3]) -> [f64; 3] {
    let f = |t: f64| {
        let d = 6.0 / 29.0;
        if t > d * d * d {
            t.cbrt()
        } else {
            t / (3.0 * d * d) + 4.0 / 29.0
        }
    };
    let (x, y, z) = (f(c[0] / WHITE[0]), f(c[1] / WHITE[1]), f(c[2] / WHITE[2]));
    [116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)]
}

fn hunt_lab(rgb: [f64; 3]) -> [f64; 3] {
    let [l, a, b] = xyz_to_lab(rgb_to_xyz(rgb.map(|v| v.clamp(0.0, 1.0))));
    [l, 0.01 * l * a, 0.01 * l * b]
}

fn hyab(p: [f64; 3], q: [f64; 3]) -> f64 {
    (p[0] - q[0]).abs() + ((p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt()
}

const QC: f64 = 0.7;
const PC: f64 = 0.4;
const PT: f64 = 0.95;
const QF: f64 = 0.5;
const FEATURE_WIDTH_DEG: f64 = 0.082;

/// A 1D kernel, index 0 at offset `-radius`.
fn gaussian_1d(sigma_px: f64, radius: usize) -> Vec<f64> {
    let r = radius as isize;
    let mut k: Vec<f64> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp())
        .collect();
    let s: f64 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= s);
    k
}

/// Separable convolution of a single channel with `kx` along x and `ky`
/// along y (odd lengths, centred), borders clamped.
fn convolve(img: &[f64], w: usize, h: usize, kx: &[f64], ky: &[f64]) -> Vec<f64> {
    let rx = (kx.len() / 2) as isize;
    let ry = (ky.len() / 2) as isize;
    let mut tmp = vec![0.0; w * h];
    for y in 0..h {
        let row = &img[y * w..(y + 1) * w];
        for x in 0..w {
            let mut s = 0.0;
            for (i, k) in kx.iter().enumerate() {
                let xx = (x as isize + i as isize - rx).clamp(0, w as isize - 1) as usize;
                s += k * row[xx];
            }
            tmp[y * w + x] = s;
        }
    }
    let mut out = vec![0.0; w * h];
    for y in 0..h {
        for (i, k) in ky.iter().enumerate() {
            let yy = (y as isize + i as isize - ry).clamp(0, h as isize - 1) as usize;
            let src = &tmp[yy * w..(yy + 1) * w];
            let dst = &mut out[y * w..(y + 1) * w];
            for (d, s) in dst.iter_mut().zip(src) {
                *d += k * s;
            }
        }
    }
    out
}

/// The CSF filter of one channel: `Σ a_i π/b_i exp(−π² r²/b_i)`, applied as
/// a weighted sum of normalised separable Gaussians (weights: each term's
/// discrete 2D mass), so the whole filter sums to 1.
fn csf_filter(img: &[f64], w: usize, h: usize, terms: &[(f64, f64)], ppd: f64) -> Vec<f64> {
    let b_max = terms.iter().map(|t| t.1).fold(0.0, f64::max);
    let radius =
        (3.0 * (b_max / (2.0 * std::f64::consts::PI.powi(2))).sqrt() * ppd).ceil() as usize;
    let mut masses = Vec::new();
    for &(a, b) in terms {
        let sigma_deg = (b / (2.0 * std::f64::consts::PI.powi(2))).sqrt();
        let sigma_px = sigma_deg * ppd;
        // Discrete 2D mass of a·π/b·exp(−π² r²/b) sampled every 1/ppd degrees.
        let r = radius as isize;
        let m1: f64 = (-r..=r)
            .map(|i| (-(i * i) as f64 / (2.0 * sigma_px * sigma_px)).exp())
            .sum();
        masses.push((a * std::f64::consts::PI / b * m1 * m1, sigma_px));
    }
    let total: f64 = masses.iter().map(|m| m.0).sum();
    let mut out = vec![0.0; w * h];
    for &(m, sigma_px) in &masses {
        let k = gaussian_1d(sigma_px, radius);
        let f = convolve(img, w, h, &k, &k);
        let wt = m / total;
        out.iter_mut().zip(f).for_each(|(o, v)| *o += wt * v);
    }
    out
}

/// First- and second-derivative Gaussian kernels for feature detection.
fn feature_kernels(ppd: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let sigma = 0.5 * FEATURE_WIDTH_DEG * ppd;
    let radius = (3.0 * sigma).ceil() as isize;
    let g: Vec<f64> = (-radius..=radius)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let gs: f64 = g.iter().sum();
    let g: Vec<f64> = g.iter().map(|v| v / gs).collect();
    let mut d1: Vec<f64> = (-radius..=radius)
        .map(|i| -(i as f64) * (-(i * i) as f64 / (2.0 * sigma * sigma)).exp())
        .collect();
    let pos: f64 = d1.iter().filter(|v| **v > 0.0).sum();
    d1.iter_mut().for_each(|v| *v /= pos);
    let mut d2: Vec<f64> = (-radius..=radius)
        .map(|i| {
            let x = i as f64;
            (x * x / (sigma * sigma) - 1.0) * (-(x * x) / (2.0 * sigma * sigma)).exp()
        })
        .collect();
    let pos: f64 = d2.iter().filter(|v| **v > 0.0).sum();
    let neg: f64 = -d2.iter().filter(|v| **v < 0.0).sum::<f64>();
    d2.iter_mut()
        .for_each(|v| *v /= if *v > 0.0 { pos } else { neg });
    (g, d1, d2)
}

/// Per-pixel feature magnitudes (edge, point) of an achromatic image.
fn features(y: &[f64], w: usize, h: usize, ppd: f64) -> (Vec<f64>, Vec<f64>) {
    let (g, d1, d2) = feature_kernels(ppd);
    let ex = convolve(y, w, h, &d1, &g);
    let ey = convolve(y, w, h, &g, &d1);
    let px = convolve(y, w, h, &d2, &g);
    let py = convolve(y, w, h, &g, &d2);
    let edge = ex.iter().zip(&ey).map(|(a, b)| a.hypot(*b)).collect();
    let point = px.iter().zip(&py).map(|(a, b)| a.hypot(*b)).collect();
    (edge, point)
}

/// The per-pixel LDR-FLIP error map of `test` against `reference` (linear
/// RGB, row major, `width × height`), viewed at `ppd` pixels per degree.
///
/// # Panics
/// If the sizes do not match `width × height`.
pub fn flip_map(
    reference: &[[f32; 3]],
    test: &[[f32; 3]],
    width: usize,
    height: usize,
    ppd: f64,
) -> Vec<f64> {
    let n = width * height;
    assert!(
        reference.len() == n && test.len() == n,
        "image size mismatch"
    );
    if n == 0 {
        return Vec::new();
    }
    let opp = |img: &[[f32; 3]]| -> [Vec<f64>; 3] {
        let mut ch = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
        for (i, c) in img.iter().enumerate() {
            let lin = c.map(|v| {
                if v.is_nan() {
                    0.0
                } else {
                    (v as f64).clamp(0.0, 1.0)
                }
            });
            let o = xyz_to_ycxcz(rgb_to_xyz(lin));
            for k in 0..3 {
                ch[k][i] = o[k];
            }
        }
        ch
    };
    let csf: [&[(f64, f64)]; 3] = [
        &[(1.0, 0.0047)],
        &[(1.0, 0.0053)],
        &[(34.1, 0.04), (13.5, 0.025)],
    ];
    let prepare = |img: &[[f32; 3]]| {
        let ch = opp(img);
        let filtered: Vec<Vec<f64>> = (0..3)
            .map(|k| csf_filter(&ch[k], width, height, csf[k], ppd))
            .collect();
        let lab: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let rgb = xyz_to_rgb(ycxcz_to_xyz([
                    filtered[0][i],
                    filtered[1][i],
                    filtered[2][i],
                ]));
                hunt_lab(rgb)
            })
            .collect();
        let ynorm: Vec<f64> = ch[0].iter().map(|v| (v + 16.0) / 116.0).collect();
        let (edge, point) = features(&ynorm, width, height, ppd);
        (lab, edge, point)
    };
    let (lr, er, pr) = prepare(reference);
    let (lt, et, pt) = prepare(test);
    let cmax = hyab(hunt_lab([0.0, 1.0, 0.0]), hunt_lab([0.0, 0.0, 1.0])).powf(QC);
    (0..n)
        .map(|i| {
            let d = hyab(lr[i], lt[i]).powf(QC);
            let dc = if d < PC * cmax {
                PT / (PC * cmax) * d
            } else {
                PT + (d - PC * cmax) / (cmax - PC * cmax) * (1.0 - PT)
            };
            let df = ((er[i] - et[i]).abs().max((pr[i] - pt[i]).abs()) / 2f64.sqrt()).powf(QF);
            dc.clamp(0.0, 1.0).powf(1.0 - df.min(1.0))
        })
        .collect()
}

/// Mean LDR-FLIP error over the pixels (see [`flip_map`]); 0 for identical
/// images.
pub fn flip_mean(
    reference: &[[f32; 3]],
    test: &[[f32; 3]],
    width: usize,
    height: usize,
    ppd: f64,
) -> f64 {
    let m = flip_map(reference, test, width, height, ppd);
    if m.is_empty() {
        0.0
    } else {
        m.iter().sum::<f64>() / m.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pattern(w: usize, h: usize) -> Vec<[f32; 3]> {
        (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let on = ((x / 6) + (y / 6)) % 2 == 0;
                let r = x as f32 / w as f32;
                if on {
                    [r, 0.8, 0.3]
                } else {
                    [0.1, 0.2 * r, 0.9]
                }
            })
            .collect()
    }

    #[test]
    fn identical_images_have_no_flip_error_and_infinite_psnr() {
        let a = pattern(40, 30);
        assert_eq!(flip_mean(&a, &a, 40, 30, DEFAULT_PPD), 0.0);
        assert_eq!(psnr_db(&a, &a), f64::INFINITY);
    }

    #[test]
    fn black_against_white_is_near_one() {
        let b = vec![[0.0f32; 3]; 32 * 32];
        let w = vec![[1.0f32; 3]; 32 * 32];
        let f = flip_mean(&b, &w, 32, 32, DEFAULT_PPD);
        assert!(f > 0.9 && f <= 1.0, "{f}");
        assert!((psnr_db(&b, &w) - 0.0).abs() < 1e-9);
    }

    #[test]
    fn flip_is_in_unit_interval_and_nearly_symmetric() {
        let a = pattern(48, 40);
        let b: Vec<[f32; 3]> = pattern(48, 40)
            .iter()
            .enumerate()
            .map(|(i, c)| if i % 7 == 0 { [c[2], c[0], c[1]] } else { *c })
            .collect();
        let m = flip_map(&a, &b, 48, 40, DEFAULT_PPD);
        assert!(m.iter().all(|v| (0.0..=1.0).contains(v)));
        let ab = flip_mean(&a, &b, 48, 40, DEFAULT_PPD);
        let ba = flip_mean(&b, &a, 48, 40, DEFAULT_PPD);
        assert!(ab > 0.01);
        assert!((ab - ba).abs() < 0.05 * ab.max(ba), "{ab} {ba}");
    }

    #[test]
    fn a_small_blur_is_a_small_error() {
        let (w, h) = (64, 64);
        let a = pattern(w, h);
        let blur: Vec<[f32; 3]> = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                let mut s = [0.0f32; 3];
                let k = [0.25f32, 0.5, 0.25];
                for (dy, ky) in k.iter().enumerate() {
                    for (dx, kx) in k.iter().enumerate() {
                        let xx = (x + dx).saturating_sub(1).min(w - 1);
                        let yy = (y + dy).saturating_sub(1).min(h - 1);
                        for c in 0..3 {
                            s[c] += kx * ky * a[yy * w + xx][c];
                        }
                    }
                }
                s
            })
            .collect();
        let f = flip_mean(&a, &blur, w, h, DEFAULT_PPD);
        let black = vec![[0.0f32; 3]; w * h];
        let far = flip_mean(&a, &black, w, h, DEFAULT_PPD);
        assert!(f > 0.0 && f < 0.2, "{f}");
        assert!(f < 0.5 * far, "{f} against {far}");
        let p = psnr_db(&a, &blur);
        assert!(p.is_finite() && p > 10.0, "{p}");
    }

    #[test]
    fn colour_transforms_round_trip() {
        let c = [0.2, 0.5, 0.9];
        let back = xyz_to_rgb(ycxcz_to_xyz(xyz_to_ycxcz(rgb_to_xyz(c))));
        for k in 0..3 {
            assert!((back[k] - c[k]).abs() < 1e-5);
        }
        let l = xyz_to_lab(rgb_to_xyz([1.0, 1.0, 1.0]));
        assert!((l[0] - 100.0).abs() < 1e-3 && l[1].abs() < 1e-2 && l[2].abs() < 1e-2);
    }

    #[test]
    fn hit_errors_count_mismatches_and_percentiles() {
        let s = |x: f64| {
            Some(PrimarySample {
                p: DVec3::new(x, 0.0, 0.0),
                ns: DVec3::Z,
                key: 0,
            })
        };
        let r = vec![s(0.0), s(0.0), None, s(0.0)];
        let t = vec![s(0.5), s(1.0), s(0.0), None];
        let e = HitErrors::compute(&r, &t, 10.0);
        assert_eq!(e.both_hit, 2);
        assert_eq!(e.silhouette_mismatch, 2);
        assert!((e.max - 0.1).abs() < 1e-12 && (e.mean - 0.075).abs() < 1e-12);
        assert_eq!(e.normal_max_deg, 0.0);
    }
}
