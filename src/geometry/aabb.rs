//! Axis-aligned bounding boxes.

use super::Ray;
use glam::DVec3;

/// An axis-aligned box `[min, max]`; empty when any `min > max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: DVec3,
    /// Upper corner.
    pub max: DVec3,
}

impl Default for Aabb {
    fn default() -> Self {
        Self::EMPTY
    }
}

impl Aabb {
    /// The empty box: the identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::splat(f64::INFINITY),
        max: DVec3::splat(f64::NEG_INFINITY),
    };

    /// The box of a set of points (empty for no points).
    ///
    /// ```
    /// use glam::DVec3;
    /// use patchtrace::geometry::Aabb;
    /// let b = Aabb::from_points([DVec3::ZERO, DVec3::new(1.0, -2.0, 3.0)]);
    /// assert_eq!(b.min, DVec3::new(0.0, -2.0, 0.0));
    /// assert_eq!(b.max, DVec3::new(1.0, 0.0, 3.0));
    /// ```
    pub fn from_points<I: IntoIterator<Item = DVec3>>(points: I) -> Self {
        points.into_iter().fold(Self::EMPTY, |b, p| b.including(p))
    }

    /// Whether the box contains no point.
    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x || self.min.y > self.max.y || self.min.z > self.max.z
    }

    /// This box grown to contain `p`.
    #[inline]
    pub fn including(self, p: DVec3) -> Self {
        Aabb {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    /// The smallest box containing both.
    #[inline]
    pub fn union(self, o: Aabb) -> Self {
        Aabb {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    /// Centre point.
    #[inline]
    pub fn center(&self) -> DVec3 {
        0.5 * (self.min + self.max)
    }

    /// Edge lengths (zero for an empty box).
    pub fn extent(&self) -> DVec3 {
        if self.is_empty() {
            DVec3::ZERO
        } else {
            self.max - self.min
        }
    }

    /// Length of the diagonal (zero for an empty box).
    pub fn diagonal(&self) -> f64 {
        self.extent().length()
    }

    /// Largest absolute coordinate of any corner: the magnitude that sets the
    /// rounding error of points inside the box.
    pub fn max_abs(&self) -> f64 {
        if self.is_empty() {
            0.0
        } else {
            self.min.abs().max(self.max.abs()).max_element()
        }
    }

    /// Surface area (for the SAH).
    pub fn surface_area(&self) -> f64 {
        let e = self.extent();
        2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
    }

    /// The box grown by `r` on every side.
    pub fn expanded(&self, r: f64) -> Self {
        Aabb {
            min: self.min - DVec3::splat(r),
            max: self.max + DVec3::splat(r),
        }
    }

    /// Slab test: the parameter interval `[t0, t1]` of the ray inside the box,
    /// clipped to the ray's `[tmin, tmax]`, or `None` when they do not meet.
    ///
    /// `inv_d` is `1 / ray.d` per component (infinities are fine). The interval
    /// is widened by a few ulps so that rounding never loses a box the ray
    /// grazes.
    #[inline]
    pub fn ray_interval(&self, ray: &Ray, inv_d: DVec3) -> Option<(f64, f64)> {
        let ta = (self.min - ray.o) * inv_d;
        let tb = (self.max - ray.o) * inv_d;
        let tn = ta.min(tb);
        let tf = ta.max(tb);
        // NaN (0 * inf when the origin lies on a slab plane) must not shrink the
        // interval: f64::max/min ignore a NaN operand.
        let t0 = max_num(max_num(max_num(ray.tmin, tn.x), tn.y), tn.z);
        let t1 = min_num(min_num(min_num(ray.tmax, tf.x), tf.y), tf.z);
        // Conservative by a few ulps of the interval's magnitude (pbrt's gamma(3)).
        let t1 = t1 + 4.0 * f64::EPSILON * t1.abs();
        if t0 <= t1 {
            Some((t0, t1))
        } else {
            None
        }
    }
}

/// `max(acc, x)` that keeps `acc` when `x` is NaN: one `maxsd`, where
/// `f64::max` needs a NaN fix-up around it (this is the hot path of every
/// box test).
#[inline(always)]
pub(crate) fn max_num(acc: f64, x: f64) -> f64 {
    if x > acc {
        x
    } else {
        acc
    }
}

/// `min(acc, x)` that keeps `acc` when `x` is NaN; see [`max_num`].
#[inline(always)]
pub(crate) fn min_num(acc: f64, x: f64) -> f64 {
    if x < acc {
        x
    } else {
        acc
    }
}
