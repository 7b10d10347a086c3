//! A ray with its parametric interval.

use glam::DVec3;

/// A ray `o + t·d` restricted to `t ∈ (tmin, tmax)`.
///
/// `d` need not be unit length: `t` is measured in units of `|d|`, as in the
/// `trace-rays` file format, so a hit at `t` is the point `o + t·d`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Origin.
    pub o: DVec3,
    /// Direction (any non-zero length).
    pub d: DVec3,
    /// Lower end of the open interval of accepted `t`.
    pub tmin: f64,
    /// Upper end of the open interval of accepted `t`.
    pub tmax: f64,
}

impl Ray {
    /// A ray over `(0, ∞)`.
    ///
    /// ```
    /// use glam::DVec3;
    /// let r = patchtrace::geometry::Ray::new(DVec3::ZERO, DVec3::X);
    /// assert_eq!(r.at(2.0), DVec3::new(2.0, 0.0, 0.0));
    /// ```
    pub fn new(o: DVec3, d: DVec3) -> Self {
        Ray {
            o,
            d,
            tmin: 0.0,
            tmax: f64::INFINITY,
        }
    }

    /// A ray over `(tmin, tmax)`.
    pub fn with_range(o: DVec3, d: DVec3, tmin: f64, tmax: f64) -> Self {
        Ray { o, d, tmin, tmax }
    }

    /// The point at parameter `t`.
    #[inline]
    pub fn at(&self, t: f64) -> DVec3 {
        self.o + t * self.d
    }

    /// Whether origin, direction and range are usable: finite origin and
    /// direction, non-zero direction, `tmin < tmax`, no NaN.
    pub fn is_valid(&self) -> bool {
        self.o.is_finite()
            && self.d.is_finite()
            && self.d.length_squared() > 0.0
            && !self.tmin.is_nan()
            && !self.tmax.is_nan()
            && self.tmin < self.tmax
    }
}
