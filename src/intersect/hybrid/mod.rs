//! The paper's hybrid (§4) and its secondary-ray improvement (§5), on the
//! obstruction grids of §3.
//!
//! §4: along a scanline, Newton's method starts on each patch from the
//! previous ray's root there (the `seed` module); obstruction detection walks the
//! patch's grid from the Newton hit back towards the ray's origin and either
//! proves the hit the closest on the patch or clips the closer root; when
//! there is no seed or Newton fails, the grid walk clips only the flat pieces
//! whose slab boxes the ray enters.
//!
//! §5: a secondary ray leaving a patch walks that patch's grid from its
//! origin; the pieces around the origin it provably crosses only there are
//! skipped, so most secondary rays need no self-intersection test at all.
//!
//! Beyond the paper: Newton that leaves its patch through an edge shared with
//! another patch carries on there, and seeds follow rays across shared edges
//! ([`Coherence`]).

mod seed;

pub use seed::Coherence;
use seed::History;

use super::obstruction::{CrossingCone, ObstructionGrid, Segment, WalkScratch};
use super::{newton, NewtonOptions, NewtonOutcome, PatchHit, Query, RayFrame};
use crate::geometry::{BoxRay, Ray};
use crate::scene::topology::{shared_edges, Neighbours};
use crate::scene::ScenePatch;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::OnceLock;

/// The hybrid's per-patch structures: an obstruction grid per patch, the
/// gap left below a Newton root, and (for the hybrid proper) the patches
/// sharing each edge.
///
/// A patch's grid is built the first time a ray needs it (or all at once by
/// [`Hybrid::build_all_grids`]): a grid depends on its patch alone, so every
/// answer is the same whichever thread builds it, in whatever order.
pub struct Hybrid {
    /// Obstruction grids, one per patch, each built on first use.
    grids: Vec<OnceLock<Box<ObstructionGrid>>>,
    /// One bit per patch: whether rays may use (and build) its grid; see
    /// [`Hybrid::plan_grids`]. All set at first.
    allowed: Vec<AtomicU64>,
    /// Per patch: the gap below a Newton root's `t` (times |d|) that
    /// obstruction detection leaves out, 1e-9 of the patch size, so the root
    /// itself is not found again.
    gap: Vec<f64>,
    /// Per patch and edge, the patch that shares it, for carrying Newton
    /// seeds across (empty when only §5 is wanted).
    neighbours: Vec<Neighbours>,
    /// Per patch, the crossing cone of its whole net, made on first use:
    /// what lets a ray leaving a patch without a grid skip its self-test.
    cones: Vec<OnceLock<CrossingCone>>,
    /// Newton's variant, iteration cap and tolerance (also the clipping
    /// tolerance of the grid walks).
    newton: NewtonOptions,
}

/// The per-thread state the hybrid works with: its coherence from ray to
/// ray, the grid walks' buffers and counters, and the Table 1 counters.
#[derive(Debug)]
pub struct HybridScratch<'a> {
    /// Seeds from the previous ray, and this ray's.
    pub coherence: &'a mut Coherence,
    /// Buffers and counters of the grid walks.
    pub walk: WalkScratch<'a>,
    /// Table 1 counters.
    pub stats: &'a mut HybridStats,
}

/// The paper's Table 1 counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HybridStats {
    /// Newton runs started from a coherent seed.
    pub newton_calls: u64,
    /// Runs that converged (termination (a)).
    pub newton_converged: u64,
    /// Iterations summed over converged runs.
    pub newton_iterations: u64,
    /// Newton hits that obstruction detection proved closest on their patch.
    pub closest: u64,
    /// Newton hits that were not the closest (a closer root was clipped).
    pub not_closest: u64,
    /// Patch hits found by Bézier clipping (first rays and fallbacks).
    pub clip_hits: u64,
    /// Failed runs that ended by (d): the iterate left the patch.
    pub newton_left_domain: u64,
    /// Failed runs that ended by (c): an ill-conditioned Jacobian.
    pub newton_ill_conditioned: u64,
    /// Failed runs that ended by (b), or stalled short of a root.
    pub newton_no_convergence: u64,
    /// Converged runs that left their patch through a shared edge and
    /// converged on the neighbour (counted in `newton_converged` too).
    pub newton_handovers: u64,
    /// Converged runs whose root the trim cuts away (clipping then looks
    /// for the closest root it keeps).
    pub newton_trimmed: u64,
}

impl HybridStats {
    /// Add another set.
    pub fn add(&mut self, o: &HybridStats) {
        self.newton_calls += o.newton_calls;
        self.newton_converged += o.newton_converged;
        self.newton_iterations += o.newton_iterations;
        self.closest += o.closest;
        self.not_closest += o.not_closest;
        self.clip_hits += o.clip_hits;
        self.newton_left_domain += o.newton_left_domain;
        self.newton_ill_conditioned += o.newton_ill_conditioned;
        self.newton_no_convergence += o.newton_no_convergence;
        self.newton_handovers += o.newton_handovers;
        self.newton_trimmed += o.newton_trimmed;
    }
}

impl Hybrid {
    /// The hybrid for `patches` (one object's), their grids not built yet;
    /// with `neighbours` the shared edges Newton and seeds cross (the hybrid
    /// proper; §5 alone needs only the grids).
    pub fn new(patches: &[ScenePatch], newton: NewtonOptions, neighbours: bool) -> Self {
        let np = patches.len();
        let grids = (0..np).map(|_| OnceLock::new()).collect();
        let cones = (0..np).map(|_| OnceLock::new()).collect();
        let allowed = (0..np.div_ceil(64))
            .map(|_| AtomicU64::new(u64::MAX))
            .collect();
        let neighbours = if neighbours {
            let size = patches
                .iter()
                .fold(crate::geometry::Aabb::EMPTY, |b, p| {
                    b.union(p.patch.bounds())
                })
                .diagonal();
            shared_edges(patches, 1e-12 * size)
        } else {
            Vec::new()
        };
        let gap = patches
            .iter()
            .map(|p| 1e-9 * p.patch.bounds().diagonal())
            .collect();
        Hybrid {
            grids,
            allowed,
            gap,
            neighbours,
            cones,
            newton,
        }
    }

    /// Whether a ray along `d` leaving patch `p` (from a hit on it) meets
    /// the patch nowhere else: the whole patch's crossing cone proves it
    /// crosses at most once, and the crossing it leaves from is that one.
    /// For a patch without a grid, so its self-test is a dot product, not a
    /// clip that converges onto the root it leaves from; `false` when the
    /// cone proves nothing.
    pub fn leaves_once(&self, patches: &[ScenePatch], p: u32, d: glam::DVec3) -> bool {
        let p = p as usize;
        self.cones[p]
            .get_or_init(|| CrossingCone::of_patch(&patches[p].patch))
            .single_crossing(d)
    }

    /// Build every grid not built yet, in parallel (`patches` are the ones
    /// the hybrid was made for).
    pub fn build_all_grids(&self, patches: &[ScenePatch]) {
        self.grids.par_iter().zip(patches).for_each(|(g, sp)| {
            g.get_or_init(|| Box::new(ObstructionGrid::build_trimmed(&sp.patch, sp.trim_test())));
        });
    }

    /// Decide which patches' grids rays may use: `keep(p)` for patch `p`.
    /// A patch few rays will meet is cheaper to clip for each of them than
    /// to subdivide once, so the caller (the renderer, knowing its view)
    /// leaves such patches to plain clipping. A grid already built stays, but
    /// is not used while its patch is left out, so the answers follow from
    /// the plan alone, whatever was traced before.
    pub fn plan_grids(&self, keep: impl Fn(usize) -> bool + Sync) {
        self.allowed.par_iter().enumerate().for_each(|(w, word)| {
            let mut bits = 0u64;
            for b in 0..64 {
                let p = w * 64 + b;
                if p < self.grids.len() && keep(p) {
                    bits |= 1 << b;
                }
            }
            word.store(bits, Ordering::Relaxed);
        });
    }

    /// Whether rays may use patch `p`'s grid (see [`Hybrid::plan_grids`]).
    #[inline]
    pub fn grid_allowed(&self, p: u32) -> bool {
        let p = p as usize;
        self.allowed[p / 64].load(Ordering::Relaxed) >> (p % 64) & 1 == 1
    }

    /// The grids built so far, with their patch indices.
    pub fn built_grids(&self) -> impl Iterator<Item = (usize, &ObstructionGrid)> {
        self.grids
            .iter()
            .enumerate()
            .filter_map(|(p, g)| g.get().map(|g| (p, &**g)))
    }

    /// Bytes held by the grids built so far, the grid slots, gaps and
    /// neighbour lists.
    pub fn memory_bytes(&self) -> usize {
        use std::mem::size_of;
        self.built_grids()
            .map(|(_, g)| g.memory_bytes())
            .sum::<usize>()
            + self.grids.len() * size_of::<OnceLock<Box<ObstructionGrid>>>()
            + self.allowed.len() * size_of::<AtomicU64>()
            + self.gap.len() * size_of::<f64>()
            + self.neighbours.len() * size_of::<Neighbours>()
            + self.cones.len() * size_of::<OnceLock<CrossingCone>>()
    }

    /// Patch `p`'s grid, built now if no ray needed it before.
    #[inline]
    fn grid(&self, sp: &ScenePatch, p: u32) -> &ObstructionGrid {
        self.grids[p as usize].get_or_init(|| Box::new(build_grid(sp)))
    }

    /// The closest root on patch `p` of `ray` within `(ray.tmin, tmax)` by
    /// the paper's hybrid (§4): Newton from the previous ray's root on this
    /// patch, verified by obstruction detection; Bézier clipping of the
    /// pieces the ray enters when there is no seed or Newton fails. Records
    /// this ray's root as the next ray's seed. `br` is `ray` prepared for box
    /// tests; `tmax` (the closest hit so far) is passed apart from the ray,
    /// which is shared by every patch test of the traversal.
    #[inline]
    pub fn closest_on_patch(
        &self,
        patches: &[ScenePatch],
        p: u32,
        ray: &Ray,
        br: &BoxRay,
        tmax: f64,
        scratch: &mut HybridScratch,
    ) -> Option<PatchHit> {
        let HybridScratch {
            coherence,
            walk: work,
            stats,
        } = scratch;
        let sp = &patches[p as usize];
        let patch = &sp.patch;
        // The surface's own box (tighter than the net's): a ray that misses it
        // needs neither a seed nor a walk.
        let grid = self.grid(sp, p);
        let span = br.interval(&grid.bounds(), ray.tmin, tmax)?;
        // A root Newton reached on this patch in this ray after crossing in
        // from a neighbour, else Newton from this patch's seed.
        let mut walk_end = tmax;
        let mut root: Option<(PatchHit, History)> = None;
        if let Some(h) = coherence.take_handover(p) {
            root = Some((h.root, (h.prev, h.prev2)));
        } else if let Some(seed) = self.seed_for(p, coherence) {
            let frame = RayFrame::new(ray);
            let opts = self.newton;
            stats.newton_calls += 1;
            match newton(patch, &frame, seed.start(), &opts) {
                NewtonOutcome::Converged(h, iters) if h.t > ray.tmin => {
                    stats.newton_converged += 1;
                    stats.newton_iterations += iters as u64;
                    root = Some((h, (Some((seed.u, seed.v)), seed.prev)));
                }
                // A root behind the ray's start: no answer for this ray, and
                // not a failure of Newton's (clipping decides).
                NewtonOutcome::Converged(..) => {}
                NewtonOutcome::LeftDomain { u, v } => {
                    // Beyond the paper: the iterate left through an edge
                    // shared with another patch, where the surface goes on;
                    // Newton goes on there (same call). That root is the
                    // neighbour's to verify when its turn comes; this patch
                    // still needs clipping, but only before it.
                    match self.continue_across(patches, p, (u, v), seed, &frame, ray) {
                        Some((handover, iters)) => {
                            stats.newton_converged += 1;
                            stats.newton_handovers += 1;
                            stats.newton_iterations += iters as u64;
                            walk_end = walk_end.min(handover.root.t);
                            coherence.push_handover(handover);
                        }
                        None => stats.newton_left_domain += 1,
                    }
                }
                NewtonOutcome::IllConditioned => stats.newton_ill_conditioned += 1,
                NewtonOutcome::MaxIterations => stats.newton_no_convergence += 1,
            }
        }
        // A root the trim cuts away is no hit: the walk below finds the
        // patch's closest root that the trim keeps.
        if let (Some((h, _)), Some(trim)) = (&root, sp.trim_test()) {
            if !trim.contains(h.u, h.v) {
                stats.newton_trimmed += 1;
                root = None;
            }
        }
        if let Some((h, prev)) = root {
            // Obstruction detection: any root of this patch before h?
            let end = (h.t - self.gap[p as usize] / ray.d.length()).min(tmax);
            let closer = if end > ray.tmin {
                let seg = self.segment(sp, ray, br, end, Some(((h.u, h.v), true)), Query::Closest);
                grid.closest_on_segment_in(&seg, Some(span), work)
            } else {
                None
            };
            let found = match closer {
                None => {
                    stats.closest += 1;
                    coherence.push_seed(p, &h, prev);
                    h
                }
                Some(c) => {
                    stats.not_closest += 1;
                    coherence.push_seed(p, &c, (None, None));
                    c
                }
            };
            return (found.t < tmax).then_some(found);
        }
        // No seed, or Newton failed: Bézier clipping, on the flat pieces whose
        // slab boxes the ray enters (the grid finds them; a ray that enters
        // the patch's box but none of them costs no clipping at all).
        let seg = self.segment(sp, ray, br, walk_end, None, Query::Closest);
        let h = grid.closest_on_segment_in(&seg, Some(span), work)?;
        stats.clip_hits += 1;
        coherence.push_seed(p, &h, (None, None));
        Some(h)
    }

    /// A secondary ray against the patch `p` it leaves from at parameters
    /// `own` (§5): walk the patch's grid; the pieces around the origin that
    /// the ray provably crosses only there (their crossing cones, the
    /// rigorous Eq. 13) are skipped, the others are clipped only when the ray
    /// enters their slab boxes. The closest root in `(ray.tmin, ray.tmax)`,
    /// if any; with [`Query::Any`] the first one the walk proves.
    #[allow(clippy::too_many_arguments)]
    pub fn from_own_root(
        &self,
        patches: &[ScenePatch],
        p: u32,
        own: (f64, f64),
        ray: &Ray,
        br: &BoxRay,
        query: Query,
        work: &mut WalkScratch,
    ) -> Option<PatchHit> {
        let sp = &patches[p as usize];
        let seg = self.segment(sp, ray, br, ray.tmax, Some((own, false)), query);
        self.grid(sp, p).closest_on_segment(&seg, work)
    }

    /// Any root of patch `p` on `ray` within `(ray.tmin, tmax)` (a shadow
    /// ray), by the grid walk: only the flat pieces whose slab boxes the
    /// segment enters are looked at, a piece the ray crosses at most once by
    /// Newton from its centre, the others by clipping; the walk stops at the
    /// first root. Beyond the paper, which clips the whole patch for every
    /// occlusion test the patch's box does not rule out.
    pub fn any_on_patch(
        &self,
        patches: &[ScenePatch],
        p: u32,
        ray: &Ray,
        br: &BoxRay,
        tmax: f64,
        work: &mut WalkScratch,
    ) -> Option<PatchHit> {
        let sp = &patches[p as usize];
        let grid = self.grid(sp, p);
        let seg = self.segment(sp, ray, br, tmax, None, Query::Any);
        grid.closest_on_segment(&seg, work)
    }

    /// The segment `(ray.tmin, t1)` of `ray` on patch `sp` (with its trim),
    /// searched from the known root `own` (if any; with `true` when the
    /// segment ends there, `false` when it starts there) at the hybrid's
    /// tolerance, for the closest root or any (`query`).
    #[inline]
    fn segment<'a>(
        &self,
        sp: &'a ScenePatch,
        ray: &'a Ray,
        br: &'a BoxRay,
        t1: f64,
        own: Option<((f64, f64), bool)>,
        query: Query,
    ) -> Segment<'a> {
        Segment {
            patch: &sp.patch,
            ray,
            br,
            t0: ray.tmin,
            t1,
            own: own.map(|(uv, _)| uv),
            own_ends: own.is_some_and(|(_, ends)| ends),
            tolerance: self.newton.tolerance,
            trim: sp.trim_test(),
            query,
        }
    }
}

/// A grid built out of line: the build is long and rare, the lookup hot.
#[inline(never)]
#[cold]
fn build_grid(sp: &ScenePatch) -> ObstructionGrid {
    ObstructionGrid::build_trimmed(&sp.patch, sp.trim_test())
}
