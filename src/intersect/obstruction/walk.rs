//! The grid walk (§3.2): a ray segment steps through the voxels nearest
//! first, and each piece whose slab box it enters is clipped, unless the
//! segment provably crosses it only at a known root (the rigorous Eq. 13),
//! the piece's boundary proves the ray's line misses it (its winding, beyond
//! the paper) or Newton proves the piece's only root. Used to verify a Newton
//! hit (§3, §4) and for a secondary ray leaving its own patch (§5).

use super::constants::NEWTON_ON_PIECE_ITERATIONS;
use super::mailbox::Mailbox;
use super::tree::PLANAR_CONE;
use super::winding::FramedNet;
use super::ObstructionGrid;
use crate::geometry::{BoxRay, Ray};
use crate::intersect::{
    clip_patch_leaving, clip_patch_trimmed, newton, ClipScratch, ClipStats, NewtonOptions,
    NewtonOutcome, NewtonVariant, PatchHit, Query, RayFrame,
};
use crate::surface::RationalBezierPatch;
use crate::trim::TrimTest;
use glam::DVec3;

/// A segment of a ray to search on one patch's grid.
#[derive(Clone, Copy, Debug)]
pub struct Segment<'a> {
    /// The patch the grid was built for.
    pub patch: &'a RationalBezierPatch,
    /// The ray.
    pub ray: &'a Ray,
    /// The same ray prepared for box tests (once per ray, not per patch).
    pub br: &'a BoxRay,
    /// Where the segment starts along the ray.
    pub t0: f64,
    /// Where it ends.
    pub t1: f64,
    /// The parameter point of a root the segment starts or ends on (the
    /// origin of a secondary ray, a Newton hit): the pieces around it that
    /// the ray provably crosses only there are skipped.
    pub own: Option<(f64, f64)>,
    /// Whether the segment ends at `own` (a Newton hit being verified, the
    /// ray arriving at it) rather than starting there (a secondary ray
    /// leaving it): which side of the surface the segment runs on.
    pub own_ends: bool,
    /// The clipping tolerance Cv.
    pub tolerance: f64,
    /// The patch's trim, if its surface is trimmed: roots it cuts away are
    /// no hits, and the walk goes on past them.
    pub trim: Option<TrimTest<'a>>,
    /// The closest root on the segment, or any (shadow rays: the walk stops
    /// at the first root it proves).
    pub query: Query,
}

/// The working state a walk writes to: clipping buffers and counters (one
/// per thread).
#[derive(Debug)]
pub struct WalkScratch<'a> {
    /// Clipping buffers.
    pub clip: &'a mut ClipScratch,
    /// Clipping counters.
    pub clip_stats: &'a mut ClipStats,
    /// Walk counters.
    pub counters: &'a mut GridCounters,
}

impl ObstructionGrid {
    /// The closest root of the patch on the segment `(seg.t0, seg.t1)` of
    /// `seg.ray`, found by walking the grid and clipping only pieces whose
    /// slab boxes the segment enters; the pieces around `seg.own` that the
    /// ray provably meets only there are skipped (the largest node of the
    /// subdivision tree around it whose crossing cone admits the ray, as in
    /// [`ObstructionGrid::single_crossing_range`], or that bends away from the
    /// side of the surface the segment runs on). Returns the root in patch
    /// parameters; with [`Query::Any`] the first root proven on the segment,
    /// not necessarily the closest.
    pub fn closest_on_segment(&self, seg: &Segment, work: &mut WalkScratch) -> Option<PatchHit> {
        self.closest_on_segment_in(seg, None, work)
    }

    /// [`ObstructionGrid::closest_on_segment`] for a caller that has the
    /// interval `known` of `(seg.t0, t)` the ray spends in the grid's
    /// [`bounds`](ObstructionGrid::bounds), for some `t ≥ seg.t1` (the
    /// hybrid tests the box before it looks for a seed).
    pub(crate) fn closest_on_segment_in(
        &self,
        seg: &Segment,
        known: Option<(f64, f64)>,
        work: &mut WalkScratch,
    ) -> Option<PatchHit> {
        let (ray, t0, t1, own) = (seg.ray, seg.t0, seg.t1, seg.own);
        let counters = &mut work.counters;
        // What the known root rules out (the rigorous Eq. 13, or the region
        // around it bending away from the ray's side).
        let skip = own.and_then(|(u, v)| self.skip_range(seg.patch, u, v, ray.d, seg.own_ends));
        if own.is_some() {
            match skip {
                Some((_, _, by_bending)) => {
                    counters.own_skipped += 1;
                    counters.own_convex += by_bending as u64;
                }
                None => counters.own_clipped += 1,
            }
        }
        let (skip_lo, skip_hi) = skip.map_or((0, 0), |(lo, hi, _)| (lo, hi));
        if skip_lo == 0 && skip_hi == self.subs.len() {
            // The ray meets the whole patch only at the known root.
            return None;
        }
        // The box's interval, cut to the segment: the ends `interval` would
        // give for `(t0, t1)`, bit for bit (its end is padded after the cut).
        let (ta, tb) = match known {
            Some((a, z)) => {
                let (a, z) = (a.max(t0), z.min(t1 + 4.0 * f64::EPSILON * t1.abs()));
                if !(a <= z) {
                    return None;
                }
                (a, z)
            }
            None => seg.br.interval(&self.bounds, t0, t1)?,
        };
        let o_rel = ray.o - self.bounds.min;
        let (ta, tb) = self.root_slab.ray_interval(o_rel, ray.d, ta, tb)?;
        // The coarse slabs the segment enters, leaving out those whose pieces
        // are all skipped, cut it to where a root can be (beyond the paper).
        let (ta, tb) = self.coarse.span(o_rel, ray.d, ta, tb, skip_lo, skip_hi)?;
        self.walk_voxels(seg, (ta, tb), (skip_lo, skip_hi), o_rel, work)
    }

    /// The voxel walk of [`ObstructionGrid::closest_on_segment_in`] over
    /// `(ta, tb)`, where the coarse slabs left the segment, the pieces
    /// `skip` left out. Out of line: most walks end before it (their ray
    /// misses the patch's slabs, or the known root rules out the patch), and
    /// its buffers need a large stack frame.
    #[inline(never)]
    fn walk_voxels(
        &self,
        seg: &Segment,
        (ta, tb): (f64, f64),
        (skip_lo, skip_hi): (usize, usize),
        o_rel: DVec3,
        work: &mut WalkScratch,
    ) -> Option<PatchHit> {
        let Segment {
            patch,
            ray,
            br,
            t0,
            t1,
            own,
            own_ends: _,
            tolerance,
            trim,
            query,
        } = *seg;
        let any = query == Query::Any;
        let WalkScratch {
            clip: scratch,
            clip_stats: stats,
            counters,
        } = work;
        let inv_d = br.inv_d();
        // Voxel walk (Amanatides–Woo) from the entry point.
        let p = ray.at(ta) - self.bounds.min;
        let mut idx = [0usize; 3];
        let mut step = [0isize; 3];
        let mut next = [f64::INFINITY; 3];
        let mut delta = [f64::INFINITY; 3];
        for k in 0..3 {
            // Truncation is the floor here (clamped at 0 first), and no
            // libm call on baseline x86-64.
            idx[k] =
                ((p[k] * self.voxels.inv_cell[k]).max(0.0) as usize).min(self.voxels.dims[k] - 1);
            // The next voxel boundary ahead, without branches on the sign
            // (they mispredict); a ray parallel to the axis never crosses.
            let up = ray.d[k] > 0.0;
            step[k] = if up { 1 } else { -1 };
            let edge = self.bounds.min[k] + (idx[k] + up as usize) as f64 * self.voxels.cell[k];
            if ray.d[k] != 0.0 {
                next[k] = (edge - ray.o[k]) * inv_d[k];
                delta[k] = self.voxels.cell[k] * inv_d[k].abs();
            }
        }
        let mut best: Option<PatchHit> = None;
        let mut tmax = t1;
        let mut tested = Mailbox::new();
        // The ray's frame and the patch in it, made when first needed.
        let mut lazy = LazyFrame::default();
        // The pieces of a voxel that need clipping, clipped together below.
        let mut pending = Pending::default();
        loop {
            counters.voxels += 1;
            let cell_exit = next[0].min(next[1]).min(next[2]);
            let items = self.voxels.items(idx);
            pending.clear();
            for &s in items {
                let si = s as usize;
                if (skip_lo..skip_hi).contains(&si) || !tested.first_visit(s) {
                    continue;
                }
                counters.slab_tests += 1;
                let sub = &self.subs[si];
                if sub.slab.ray_interval(o_rel, ray.d, t0, tmax).is_none() {
                    continue;
                }
                let region = sub.region();
                let (u0, u1, v0, v1) = region;
                let holds_own =
                    own.is_some_and(|(u, v)| (u0..=u1).contains(&u) && (v0..=v1).contains(&v));
                match self.piece_root(patch, ray, &mut lazy, region, tolerance, own, holds_own) {
                    PieceRoot::Missed => {
                        counters.pieces_missed += 1;
                        continue;
                    }
                    PieceRoot::Unique(h) => {
                        counters.newton_pieces += 1;
                        // The piece's only root, trimmed away: nothing.
                        let kept = trim.is_none_or(|t| t.contains(h.u, h.v));
                        if kept && h.t > t0 && h.t < tmax {
                            tmax = h.t;
                            best = Some(h);
                            if any {
                                return best;
                            }
                        }
                        continue;
                    }
                    PieceRoot::Unknown => {}
                }
                pending.push(region);
            }
            // Clip what is left, neighbouring pieces as one region (beyond
            // the paper): pieces meeting at a pole or along a crease are often
            // entered together, and one clip of their union costs about what
            // one of them does. Not on walks from a known root: a union could
            // take in the pieces around it that the walk has proven it need
            // not clip.
            for region in pending.regions(own.is_none()) {
                counters.sub_clips += 1;
                if own.is_some() {
                    counters.clips_from_root += 1;
                }
                let rr = Ray {
                    tmin: t0,
                    tmax,
                    ..*ray
                };
                // A piece holding the known root (outside the segment) drops
                // the boxes that provably hold only it, instead of clipping
                // down onto it.
                let (u0, u1, v0, v1) = region;
                let hit = match own {
                    Some((u, v)) if (u0..=u1).contains(&u) && (v0..=v1).contains(&v) => {
                        counters.clips_holding_root += 1;
                        clip_patch_leaving(
                            patch,
                            region,
                            trim,
                            (u, v),
                            &rr,
                            tolerance,
                            query,
                            scratch,
                            stats,
                        )
                    }
                    _ => clip_patch_trimmed(
                        patch, region, trim, &rr, tolerance, query, scratch, stats,
                    ),
                };
                if let Some(h) = hit {
                    tmax = h.t;
                    best = Some(PatchHit {
                        t: h.t,
                        u: region.0 + h.u * (region.1 - region.0),
                        v: region.2 + h.v * (region.3 - region.2),
                    });
                    if any {
                        return best;
                    }
                }
            }
            // Stop once the best root lies before this voxel's exit.
            if tmax <= cell_exit || cell_exit > tb {
                break;
            }
            let k = if next[0] <= next[1] && next[0] <= next[2] {
                0
            } else if next[1] <= next[2] {
                1
            } else {
                2
            };
            let ni = idx[k] as isize + step[k];
            if ni < 0 || ni >= self.voxels.dims[k] as isize {
                break;
            }
            idx[k] = ni as usize;
            next[k] += delta[k];
        }
        best
    }

    /// What the piece over `region` holds, when its leaf's crossing cone
    /// admits the ray (it crosses the piece at most once): nothing, when the
    /// piece's boundary winds zero times around the ray
    /// ([`winding`](super::winding)); else, on walks without a known root,
    /// the root Newton converges to inside the piece from its centre (its
    /// only one). Walks from a known root try no Newton: their neighbouring
    /// pieces seldom hold a root, and Newton would mostly run back to the
    /// known one. `holds_own`: the piece holds the known root (no winding
    /// test; the ray's line meets it there).
    #[allow(clippy::too_many_arguments)]
    fn piece_root(
        &self,
        patch: &RationalBezierPatch,
        ray: &Ray,
        lazy: &mut LazyFrame,
        region: (f64, f64, f64, f64),
        tolerance: f64,
        own: Option<(f64, f64)>,
        holds_own: bool,
    ) -> PieceRoot {
        let (u0, u1, v0, v1) = region;
        let (uc, vc) = (0.5 * (u0 + u1), 0.5 * (v0 + v1));
        let leaf = self.leaf(uc, vc);
        if !leaf.cone.single_crossing(ray.d) {
            return PieceRoot::Unknown;
        }
        // A planar stand-in proves one root, not an injective projection.
        if leaf.flags & PLANAR_CONE == 0 && !holds_own {
            if let Some(framed) = lazy.framed(patch, ray) {
                if framed.boundary_winding(region) == Some(0) {
                    return PieceRoot::Missed;
                }
            }
        }
        if own.is_some() {
            return PieceRoot::Unknown;
        }
        let opts = NewtonOptions {
            variant: NewtonVariant::Full,
            max_iterations: NEWTON_ON_PIECE_ITERATIONS,
            tolerance,
        };
        match newton(patch, lazy.frame(ray), (uc, vc), &opts) {
            NewtonOutcome::Converged(h, _)
                if (u0..=u1).contains(&h.u) && (v0..=v1).contains(&h.v) =>
            {
                PieceRoot::Unique(h)
            }
            _ => PieceRoot::Unknown,
        }
    }
}

/// A walk's ray frame and its patch's net in it, each made when first
/// needed (most walks need neither).
#[derive(Default)]
struct LazyFrame {
    frame: Option<RayFrame>,
    /// The net in the frame; `Some(None)` when the patch's degree is too
    /// high for the winding test.
    framed: Option<Option<FramedNet>>,
}

impl LazyFrame {
    fn frame(&mut self, ray: &Ray) -> &RayFrame {
        // Out of line: inlined, the frame's square root and divisions get
        // hoisted to the start of every walk, needed or not.
        self.frame.get_or_insert_with(|| ray_frame_cold(ray))
    }

    fn framed(&mut self, patch: &RationalBezierPatch, ray: &Ray) -> Option<&FramedNet> {
        if self.framed.is_none() {
            let framed = FramedNet::new(patch, self.frame(ray));
            self.framed = Some(framed);
        }
        self.framed.as_ref().and_then(Option::as_ref)
    }
}

/// [`RayFrame::new`], kept out of line (see its one use).
#[inline(never)]
fn ray_frame_cold(ray: &Ray) -> RayFrame {
    RayFrame::new(ray)
}

/// Parameter boxes `(u0, u1, v0, v1)` of the pieces of one voxel that need
/// clipping.
#[derive(Default)]
struct Pending {
    regions: [(f64, f64, f64, f64); PENDING],
    len: usize,
    /// Pieces that did not fit, clipped one by one.
    more: Vec<(f64, f64, f64, f64)>,
}

/// Pieces of one voxel gathered for clipping together; more are clipped
/// singly (a voxel seldom lists more than a few).
const PENDING: usize = 8;

impl Pending {
    /// Empty it for the next voxel.
    #[inline]
    fn clear(&mut self) {
        self.len = 0;
        self.more.clear();
    }

    #[inline]
    fn push(&mut self, r: (f64, f64, f64, f64)) {
        if self.len < PENDING {
            self.regions[self.len] = r;
            self.len += 1;
        } else {
            self.more.push(r);
        }
    }

    /// The regions to clip: with `merge`, the union of the gathered pieces
    /// when it is compact (at most twice their total area, so little that no
    /// ray entered is clipped with them), else each piece.
    fn regions(&self, merge: bool) -> impl Iterator<Item = (f64, f64, f64, f64)> + '_ {
        let got = &self.regions[..self.len];
        let union = got.iter().skip(1).fold(got.first().copied(), |u, r| {
            u.map(|u| (u.0.min(r.0), u.1.max(r.1), u.2.min(r.2), u.3.max(r.3)))
        });
        let area = |r: &(f64, f64, f64, f64)| (r.1 - r.0) * (r.3 - r.2);
        let total: f64 = got.iter().map(area).sum();
        let merged = union.filter(|u| merge && got.len() > 1 && area(u) <= 2.0 * total);
        let singles = if merged.is_some() { &got[..0] } else { got };
        merged
            .into_iter()
            .chain(singles.iter().copied())
            .chain(self.more.iter().copied())
    }
}

/// What a flat piece holds on a ray, as far as its cone, its boundary's
/// winding and Newton prove.
enum PieceRoot {
    /// No root: the ray's line misses it.
    Missed,
    /// Its only root (in patch parameters), wherever along the ray.
    Unique(PatchHit),
    /// Nothing: clip it.
    Unknown,
}

/// Work counters of grid walks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GridCounters {
    /// Voxels visited.
    pub voxels: u64,
    /// Slab-box tests.
    pub slab_tests: u64,
    /// Sub-patches clipped.
    pub sub_clips: u64,
    /// Sub-patches whose root Newton proved instead of clipping (a
    /// single-crossing piece, Newton from its centre converging inside it).
    pub newton_pieces: u64,
    /// Sub-patches whose slab boxes the ray entered but whose boundary,
    /// projected along the ray, winds zero times around it: the line misses
    /// them, no clipping needed (beyond the paper).
    pub pieces_missed: u64,
    /// Walks from a known root whose own sub-patch was skipped: its crossing
    /// cone (the rigorous Eq. 13) proved the ray crosses it only there.
    pub own_skipped: u64,
    /// Walks from a known root whose own sub-patch had to be clipped (no
    /// cone around it proved a single crossing).
    pub own_clipped: u64,
    /// Of `own_skipped`, the walks whose skipped pieces the region's bending
    /// away from the ray's side proved (no cone around the root did).
    pub own_convex: u64,
    /// Of `sub_clips`, those of walks from a known root (verifying a Newton
    /// hit, or a secondary ray leaving its own patch).
    pub clips_from_root: u64,
    /// Of `clips_from_root`, those of the piece holding the known root
    /// (clipped with that root found first and its boxes dropped).
    pub clips_holding_root: u64,
}

impl GridCounters {
    /// Add another set.
    pub fn add(&mut self, o: &GridCounters) {
        self.voxels += o.voxels;
        self.slab_tests += o.slab_tests;
        self.sub_clips += o.sub_clips;
        self.newton_pieces += o.newton_pieces;
        self.pieces_missed += o.pieces_missed;
        self.own_skipped += o.own_skipped;
        self.own_clipped += o.own_clipped;
        self.own_convex += o.own_convex;
        self.clips_from_root += o.clips_from_root;
        self.clips_holding_root += o.clips_holding_root;
    }
}
