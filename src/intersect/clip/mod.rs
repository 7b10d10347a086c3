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
//! Robustness, on the hard cases of `tests/hard/` (`hard_*.rs`) (grazing rays,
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

/// Evaluates `$body` with the degrees `$n` and `$m` rebound as constants
/// for bicubic nets (nearly every patch of a scene) and biquadratic ones
/// (tori, spheres), so that the body, copied into each arm, unrolls its
/// loops and loses its index divisions there; other degrees run the same
/// body with their runtime values. The same operations in the same order
/// in every arm, so the same results bit for bit.
macro_rules! with_constant_degrees {
    ($n:ident, $m:ident, $body:block) => {
        match ($n, $m) {
            (3, 3) => {
                let ($n, $m) = (3usize, 3usize);
                $body
            }
            (2, 2) => {
                let ($n, $m) = (2usize, 2usize);
                $body
            }
            _ => $body,
        }
    };
}

mod hull;
mod root;

use super::frame::RayFrame;
use super::PatchHit;
use crate::geometry::{max_num, Ray};
use crate::surface::RationalBezierPatch;
use crate::trim::TrimTest;
use glam::DVec4;
use hull::{clip_interval, max4, min4, restrict, split_item, Dir, NetBounds};
use root::{
    clamp_hit, eval_hit, injective, on_patch, polish, polish_newton, single_root, BEYOND, EDGE_PAD,
};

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
    /// Roots rejected because the trim cuts their point away.
    pub trimmed: u64,
    /// Boxes dropped because they hold one root at most, and that the known
    /// root outside the ray's range ([`clip_patch_leaving`]: the one a ray
    /// leaves from, or a Newton hit the segment ends short of).
    pub left_behind: u64,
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
        self.trimmed += o.trimmed;
        self.left_behind += o.left_behind;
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
    clip_patch_trimmed(patch, region, None, ray, tolerance, query, scratch, stats)
}

/// [`clip_patch_region`] on a trimmed patch: a root whose parameters fall
/// outside the trimmed region (`trim`, the patch's view of it, over the
/// whole patch's `[0, 1]²`) is no hit, and the search goes on for the next
/// one. A rejected root's box is dropped only when it provably holds no
/// other root (the one-root test); otherwise it is clipped further.
#[allow(clippy::too_many_arguments)]
pub fn clip_patch_trimmed(
    patch: &RationalBezierPatch,
    region: (f64, f64, f64, f64),
    trim: Option<TrimTest>,
    ray: &Ray,
    tolerance: f64,
    query: Query,
    scratch: &mut ClipScratch,
    stats: &mut ClipStats,
) -> Option<PatchHit> {
    let s = Search {
        trim,
        tolerance,
        query,
        leaving: None,
    };
    clip(patch, region, ray, s, scratch, stats)
}

/// [`clip_patch_trimmed`] for a ray with a known root near `leaving =
/// (u, v)` (patch parameters) outside its range: the root it leaves the
/// patch from (a secondary or shadow ray from a hit on this patch,
/// `ray.tmin` past that root), or the one it arrives at (a Newton hit being
/// verified, `ray.tmax` short of it); on the sub-patch over `region` (the
/// whole patch, or a piece of its obstruction grid). Beyond the paper (its
/// §5 at the scale of a clipped box): that root is found once by Newton from
/// `leaving`; a box that holds it and provably no other root
/// (the single-root test on the box's own net) is dropped at once,
/// instead of being clipped down until its `t` range leaves the ray's.
/// Same roots as [`clip_patch_trimmed`] on the same ray and region; the
/// root's `(u, v)` are local to the region.
#[allow(clippy::too_many_arguments)]
pub fn clip_patch_leaving(
    patch: &RationalBezierPatch,
    region: (f64, f64, f64, f64),
    trim: Option<TrimTest>,
    leaving: (f64, f64),
    ray: &Ray,
    tolerance: f64,
    query: Query,
    scratch: &mut ClipScratch,
    stats: &mut ClipStats,
) -> Option<PatchHit> {
    let (u0, u1, v0, v1) = region;
    let s = Search {
        trim,
        tolerance,
        query,
        leaving: Some(((leaving.0 - u0) / (u1 - u0), (leaving.1 - v0) / (v1 - v0))),
    };
    clip(patch, region, ray, s, scratch, stats)
}

/// What one clipping search is for: its trim, tolerance and query, and the
/// root the ray leaves from, if it leaves the patch (in the region's own
/// parameters).
#[derive(Clone, Copy)]
struct Search<'a> {
    trim: Option<TrimTest<'a>>,
    tolerance: f64,
    query: Query,
    leaving: Option<(f64, f64)>,
}

/// The clipping search of [`clip_patch_trimmed`] and [`clip_patch_leaving`].
fn clip(
    patch: &RationalBezierPatch,
    region: (f64, f64, f64, f64),
    ray: &Ray,
    s: Search<'_>,
    scratch: &mut ClipScratch,
    stats: &mut ClipStats,
) -> Option<PatchHit> {
    let Search {
        trim,
        tolerance,
        query,
        leaving,
    } = s;
    stats.calls += 1;
    // The trim as the region's own [0, 1]² sees it.
    let trim = trim.map(|t| t.restricted(region));
    let trimmed_out = |h: &PatchHit| trim.is_some_and(|t| !t.contains(h.u, h.v));
    let frame = RayFrame::new(ray);
    let (n, m) = patch.degree();
    let k = (n + 1) * (m + 1);
    let cv = tolerance.max(MIN_TOLERANCE);

    // Map the net into the ray frame; measure the rounding floor and scale.
    scratch.root.clear();
    let olen = frame.o.length();
    // The largest squared Euclidean norm of a control point (one root at
    // the end, not one per point).
    let mut norm2: f64 = 0.0;
    let (mut lo, mut hi) = (DVec4::splat(f64::INFINITY), DVec4::splat(f64::NEG_INFINITY));
    for h in patch.homogeneous_points() {
        let q = frame.project(*h);
        let inv = 1.0 / h.w;
        norm2 = max_num(norm2, h.truncate().length_squared() * (inv * inv));
        let e = DVec4::new(q.x * inv, q.y * inv, q.z * inv, 0.0);
        lo = min4(lo, e);
        hi = max4(hi, e);
        scratch.root.push(q);
    }
    let reach = norm2.sqrt() + olen;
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
    // The root the ray leaves from (or a known root past `tmax`), to ulps on
    // this ray: kept only when it lies outside (tmin, tmax) (it is no hit).
    let patch_pad = (-EDGE_PAD, 1.0 + EDGE_PAD, -EDGE_PAD, 1.0 + EDGE_PAD);
    let left = leaving
        .and_then(|start| polish_newton(&scratch.root, n, m, start, patch_pad, res_floor))
        .filter(|h| h.t <= ray.tmin || h.t >= ray.tmax)
        .map(|h| (h.u, h.v));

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
    // Where the search is settled from (closest-hit): `tmax`, or less once a
    // piece proved the stretch from its front to `tmax` one root within
    // tolerance (see the size branch).
    let mut settled = tmax;
    let mut boxes = 0u64;
    while let Some(mut it) = scratch.stack.pop() {
        let off = scratch.nets.len() - k;
        if query == Query::Closest && it.tlo + eps_t >= settled {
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
            if b.tmax < ray.tmin - eps_t || b.tmin > settled + eps_t {
                break Outcome::Empty;
            }
            it.tlo = b.tmin;
            // The box holds the known root outside the ray's range (strictly
            // inside, by more than its rounding) and at most one root:
            // nothing in range.
            if let Some((lu, lv)) = left {
                let pad = 8.0 * f64::EPSILON;
                let inside =
                    lu - it.u0 > pad && it.u1 - lu > pad && lv - it.v0 > pad && it.v1 - lv > pad;
                if inside && injective(&scratch.nets[off..off + k], n, m) {
                    stats.left_behind += 1;
                    break Outcome::Empty;
                }
            }
            let psize = (it.u1 - it.u0) + (it.v1 - it.v0);
            // Accept a verified simple root by Newton polish. A closest-hit
            // query also needs it to be the region's only root: Newton from
            // the centre of a box holding a close pair (a grazing entry and
            // exit) converges to either, and the nearer would be lost.
            if psize <= cv && psize <= it.polish_after {
                // The box's only root: a root inside the box whose own net
                // is injective (no restriction needed), else the single-root
                // test on the region the polish searched.
                let only_root = |h: &PatchHit, s: &mut ClipScratch| {
                    let inside = (it.u0..=it.u1).contains(&h.u) && (it.v0..=it.v1).contains(&h.v);
                    (inside && injective(&s.nets[off..off + k], n, m))
                        || single_root(&s.root, &mut s.region, n, m, &it)
                };
                match polish(&scratch.root, n, m, &it, res_floor) {
                    // Trimmed away: no hit. The box is done if that root is
                    // its only one; otherwise clipping goes on.
                    Some(h) if trimmed_out(&h) => {
                        if only_root(&h, scratch) {
                            stats.trimmed += 1;
                            break Outcome::Empty;
                        }
                        it.polish_after = 0.5 * psize;
                    }
                    // Any root will do for a shadow ray, but only one in
                    // its range: a root before `tmin` (the one a ray leaves
                    // from) must not take others of the box with it.
                    Some(h)
                        if (query == Query::Any && h.t > ray.tmin && h.t < tmax)
                            || only_root(&h, scratch) =>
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
            if within(b.ext1, b.ext2, eps_geo) {
                let (u, v) = (0.5 * (it.u0 + it.u1), 0.5 * (it.v0 + it.v1));
                // The piece is only within eps_geo of the ray; at grazing
                // incidence that spans eps_geo/sin α along it. Newton from the
                // centre, free over the patch (and a little beyond), finds
                // the actual crossing to ulps.
                let reach = (-BEYOND, 1.0 + BEYOND, -BEYOND, 1.0 + BEYOND);
                match polish_newton(&scratch.root, n, m, (u, v), reach, res_floor) {
                    // A root of this patch: report it. (If the piece itself
                    // held another, that one is within the tolerance.) The
                    // piece and everything between it and the root along the
                    // ray are one root within tolerance, so the piece's front
                    // bounds the search from then on: otherwise every box of
                    // that stretch is refined only to converge to the same
                    // root, box by box.
                    Some(h) if on_patch(h.u, h.v) => {
                        let h = clamp_hit(&scratch.root, n, m, h);
                        // The piece lies within eps_geo of the ray: its
                        // root and the piece are one point within
                        // tolerance, trimmed away or not as the root is.
                        if trimmed_out(&h) {
                            stats.trimmed += 1;
                            break Outcome::Empty;
                        }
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
                if trimmed_out(&h) {
                    stats.trimmed += 1;
                    break Outcome::Empty;
                }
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
                    settled = settled.min(tmax);
                    best = Some(h);
                    if query == Query::Any {
                        break;
                    }
                } else if query == Query::Closest && h.t >= tmax && claim < tmax {
                    // A piece within tolerance of the ray whose crossing
                    // lies at or beyond the best root so far (often another
                    // patch's, a tangent ray at a pole): from the piece's
                    // front to that crossing the ray runs along the surface,
                    // one root within tolerance with the best, so nothing in
                    // that stretch can improve on it. Otherwise every box of
                    // the stretch is refined only to find its crossing beyond
                    // `tmax`, box by box (the pathology of #15: 10^5 boxes).
                    settled = settled.min(claim);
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

/// Whether `hypot(x, y) <= eps` (non-negative `x`, `y`): the cheap test on
/// the larger first, which nearly every box fails.
#[inline]
fn within(x: f64, y: f64, eps: f64) -> bool {
    x.max(y) <= eps && x.hypot(y) <= eps
}

enum Outcome {
    Empty,
    /// A root, whether it was polished, and the `t` from which on the
    /// search is settled by it (its own `t`, or less: see the size branch).
    Root(PatchHit, bool, f64),
    Split,
}
