//! Bézier clipping (Nishita, Sederberg and Kakimoto 1990; the paper's §2.2),
//! with the corrections of Campagna, Slusallek and Seidel (1997).
//!
//! The patch is mapped into the ray's frame ([`RayFrame`]): a root of the first
//! two homogeneous coordinates is an intersection. Each pass clips the
//! parameter box with the convex hull of an explicit distance surface, first
//! along u (distance to a line through the ray parallel to the v-edges), then
//! along v. Distances are homogeneous (`w·d`), so the rational denominator
//! never enters. When a pass keeps more than 80% of the box in both
//! directions, the box is split in two.
//!
//! Robustness, on the hard cases of `tests/clip_hard_cases.rs` (grazing rays,
//! roots on patch boundaries, collapsed edges, rational weights, double
//! roots):
//! - every hull test is widened by a rounding floor `η` computed from the
//!   magnitudes involved (no world-space epsilon), and clipped ranges are
//!   widened by a few ulps, so a root on a box or patch boundary is never lost;
//! - the clipping line comes from a non-degenerate edge when one collapses;
//! - a box is accepted only when Newton polish converges *inside* it (a
//!   verified simple root, accurate to ulps; for closest-hit queries also
//!   provably the box's only root), or when its control net lies within a
//!   geometric tolerance of the ray relative to the patch (poles, tangent
//!   rays, double roots, where Newton's Jacobian is singular; a regular root
//!   in such a piece is still polished to ulps): never an unverified midpoint
//!   at a depth cap;
//! - closest-hit queries visit boxes nearest first and prune by the ray-frame
//!   `t` bounds of the net, so only the roots that matter are refined.

use super::frame::RayFrame;
use super::PatchHit;
use crate::geometry::{max_num, min_num, Ray};
use crate::surface::{
    restrict_strided, split_strided, BernsteinBasis, RationalBezierPatch, MAX_ORDER,
};
use glam::{DVec2, DVec4};

/// Which root a query wants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Query {
    /// The root of smallest `t` in `(tmin, tmax)`.
    Closest,
    /// Any root in `(tmin, tmax)` (shadow rays).
    Any,
}

/// Counters of the clipping work, summed over calls.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ClipStats {
    /// Patch/ray clipping calls.
    pub calls: u64,
    /// Calls that found a root.
    pub hits: u64,
    /// Parameter boxes examined.
    pub boxes: u64,
    /// Clipping passes (u and v each count one).
    pub clips: u64,
    /// Box splits (a pass removed less than 20%).
    pub splits: u64,
    /// Roots accepted by Newton polish (verified simple roots).
    pub polished: u64,
    /// Roots accepted by the size of their control net (singular Jacobian).
    pub by_size: u64,
    /// Calls stopped by the work cap (never expected; reported for audits).
    pub capped: u64,
}

impl ClipStats {
    /// Add another set of counters to this one.
    pub fn add(&mut self, o: &ClipStats) {
        self.calls += o.calls;
        self.hits += o.hits;
        self.boxes += o.boxes;
        self.clips += o.clips;
        self.splits += o.splits;
        self.polished += o.polished;
        self.by_size += o.by_size;
        self.capped += o.capped;
    }
}

/// Reusable buffers for clipping; one per thread, so clipping never allocates
/// once warmed up.
#[derive(Default, Debug)]
pub struct ClipScratch {
    root: Vec<DVec4>,
    nets: Vec<DVec4>,
    stack: Vec<Item>,
    /// The net of the region a polish searched (uniqueness test).
    region: Vec<DVec4>,
}

/// A parameter box still to examine; its control net is the last `K` points
/// of the arena when it is on top of the stack.
#[derive(Clone, Copy, Debug)]
struct Item {
    u0: f64,
    u1: f64,
    v0: f64,
    v1: f64,
    /// Lower bound of `t` over the box (from its net), for nearest-first pruning.
    tlo: f64,
    /// Newton polish already failed on a box at least this size: wait for the
    /// box to halve before trying again.
    polish_after: f64,
}

/// Boxes examined per call before giving up: far beyond any case seen, it only
/// bounds the time of a pathological input.
const MAX_BOXES: u64 = 200_000;

/// Clipping tolerance relaxes nothing below this (parameter units).
const MIN_TOLERANCE: f64 = 1e-15;

/// Intersect `ray` with `patch` by Bézier clipping.
///
/// `tolerance` is the paper's Cv: a box whose parameter size
/// `|Δu| + |Δv|` is at most Cv is handed to Newton polish; see
/// `docs/tolerance.md` for how it maps to geometric error. Roots must satisfy
/// `ray.tmin < t < ray.tmax`. Returns the closest root or any root.
pub fn clip_patch(
    patch: &RationalBezierPatch,
    ray: &Ray,
    tolerance: f64,
    query: Query,
    scratch: &mut ClipScratch,
    stats: &mut ClipStats,
) -> Option<PatchHit> {
    clip_patch_region(
        patch,
        (0.0, 1.0, 0.0, 1.0),
        ray,
        tolerance,
        query,
        scratch,
        stats,
    )
}

/// [`clip_patch`] on the sub-patch over `region = (u0, u1, v0, v1)` of
/// `patch`, without building it: the net is restricted in the ray's frame.
/// The root's `(u, v)` are local to the region (`[0, 1]²` spans it); the
/// rounding floor and acceptance sizes are those of the whole patch.
pub fn clip_patch_region(
    patch: &RationalBezierPatch,
    region: (f64, f64, f64, f64),
    ray: &Ray,
    tolerance: f64,
    query: Query,
    scratch: &mut ClipScratch,
    stats: &mut ClipStats,
) -> Option<PatchHit> {
    stats.calls += 1;
    let frame = RayFrame::new(ray);
    let (n, m) = patch.degree();
    let k = (n + 1) * (m + 1);
    let cv = tolerance.max(MIN_TOLERANCE);

    // Map the net into the ray frame; measure the rounding floor and scale.
    scratch.root.clear();
    let olen = frame.o.length();
    let mut reach: f64 = 0.0;
    let (mut lo, mut hi) = (DVec4::splat(f64::INFINITY), DVec4::splat(f64::NEG_INFINITY));
    for h in patch.homogeneous_points() {
        let q = frame.project(*h);
        reach = max_num(reach, (h.truncate() / h.w).length() + olen);
        let e = euclid(q);
        lo = min4(lo, e);
        hi = max4(hi, e);
        scratch.root.push(q);
    }
    let (u0, u1, v0, v1) = region;
    restrict(&mut scratch.root, n, m, Dir::U, u0, u1);
    restrict(&mut scratch.root, n, m, Dir::V, v0, v1);
    // Projection rounds each homogeneous coordinate by about eps·w·(|x| + |o|).
    // Subdivision forms positive combinations, so the error of every sub-net
    // point stays below eps·w·reach for its own weight w: a Euclidean floor
    // `eta`, applied per point as `eta·w` to homogeneous values.
    let eta = 64.0 * f64::EPSILON * reach;
    let dlen = ray.d.length();
    let diag = ((hi - lo).truncate() * glam::DVec3::new(1.0, 1.0, dlen)).length();
    // Acceptance by size is for singular cases only (poles, tangents, double
    // roots), where Newton cannot certify the root: demand a net within 1e-12
    // of the patch of the ray, floored at rounding. Regular roots are
    // polished to ulps.
    let eps_geo = (1e-12 * diag).max(4.0 * eta);
    // Residual at which Newton polish stops: rounding of the Euclidean
    // ray-frame coordinates.
    let res_floor = 0.25 * eta;
    let eps_t = eta / dlen.max(f64::MIN_POSITIVE);

    scratch.nets.clear();
    scratch.nets.extend_from_slice(&scratch.root);
    scratch.stack.clear();
    scratch.stack.push(Item {
        u0: 0.0,
        u1: 1.0,
        v0: 0.0,
        v1: 1.0,
        tlo: f64::NEG_INFINITY,
        polish_after: f64::INFINITY,
    });

    let mut best: Option<PatchHit> = None;
    let mut tmax = ray.tmax;
    let mut boxes = 0u64;
    while let Some(mut it) = scratch.stack.pop() {
        let off = scratch.nets.len() - k;
        if query == Query::Closest && it.tlo + eps_t >= tmax {
            scratch.nets.truncate(off);
            continue;
        }
        boxes += 1;
        if boxes > MAX_BOXES {
            stats.capped += 1;
            break;
        }
        // Clip this box until it vanishes, is accepted, or must be split.
        let outcome = loop {
            let net = &scratch.nets[off..off + k];
            // Reject when the ray misses the hull or the t-range is outside.
            let b = NetBounds::of(net, eta);
            if !b.contains_origin() {
                break Outcome::Empty;
            }
            if b.tmax < ray.tmin - eps_t || b.tmin > tmax + eps_t {
                break Outcome::Empty;
            }
            it.tlo = b.tmin;
            let psize = (it.u1 - it.u0) + (it.v1 - it.v0);
            // Accept a verified simple root by Newton polish. A closest-hit
            // query also needs it to be the region's only root: Newton from
            // the centre of a box holding a close pair (a grazing entry and
            // exit) converges to either, and the nearer would be lost.
            if psize <= cv && psize <= it.polish_after {
                match polish(&scratch.root, n, m, &it, res_floor) {
                    Some(h)
                        if query == Query::Any
                            || single_root(&scratch.root, &mut scratch.region, n, m, &it) =>
                    {
                        break Outcome::Root(h, true, h.t)
                    }
                    _ => it.polish_after = 0.5 * psize,
                }
            }
            // Accept by size when the whole net lies within eps_geo of the
            // ray: every point of the piece is a root within tolerance (poles,
            // tangent rays, double roots). Only the distance from the ray
            // counts, not the length along it: at grazing incidence the
            // rounding floor keeps a stretch ~η/sin α long of boxes it cannot
            // reject, and demanding that boxes be tiny along the ray too made
            // closest-hit crawl through that stretch a box at a time.
            if b.ext1.hypot(b.ext2) <= eps_geo {
                let (u, v) = (0.5 * (it.u0 + it.u1), 0.5 * (it.v0 + it.v1));
                // The piece is only within eps_geo of the ray; at grazing
                // incidence that spans eps_geo/sin α along it. Newton from the
                // centre, free over the patch (and a little beyond), finds
                // the actual crossing to ulps.
                let reach = (-BEYOND, 1.0 + BEYOND, -BEYOND, 1.0 + BEYOND);
                match newton(&scratch.root, n, m, (u, v), reach, res_floor) {
                    // A root of this patch: report it. (If the piece itself
                    // held another, that one is within the tolerance.) The
                    // piece and everything between it and the root along the
                    // ray are one root within tolerance, so the piece's front
                    // bounds the search from then on: otherwise every box of
                    // that stretch is refined only to converge to the same
                    // root, box by box.
                    Some(h) if on_patch(h.u, h.v) => {
                        let h = clamp_hit(&scratch.root, n, m, h);
                        let claim = if b.tmin > ray.tmin {
                            h.t.min(b.tmin)
                        } else {
                            h.t
                        };
                        break Outcome::Root(h, true, claim);
                    }
                    // The crossing is just beyond this patch's edge: on a seam
                    // it belongs to the neighbour, which finds it exactly (at a
                    // free edge the ray misses by less than the tolerance).
                    Some(_) => break Outcome::Empty,
                    // Singular or wandering (poles, tangents): the centre.
                    None => {}
                }
                let h = eval_hit(&scratch.root, n, m, u, v);
                break Outcome::Root(h, false, h.t);
            }
            // One pass: clip u, then v.
            let net = &mut scratch.nets[off..off + k];
            let Some((a, bb)) = clip_interval(net, n, m, Dir::U, eta) else {
                break Outcome::Empty;
            };
            restrict(net, n, m, Dir::U, a, bb);
            let (w0, w1) = (it.u1 - it.u0, it.v1 - it.v0);
            let (nu0, nu1) = (it.u0 + a * w0, it.u0 + bb * w0);
            it.u0 = nu0;
            it.u1 = nu1;
            let Some((c, d)) = clip_interval(net, n, m, Dir::V, eta) else {
                break Outcome::Empty;
            };
            restrict(net, n, m, Dir::V, c, d);
            let (nv0, nv1) = (it.v0 + c * w1, it.v0 + d * w1);
            it.v0 = nv0;
            it.v1 = nv1;
            stats.clips += 2;
            // Split when the pass kept more than 80% in both directions.
            if bb - a > 0.8 && d - c > 0.8 {
                break Outcome::Split;
            }
        };
        match outcome {
            Outcome::Empty => scratch.nets.truncate(off),
            Outcome::Root(h, polished, claim) => {
                scratch.nets.truncate(off);
                if h.t > ray.tmin && h.t < tmax {
                    if polished {
                        stats.polished += 1;
                    } else {
                        stats.by_size += 1;
                    }
                    tmax = h.t.min(claim);
                    best = Some(h);
                    if query == Query::Any {
                        break;
                    }
                }
            }
            Outcome::Split => {
                stats.splits += 1;
                split_item(scratch, off, n, m, it, dlen);
            }
        }
    }
    if best.is_some() {
        stats.hits += 1;
    }
    stats.boxes += boxes;
    best
}

enum Outcome {
    Empty,
    /// A root, whether it was polished, and the `t` from which on the
    /// search is settled by it (its own `t`, or less: see the size branch).
    Root(PatchHit, bool, f64),
    Split,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Dir {
    U,
    V,
}

/// Euclidean ray-frame coordinates of a homogeneous ray-frame point.
#[inline]
fn euclid(q: DVec4) -> DVec4 {
    let inv = 1.0 / q.w;
    DVec4::new(q.x * inv, q.y * inv, q.z * inv, 0.0)
}

/// Bounds of a ray-frame net: signs of the homogeneous distances (hull test)
/// and the Euclidean extent.
struct NetBounds {
    neg1: bool,
    pos1: bool,
    neg2: bool,
    pos2: bool,
    tmin: f64,
    tmax: f64,
    ext1: f64,
    ext2: f64,
}

impl NetBounds {
    #[inline]
    fn of(net: &[DVec4], eta: f64) -> Self {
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
    fn contains_origin(&self) -> bool {
        self.neg1 && self.pos1 && self.neg2 && self.pos2
    }
}

/// Per-component minimum that ignores a NaN in `x`, like `f64::min` (the
/// accumulators here are never NaN) but a single `minsd` per lane.
#[inline(always)]
fn min4(acc: DVec4, x: DVec4) -> DVec4 {
    lanewise(acc, x, min_num)
}

/// Per-component maximum; see [`min4`].
#[inline(always)]
fn max4(acc: DVec4, x: DVec4) -> DVec4 {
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
fn clip_interval(net: &[DVec4], n: usize, m: usize, dir: Dir, eta: f64) -> Option<(f64, f64)> {
    let at = |i: usize, j: usize| net[j * (n + 1) + i];
    // Edges across the clipping direction give the line Ls (through the
    // origin, i.e. the ray); its normal measures progress along `dir`.
    let (e0, e1, along0, along1) = match dir {
        Dir::U => (
            p2(at(0, m)) - p2(at(0, 0)),
            p2(at(n, m)) - p2(at(n, 0)),
            p2(at(n, 0)) - p2(at(0, 0)),
            p2(at(n, m)) - p2(at(0, m)),
        ),
        Dir::V => (
            p2(at(n, 0)) - p2(at(0, 0)),
            p2(at(n, m)) - p2(at(0, m)),
            p2(at(0, m)) - p2(at(0, 0)),
            p2(at(n, m)) - p2(at(n, 0)),
        ),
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
}

/// Where the convex hull of the points `(i/k, lo_i)` and `(i/k, hi_i)` meets
/// the axis: the hull's crossing points all lie on segments between points of
/// opposite sign, so the extremes over such segments bound it exactly.
fn hull_zero_interval(lo: &[f64], hi: &[f64]) -> Option<(f64, f64)> {
    let k = lo.len() - 1;
    let x = |i: usize| i as f64 / k as f64;
    let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..=k {
        if lo[i] <= 0.0 && hi[i] >= 0.0 {
            a = min_num(a, x(i));
            b = max_num(b, x(i));
        }
    }
    let mut cross = |x0: f64, y0: f64, x1: f64, y1: f64| {
        if (y0 < 0.0 && y1 > 0.0) || (y0 > 0.0 && y1 < 0.0) {
            let xc = x0 + (x1 - x0) * (y0 / (y0 - y1));
            a = min_num(a, xc);
            b = max_num(b, xc);
        }
    };
    for i in 0..=k {
        for j in (i + 1)..=k {
            let (xi, xj) = (x(i), x(j));
            cross(xi, lo[i], xj, lo[j]);
            cross(xi, lo[i], xj, hi[j]);
            cross(xi, hi[i], xj, lo[j]);
            cross(xi, hi[i], xj, hi[j]);
        }
    }
    if a > b {
        return None;
    }
    // Widen by a few ulps of the unit interval against rounding in the
    // crossing formula, so boundary roots survive.
    let pad = 16.0 * f64::EPSILON;
    Some(((a - pad).max(0.0), (b + pad).min(1.0)))
}

/// Restrict the net in place to `[a, b]` (local) in direction `dir`.
fn restrict(net: &mut [DVec4], n: usize, m: usize, dir: Dir, a: f64, b: f64) {
    if a <= 0.0 && b >= 1.0 {
        return;
    }
    let (cnt, lines, stride, step) = match dir {
        Dir::U => (n, m, 1, n + 1),
        Dir::V => (m, n, n + 1, 1),
    };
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
fn split_item(s: &mut ClipScratch, off: usize, n: usize, m: usize, it: Item, dlen: f64) {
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

/// Evaluate the ray-frame net: homogeneous value and first derivatives.
#[inline]
pub(crate) fn eval_frame(
    root: &[DVec4],
    n: usize,
    m: usize,
    u: f64,
    v: f64,
) -> (DVec4, DVec4, DVec4) {
    let bu = BernsteinBasis::new(n, u);
    let bv = BernsteinBasis::new(m, v);
    let (mut h, mut hu, mut hv) = (DVec4::ZERO, DVec4::ZERO, DVec4::ZERO);
    for j in 0..=m {
        let row = &root[j * (n + 1)..(j + 1) * (n + 1)];
        let (mut r0, mut r1) = (DVec4::ZERO, DVec4::ZERO);
        for i in 0..=n {
            r0 += bu.b[i] * row[i];
            r1 += bu.d1[i] * row[i];
        }
        h += bv.b[j] * r0;
        hu += bv.b[j] * r1;
        hv += bv.d1[j] * r0;
    }
    (h, hu, hv)
}

fn eval_hit(root: &[DVec4], n: usize, m: usize, u: f64, v: f64) -> PatchHit {
    let bu = BernsteinBasis::values(n, u);
    let bv = BernsteinBasis::values(m, v);
    let mut h = DVec4::ZERO;
    for j in 0..=m {
        let mut r = DVec4::ZERO;
        for i in 0..=n {
            r += bu[i] * root[j * (n + 1) + i];
        }
        h += bv[j] * r;
    }
    PatchHit { t: h.z / h.w, u, v }
}

/// Newton may step this far (parameter units) beyond the patch: a root on a
/// seam is, after rounding, as likely just outside the patch as inside; the
/// converged point is clamped back onto it.
const EDGE_PAD: f64 = 1e-12;

/// How far beyond the patch (parameter units) the Newton run of a size-
/// accepted piece may go to tell a crossing just past the patch's edge
/// (the neighbour's) from one on the patch.
const BEYOND: f64 = 1e-6;

/// The parameter region a polish of box `it` may converge in: the box,
/// widened by 10% (and a little more) on each side, within the patch
/// widened by [`EDGE_PAD`].
fn polish_region(it: &Item) -> (f64, f64, f64, f64) {
    let (wu, wv) = (it.u1 - it.u0, it.v1 - it.v0);
    let pad_u = 0.1 * wu + 1e-12;
    let pad_v = 0.1 * wv + 1e-12;
    (
        (it.u0 - pad_u).max(-EDGE_PAD),
        (it.u1 + pad_u).min(1.0 + EDGE_PAD),
        (it.v0 - pad_v).max(-EDGE_PAD),
        (it.v1 + pad_v).min(1.0 + EDGE_PAD),
    )
}

/// Whether the ray has at most one root in the polish region of box `it`.
///
/// Roots are the zeros of the polynomial map `G = (X, Y)` (the first two
/// homogeneous ray-frame coordinates; `W > 0`). For two points of the
/// (convex) region, `G(q) − G(p) = Δu·A + Δv·B` with `A` in the convex hull
/// of the control vectors of `∂G/∂u` and `B` in that of `∂G/∂v`; when every
/// pair of those control vectors has a determinant of the same strict sign,
/// `det(A, B) ≠ 0` and `G(q) = G(p)` forces `q = p`: `G` is injective, so it
/// has at most one zero there.
fn single_root(root: &[DVec4], region: &mut Vec<DVec4>, n: usize, m: usize, it: &Item) -> bool {
    let (u0, u1, v0, v1) = polish_region(it);
    let (u0, u1, v0, v1) = (u0.max(0.0), u1.min(1.0), v0.max(0.0), v1.min(1.0));
    region.clear();
    region.extend_from_slice(root);
    restrict(region, n, m, Dir::U, u0, u1);
    restrict(region, n, m, Dir::V, v0, v1);
    let at = |i: usize, j: usize| {
        let q = region[j * (n + 1) + i];
        DVec2::new(q.x, q.y)
    };
    let mut sign = 0.0;
    for j in 0..=m {
        for i in 0..n {
            let a = at(i + 1, j) - at(i, j);
            for jj in 0..m {
                for ii in 0..=n {
                    let b = at(ii, jj + 1) - at(ii, jj);
                    let det = a.perp_dot(b);
                    // Rounding of the determinant itself.
                    if !(det.abs() > 4.0 * f64::EPSILON * a.length() * b.length()) {
                        return false;
                    }
                    if sign == 0.0 {
                        sign = det.signum();
                    } else if det.signum() != sign {
                        return false;
                    }
                }
            }
        }
    }
    true
}

/// Newton's method on the projected 2D system (Eq. 6–9) from the box centre,
/// used to polish a clipped box. Succeeds only when it converges inside the
/// box (slightly widened), so the box's own root is the one found; it iterates
/// until the residual reaches the rounding floor `res_floor` or the step is a
/// few ulps, so the point is exact whatever the parametrisation's speed.
fn polish(root: &[DVec4], n: usize, m: usize, it: &Item, res_floor: f64) -> Option<PatchHit> {
    let centre = (0.5 * (it.u0 + it.u1), 0.5 * (it.v0 + it.v1));
    newton(root, n, m, centre, polish_region(it), res_floor).map(|h| clamp_hit(root, n, m, h))
}

/// Whether `(u, v)` is on the patch, up to [`EDGE_PAD`].
#[inline]
fn on_patch(u: f64, v: f64) -> bool {
    let r = -EDGE_PAD..=1.0 + EDGE_PAD;
    r.contains(&u) && r.contains(&v)
}

/// A root found up to [`EDGE_PAD`] outside the patch, moved onto it.
fn clamp_hit(root: &[DVec4], n: usize, m: usize, h: PatchHit) -> PatchHit {
    if (0.0..=1.0).contains(&h.u) && (0.0..=1.0).contains(&h.v) {
        h
    } else {
        eval_hit(root, n, m, h.u.clamp(0.0, 1.0), h.v.clamp(0.0, 1.0))
    }
}

/// Newton's method from `start`, failing when an iterate leaves `region`
/// (`(u0, u1, v0, v1)`, which may reach beyond the patch), the Jacobian is
/// ill-conditioned, or it does not converge in 12 steps. The point is not
/// clamped: see [`clamp_hit`].
fn newton(
    root: &[DVec4],
    n: usize,
    m: usize,
    start: (f64, f64),
    region: (f64, f64, f64, f64),
    res_floor: f64,
) -> Option<PatchHit> {
    let (lo_u, hi_u, lo_v, hi_v) = region;
    let (mut u, mut v) = start;
    for _ in 0..12 {
        let (h, hu, hv) = eval_frame(root, n, m, u, v);
        // Off the patch the weight may vanish (wild weights): no root there.
        if !(h.w > 0.0) {
            return None;
        }
        let inv = 1.0 / h.w;
        let f = DVec2::new(h.x, h.y) * inv;
        if f.length() <= res_floor {
            return Some(PatchHit { t: h.z * inv, u, v });
        }
        let fu = (DVec2::new(hu.x, hu.y) - f * hu.w) * inv;
        let fv = (DVec2::new(hv.x, hv.y) - f * hv.w) * inv;
        let det = fu.x * fv.y - fu.y * fv.x;
        // Ill-conditioned relative to the tangents' own lengths: hand over.
        if !(det.abs() > 1e-10 * fu.length() * fv.length()) {
            return None;
        }
        let du = -(fv.y * f.x - fv.x * f.y) / det;
        let dv = -(-fu.y * f.x + fu.x * f.y) / det;
        u += du;
        v += dv;
        if !(u >= lo_u && u <= hi_u && v >= lo_v && v <= hi_v) {
            return None;
        }
        if du.abs() + dv.abs() <= 4.0 * f64::EPSILON {
            return Some(eval_hit(root, n, m, u, v));
        }
    }
    None
}
