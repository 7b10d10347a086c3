//! One object's exact geometry: its Bézier pieces and triangles in its own
//! space, the BVH over them, and the hybrid's grids; how a ray (already in
//! that space) is traced through it.

use super::{ExactOptions, GridBuild, Method, PATCH_COST};
use crate::accel::bvh::FanLeaf;
use crate::accel::fan::Pencil;
use crate::accel::texcoord::{surface_frame, triangle_texture_frame};
use crate::accel::{Bvh, Hit, Prim, SurfaceInteraction, TraceContext};
use crate::geometry::{Aabb, BoxRay, CameraView, Ray};
use crate::intersect::obstruction::{refined_bounds, refined_bounds_and_slab, PatchSlab};
use crate::intersect::{
    clip_patch_leaving, clip_patch_trimmed, newton,
    triangle::{intersect_triangle_edges, TriangleEdges},
    Hybrid, NewtonOptions, NewtonOutcome, PatchHit, Query, RayFrame,
};
use crate::scene::{ScenePatch, SurfaceInfo, TriangleMesh};
use glam::{DAffine2, DVec2, DVec3};
use rayon::prelude::*;

/// Keep the patch and root that blocked a shadow ray (for the next one's
/// Newton, see `ExactAccel::any_hit`); triangles are not kept.
fn note_blocker(ctx: &mut TraceContext, h: &Hit) {
    if let Prim::Patch(p) = h.prim {
        ctx.shadow_found = Some((p, h.u, h.v));
    }
}

/// The geometry of one object and the structures that trace it.
pub(super) struct ObjectAccel {
    pub patches: Vec<ScenePatch>,
    /// Material of each of the object's surfaces.
    pub surface_material: Vec<usize>,
    /// Each surface's map from `(u, v)` to texture coordinates; empty when
    /// no surface is textured (see [`crate::accel::texcoord::surface_maps`]).
    pub uv_to_st: Vec<DAffine2>,
    pub meshes: Vec<TriangleMesh>,
    pub prims: Vec<Prim>,
    pub bvh: Bvh,
    pub bounds: Aabb,
    pub opts: ExactOptions,
    /// The hybrid's grids and neighbours (§3–§5), when the hybrid or §5
    /// self-skip needs them.
    pub hybrid: Option<Hybrid>,
    /// Each patch's slab box, for the hybrid (empty otherwise): a ray that
    /// enters the box of a patch without a grid but misses its slab box
    /// needs no clipping.
    pub slabs: Vec<PatchSlab>,
    /// Each triangle primitive's first vertex and edges, in `prims` order
    /// after the patches (72 bytes a triangle, read by every test instead
    /// of three indexed vertices).
    pub triangles: Vec<TriangleEdges>,
}

/// A ray being traced through one object: the ray in the object's space,
/// prepared for box tests (once per ray, not once per primitive), and what
/// it asks for.
pub(super) struct Traced<'a> {
    pub ray: &'a Ray,
    pub br: BoxRay,
    pub query: Query,
}

impl<'a> Traced<'a> {
    #[inline]
    pub fn new(ray: &'a Ray, query: Query) -> Self {
        Traced {
            ray,
            br: BoxRay::new(ray),
            query,
        }
    }
}

/// How a closest-hit trace of one object starts: the root a secondary ray
/// leaves from on this object (patch and hit), the primitive to test first,
/// and whether the fan's leaves stand in for the BVH walk.
#[derive(Clone, Copy, Default)]
pub(super) struct Start<'a> {
    pub own: Option<(u32, &'a Hit)>,
    pub lead: Option<u32>,
    pub fan: bool,
}

impl ObjectAccel {
    /// The object of `patches` (their surfaces' materials in
    /// `surface_material`) and plain `meshes`.
    pub fn new(
        patches: Vec<ScenePatch>,
        surfaces: &[SurfaceInfo],
        meshes: Vec<TriangleMesh>,
        opts: ExactOptions,
    ) -> Self {
        let mut prims = Vec::new();
        let mut boxes = Vec::new();
        // Patch boxes from refined nets: far tighter around the surface than
        // the net's own box, so fewer rays reach a patch test; for the
        // hybrid, slab boxes from the same refinement.
        let hybrid_slabs = opts.method == Method::Hybrid;
        let boxes_and_slabs: Vec<(Aabb, Option<PatchSlab>)> = patches
            .par_iter()
            .map(|p| {
                if hybrid_slabs {
                    let (tight, slab) = refined_bounds_and_slab(&p.patch);
                    let b = if opts.tight_bounds {
                        tight
                    } else {
                        p.patch.bounds()
                    };
                    (b, Some(slab))
                } else if opts.tight_bounds {
                    (refined_bounds(&p.patch), None)
                } else {
                    (p.patch.bounds(), None)
                }
            })
            .collect();
        let (patch_boxes, slabs): (Vec<Aabb>, Vec<Option<PatchSlab>>) =
            boxes_and_slabs.into_iter().unzip();
        let slabs: Vec<PatchSlab> = slabs.into_iter().flatten().collect();
        for (i, b) in patch_boxes.into_iter().enumerate() {
            prims.push(Prim::Patch(i as u32));
            boxes.push(b);
        }
        let mut triangles = Vec::new();
        for (mi, m) in meshes.iter().enumerate() {
            for (ti, t) in m.triangles.iter().enumerate() {
                let Some(b) = triangle_bounds(m, t) else {
                    continue;
                };
                prims.push(Prim::Triangle {
                    mesh: mi as u32,
                    tri: ti as u32,
                });
                boxes.push(b);
                let p = t.map(|k| m.positions[k as usize]);
                triangles.push(TriangleEdges::new(p[0], p[1], p[2]));
            }
        }
        let bvh = Bvh::build(&boxes, 2, PATCH_COST);
        let bounds = boxes.iter().fold(Aabb::EMPTY, |a, b| a.union(*b));
        let hybrid = (opts.method == Method::Hybrid || opts.self_skip).then(|| {
            let newton = NewtonOptions {
                variant: opts.newton,
                max_iterations: opts.max_iterations,
                tolerance: opts.tolerance,
            };
            let hybrid = Hybrid::new(&patches, newton, opts.method == Method::Hybrid);
            if opts.grids == GridBuild::AtSetup {
                hybrid.build_all_grids(&patches);
            }
            hybrid
        });
        ObjectAccel {
            hybrid,
            slabs,
            triangles,
            surface_material: surfaces.iter().map(|s| s.material).collect(),
            uv_to_st: Vec::new(),
            patches,
            meshes,
            prims,
            bvh,
            bounds,
            opts,
        }
    }

    /// Let rays use the grid of patch `p` where `keep(p)`.
    pub fn plan_grids(&self, keep: impl Fn(usize) -> bool + Sync) {
        if let Some(h) = &self.hybrid {
            h.plan_grids(keep);
        }
    }

    /// Grids for the patches about `min` camera rays or more of `view` will
    /// meet, the object placed by `to_world` (its own space is the world's
    /// when `None`).
    pub fn plan_for_view(&self, view: &CameraView, min: f64) {
        self.plan_grids(|p| {
            min <= 0.0 || view.expected_rays(&self.patches[p].patch.bounds()) >= min
        });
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

    /// The closest hit of `traced` in this object before `tmax` (with
    /// Newton seeded from `ctx.coherence` in its current scope), and the
    /// index in `prims` of what it struck.
    pub fn trace_closest(
        &self,
        traced: &Traced,
        tmax: f64,
        start: Start,
        ctx: &mut TraceContext,
    ) -> Option<(Hit, u32)> {
        let ray = traced.ray;
        let br = &traced.br;
        let test = |i: usize, tmax: f64, ctx: &mut TraceContext| match (self.prims[i], start.own) {
            (Prim::Patch(p), Some((o, origin))) if p == o => {
                self.own_patch(p, origin, traced, tmax, ctx)
            }
            _ => self.test_prim(i, traced, tmax, ctx),
        };
        let mut best: Option<(Hit, u32)> = None;
        let mut tmax = tmax;
        // Coherence for the traversal as well (beyond the paper): the
        // primitive the previous ray of the scanline hit is tested first, so
        // the BVH walk starts with the ray already cut at that hit and skips
        // what lies behind it. The answer is the same in any order.
        let lead = start.lead.filter(|&l| (l as usize) < self.prims.len());
        if let Some(l) = lead {
            if let Some(h) = test(l as usize, tmax, ctx) {
                tmax = h.t;
                best = Some((h, l));
            }
        }
        if start.fan {
            // The leaves this ray's fan reached, near first: each one whose
            // box the ray enters before its closest hit so far.
            ctx.stats.fan_rays += 1;
            ctx.stats.fan_leaves += ctx.fan_leaves.len() as u64;
            let leaves: Vec<FanLeaf> = std::mem::take(&mut ctx.fan_leaves);
            // The plane of the fan's pencil this ray lies in: leaves whose
            // boxes it does not meet are passed without a box test.
            let plane = ctx.fan_pencil.map_or(f64::NAN, |p| p.coordinate(ray.d));
            let mut beside = 0;
            for leaf in &leaves {
                if !Pencil::may_hold(leaf.pencil, plane) {
                    beside += 1;
                    continue;
                }
                if br.interval(&leaf.bounds, ray.tmin, tmax).is_none() {
                    continue;
                }
                for &i in self.bvh.leaf_prims(leaf) {
                    if lead == Some(i) {
                        continue;
                    }
                    if let Some(h) = test(i as usize, tmax, ctx) {
                        tmax = h.t;
                        best = Some((h, i));
                    }
                }
            }
            ctx.stats.fan_box_tests += (leaves.len() - beside) as u64;
            ctx.fan_leaves = leaves;
        } else {
            self.bvh.traverse(ray, tmax, |i, tmax| {
                if lead == Some(i as u32) {
                    return None;
                }
                let h = test(i, tmax, ctx)?;
                best = Some((h, i as u32));
                Some(h.t)
            });
        }
        best
    }

    /// Whether anything of this object lies on `traced` before `tmax`; with
    /// `own`, the patch and hit a shadow ray leaves from.
    pub fn occluded(
        &self,
        traced: &Traced,
        tmax: f64,
        own: Option<(u32, &Hit)>,
        ctx: &mut TraceContext,
    ) -> bool {
        let ray = Ray {
            tmax,
            ..*traced.ray
        };
        // The patch the ray leaves from is tested last, if the walk reaches
        // it and nothing else blocks the ray: its self-test costs the most
        // (a root at the very start of the ray), and any occluder found
        // first makes it needless. The answer is the same in any order.
        let mut own_reached = false;
        let blocked = self.bvh.any(&ray, |i| match (self.prims[i], own) {
            (Prim::Patch(p), Some((o, _))) if p == o => {
                own_reached = true;
                false
            }
            _ => self
                .test_prim(i, traced, tmax, ctx)
                .map(|h| note_blocker(ctx, &h))
                .is_some(),
        });
        match own {
            Some((o, origin)) if !blocked && own_reached => self
                .own_patch(o, origin, traced, tmax, ctx)
                .map(|h| note_blocker(ctx, &h))
                .is_some(),
            _ => blocked,
        }
    }

    /// A root of patch `p` on `ray` within `(ray.tmin, ray.tmax)` by Newton
    /// from `start` alone (no claim that it is the closest): for a shadow
    /// ray, proof that it is blocked.
    pub fn newton_any(&self, p: u32, ray: &Ray, start: (f64, f64)) -> Option<PatchHit> {
        let sp = self.patches.get(p as usize)?;
        let newton_opts = NewtonOptions {
            variant: self.opts.newton,
            max_iterations: self.opts.max_iterations,
            tolerance: self.opts.tolerance,
        };
        let frame = RayFrame::new(ray);
        match newton(&sp.patch, &frame, start, &newton_opts) {
            NewtonOutcome::Converged(h, _)
                if h.t > ray.tmin
                    && h.t < ray.tmax
                    && sp.trim_test().is_none_or(|t| t.contains(h.u, h.v)) =>
            {
                Some(h)
            }
            _ => None,
        }
    }

    /// A secondary ray against the patch it leaves from: the §5 grid walk
    /// when self-skip is on, the ordinary patch test otherwise; counted as a
    /// self test either way (Table 3), and as avoided when the walk clipped
    /// nothing.
    fn own_patch(
        &self,
        p: u32,
        origin: &Hit,
        traced: &Traced,
        tmax: f64,
        ctx: &mut TraceContext,
    ) -> Option<Hit> {
        ctx.stats.self_calls += 1;
        match &self.hybrid {
            Some(hybrid) if self.opts.self_skip && hybrid.grid_allowed(p) => {
                ctx.stats.patch_tests += 1;
                let before = ctx.stats.grid.sub_clips;
                let mut work = ctx.walk_scratch();
                let ray = Ray {
                    tmax,
                    ..*traced.ray
                };
                let own = (origin.u, origin.v);
                let h = hybrid.from_own_root(
                    &self.patches,
                    p,
                    own,
                    &ray,
                    &traced.br,
                    traced.query,
                    &mut work,
                );
                if ctx.stats.grid.sub_clips == before {
                    ctx.stats.self_avoided += 1;
                }
                h.map(|h| patch_hit(p, h))
            }
            // No grid: a cone over the whole patch may still prove the ray
            // leaves it for good (§5's skip at the patch's scale).
            Some(hybrid)
                if self.opts.self_skip && hybrid.leaves_once(&self.patches, p, traced.ray.d) =>
            {
                ctx.stats.self_avoided += 1;
                None
            }
            // No grid and no proof at the patch's scale: clip, dropping
            // the boxes that hold only the root the ray leaves from.
            Some(_) if self.opts.self_skip => {
                ctx.stats.patch_tests += 1;
                let leaving = Some((origin.u, origin.v));
                self.clip_patch(p, traced.ray, tmax, traced.query, leaving, ctx)
                    .map(|h| patch_hit(p, h))
            }
            _ => self.test_prim(self.prim_of_patch(p), traced, tmax, ctx),
        }
    }

    /// Whether `ray` provably misses the slab box of patch `p` within
    /// `(ray.tmin, tmax)` (false without slab boxes).
    #[inline]
    fn slab_misses(&self, p: u32, ray: &Ray, tmax: f64) -> bool {
        self.slabs
            .get(p as usize)
            .is_some_and(|s| s.misses(&self.patches[p as usize].patch, ray, ray.tmin, tmax))
    }

    /// Index in `prims` of patch `p` (patches come first, in order).
    #[inline]
    fn prim_of_patch(&self, p: u32) -> usize {
        p as usize
    }

    /// Primitive `i` against the traced ray, up to `tmax`.
    #[inline]
    fn test_prim(
        &self,
        i: usize,
        traced: &Traced,
        tmax: f64,
        ctx: &mut TraceContext,
    ) -> Option<Hit> {
        let ray = traced.ray;
        match self.prims[i] {
            Prim::Patch(p) => {
                ctx.stats.patch_tests += 1;
                match &self.hybrid {
                    Some(hybrid)
                        if self.opts.method == Method::Hybrid
                            && traced.query == Query::Closest
                            && hybrid.grid_allowed(p) =>
                    {
                        let mut scratch = ctx.hybrid_scratch();
                        let br = &traced.br;
                        hybrid.closest_on_patch(&self.patches, p, ray, br, tmax, &mut scratch)
                    }
                    // A shadow ray: the grid's slab boxes rule out most of
                    // the patch, and the walk stops at the first root.
                    Some(hybrid)
                        if self.opts.method == Method::Hybrid
                            && traced.query == Query::Any
                            && hybrid.grid_allowed(p) =>
                    {
                        let mut work = ctx.walk_scratch();
                        hybrid.any_on_patch(&self.patches, p, ray, &traced.br, tmax, &mut work)
                    }
                    // No grid: its slab box first (most rays that reach a
                    // patch this way pass beside it), then clipping.
                    _ if self.slab_misses(p, ray, tmax) => {
                        ctx.stats.slab_culled += 1;
                        None
                    }
                    // A shadow ray needs any root, not the closest: Newton
                    // from the patch's centre finds one for some blocked
                    // rays at a fraction of a clip's cost (on a field of
                    // 1,000 teapots at 512², 14,848 of 422,991 clips, 2.2%
                    // of the instructions).
                    Some(_) if self.opts.method == Method::Hybrid && traced.query == Query::Any => {
                        match self.newton_any(p, &Ray { tmax, ..*ray }, (0.5, 0.5)) {
                            Some(h) => {
                                ctx.stats.newton_blocked += 1;
                                Some(h)
                            }
                            None => self.clip_patch(p, ray, tmax, traced.query, None, ctx),
                        }
                    }
                    _ => self.clip_patch(p, ray, tmax, traced.query, None, ctx),
                }
                .map(|h| patch_hit(p, h))
            }
            Prim::Triangle { mesh, tri } => {
                ctx.stats.triangle_tests += 1;
                let edges = &self.triangles[i - self.patches.len()];
                intersect_triangle_edges(ray, edges, tmax).map(|(t, u, v)| Hit {
                    t,
                    prim: Prim::Triangle { mesh, tri },
                    u,
                    v,
                })
            }
            // Placed patches are the instancing level's, never an object's.
            Prim::Placed { .. } => None,
        }
    }

    /// Patch `p` against `ray` within `(ray.tmin, tmax)` by Bézier clipping of
    /// the whole patch; `leaving`: the `(u, v)` of the root on it the ray
    /// leaves from (see [`clip_patch_leaving`]).
    #[inline]
    fn clip_patch(
        &self,
        p: u32,
        ray: &Ray,
        tmax: f64,
        query: Query,
        leaving: Option<(f64, f64)>,
        ctx: &mut TraceContext,
    ) -> Option<PatchHit> {
        let sp = &self.patches[p as usize];
        let ray = Ray { tmax, ..*ray };
        let (tol, scratch, stats) = (self.opts.tolerance, &mut ctx.clip, &mut ctx.stats.clip);
        match leaving {
            Some(uv) => clip_patch_leaving(
                &sp.patch,
                (0.0, 1.0, 0.0, 1.0),
                sp.trim_test(),
                uv,
                &ray,
                tol,
                query,
                scratch,
                stats,
            ),
            None => {
                let whole = (0.0, 1.0, 0.0, 1.0);
                clip_patch_trimmed(
                    &sp.patch,
                    whole,
                    sp.trim_test(),
                    &ray,
                    tol,
                    query,
                    scratch,
                    stats,
                )
            }
        }
    }

    /// Full surface data for a hit on this object, in its own space
    /// (`surface` numbered within the object).
    pub fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        match hit.prim {
            Prim::Patch(pi) | Prim::Placed { prim: pi, .. } => {
                let sp = &self.patches[pi as usize];
                // One evaluation for the point, its tangents and normal.
                let (p, du, dv, n) = sp.patch.point_and_normal(hit.u, hit.v);
                let uv = sp.to_surface_uv(hit.u, hit.v);
                // Texture coordinates only where a textured material needs them.
                let (st, dpds, dpdt) = match self.uv_to_st.get(sp.surface) {
                    Some(map) => {
                        let du = du / (sp.u_range.1 - sp.u_range.0);
                        let dv = dv / (sp.v_range.1 - sp.v_range.0);
                        surface_frame(map, uv, du, dv)
                    }
                    None => (DVec2::ZERO, DVec3::ZERO, DVec3::ZERO),
                };
                // Evaluation error: a few ulps of the control points' magnitude
                // per de Casteljau level, plus the ray/surface gap of the root.
                let (du, dv) = sp.patch.degree();
                // (The magnitude bound, not the control points' bounds: it
                // is stored, and at least their largest coordinate.)
                let mag = sp.patch.magnitude_bound().max(p.abs().max_element());
                let p_error =
                    4.0 * (du + dv + 2) as f64 * f64::EPSILON * mag + (ray.at(hit.t) - p).length();
                SurfaceInteraction {
                    p,
                    ng: n,
                    ns: n,
                    material: self.surface_material[sp.surface],
                    surface: Some(sp.surface),
                    uv,
                    p_error,
                    st,
                    dpds,
                    dpdt,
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
                let (st, dpds, dpdt) = mesh_frame(m, tri as usize, [a, b, c], b1, b2, ns);
                SurfaceInteraction {
                    p,
                    ng,
                    ns,
                    material: m.material,
                    surface: None,
                    uv: (b1, b2),
                    p_error: 8.0 * f64::EPSILON * mag,
                    st,
                    dpds,
                    dpdt,
                }
            }
        }
    }
}

/// Texture coordinates and `∂P/∂s`, `∂P/∂t` at barycentrics `(b1, b2)` of
/// triangle `tri` (corners `p`) of `m`, whose shading normal there is `ns`.
fn mesh_frame(
    m: &TriangleMesh,
    tri: usize,
    p: [DVec3; 3],
    b1: f64,
    b2: f64,
    ns: DVec3,
) -> (DVec2, DVec3, DVec3) {
    let corners = m.triangles[tri].map(|k| k as usize);
    let gather = |v: Option<&Vec<DVec2>>| {
        let v = v?;
        let [a, b, c] = corners.map(|k| v.get(k).copied());
        Some([a?, b?, c?])
    };
    let st = gather(m.texcoords.as_ref());
    let tangents = m.tangents.as_ref().and_then(|t| {
        let [a, b, c] = corners.map(|k| t.get(k).copied());
        Some([a?, b?, c?])
    });
    triangle_texture_frame(p, st, tangents, b1, b2, ns)
}

/// The hit record of a root on patch `p`.
#[inline]
fn patch_hit(p: u32, h: PatchHit) -> Hit {
    Hit {
        t: h.t,
        prim: Prim::Patch(p),
        u: h.u,
        v: h.v,
    }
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
