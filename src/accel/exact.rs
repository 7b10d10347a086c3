//! The exact backend: a BVH over Bézier pieces and mesh triangles, with
//! patches intersected by Bézier clipping (or the paper's hybrid).

use super::fan::RayFan;
use super::obstruction::{refined_bounds, ObstructionGrid};
use super::{Accelerator, Bvh, Hit, Prim, Seed, SurfaceInteraction, TraceContext};
use crate::geometry::{Aabb, BoxRay, Ray};
use crate::intersect::{
    clip_patch, newton, triangle::intersect_triangle, NewtonOptions, NewtonOutcome, NewtonVariant,
    PatchHit, Query, RayFrame,
};
use crate::scene::{Scene, ScenePatch, TriangleMesh};
use crate::tessellate::{shared_edges, EdgeMatch};
use glam::DVec3;
use rayon::prelude::*;

/// How patches are intersected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// Pure Bézier clipping (the paper's baseline, Nishita et al. 1990).
    Clip,
    /// Coherent Newton + obstruction detection, clipping as fallback.
    Hybrid,
}

/// Options of the exact backend.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactOptions {
    /// Intersection method.
    pub method: Method,
    /// The paper's Cv: convergence tolerance on `|Δu| + |Δv|`.
    pub tolerance: f64,
    /// Skip self-intersection tests of secondary rays when the obstruction
    /// grid proves the ray cannot meet its own surface again (§5).
    pub self_skip: bool,
    /// Full or simple Newton for the hybrid.
    pub newton: NewtonVariant,
    /// Mn: Newton's iteration cap.
    pub max_iterations: u32,
    /// Coherence for secondary rays (hybrid only): a reflected or refracted
    /// ray starts Newton from the roots of the previous ray traced on the
    /// same [`TraceContext`] (the renderer keeps one per ray kind and depth,
    /// so that is the same kind of ray from the neighbouring sample of the
    /// scanline).
    pub secondary_coherence: bool,
    /// Bound each patch in the BVH by the box of its 4 × 4 refined nets
    /// (tight around the surface) instead of its net's min–max box (the
    /// paper's bounding volume). On for rendering; the paper's Table 2 is
    /// reproduced with it off for both methods.
    pub tight_bounds: bool,
}

impl Default for ExactOptions {
    fn default() -> Self {
        ExactOptions {
            method: Method::Clip,
            tolerance: 1e-4,
            self_skip: true,
            newton: NewtonVariant::Full,
            max_iterations: 8,
            secondary_coherence: true,
            tight_bounds: true,
        }
    }
}

/// Exact ray tracing of a scene's patches and meshes.
pub struct ExactAccel {
    patches: Vec<ScenePatch>,
    surface_material: Vec<usize>,
    meshes: Vec<TriangleMesh>,
    prims: Vec<Prim>,
    bvh: Bvh,
    bounds: Aabb,
    opts: ExactOptions,
    /// Obstruction grids, one per patch, when the hybrid or self-skip needs them.
    grids: Vec<ObstructionGrid>,
    /// Per patch: the gap below a Newton root's `t` (times |d|) that
    /// obstruction detection leaves out, 1e-9 of the patch size, so the root
    /// itself is not found again.
    gap: Vec<f64>,
    /// Per patch and edge (`0: v=0, 1: u=1, 2: v=1, 3: u=0`), the patch that
    /// shares it, for carrying Newton seeds across (hybrid only).
    neighbours: Vec<[Option<EdgeMatch>; 4]>,
}

/// Rays of a scanline that walk the BVH together as one fan: more share a
/// walk, but each then tests the boxes of more leaves it may not enter.
pub const FAN_RAYS: usize = 32;

/// Patch tests cost about this many box tests (for the SAH).
const PATCH_COST: f64 = 40.0;

impl ExactAccel {
    /// Build the accelerator (copies the scene's geometry).
    pub fn new(scene: &Scene, opts: ExactOptions) -> Self {
        let mut prims = Vec::new();
        let mut boxes = Vec::new();
        // Patch boxes from 4 × 4 refined nets: about 16 times tighter around
        // the surface than the net's own box, so fewer rays reach a patch test.
        let patch_boxes: Vec<Aabb> = scene
            .patches
            .par_iter()
            .map(|p| {
                if opts.tight_bounds {
                    refined_bounds(&p.patch)
                } else {
                    p.patch.bounds()
                }
            })
            .collect();
        for (i, b) in patch_boxes.into_iter().enumerate() {
            prims.push(Prim::Patch(i as u32));
            boxes.push(b);
        }
        for (mi, m) in scene.meshes.iter().enumerate() {
            for (ti, t) in m.triangles.iter().enumerate() {
                let Some(b) = triangle_bounds(m, t) else {
                    continue;
                };
                prims.push(Prim::Triangle {
                    mesh: mi as u32,
                    tri: ti as u32,
                });
                boxes.push(b);
            }
        }
        let bvh = Bvh::build(&boxes, 2, PATCH_COST);
        let bounds = boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(*b));
        let grids = if opts.method == Method::Hybrid || opts.self_skip {
            scene
                .patches
                .par_iter()
                .map(|p| ObstructionGrid::build(&p.patch))
                .collect()
        } else {
            Vec::new()
        };
        let neighbours = if opts.method == Method::Hybrid {
            shared_edges(scene, 1e-12 * bounds.diagonal())
        } else {
            Vec::new()
        };
        let gap = scene
            .patches
            .iter()
            .map(|p| 1e-9 * p.patch.bounds().diagonal())
            .collect();
        ExactAccel {
            grids,
            neighbours,
            gap,
            patches: scene.patches.clone(),
            surface_material: scene.surfaces.iter().map(|s| s.material).collect(),
            meshes: scene.meshes.clone(),
            prims,
            bvh,
            bounds,
            opts,
        }
    }

    /// The options in force.
    pub fn options(&self) -> &ExactOptions {
        &self.opts
    }

    /// The world-space patches.
    pub fn patches(&self) -> &[ScenePatch] {
        &self.patches
    }

    #[inline(always)]
    fn tri(&self, mesh: u32, tri: u32) -> (DVec3, DVec3, DVec3) {
        let m = &self.meshes[mesh as usize];
        let t = m.triangles[tri as usize];
        (
            m.positions[t[0] as usize],
            m.positions[t[1] as usize],
            m.positions[t[2] as usize],
        )
    }

    /// The obstruction grids (empty unless the hybrid or self-skip is on).
    pub fn grids(&self) -> &[ObstructionGrid] {
        &self.grids
    }

    /// The paper's hybrid on one patch (§4): Newton from the previous ray's
    /// root on this patch, verified by obstruction detection; Bézier clipping
    /// when there is no seed or Newton fails. Records this ray's root as the
    /// next ray's seed.
    fn hybrid_patch(
        &self,
        p: u32,
        ray: &Ray,
        br: &BoxRay,
        tmax: f64,
        ctx: &mut TraceContext,
    ) -> Option<PatchHit> {
        let patch = &self.patches[p as usize].patch;
        // The surface's own box (tighter than the net's): a ray that misses it
        // needs neither a seed nor a walk.
        let grid = &self.grids[p as usize];
        br.interval(&grid.bounds(), ray.tmin, tmax)?;
        // A root Newton reached on this patch in this ray after crossing in
        // from a neighbour, else Newton from this patch's seed.
        let mut walk_end = tmax;
        let mut root: Option<(PatchHit, Option<(f64, f64)>)> = None;
        if let Some(i) = ctx.handovers.iter().position(|x| x.0 == p) {
            let (_, h, prev) = ctx.handovers.swap_remove(i);
            root = Some((h, prev));
        } else if let Some(seed) = self.seed_for(p, ctx) {
            let frame = RayFrame::new(ray);
            let opts = NewtonOptions {
                variant: self.opts.newton,
                max_iterations: self.opts.max_iterations,
                tolerance: self.opts.tolerance,
            };
            ctx.stats.hybrid.newton_calls += 1;
            let stats = &mut ctx.stats.hybrid;
            match newton(patch, &frame, seed.start(), &opts) {
                NewtonOutcome::Converged(h, iters) if h.t > ray.tmin => {
                    stats.newton_converged += 1;
                    stats.newton_iterations += iters as u64;
                    root = Some((h, Some((seed.u, seed.v))));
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
                    match self.continue_across(p, (u, v), seed, &frame, &opts, ray) {
                        Some((q, h, iters, prev)) => {
                            stats.newton_converged += 1;
                            stats.newton_handovers += 1;
                            stats.newton_iterations += iters as u64;
                            walk_end = walk_end.min(h.t);
                            ctx.handovers.push((q, h, prev));
                        }
                        None => stats.newton_left_domain += 1,
                    }
                }
                NewtonOutcome::IllConditioned => stats.newton_ill_conditioned += 1,
                NewtonOutcome::MaxIterations => stats.newton_no_convergence += 1,
            }
        }
        if let Some((h, prev)) = root {
            // Obstruction detection: any root of this patch before h?
            let grid = &self.grids[p as usize];
            let end = (h.t - self.gap[p as usize] / ray.d.length()).min(tmax);
            let closer = if end > ray.tmin {
                grid.closest_on_segment_prepared(
                    patch,
                    ray,
                    br,
                    ray.tmin,
                    end,
                    Some((h.u, h.v)),
                    self.opts.tolerance,
                    &mut ctx.clip,
                    &mut ctx.stats.clip,
                    &mut ctx.stats.grid,
                )
            } else {
                None
            };
            let found = match closer {
                None => {
                    ctx.stats.hybrid.closest += 1;
                    push_seed(ctx, p, &h, prev);
                    h
                }
                Some(c) => {
                    ctx.stats.hybrid.not_closest += 1;
                    push_seed(ctx, p, &c, None);
                    c
                }
            };
            return (found.t < tmax).then_some(found);
        }
        let tmax = walk_end;
        // No seed, or Newton failed: Bézier clipping, on the flat sub-patches
        // whose slab boxes the ray enters (the grid finds them; a ray that
        // enters the patch's box but none of them costs no clipping at all).
        let h = self.grids[p as usize].closest_on_segment_prepared(
            patch,
            ray,
            br,
            ray.tmin,
            tmax,
            None,
            self.opts.tolerance,
            &mut ctx.clip,
            &mut ctx.stats.clip,
            &mut ctx.stats.grid,
        )?;
        ctx.stats.hybrid.clip_hits += 1;
        push_seed(ctx, p, &h, None);
        Some(h)
    }

    /// Newton carried on from patch `p`, whose iterate left it at `(u, v)`,
    /// into the patch across the edge it crossed: the neighbour, its root,
    /// the iterations and the previous ray's root in its parameters (for the
    /// next seed), when Newton converges there.
    fn continue_across(
        &self,
        p: u32,
        (u, v): (f64, f64),
        seed: Seed,
        frame: &RayFrame,
        opts: &NewtonOptions,
        ray: &Ray,
    ) -> Option<Handover> {
        if !(u.is_finite() && v.is_finite()) {
            return None;
        }
        let edges = self.neighbours.get(p as usize)?;
        // The edge crossed: the one the iterate lies furthest beyond.
        let beyond = [-v, u - 1.0, v - 1.0, -u];
        let (e, _) = beyond
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))?;
        let m = edges[e]?;
        if m.patch == p {
            // A patch closed onto itself: its own root would go unverified.
            return None;
        }
        let map = |uv: (f64, f64)| across_edge(uv, e as u8, m.reversed, m.edge);
        let (su, sv) = map((u, v));
        let start = (su.clamp(0.0, 1.0), sv.clamp(0.0, 1.0));
        let q = &self.patches[m.patch as usize].patch;
        match newton(q, frame, start, opts) {
            NewtonOutcome::Converged(h, iters) if h.t > ray.tmin => {
                Some((m.patch, h, iters, Some(map((seed.u, seed.v)))))
            }
            _ => None,
        }
    }

    /// Where Newton starts on patch `p` for this ray (Fig. 7), if anywhere.
    ///
    /// A seed extrapolated out of its patch means the ray has left it: Newton
    /// would end by (d) at once, so that patch goes to clipping. Beyond the
    /// paper, a seed that left a neighbour across an edge it shares with `p`
    /// continues on `p`, mapped through the shared edge, so the chain of
    /// coherent rays survives the crossing instead of restarting by clipping.
    fn seed_for(&self, p: u32, ctx: &TraceContext) -> Option<Seed> {
        let inside = |(x, y): (f64, f64)| (0.0..=1.0).contains(&x) && (0.0..=1.0).contains(&y);
        if let Some(s) = ctx.prev_seeds.iter().find(|s| s.0 == p) {
            if inside(s.1.start()) {
                return Some(s.1);
            }
        }
        let edges = self.neighbours.get(p as usize)?;
        for (e, m) in edges.iter().enumerate() {
            let Some(m) = m else { continue };
            let Some(q) = ctx.prev_seeds.iter().find(|s| s.0 == m.patch) else {
                continue;
            };
            let map = |uv: (f64, f64)| across_edge(uv, m.edge, m.reversed, e as u8);
            let start = map(q.1.start());
            if inside(start) {
                let (u, v) = map((q.1.u, q.1.v));
                return Some(Seed {
                    u,
                    v,
                    prev: q.1.prev.map(map),
                });
            }
        }
        None
    }

    /// A secondary ray against the patch it leaves from (§5): walk the
    /// patch's grid; the sub-patches around the origin that the ray provably
    /// crosses only there (their crossing cones, the rigorous Eq. 13) are
    /// skipped, others are clipped only when the ray enters their slab boxes.
    fn self_patch(
        &self,
        p: u32,
        origin: &Hit,
        ray: &Ray,
        br: &BoxRay,
        tmax: f64,
        ctx: &mut TraceContext,
    ) -> Option<PatchHit> {
        let grid = &self.grids[p as usize];
        let own = (origin.u, origin.v);
        ctx.stats.self_calls += 1;
        let before = ctx.stats.grid.sub_clips;
        let h = grid.closest_on_segment_prepared(
            &self.patches[p as usize].patch,
            ray,
            br,
            ray.tmin,
            tmax,
            Some(own),
            self.opts.tolerance,
            &mut ctx.clip,
            &mut ctx.stats.clip,
            &mut ctx.stats.grid,
        );
        if ctx.stats.grid.sub_clips == before {
            ctx.stats.self_avoided += 1;
        }
        h
    }

    /// A secondary ray against the patch it leaves from: the §5 grid walk
    /// when self-skip is on, the ordinary patch test otherwise; counted as a
    /// self test either way (Table 3).
    #[allow(clippy::too_many_arguments)]
    fn own_patch(
        &self,
        p: u32,
        origin: &Hit,
        ray: &Ray,
        br: &BoxRay,
        tmax: f64,
        query: Query,
        ctx: &mut TraceContext,
    ) -> Option<Hit> {
        if self.opts.self_skip && !self.grids.is_empty() {
            ctx.stats.patch_tests += 1;
            self.self_patch(p, origin, ray, br, tmax, ctx).map(|h| Hit {
                t: h.t,
                prim: Prim::Patch(p),
                u: h.u,
                v: h.v,
            })
        } else {
            ctx.stats.self_calls += 1;
            let i = self.prim_of_patch(p);
            self.test_prim(i, ray, br, tmax, query, ctx)
        }
    }

    /// Index in `prims` of patch `p` (patches come first, in order).
    #[inline]
    fn prim_of_patch(&self, p: u32) -> usize {
        p as usize
    }

    fn test_prim(
        &self,
        i: usize,
        ray: &Ray,
        br: &BoxRay,
        tmax: f64,
        query: Query,
        ctx: &mut TraceContext,
    ) -> Option<Hit> {
        match self.prims[i] {
            Prim::Patch(p) if self.opts.method == Method::Hybrid && query == Query::Closest => {
                ctx.stats.patch_tests += 1;
                self.hybrid_patch(p, ray, br, tmax, ctx).map(|h| Hit {
                    t: h.t,
                    prim: Prim::Patch(p),
                    u: h.u,
                    v: h.v,
                })
            }
            Prim::Patch(p) => {
                ctx.stats.patch_tests += 1;
                let r = Ray { tmax, ..*ray };
                clip_patch(
                    &self.patches[p as usize].patch,
                    &r,
                    self.opts.tolerance,
                    query,
                    &mut ctx.clip,
                    &mut ctx.stats.clip,
                )
                .map(|h| Hit {
                    t: h.t,
                    prim: Prim::Patch(p),
                    u: h.u,
                    v: h.v,
                })
            }
            Prim::Triangle { mesh, tri } => {
                ctx.stats.triangle_tests += 1;
                let (a, b, c) = self.tri(mesh, tri);
                intersect_triangle(ray, a, b, c, tmax).map(|(t, u, v)| Hit {
                    t,
                    prim: Prim::Triangle { mesh, tri },
                    u,
                    v,
                })
            }
        }
    }
}

/// Parameters `(u, v)` of a patch, carried through its edge `from` (`0: v=0,
/// 1: u=1, 2: v=1, 3: u=0`) onto the patch sharing it as edge `to`
/// (`reversed` when the edge runs the other way there): the affine map that
/// keeps the position along the edge and turns the distance inside the first
/// patch into the distance beyond the second's edge. Points past `from` land
/// inside the second patch.
fn across_edge(uv: (f64, f64), from: u8, reversed: bool, to: u8) -> (f64, f64) {
    let (u, v) = uv;
    // Distance inside the first patch from its edge, and position along it.
    let (inward, along) = match from {
        0 => (v, u),
        2 => (1.0 - v, u),
        1 => (1.0 - u, v),
        _ => (u, v),
    };
    let s = if reversed { 1.0 - along } else { along };
    let b = -inward;
    match to {
        0 => (s, b),
        2 => (s, 1.0 - b),
        1 => (1.0 - b, s),
        _ => (b, s),
    }
}

/// Newton carried across an edge: the patch it reached, its root there, the
/// iterations, and the previous ray's root in that patch's parameters.
type Handover = (u32, PatchHit, u32, Option<(f64, f64)>);

/// Record this ray's root on patch `p` as a seed for the next ray.
fn push_seed(ctx: &mut TraceContext, p: u32, h: &PatchHit, prev: Option<(f64, f64)>) {
    ctx.cur_seeds.push((
        p,
        Seed {
            u: h.u,
            v: h.v,
            prev,
        },
    ));
}

fn triangle_bounds(m: &TriangleMesh, t: &[u32; 3]) -> Option<Aabb> {
    let n = m.positions.len();
    if t.iter().any(|&i| i as usize >= n) {
        return None;
    }
    Some(Aabb::from_points(
        t.iter().map(|&i| m.positions[i as usize]),
    ))
}

impl ExactAccel {
    /// The closest hit of one ray, with Newton seeded from `ctx.prev_seeds`
    /// and this ray's roots gathered in `ctx.cur_seeds` (the caller manages
    /// both). `origin`, for a secondary ray, is the hit it leaves from.
    /// `fan`: the ray belongs to the fan whose leaves are in
    /// `ctx.fan_leaves` (no BVH walk of its own).
    fn trace_closest(
        &self,
        ray: &Ray,
        origin: Option<&Hit>,
        fan: bool,
        ctx: &mut TraceContext,
    ) -> Option<Hit> {
        ctx.stats.rays += 1;
        ctx.handovers.clear();
        let own = match origin {
            Some(
                h @ Hit {
                    prim: Prim::Patch(p),
                    ..
                },
            ) => Some((*p, h)),
            _ => None,
        };
        // Coherence for the traversal as well (beyond the paper): the
        // primitive the previous ray of the scanline hit is tested first, so
        // the BVH walk starts with the ray already cut at that hit and skips
        // what lies behind it. The answer is the same in any order.
        // (A context reused with another accelerator may hold an index of
        // that one's: ignored.)
        let lead = ctx.prev_lead.filter(|&l| (l as usize) < self.prims.len());
        let mut best: Option<(Hit, usize)> = None;
        let br = BoxRay::new(ray);
        let test = |i: usize, tmax: f64, ctx: &mut TraceContext| match (self.prims[i], own) {
            (Prim::Patch(p), Some((o, origin))) if p == o => {
                self.own_patch(p, origin, ray, &br, tmax, Query::Closest, ctx)
            }
            _ => self.test_prim(i, ray, &br, tmax, Query::Closest, ctx),
        };
        let mut tmax = ray.tmax;
        if let Some(l) = lead {
            if let Some(h) = test(l as usize, tmax, ctx) {
                tmax = h.t;
                best = Some((h, l as usize));
            }
        }
        if fan {
            // The leaves this ray's fan reached, near first: each one whose
            // box the ray enters before its closest hit so far.
            ctx.stats.fan_rays += 1;
            ctx.stats.fan_leaves += ctx.fan_leaves.len() as u64;
            let leaves = std::mem::take(&mut ctx.fan_leaves);
            for leaf in &leaves {
                if br.interval(&leaf.bounds, ray.tmin, tmax).is_none() {
                    continue;
                }
                for &i in self.bvh.leaf_prims(leaf) {
                    if lead == Some(i) {
                        continue;
                    }
                    if let Some(h) = test(i as usize, tmax, ctx) {
                        tmax = h.t;
                        best = Some((h, i as usize));
                    }
                }
            }
            ctx.fan_leaves = leaves;
        } else {
            self.bvh.traverse(ray, tmax, |i, tmax| {
                if lead == Some(i as u32) {
                    return None;
                }
                let h = test(i, tmax, ctx)?;
                best = Some((h, i));
                Some(h.t)
            });
        }
        ctx.cur_lead = best.map(|(_, i)| i as u32);
        if lead.is_some() {
            ctx.stats.lead_tests += 1;
            if ctx.cur_lead == lead {
                ctx.stats.lead_kept += 1;
            }
        }
        best.map(|(h, _)| h)
    }
}

impl Accelerator for ExactAccel {
    fn closest_hit(&self, ray: &Ray, ctx: &mut TraceContext) -> Option<Hit> {
        // A lone ray: no seeds in, none kept.
        ctx.start_scanline();
        let h = self.trace_closest(ray, None, false, ctx);
        ctx.start_scanline();
        h
    }

    fn occluded(&self, ray: &Ray, ctx: &mut TraceContext) -> bool {
        ctx.stats.rays += 1;
        let br = BoxRay::new(ray);
        self.bvh.any(ray, |i| {
            self.test_prim(i, ray, &br, ray.tmax, Query::Any, ctx)
                .is_some()
        })
    }

    fn closest_hits(&self, rays: &[Ray], hits: &mut [Option<Hit>], ctx: &mut TraceContext) {
        // A scanline: seeds flow from each ray to the next (§4, Fig. 6).
        // Beyond the paper, runs of FAN_RAYS rays from one origin walk the
        // BVH together (the answer is the same, found with less work).
        ctx.start_scanline();
        for (rs, hs) in rays.chunks(FAN_RAYS).zip(hits.chunks_mut(FAN_RAYS)) {
            ctx.fan_leaves.clear();
            let fan = match RayFan::new(rs) {
                Some(f) => {
                    self.bvh.fan_leaves(&f, &mut ctx.fan_leaves);
                    true
                }
                None => false,
            };
            for (r, h) in rs.iter().zip(hs.iter_mut()) {
                *h = self.trace_closest(r, None, fan, ctx);
                ctx.next_ray();
            }
        }
        ctx.start_scanline();
    }

    fn closest_hit_from(&self, ray: &Ray, origin: &Hit, ctx: &mut TraceContext) -> Option<Hit> {
        // Coherent secondary rays: the previous ray on this context seeds
        // this one (the caller starts each scanline afresh); otherwise no
        // seeds at all.
        if self.opts.secondary_coherence && self.opts.method == Method::Hybrid {
            ctx.next_ray();
        } else {
            ctx.start_scanline();
        }
        self.trace_closest(ray, Some(origin), false, ctx)
    }

    fn occluded_from(&self, ray: &Ray, origin: &Hit, ctx: &mut TraceContext) -> bool {
        let Prim::Patch(own) = origin.prim else {
            return self.occluded(ray, ctx);
        };
        ctx.stats.rays += 1;
        let br = BoxRay::new(ray);
        self.bvh.any(ray, |i| match self.prims[i] {
            Prim::Patch(p) if p == own => self
                .own_patch(p, origin, ray, &br, ray.tmax, Query::Any, ctx)
                .is_some(),
            _ => self
                .test_prim(i, ray, &br, ray.tmax, Query::Any, ctx)
                .is_some(),
        })
    }

    fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        match hit.prim {
            Prim::Patch(pi) => {
                let sp = &self.patches[pi as usize];
                let p = sp.patch.eval(hit.u, hit.v);
                let n = sp.patch.normal(hit.u, hit.v);
                // Evaluation error: a few ulps of the control points' magnitude
                // per de Casteljau level, plus the ray/surface gap of the root.
                let (du, dv) = sp.patch.degree();
                let mag = sp.patch.bounds().max_abs().max(p.abs().max_element());
                let p_error =
                    4.0 * (du + dv + 2) as f64 * f64::EPSILON * mag + (ray.at(hit.t) - p).length();
                SurfaceInteraction {
                    p,
                    ng: n,
                    ns: n,
                    material: self.surface_material[sp.surface],
                    surface: Some(sp.surface),
                    uv: sp.to_surface_uv(hit.u, hit.v),
                    p_error,
                }
            }
            Prim::Triangle { mesh, tri } => {
                let (a, b, c) = self.tri(mesh, tri);
                let m = &self.meshes[mesh as usize];
                let (b1, b2) = (hit.u, hit.v);
                let b0 = 1.0 - b1 - b2;
                let p = b0 * a + b1 * b + b2 * c;
                let ng = (b - a).cross(c - a).normalize_or(DVec3::Z);
                let ns = match &m.normals {
                    Some(ns) => {
                        let t = m.triangles[tri as usize];
                        let get = |k: usize| ns.get(t[k] as usize).copied().unwrap_or(ng);
                        let s = b0 * get(0) + b1 * get(1) + b2 * get(2);
                        s.normalize_or(ng)
                    }
                    None => ng,
                };
                let mag = a.abs().max(b.abs()).max(c.abs()).max_element();
                SurfaceInteraction {
                    p,
                    ng,
                    ns,
                    material: m.material,
                    surface: None,
                    uv: (b1, b2),
                    p_error: 8.0 * f64::EPSILON * mag,
                }
            }
        }
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }

    fn memory_bytes(&self) -> usize {
        let patches: usize = self
            .patches
            .iter()
            .map(|p| std::mem::size_of::<ScenePatch>() + p.patch.homogeneous_points().len() * 32)
            .sum();
        let meshes: usize = self
            .meshes
            .iter()
            .map(|m| m.positions.len() * 24 * 2 + m.triangles.len() * 12)
            .sum();
        let grids: usize = self.grids.iter().map(|g| g.memory_bytes()).sum();
        patches
            + meshes
            + grids
            + self.prims.len() * std::mem::size_of::<Prim>()
            + self.bvh.memory_bytes()
    }
}
