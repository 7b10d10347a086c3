//! From linear radiance to the displayable range of an 8-bit image:
//! exposure in stops, then a tone-mapping curve, applied per channel before
//! the sRGB transfer function.

/// How linear values above 1 are brought into `[0, 1]` for PNG output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ToneMap {
    /// Clip to `[0, 1]` (the default: what every earlier image used).
    #[default]
    Clamp,
    /// Reinhard's `x / (1 + x)`: nothing clips, highlights compress.
    Reinhard,
    /// Narkowicz's fit of the ACES filmic curve,
    /// `x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14)`, clipped to `[0, 1]`.
    Aces,
}

impl ToneMap {
    /// The displayable value of linear value `v`, in `[0, 1]`: NaN and
    /// negative values become 0, `+∞` becomes 1.
    ///
    /// ```
    /// use patchtrace::render::ToneMap;
    /// assert_eq!(ToneMap::Clamp.apply(3.0), 1.0);
    /// assert_eq!(ToneMap::Reinhard.apply(1.0), 0.5);
    /// assert_eq!(ToneMap::Aces.apply(f64::INFINITY), 1.0);
    /// assert_eq!(ToneMap::Reinhard.apply(f64::NAN), 0.0);
    /// ```
    pub fn apply(self, v: f64) -> f64 {
        if !(v > 0.0) {
            return 0.0;
        }
        if v == f64::INFINITY {
            return 1.0;
        }
        match self {
            ToneMap::Clamp => v.min(1.0),
            ToneMap::Reinhard => v / (1.0 + v),
            ToneMap::Aces => {
                let y = v * (2.51 * v + 0.03) / (v * (2.43 * v + 0.59) + 0.14);
                if y.is_finite() {
                    y.clamp(0.0, 1.0)
                } else {
                    1.0
                }
            }
        }
    }
}

/// The factor of an exposure of `stops` (each stop doubles): `2^stops`.
///
/// ```
/// assert_eq!(patchtrace::render::exposure_scale(1.0), 2.0);
/// assert_eq!(patchtrace::render::exposure_scale(-2.0), 0.25);
/// ```
pub fn exposure_scale(stops: f64) -> f64 {
    stops.exp2()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The curves against values worked out by hand, and their shapes:
    /// monotone, in `[0, 1]`.
    #[test]
    fn curves_match_their_formulas() {
        assert_eq!(ToneMap::Clamp.apply(0.25), 0.25);
        assert_eq!(ToneMap::Reinhard.apply(3.0), 0.75);
        // ACES at 1: 2.54 / 3.16.
        assert!((ToneMap::Aces.apply(1.0) - 2.54 / 3.16).abs() < 1e-15);
        // It saturates (2.51 / 2.43 > 1, clipped).
        assert_eq!(ToneMap::Aces.apply(1e6), 1.0);
        for t in [ToneMap::Clamp, ToneMap::Reinhard, ToneMap::Aces] {
            let mut last = 0.0;
            for k in 0..200 {
                let y = t.apply(k as f64 * 0.05);
                assert!((0.0..=1.0).contains(&y) && y >= last, "{t:?} at {k}");
                last = y;
            }
            assert_eq!(t.apply(-1.0), 0.0);
        }
    }
}
