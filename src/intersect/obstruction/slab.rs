//! Oriented-slab boxes (Yen et al.; the paper's Fig. 3, Eq. 10–13): the
//! exact box of a piece, its compact stored form (f32 normals, ends rounded
//! outwards) and the ray/slab interval of Eq. 11–12.

use super::build::{refined_points, Net};
use super::constants::SLOPE_SAFETY;
use crate::geometry::{max_num, min_num, Ray};
use crate::surface::RationalBezierPatch;
use glam::DVec3;

/// An oriented-slab box (Yen et al.; the paper's Eq. 10): the intersection of
/// three slabs `lo_k ≤ n_k·x ≤ hi_k` with orthonormal `n_k`, `n₀` along the
/// sub-patch's normal so the box is thin along it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlabBox {
    /// Slab normals (unit to f32 precision, and exactly representable in
    /// f32); `n[0]` is close to the surface normal.
    pub n: [DVec3; 3],
    /// Lower ends of the slabs.
    pub lo: [f64; 3],
    /// Upper ends of the slabs.
    pub hi: [f64; 3],
}

impl SlabBox {
    /// The slab box of a patch: normals from its control net's corners,
    /// ends from the points of its refined nets.
    pub fn of_patch(p: &RationalBezierPatch) -> Self {
        let mut pts = Vec::new();
        refined_points(p, &mut pts);
        Self::of_net(&Net::of(p), &pts)
    }

    /// [`SlabBox::of_patch`] for the piece with control net `net`, given the
    /// points of its refined nets.
    pub(super) fn of_net(net: &Net, refined: &[DVec3]) -> Self {
        let (n, m) = (net.n, net.m);
        let c = |i, j| net.euclid(i, j);
        // Fig. 3: n1 from the net's mean normal, u from the u-edges, then
        // n2 = n1 × u and n3 = n2 × n1.
        let du = (c(n, 0) - c(0, 0)) + (c(n, m) - c(0, m));
        let dv = (c(0, m) - c(0, 0)) + (c(n, m) - c(n, 0));
        let diag = c(n, m) - c(0, 0);
        let anti = c(0, m) - c(n, 0);
        let mut n1 = du.cross(dv);
        if n1.length_squared()
            <= 1e-24 * (du.length_squared() * dv.length_squared()).max(f64::MIN_POSITIVE)
        {
            n1 = diag.cross(anti);
        }
        let n1 = n1.try_normalize().unwrap_or(DVec3::Z);
        let mut u = du - n1 * n1.dot(du);
        if u.length_squared() <= 1e-24 * du.length_squared().max(f64::MIN_POSITIVE) {
            u = n1.any_orthonormal_vector();
        }
        let n2 = n1.cross(u.normalize()).normalize();
        let n3 = n2.cross(n1);
        // Normals rounded to f32 before the ends are measured along them, so
        // the compact copy the grid stores is the same box.
        let ns = [n1, n2, n3].map(|v| v.as_vec3().as_dvec3());
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        // The slabs' ends from the nets of a 4 × 4 split: the surface lies in
        // the union of their hulls, and refined nets hug it about 16 times
        // closer than the piece's own net, so neighbouring boxes overlap
        // less and the box is thinner.
        for x in refined {
            for k in 0..3 {
                let d = ns[k].dot(*x);
                lo[k] = min_num(lo[k], d);
                hi[k] = max_num(hi[k], d);
            }
        }
        // Widen by rounding of the dot products so the box contains the net.
        let mag = net.max_abs();
        let pad = 8.0 * f64::EPSILON * mag;
        for k in 0..3 {
            lo[k] -= pad;
            hi[k] += pad;
        }
        SlabBox { n: ns, lo, hi }
    }

    /// Thickness along `n[0]` (the paper's h).
    pub fn thickness(&self) -> f64 {
        self.hi[0] - self.lo[0]
    }

    /// The smaller lateral width (the paper's w, with h ≪ w ≤ l).
    pub fn width(&self) -> f64 {
        (self.hi[1] - self.lo[1]).min(self.hi[2] - self.lo[2])
    }

    /// Eq. 11–12: the interval of `t` inside the box, within `(t0, t1)`.
    /// A ray parallel to a pair of faces gets an unbounded interval from that
    /// pair when between them, an empty one otherwise.
    #[inline]
    pub fn ray_interval(&self, ray: &Ray, t0: f64, t1: f64) -> Option<(f64, f64)> {
        slab_interval(&self.n, &self.lo, &self.hi, ray.o, ray.d, t0, t1)
    }

    /// Eq. 13, read the way the geometry demands: with α the angle between
    /// the ray and the box's large faces, a ray with `tan α ≥ k·h/w` crosses
    /// a flat sub-patch at most once (its slopes stay below `h/w` up to the
    /// factor `k`); a shallower ray may cross it twice and must be clipped.
    #[inline]
    pub fn single_crossing(&self, d: DVec3) -> bool {
        let s = self.n[0].dot(d).abs() / d.length();
        let c2 = (1.0 - s * s).max(0.0);
        // tan α ≥ k h / w  ⇔  s·w ≥ k·h·cos α.
        s * self.width() >= SLOPE_SAFETY * self.thickness() * c2.sqrt()
    }
}

/// The slab box of a whole patch (beyond the paper: for patches without a
/// grid, whose rays would otherwise go from the patch's box straight to
/// clipping), stored as a grid stores its root's: `f32` normals and ends
/// rounded outwards, relative to the patch's first control point (near the
/// patch, so the ends keep the patch's own precision).
#[derive(Clone, Copy, Debug)]
pub struct PatchSlab(StoredSlab);

impl PatchSlab {
    /// The stored form of `slab`, the slab box of `p`
    /// ([`SlabBox::of_patch`]).
    pub fn new(p: &RationalBezierPatch, slab: &SlabBox) -> Self {
        PatchSlab(StoredSlab::new(slab, p.euclidean_point(0, 0)))
    }

    /// Whether `ray` provably misses the box within `(t0, t1)` (false when
    /// it may enter it).
    #[inline]
    pub fn misses(&self, p: &RationalBezierPatch, ray: &Ray, t0: f64, t1: f64) -> bool {
        self.0
            .ray_interval(ray.o - p.euclidean_point(0, 0), ray.d, t0, t1)
            .is_none()
    }
}

/// The largest `f32` not above `x`.
pub(super) fn f32_down(x: f64) -> f32 {
    let y = x as f32;
    if y as f64 > x {
        y.next_down()
    } else {
        y
    }
}

/// The smallest `f32` not below `x`.
pub(super) fn f32_up(x: f64) -> f32 {
    let y = x as f32;
    if (y as f64) < x {
        y.next_up()
    } else {
        y
    }
}

/// A slab box as stored: normals exactly as built (f32-representable), ends
/// relative to the grid's corner rounded outwards to f32.
#[derive(Clone, Copy, Debug)]
pub(super) struct StoredSlab {
    pub(super) n: [[f32; 3]; 3],
    pub(super) lo: [f32; 3],
    pub(super) hi: [f32; 3],
}

impl StoredSlab {
    pub(super) fn new(b: &SlabBox, origin: DVec3) -> Self {
        let mut lo = [0.0f32; 3];
        let mut hi = [0.0f32; 3];
        for k in 0..3 {
            let shift = b.n[k].dot(origin);
            // Rounding of the shift and of the subtraction.
            let pad = 4.0 * f64::EPSILON * (b.lo[k].abs().max(b.hi[k].abs()) + shift.abs());
            lo[k] = f32_down(b.lo[k] - shift - pad);
            hi[k] = f32_up(b.hi[k] - shift + pad);
        }
        StoredSlab {
            n: b.n.map(|v| v.as_vec3().to_array()),
            lo,
            hi,
        }
    }

    /// Eq. 11–12 for a ray whose origin relative to the grid's corner is
    /// `o_rel`: the interval of `t` inside the box, within `(t0, t1)`.
    ///
    /// The same arithmetic as [`slab_interval`], written out without
    /// branches so the three axes' products and divisions overlap: this is
    /// the inner loop of every grid walk. A ray parallel to a pair of faces
    /// (see [`slab_axis`]) is rejected when outside the pair and unbounded
    /// inside, as the reference routine decides.
    #[inline(always)]
    pub(super) fn ray_interval(
        &self,
        o_rel: DVec3,
        d: DVec3,
        t0: f64,
        t1: f64,
    ) -> Option<(f64, f64)> {
        let axis = |k: usize| slab_axis(self.n[k], self.lo[k], self.hi[k], o_rel, d);
        // The thin axis (the normal) first: most misses pass above or below
        // the piece, and the other axes cannot reopen an empty interval.
        let (a0, b0) = axis(0);
        let (a, b) = (max_num(t0, a0), min_num(t1, b0));
        if !(a <= b) {
            return None;
        }
        let (a1, b1) = axis(1);
        let (a2, b2) = axis(2);
        let a = max_num(max_num(a, a1), a2);
        let b = min_num(min_num(b, b1), b2);
        (a <= b).then_some((a, b))
    }
}

/// One slab `lo ≤ n·x ≤ hi` of a stored box against the ray `o_rel + t·d`:
/// the interval of `t` between its faces, padded by a few ulps. For a ray
/// parallel to the faces the reciprocal is clamped to `±f64::MAX` instead of
/// `±∞`: the ends come out infinite on the far side of a face and 0, not
/// NaN, for a ray in a face's plane.
#[inline(always)]
pub(super) fn slab_axis(n: [f32; 3], lo: f32, hi: f32, o_rel: DVec3, d: DVec3) -> (f64, f64) {
    let (x, y, z) = (n[0] as f64, n[1] as f64, n[2] as f64);
    let num = x * o_rel.x + y * o_rel.y + z * o_rel.z;
    let inv = 1.0 / (x * d.x + y * d.y + z * d.z);
    let inv = min_num(f64::MAX, max_num(-f64::MAX, inv));
    let p = (lo as f64 - num) * inv;
    let q = (hi as f64 - num) * inv;
    let (x, y) = (min_num(p, q), max_num(p, q));
    // max(|x|, |y|) for x ≤ y, kept finite so that infinite ends stay
    // infinite.
    let pad = 4.0 * f64::EPSILON * min_num(f64::MAX, max_num(-x, y));
    (x - pad, y + pad)
}

/// Eq. 11–12 for the slabs `lo_k ≤ n_k·x ≤ hi_k` and the ray `o + t·d`: the
/// interval of `t` inside all three, within `(t0, t1)`. A ray parallel to a
/// pair of faces gets an unbounded interval from that pair when between
/// them, an empty one otherwise.
#[inline(always)]
pub(super) fn slab_interval(
    n: &[DVec3; 3],
    lo: &[f64; 3],
    hi: &[f64; 3],
    o: DVec3,
    d: DVec3,
    t0: f64,
    t1: f64,
) -> Option<(f64, f64)> {
    let (mut a, mut b) = (t0, t1);
    for k in 0..3 {
        let num = n[k].dot(o);
        let den = n[k].dot(d);
        if den == 0.0 {
            if num < lo[k] || num > hi[k] {
                return None;
            }
            continue;
        }
        let inv = 1.0 / den;
        let (x, y) = ((lo[k] - num) * inv, (hi[k] - num) * inv);
        let (x, y) = if x <= y { (x, y) } else { (y, x) };
        // A few ulps wider, so rounding never loses a grazed box.
        let pad = 4.0 * f64::EPSILON * (x.abs().max(y.abs()));
        a = a.max(x - pad);
        b = b.min(y + pad);
        if a > b {
            return None;
        }
    }
    Some((a, b))
}
