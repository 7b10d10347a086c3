//! Deterministic stratified sub-pixel sample positions.
//!
//! Positions depend only on the pixel, the sample count and the jitter switch,
//! never on the thread that renders the pixel or on anything rendered before,
//! so images are identical for every thread count.

/// Sample positions within one pixel, in `[0, 1)²`, sorted by x (the order in
/// which they join the scanline batch of primary rays; a `k × k` grid is
/// listed column by column, and the renderer traces each row of its cells as
/// a scanline of its own).
///
/// * one sample: the pixel centre;
/// * `k²` samples: a `k × k` grid, each sample in its own cell, jittered in
///   the cell by a hash of the pixel (or at the cell centre without jitter);
/// * other counts: a Hammersley set `((s + ½)/n, φ₂(s))` shifted by a
///   per-pixel hash (Cranley–Patterson rotation, in y only with jitter), one
///   sample in each of `n` vertical strips.
pub fn pixel_samples(px: u32, py: u32, spp: u32, jitter: bool, out: &mut Vec<(f64, f64)>) {
    out.clear();
    if spp <= 1 {
        out.push((0.5, 0.5));
        return;
    }
    let k = (spp as f64).sqrt().round() as u32;
    if k * k == spp {
        // Column by column, so x increases along the list.
        for i in 0..k {
            for j in 0..k {
                let (jx, jy) = if jitter {
                    let s = i * k + j;
                    (unit(hash(px, py, s, 0)), unit(hash(px, py, s, 1)))
                } else {
                    (0.5, 0.5)
                };
                out.push(((i as f64 + jx) / k as f64, (j as f64 + jy) / k as f64));
            }
        }
    } else {
        let shift = if jitter {
            unit(hash(px, py, u32::MAX, 2))
        } else {
            0.0
        };
        for s in 0..spp {
            let x = (s as f64 + 0.5) / spp as f64;
            let y = (radical_inverse_2(s) + shift).fract();
            out.push((x, y));
        }
    }
}

/// Index of the sample nearest the pixel centre (first on ties): the sample
/// whose hit fills the depth, normal and surface-id channels.
pub fn centre_sample(samples: &[(f64, f64)]) -> usize {
    let mut best = 0;
    let mut best_d = f64::INFINITY;
    for (k, &(x, y)) in samples.iter().enumerate() {
        let d = (x - 0.5).powi(2) + (y - 0.5).powi(2);
        if d < best_d {
            best_d = d;
            best = k;
        }
    }
    best
}

/// Van der Corput radical inverse in base 2.
fn radical_inverse_2(s: u32) -> f64 {
    s.reverse_bits() as f64 / 4_294_967_296.0
}

/// A 64-bit hash of (pixel, sample, dimension): splitmix64 finalisers.
fn hash(px: u32, py: u32, s: u32, dim: u32) -> u64 {
    let mut z = (px as u64) << 32 | py as u64;
    z = mix(z ^ 0x9E37_79B9_7F4A_7C15);
    z = mix(z ^ ((s as u64) << 32 | dim as u64));
    z
}

fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The top 53 bits as a number in `[0, 1)`.
fn unit(h: u64) -> f64 {
    (h >> 11) as f64 / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_centre() {
        let mut v = Vec::new();
        pixel_samples(3, 4, 1, true, &mut v);
        assert_eq!(v, vec![(0.5, 0.5)]);
    }

    #[test]
    fn grid_samples_are_stratified_sorted_and_deterministic() {
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for spp in [4, 9, 16] {
            let k = (spp as f64).sqrt() as usize;
            pixel_samples(10, 20, spp, true, &mut a);
            pixel_samples(10, 20, spp, true, &mut b);
            assert_eq!(a, b);
            let mut cells = vec![0; spp as usize];
            for &(x, y) in &a {
                assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
                cells[(x * k as f64) as usize * k + (y * k as f64) as usize] += 1;
            }
            assert!(cells.iter().all(|&c| c == 1), "{cells:?}");
            assert!(a.windows(2).all(|w| w[0].0 <= w[1].0 + 1.0 / k as f64));
        }
        pixel_samples(11, 20, 4, true, &mut b);
        pixel_samples(10, 20, 4, true, &mut a);
        assert_ne!(a, b, "jitter varies by pixel");
    }

    #[test]
    fn other_counts_use_strips() {
        let mut a = Vec::new();
        pixel_samples(1, 2, 3, true, &mut a);
        assert_eq!(a.len(), 3);
        for (s, &(x, y)) in a.iter().enumerate() {
            assert_eq!(x, (s as f64 + 0.5) / 3.0);
            assert!((0.0..1.0).contains(&y));
        }
        pixel_samples(1, 2, 4, false, &mut a);
        assert_eq!(
            a,
            vec![(0.25, 0.25), (0.25, 0.75), (0.75, 0.25), (0.75, 0.75)]
        );
        assert_eq!(centre_sample(&a), 0);
    }
}
