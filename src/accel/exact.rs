//! The exact backend: a BVH over Bézier pieces and mesh triangles, with
//! patches intersected by Bézier clipping (or the paper's hybrid).

use super::fan::RayFan;
use super::{Accelerator, Bvh, Hit, Prim, SurfaceInteraction, TraceContext};
use crate::geometry::{Aabb, BoxRay, CameraView, Ray};
use crate::intersect::obstruction::{refined_bounds, WalkScratch};
use crate::intersect::{
    clip_patch, triangle::intersect_triangle, Hybrid, HybridScratch, NewtonOptions, NewtonVariant,
    PatchHit, Query,
};
use crate::scene::{Scene, ScenePatch, TriangleMesh};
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
    /// When the obstruction grids are built.
    pub grids: GridBuild,
    /// Which patches get grids when the backend is told a view
    /// ([`Accelerator::plan_view`]): those about this many camera rays will
    /// meet (0: every patch, as without a view).
    pub grid_min_rays: f64,
}

/// When the obstruction grids of the hybrid (and of §5 self-skip) are built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GridBuild {
    /// A patch's grid the first time a ray needs it: setup costs nothing,
    /// and patches no ray reaches never get one.
    OnFirstUse,
    /// Every grid at setup, in parallel (the paper's preprocessing; for
    /// timing the trace apart from the build).
    AtSetup,
}

impl Default for ExactOptions {
    /// The hybrid with full Newton at the paper's tolerance 1e-4, §5
    /// self-skip, coherent secondary rays and tight patch boxes: what every
    /// command uses unless told otherwise.
    fn default() -> Self {
        ExactOptions {
            method: Method::Hybrid,
            tolerance: 1e-4,
            self_skip: true,
            newton: NewtonVariant::Full,
            max_iterations: 8,
            secondary_coherence: true,
            tight_bounds: true,
            grids: GridBuild::OnFirstUse,
            grid_min_rays: GRID_MIN_RAYS,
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
    /// The hybrid's grids and neighbours (§3–§5), when the hybrid or §5
    /// self-skip needs them.
    hybrid: Option<Hybrid>,
}

/// Rays of a scanline that walk the BVH together as one fan: more share a
/// walk, but each then tests the boxes of more leaves it may not enter.
pub const FAN_RAYS: usize = 32;

/// A patch's obstruction grid pays for its build once about this many
/// camera rays (as [`CameraView::expected_rays`] counts them from its box)
/// meet the patch; fewer, and clipping each ray is cheaper (see
/// [`Accelerator::plan_view`]). Measured on a field of 1,000 teapots (1024²,
/// 1 spp: fastest with no grid at all) and on the paper's scenes (512²,
/// 4 spp, depth 3: as fast as with every grid up to 2,048).
pub const GRID_MIN_RAYS: f64 = 1024.0;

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
        let hybrid = (opts.method == Method::Hybrid || opts.self_skip).then(|| {
            let newton = NewtonOptions {
                variant: opts.newton,
                max_iterations: opts.max_iterations,
                tolerance: opts.tolerance,
            };
            let hybrid = Hybrid::new(scene, newton, opts.method == Method::Hybrid);
            if opts.grids == GridBuild::AtSetup {
                hybrid.build_all_grids(&scene.patches);
            }
            hybrid
        });
        ExactAccel {
            hybrid,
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

    /// Build every obstruction grid not built yet, in parallel (none when
    /// neither the hybrid nor self-skip is on).
    pub fn build_all_grids(&self) {
        if let Some(h) = &self.hybrid {
            h.build_all_grids(&self.patches);
        }
    }

    /// What the accelerator holds, part by part.
    pub fn memory(&self) -> MemoryReport {
        use std::mem::size_of;
        let patches = self
            .patches
            .iter()
            .map(|p| size_of::<ScenePatch>() + p.patch.homogeneous_points().len() * 32)
            .sum::<usize>()
            + self.surface_material.len() * size_of::<usize>();
        let meshes = self
            .meshes
            .iter()
            .map(|m| {
                size_of::<TriangleMesh>()
                    + m.positions.len() * size_of::<DVec3>()
                    + m.normals
                        .as_ref()
                        .map_or(0, |n| n.len() * size_of::<DVec3>())
                    + m.triangles.len() * size_of::<[u32; 3]>()
            })
            .sum();
        let bvh = self.prims.len() * size_of::<Prim>() + self.bvh.memory_bytes();
        let (mut grids, mut built, mut pieces, mut voxels) = (0, 0, 0, 0);
        if let Some(h) = &self.hybrid {
            grids = h.memory_bytes();
            for (_, g) in h.built_grids() {
                built += 1;
                pieces += g.sub_patch_count();
                voxels += g.voxel_count();
            }
        }
        MemoryReport {
            patches,
            meshes,
            bvh,
            grids,
            patch_count: self.patches.len(),
            grids_built: built,
            pieces,
            voxels,
        }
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
                let mut work = WalkScratch {
                    clip: &mut ctx.clip,
                    clip_stats: &mut ctx.stats.clip,
                    counters: &mut ctx.stats.grid,
                };
                let ray = Ray {
                    tmax,
                    ..*traced.ray
                };
                let own = (origin.u, origin.v);
                let h = hybrid.closest_from_own_root(
                    &self.patches,
                    p,
                    own,
                    &ray,
                    &traced.br,
                    &mut work,
                );
                if ctx.stats.grid.sub_clips == before {
                    ctx.stats.self_avoided += 1;
                }
                h.map(|h| patch_hit(p, h))
            }
            _ => self.test_prim(self.prim_of_patch(p), traced, tmax, ctx),
        }
    }

    /// Index in `prims` of patch `p` (patches come first, in order).
    #[inline]
    fn prim_of_patch(&self, p: u32) -> usize {
        p as usize
    }

    /// Primitive `i` against the traced ray, up to `tmax`.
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
                        let mut scratch = HybridScratch {
                            coherence: &mut ctx.coherence,
                            walk: WalkScratch {
                                clip: &mut ctx.clip,
                                clip_stats: &mut ctx.stats.clip,
                                counters: &mut ctx.stats.grid,
                            },
                            stats: &mut ctx.stats.hybrid,
                        };
                        let br = &traced.br;
                        hybrid.closest_on_patch(&self.patches, p, ray, br, tmax, &mut scratch)
                    }
                    _ => clip_patch(
                        &self.patches[p as usize].patch,
                        &Ray { tmax, ..*ray },
                        self.opts.tolerance,
                        traced.query,
                        &mut ctx.clip,
                        &mut ctx.stats.clip,
                    ),
                }
                .map(|h| patch_hit(p, h))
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

/// A ray being traced: the ray, prepared for box tests (once per ray, not
/// once per primitive), and what it asks for.
struct Traced<'a> {
    ray: &'a Ray,
    br: BoxRay,
    query: Query,
}

impl<'a> Traced<'a> {
    #[inline]
    fn new(ray: &'a Ray, query: Query) -> Self {
        Traced {
            ray,
            br: BoxRay::new(ray),
            query,
        }
    }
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
        ctx.coherence.start_ray();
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
        let traced = Traced::new(ray, Query::Closest);
        let br = &traced.br;
        let test = |i: usize, tmax: f64, ctx: &mut TraceContext| match (self.prims[i], own) {
            (Prim::Patch(p), Some((o, origin))) if p == o => {
                self.own_patch(p, origin, &traced, tmax, ctx)
            }
            _ => self.test_prim(i, &traced, tmax, ctx),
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
        let traced = Traced::new(ray, Query::Any);
        self.bvh
            .any(ray, |i| self.test_prim(i, &traced, ray.tmax, ctx).is_some())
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
        let traced = Traced::new(ray, Query::Any);
        self.bvh.any(ray, |i| {
            match self.prims[i] {
                Prim::Patch(p) if p == own => self.own_patch(p, origin, &traced, ray.tmax, ctx),
                _ => self.test_prim(i, &traced, ray.tmax, ctx),
            }
            .is_some()
        })
    }

    /// Grids only for patches about [`ExactOptions::grid_min_rays`] camera
    /// rays or more will meet; the others are clipped (both for the hybrid
    /// and for the §5 self-test).
    fn plan_view(&self, view: &CameraView) {
        let min = self.opts.grid_min_rays;
        if let Some(h) = &self.hybrid {
            h.plan_grids(|p| {
                min <= 0.0 || view.expected_rays(&self.patches[p].patch.bounds()) >= min
            });
        }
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
        self.memory().total()
    }
}

/// The bytes an [`ExactAccel`] holds, part by part, and what its grids hold.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MemoryReport {
    /// The Bézier pieces (control points and bookkeeping).
    pub patches: usize,
    /// Plain triangle meshes.
    pub meshes: usize,
    /// The BVH and its primitive list.
    pub bvh: usize,
    /// The hybrid's obstruction grids built so far, their slots, and the
    /// per-patch gaps and edge matches.
    pub grids: usize,
    /// Bézier pieces in the accelerator.
    pub patch_count: usize,
    /// Grids built so far.
    pub grids_built: usize,
    /// Flat sub-patches in those grids.
    pub pieces: usize,
    /// Voxels in those grids.
    pub voxels: usize,
}

impl MemoryReport {
    /// All of it.
    pub fn total(&self) -> usize {
        self.patches + self.meshes + self.bvh + self.grids
    }

    /// Bytes per Bézier piece of everything but the plain meshes (0 for a
    /// scene without patches).
    pub fn per_patch(&self) -> f64 {
        if self.patch_count == 0 {
            0.0
        } else {
            (self.patches + self.bvh + self.grids) as f64 / self.patch_count as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{load_scene, LoadOptions};

    fn teapot() -> Scene {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/teapot.bpt");
        load_scene(&p, &LoadOptions::default()).unwrap()
    }

    /// The memory count follows what is held: a mesh's normals only when it
    /// has them, and the hybrid's grids, gaps and neighbour lists on top of
    /// pure clipping's geometry and BVH.
    #[test]
    fn memory_counts_what_is_held() {
        let mut scene = teapot();
        let n = 1000;
        scene.meshes.push(TriangleMesh {
            name: "strip".into(),
            positions: (0..n)
                .map(|i| DVec3::new(i as f64, 0.0, (i % 2) as f64))
                .collect(),
            normals: None,
            triangles: (0..n as u32 - 2).map(|i| [i, i + 1, i + 2]).collect(),
            material: 0,
        });
        let clip = ExactOptions {
            method: Method::Clip,
            self_skip: false,
            ..ExactOptions::default()
        };
        let bare = ExactAccel::new(&scene, clip).memory_bytes();
        scene.meshes[0].normals = Some(vec![DVec3::Z; n]);
        let with_normals = ExactAccel::new(&scene, clip).memory_bytes();
        assert_eq!(with_normals - bare, n * 24);
        let hybrid = ExactAccel::new(&scene, ExactOptions::default());
        // Before any ray: the slots, one f64 gap and four optional edge
        // matches per patch.
        let patches = scene.patches.len();
        let slot = std::mem::size_of::<
            std::sync::OnceLock<Box<crate::intersect::obstruction::ObstructionGrid>>,
        >();
        let per_patch = slot + 8 + std::mem::size_of::<crate::scene::topology::Neighbours>();
        // And one bit per patch for the plan of which grids rays may use.
        let plan = patches.div_ceil(64) * 8;
        assert_eq!(
            hybrid.memory_bytes() - with_normals,
            patches * per_patch + plan
        );
        assert_eq!(hybrid.memory().grids_built, 0);
        // Then every grid, as built on its own.
        hybrid.build_all_grids();
        let grids: usize = scene
            .patches
            .iter()
            .map(|p| crate::intersect::obstruction::ObstructionGrid::build(&p.patch).memory_bytes())
            .sum();
        assert_eq!(hybrid.memory().grids_built, patches);
        assert_eq!(
            hybrid.memory_bytes() - with_normals,
            grids + patches * per_patch + plan
        );
    }
}
