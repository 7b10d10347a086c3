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

    /// A box holding the image of this one under `m`: the box of its
    /// transformed corners, widened by the rounding of the transform.
    ///
    /// ```
    /// use glam::{DAffine3, DVec3};
    /// use patchtrace::geometry::Aabb;
    /// let b = Aabb::from_points([DVec3::ZERO, DVec3::ONE]);
    /// let t = b.transformed(&DAffine3::from_translation(DVec3::new(2.0, 0.0, 0.0)));
    /// assert!((t.min.x - 2.0).abs() < 1e-14 && (t.max.x - 3.0).abs() < 1e-14);
    /// ```
    pub fn transformed(&self, m: &glam::DAffine3) -> Self {
        if self.is_empty() {
            return *self;
        }
        let mut out = Aabb::EMPTY;
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { self.min.x } else { self.max.x },
                if k & 2 == 0 { self.min.y } else { self.max.y },
                if k & 4 == 0 { self.min.z } else { self.max.z },
            );
            out = out.including(m.transform_point3(c));
        }
        // Each coordinate is a sum of three products and a translation.
        let pad = 8.0
            * f64::EPSILON
            * (out.max_abs()
                + self.max_abs()
                    * m.matrix3
                        .abs()
                        .to_cols_array()
                        .iter()
                        .fold(0.0f64, |a, &x| a.max(x)));
        Aabb {
            min: out.min - DVec3::splat(pad),
            max: out.max + DVec3::splat(pad),
        }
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

/// A ray prepared for many box tests: its origin, reciprocal direction and,
/// per axis, which face it enters by (Williams et al.'s sign trick). A test is
/// then six subtract-multiplies with no per-axis min and max, the inner loop
/// of every BVH walk.
///
/// ```
/// use glam::DVec3;
/// use patchtrace::geometry::{Aabb, BoxRay, Ray};
/// let b = Aabb::from_points([DVec3::ZERO, DVec3::ONE]);
/// let ray = Ray::new(DVec3::new(0.5, 0.5, -1.0), DVec3::Z);
/// let (t0, t1) = BoxRay::new(&ray).interval(&b, 0.0, f64::INFINITY).unwrap();
/// assert!((t0 - 1.0).abs() < 1e-12 && (t1 - 2.0).abs() < 1e-12);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct BoxRay {
    o: DVec3,
    inv_d: DVec3,
    neg: [bool; 3],
}

impl BoxRay {
    /// Prepare `ray` (its `tmin`/`tmax` are not used: see
    /// [`BoxRay::interval`]).
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        let inv_d = DVec3::ONE / ray.d;
        BoxRay {
            o: ray.o,
            inv_d,
            // The sign of 1/d, so a zero component of either sign enters
            // by the face its infinity points away from.
            neg: [
                inv_d.x.is_sign_negative(),
                inv_d.y.is_sign_negative(),
                inv_d.z.is_sign_negative(),
            ],
        }
    }

    /// `1 / d` per component.
    #[inline]
    pub fn inv_d(&self) -> DVec3 {
        self.inv_d
    }

    /// The part of `(t0, t1)` the ray spends inside `b`, widened by a few
    /// ulps like [`Aabb::ray_interval`], or `None` when it misses.
    #[inline(always)]
    pub fn interval(&self, b: &Aabb, t0: f64, t1: f64) -> Option<(f64, f64)> {
        let pick = |neg: bool, lo: f64, hi: f64| if neg { (hi, lo) } else { (lo, hi) };
        let (nx, fx) = pick(self.neg[0], b.min.x, b.max.x);
        let (ny, fy) = pick(self.neg[1], b.min.y, b.max.y);
        let (nz, fz) = pick(self.neg[2], b.min.z, b.max.z);
        // NaN (0 · ∞: the origin on a face plane of a parallel ray) is
        // ignored by max_num/min_num, so it never shrinks the interval.
        let a = max_num(
            max_num(
                max_num(t0, (nx - self.o.x) * self.inv_d.x),
                (ny - self.o.y) * self.inv_d.y,
            ),
            (nz - self.o.z) * self.inv_d.z,
        );
        let z = min_num(
            min_num(
                min_num(t1, (fx - self.o.x) * self.inv_d.x),
                (fy - self.o.y) * self.inv_d.y,
            ),
            (fz - self.o.z) * self.inv_d.z,
        );
        let z = z + 4.0 * f64::EPSILON * z.abs();
        if a <= z {
            Some((a, z))
        } else {
            None
        }
    }
}

/// Two boxes side by side, laid out so one ray tests both at once (two SIMD
/// lanes on any x86-64): the children of a BVH node. `c[axis][0]` holds the
/// two minima on that axis, `c[axis][1]` the two maxima.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AabbPair {
    c: [[[f64; 2]; 2]; 3],
}

impl AabbPair {
    /// The pair `(a, b)`.
    pub fn new(a: &Aabb, b: &Aabb) -> Self {
        let axis = |k: usize| [[a.min[k], b.min[k]], [a.max[k], b.max[k]]];
        AabbPair {
            c: [axis(0), axis(1), axis(2)],
        }
    }

    /// Centres and half-extents of both boxes, `[axis][box]`.
    #[inline]
    pub(crate) fn centres_and_half_extents(&self) -> ([[f64; 2]; 3], [[f64; 2]; 3]) {
        let mut c = [[0.0; 2]; 3];
        let mut e = [[0.0; 2]; 3];
        for k in 0..3 {
            let [lo, hi] = self.c[k];
            for j in 0..2 {
                c[k][j] = 0.5 * (lo[j] + hi[j]);
                e[k][j] = 0.5 * (hi[j] - lo[j]);
            }
        }
        (c, e)
    }

    /// Box `j` (0 or 1) of the pair.
    ///
    /// # Panics
    /// If `j > 1`.
    pub fn get(&self, j: usize) -> Aabb {
        Aabb {
            min: DVec3::new(self.c[0][0][j], self.c[1][0][j], self.c[2][0][j]),
            max: DVec3::new(self.c[0][1][j], self.c[1][1][j], self.c[2][1][j]),
        }
    }
}

impl BoxRay {
    /// [`BoxRay::interval`] for both boxes of a pair: the entry and exit
    /// parameters of each; box `j` is entered when `entry[j] <= exit[j]`.
    #[inline(always)]
    pub fn interval_pair(&self, p: &AabbPair, t0: f64, t1: f64) -> ([f64; 2], [f64; 2]) {
        let (mut a, mut z) = ([t0; 2], [t1; 2]);
        for k in 0..3 {
            let near = &p.c[k][self.neg[k] as usize];
            let far = &p.c[k][(!self.neg[k]) as usize];
            for j in 0..2 {
                a[j] = max_num(a[j], (near[j] - self.o[k]) * self.inv_d[k]);
                z[j] = min_num(z[j], (far[j] - self.o[k]) * self.inv_d[k]);
            }
        }
        for zj in &mut z {
            *zj += 4.0 * f64::EPSILON * zj.abs();
        }
        (a, z)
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
