//! The clipping step (§2.2): bounds of a ray-frame net, the clipping
//! interval from the convex hull of an explicit distance surface, restriction
//! of a net to an interval, and the split of a box that clipping cannot
//! shrink.

use super::{ClipScratch, Item};
use crate::geometry::{max_num, min_num};
use crate::surface::{restrict_fixed, restrict_strided, split_strided, MAX_ORDER};
use glam::{DVec2, DVec4};

#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Dir {
    U,
    V,
}

/// Euclidean ray-frame coordinates of a homogeneous ray-frame point.
#[inline]
pub(super) fn euclid(q: DVec4) -> DVec4 {
    let inv = 1.0 / q.w;
    DVec4::new(q.x * inv, q.y * inv, q.z * inv, 0.0)
}

/// Bounds of a ray-frame net: signs of the homogeneous distances (hull test)
/// and the Euclidean extent.
pub(super) struct NetBounds {
    pub(super) neg1: bool,
    pub(super) pos1: bool,
    pub(super) neg2: bool,
    pub(super) pos2: bool,
    pub(super) tmin: f64,
    pub(super) tmax: f64,
    pub(super) ext1: f64,
    pub(super) ext2: f64,
}

impl NetBounds {
    #[inline]
    pub(super) fn of(net: &[DVec4], eta: f64) -> Self {
        let (mut neg1, mut pos1, mut neg2, mut pos2) = (false, false, false, false);
        let (mut tmin, mut tmax) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut lo1, mut hi1, mut lo2, mut hi2) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for q in net {
            let inv = 1.0 / q.w;
            let (x, y, t) = (q.x * inv, q.y * inv, q.z * inv);
            neg1 |= x <= eta;
            pos1 |= x >= -eta;
            neg2 |= y <= eta;
            pos2 |= y >= -eta;
            tmin = min_num(tmin, t);
            tmax = max_num(tmax, t);
            lo1 = min_num(lo1, x);
            hi1 = max_num(hi1, x);
            lo2 = min_num(lo2, y);
            hi2 = max_num(hi2, y);
        }
        NetBounds {
            neg1,
            pos1,
            neg2,
            pos2,
            tmin,
            tmax,
            ext1: hi1 - lo1,
            ext2: hi2 - lo2,
        }
    }

    #[inline]
    pub(super) fn contains_origin(&self) -> bool {
        self.neg1 && self.pos1 && self.neg2 && self.pos2
    }
}

/// Per-component minimum that ignores a NaN in `x`, like `f64::min` (the
/// accumulators here are never NaN) but a single `minsd` per lane.
#[inline(always)]
pub(super) fn min4(acc: DVec4, x: DVec4) -> DVec4 {
    lanewise(acc, x, min_num)
}

/// Per-component maximum; see [`min4`].
#[inline(always)]
pub(super) fn max4(acc: DVec4, x: DVec4) -> DVec4 {
    lanewise(acc, x, max_num)
}

#[inline(always)]
fn lanewise(a: DVec4, b: DVec4, f: fn(f64, f64) -> f64) -> DVec4 {
    DVec4::new(f(a.x, b.x), f(a.y, b.y), f(a.z, b.z), f(a.w, b.w))
}

#[inline]
fn p2(q: DVec4) -> DVec2 {
    DVec2::new(q.x / q.w, q.y / q.w)
}

/// The clipping interval `[a, b] ⊆ [0, 1]` (local to the box) in direction
/// `dir`, or `None` when the hull of the explicit distance surface misses zero.
pub(super) fn clip_interval(
    net: &[DVec4],
    n: usize,
    m: usize,
    dir: Dir,
    eta: f64,
) -> Option<(f64, f64)> {
    // Bicubic and biquadratic nets run this with constant degrees (see
    // `with_constant_degrees`).
    with_constant_degrees!(n, m, {
        let at = |i: usize, j: usize| net[j * (n + 1) + i];
        // Edges across the clipping direction give the line Ls (through the
        // origin, i.e. the ray); its normal measures progress along `dir`.
        let (c00, cn0, c0m, cnm) = (p2(at(0, 0)), p2(at(n, 0)), p2(at(0, m)), p2(at(n, m)));
        let (e0, e1, along0, along1) = match dir {
            Dir::U => (c0m - c00, cnm - cn0, cn0 - c00, cnm - c0m),
            Dir::V => (cn0 - c00, cnm - c0m, c0m - c00, cnm - cn0),
        };
        let mut l = e0 + e1;
        let span = e0.length() + e1.length();
        if l.length() <= 1e-3 * span {
            // Opposite edges point opposite ways (a twisted box): take the longer.
            l = if e0.length() >= e1.length() { e0 } else { e1 };
        }
        let normal = if l.length() > 0.0
            && l.is_finite()
            && l.length() > 1e-12 * (along0.length() + along1.length())
        {
            l.perp().normalize()
        } else {
            // Both cross edges collapsed (a pole): the clipping line's normal is
            // the direction along the box instead.
            let a = along0 + along1;
            if a.length() > 0.0 && a.is_finite() {
                a.normalize()
            } else {
                return Some((0.0, 1.0));
            }
        };
        let (cnt, other) = match dir {
            Dir::U => (n, m),
            Dir::V => (m, n),
        };
        // Per column of the clipping direction: min and max homogeneous distance,
        // each widened by its own rounding floor.
        let mut lo = [0.0f64; MAX_ORDER];
        let mut hi = [0.0f64; MAX_ORDER];
        for c in 0..=cnt {
            let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
            for r in 0..=other {
                let q = match dir {
                    Dir::U => at(c, r),
                    Dir::V => at(r, c),
                };
                let d = normal.x * q.x + normal.y * q.y;
                let slack = 2.0 * eta * q.w;
                a = min_num(a, d - slack);
                b = max_num(b, d + slack);
            }
            lo[c] = a;
            hi[c] = b;
        }
        hull_zero_interval(&lo[..=cnt], &hi[..=cnt])
    })
}

/// Where the convex hull of the points `(i/k, lo_i)` and `(i/k, hi_i)` meets
/// the axis: the hull's crossing points all lie on segments between points of
/// opposite sign, so the extremes over such segments bound it exactly.
#[inline(always)]
fn hull_zero_interval(lo: &[f64], hi: &[f64]) -> Option<(f64, f64)> {
    // The hull is bounded below by the lower hull of the `lo` points (a
    // convex function L) and above by the upper hull of the `hi` points (a
    // concave U): it meets the axis where L ≤ 0 ≤ U, the intersection of
    // {L ≤ 0} and {U ≥ 0}, each an interval whose ends are crossings of
    // chords between points of opposite sign.
    let (al, bl) = sublevel(lo, 1.0)?;
    let (au, bu) = sublevel(hi, -1.0)?;
    let (a, b) = (al.max(au), bl.min(bu));
    if a > b {
        return None;
    }
    // Widen by a few ulps of the unit interval against rounding in the
    // crossing formula, so boundary roots survive.
    let pad = 16.0 * f64::EPSILON;
    Some(((a - pad).max(0.0), (b + pad).min(1.0)))
}

/// Where the lower convex hull of the points `(i/k, s·y_i)` is at or below
/// zero (`s = 1`; `s = −1`: where the upper hull of `y` is at or above zero),
/// or `None` when nowhere.
///
/// The hull is a convex function `L` with `L(0) = y_0`, `L(1) = y_k`: at or
/// below zero from 0 when `y_0 ≤ 0`; otherwise from the first crossing of a
/// chord from a positive point to a later point at or below zero (chords lie
/// on or above `L`, and `L`'s own crossing is one of theirs). Likewise at the
/// right end.
#[inline(always)]
fn sublevel(y: &[f64], s: f64) -> Option<(f64, f64)> {
    let k = y.len() - 1;
    let x = |i: usize| i as f64 / k as f64;
    let (first, last) = (s * y[0], s * y[k]);
    let crossing = |i: usize, j: usize, yi: f64, yj: f64| {
        let (x0, x1) = (x(i), x(j));
        x0 + (x1 - x0) * (yi / (yi - yj))
    };
    let a = if first <= 0.0 {
        0.0
    } else {
        let mut a = f64::INFINITY;
        for i in 0..k {
            let yi = s * y[i];
            if yi > 0.0 {
                for j in (i + 1)..=k {
                    let yj = s * y[j];
                    if yj <= 0.0 {
                        a = min_num(a, crossing(i, j, yi, yj));
                    }
                }
            }
        }
        a
    };
    if a > 1.0 {
        return None;
    }
    let b = if last <= 0.0 {
        1.0
    } else {
        let mut b = f64::NEG_INFINITY;
        for i in 0..k {
            let yi = s * y[i];
            if yi <= 0.0 {
                for j in (i + 1)..=k {
                    let yj = s * y[j];
                    if yj > 0.0 {
                        b = max_num(b, crossing(i, j, yi, yj));
                    }
                }
            }
        }
        b
    };
    Some((a, b))
}

/// Restrict the net in place to `[a, b]` (local) in direction `dir`.
pub(super) fn restrict(net: &mut [DVec4], n: usize, m: usize, dir: Dir, a: f64, b: f64) {
    if a <= 0.0 && b >= 1.0 {
        return;
    }
    let (cnt, lines, stride, step) = match dir {
        Dir::U => (n, m, 1, n + 1),
        Dir::V => (m, n, n + 1, 1),
    };
    // Bicubic and biquadratic nets call their restriction directly,
    // inlined, rather than through the per-line choice of degree.
    if n == 3 && m == 3 {
        for l in 0..4 {
            restrict_fixed::<4>(net, l * step, stride, a, b);
        }
        return;
    }
    if n == 2 && m == 2 {
        for l in 0..3 {
            restrict_fixed::<3>(net, l * step, stride, a, b);
        }
        return;
    }
    for l in 0..=lines {
        restrict_strided(net, l * step, stride, cnt, a, b);
    }
}

/// Split the box on top of the arena in half along its longer direction and
/// push both halves, the nearer one on top.
///
/// Length is that of the longest control polygon in each direction, in the
/// ray frame with `t` scaled to length (`dlen = |d|`). Corner distances in
/// the projected plane would miss a piece lying along the ray and symmetric
/// about its contact (a grazing pair of roots): its corners project onto
/// each other, that direction would never be split, and the two roots never
/// separated.
pub(super) fn split_item(s: &mut ClipScratch, off: usize, n: usize, m: usize, it: Item, dlen: f64) {
    let k = (n + 1) * (m + 1);
    let net = &s.nets[off..off + k];
    let at = |i: usize, j: usize| {
        let e = euclid(net[j * (n + 1) + i]);
        glam::DVec3::new(e.x, e.y, e.z * dlen)
    };
    let polygon = |pts: &mut dyn Iterator<Item = glam::DVec3>| {
        let first = pts.next().unwrap_or_default();
        pts.fold((0.0, first), |(l, p), q| (l + (q - p).length(), q))
            .0
    };
    let ext_u = (0..=m)
        .map(|j| polygon(&mut (0..=n).map(|i| at(i, j))))
        .fold(0.0, f64::max);
    let ext_v = (0..=n)
        .map(|i| polygon(&mut (0..=m).map(|j| at(i, j))))
        .fold(0.0, f64::max);
    let dir = if ext_u >= ext_v { Dir::U } else { Dir::V };
    s.nets.extend_from_within(off..off + k);
    let (left, right) = s.nets[off..].split_at_mut(k);
    let mut tmp = [DVec4::ZERO; MAX_ORDER];
    match dir {
        Dir::U => {
            for j in 0..=m {
                split_strided(left, j * (n + 1), 1, n, 0.5, &mut tmp);
                right[j * (n + 1)..(j + 1) * (n + 1)].copy_from_slice(&tmp[..=n]);
            }
        }
        Dir::V => {
            for i in 0..=n {
                split_strided(left, i, n + 1, m, 0.5, &mut tmp);
                for j in 0..=m {
                    right[j * (n + 1) + i] = tmp[j];
                }
            }
        }
    }
    let tmin_of = |net: &[DVec4]| net.iter().map(|q| q.z / q.w).fold(f64::INFINITY, f64::min);
    let (tl, tr) = (tmin_of(left), tmin_of(right));
    let (mut a, mut b) = (it, it);
    match dir {
        Dir::U => {
            let mid = 0.5 * (it.u0 + it.u1);
            a.u1 = mid;
            b.u0 = mid;
        }
        Dir::V => {
            let mid = 0.5 * (it.v0 + it.v1);
            a.v1 = mid;
            b.v0 = mid;
        }
    }
    a.tlo = tl;
    b.tlo = tr;
    if tl < tr {
        // The nearer (left) must be on top, i.e. its net last in the arena.
        let (l, r) = s.nets[off..].split_at_mut(k);
        l.swap_with_slice(r);
        s.stack.push(b);
        s.stack.push(a);
    } else {
        s.stack.push(a);
        s.stack.push(b);
    }
}
