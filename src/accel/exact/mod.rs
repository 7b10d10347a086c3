//! The exact backend: a BVH over the scene's Bézier pieces and mesh
//! triangles, patches intersected by Bézier clipping or the paper's hybrid;
//! objects placed more than once are stored once and traced through a BVH
//! over their placements (Embree's two-level scenes are the model).
//!
//! `object` holds one object's geometry and its traversal, `memory` the
//! report of what is held; a placement's maps between world and object space
//! are `super::instance`'s.

mod memory;
mod object;
#[cfg(test)]
mod tests;

pub use memory::MemoryReport;

use super::fan::RayFan;
use super::instance::Instance;
use super::texcoord::surface_maps;
use super::{Accelerator, Bvh, Hit, Prim, SurfaceInteraction, TraceContext};
use crate::geometry::{Aabb, CameraView, Ray};
use crate::intersect::{NewtonVariant, Query};
use crate::scene::{Scene, ScenePatch, TriangleMesh};
use glam::DVec3;
use object::{ObjectAccel, Start, Traced};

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
    /// The scene's own geometry, in world space.
    world: ObjectAccel,
    /// The instanced objects, each in its own space.
    objects: Vec<ObjectAccel>,
    /// Every placement of every instanced object, object by object.
    instances: Vec<Instance>,
    /// A BVH over the placements' world boxes (empty without instances).
    top: Bvh,
    bounds: Aabb,
    opts: ExactOptions,
}

/// Rays of a scanline that walk the BVH together as one fan: more share a
/// walk, but each then tests the boxes of more leaves it may not enter.
pub const FAN_RAYS: usize = 32;

/// A patch's obstruction grid pays for its build once about this many
/// camera rays (as [`CameraView::expected_rays`] counts them from its box)
/// meet the patch; fewer, and clipping each ray is cheaper (see
/// [`Accelerator::plan_view`]). Measured on fields of 100 and 1,000 teapots
/// (1024², 1 spp, depth 1: 512 is 0.93-0.94x the time of 1,024, 256 is
/// 1.06x, 128 1.4x) and on the paper's scenes (512², 4 spp, depth 3: the
/// same time from 512 to 2,048).
pub const GRID_MIN_RAYS: f64 = 512.0;

/// Give the world and each instanced object its surfaces' texture maps
/// (where a surface's material is textured).
fn texture_maps(scene: &Scene, world: &mut ObjectAccel, objects: &mut [ObjectAccel]) {
    world.uv_to_st = surface_maps(&scene.surfaces, &scene.materials);
    for (o, object) in scene.instanced.iter().zip(objects) {
        object.uv_to_st = surface_maps(&o.surfaces, &scene.materials);
    }
}

/// The world's own patch and hit a secondary ray leaves from, if it leaves
/// from one.
fn own_patch(origin: Option<&Hit>) -> Option<(u32, &Hit)> {
    match origin {
        Some(
            h @ Hit {
                prim: Prim::Patch(p),
                ..
            },
        ) => Some((*p, h)),
        _ => None,
    }
}

/// The object's patch and hit a secondary ray leaves from, if it leaves
/// from placement `instance`.
fn own_in_placement(origin: Option<&Hit>, instance: u32) -> Option<(u32, &Hit)> {
    match origin {
        Some(
            h @ Hit {
                prim: Prim::Placed { instance: i, prim },
                ..
            },
        ) if *i == instance => Some((*prim, h)),
        _ => None,
    }
}

/// Patch tests cost about this many box tests (for the SAH).
const PATCH_COST: f64 = 40.0;

/// Placements cost about this many box tests (the object's BVH behind).
const INSTANCE_COST: f64 = 20.0;

impl ExactAccel {
    /// Build the accelerator (copies the scene's geometry). Obstruction
    /// grids are built as [`ExactOptions::grids`] says.
    pub fn new(scene: &Scene, opts: ExactOptions) -> Self {
        let mut world = ObjectAccel::new(
            scene.patches.clone(),
            &scene.surfaces,
            scene.meshes.clone(),
            opts,
        );
        let mut objects: Vec<ObjectAccel> = scene
            .instanced
            .iter()
            .map(|o| ObjectAccel::new(o.patches.clone(), &o.surfaces, Vec::new(), opts))
            .collect();
        texture_maps(scene, &mut world, &mut objects);
        Self::assemble(scene, world, objects, opts)
    }

    /// [`ExactAccel::new`] taking the geometry out of `scene` instead of
    /// copying it: its Bézier pieces, its meshes and its instanced objects'
    /// pieces are moved into the accelerator and left empty in `scene`
    /// (surface records, materials, lights, camera and placements stay).
    /// For a caller that traces through the accelerator alone, as the
    /// renderer does: a large scene is then held once, not twice.
    ///
    /// ```
    /// use glam::DVec3;
    /// use patchtrace::accel::{Accelerator, ExactAccel, ExactOptions};
    /// use patchtrace::scene::Scene;
    /// use patchtrace::surface::RationalBezierPatch;
    /// let p = RationalBezierPatch::from_points(1, 1, &[DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::ONE]).unwrap();
    /// let mut scene = Scene::from_patches(vec![p]);
    /// let accel = ExactAccel::from_scene(&mut scene, ExactOptions::default());
    /// assert!(scene.patches.is_empty() && !accel.bounds().is_empty());
    /// ```
    pub fn from_scene(scene: &mut Scene, opts: ExactOptions) -> Self {
        let mut world = ObjectAccel::new(
            std::mem::take(&mut scene.patches),
            &scene.surfaces,
            std::mem::take(&mut scene.meshes),
            opts,
        );
        let mut objects: Vec<ObjectAccel> = scene
            .instanced
            .iter_mut()
            .map(|o| {
                ObjectAccel::new(
                    std::mem::take(&mut o.patches),
                    &o.surfaces,
                    Vec::new(),
                    opts,
                )
            })
            .collect();
        texture_maps(scene, &mut world, &mut objects);
        Self::assemble(scene, world, objects, opts)
    }

    /// The top level over the world's own geometry and the placements.
    fn assemble(
        scene: &Scene,
        world: ObjectAccel,
        objects: Vec<ObjectAccel>,
        opts: ExactOptions,
    ) -> Self {
        let mut instances = Vec::new();
        for (k, o) in scene.instanced.iter().enumerate() {
            if objects[k].bounds.is_empty() {
                continue;
            }
            for pl in &o.placements {
                instances.push(Instance::new(k as u32, pl, &objects[k].bounds));
            }
        }
        let boxes: Vec<Aabb> = instances.iter().map(|i| i.world_box).collect();
        let top = Bvh::build(&boxes, 1, INSTANCE_COST);
        let bounds = boxes.iter().fold(world.bounds, |a, b| a.union(*b));
        ExactAccel {
            world,
            objects,
            instances,
            top,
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
        for o in std::iter::once(&self.world).chain(&self.objects) {
            if let Some(h) = &o.hybrid {
                h.build_all_grids(&o.patches);
            }
        }
    }

    /// What the accelerator holds, part by part.
    pub fn memory(&self) -> MemoryReport {
        use std::mem::size_of;
        let mut m = MemoryReport::default();
        for o in std::iter::once(&self.world).chain(&self.objects) {
            m.patches += o
                .patches
                .iter()
                .map(|p| size_of::<ScenePatch>() + p.patch.homogeneous_points().len() * 32)
                .sum::<usize>()
                + o.surface_material.len() * size_of::<usize>()
                + o.uv_to_st.len() * size_of::<glam::DAffine2>();
            m.meshes += o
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
                .sum::<usize>()
                + o.triangles.len() * size_of::<crate::intersect::triangle::TriangleEdges>();
            m.bvh += o.prims.len() * size_of::<Prim>() + o.bvh.memory_bytes();
            m.patch_count += o.patches.len();
            m.grids += o.slabs.len() * size_of::<crate::intersect::obstruction::PatchSlab>();
            if let Some(h) = &o.hybrid {
                m.grids += h.memory_bytes();
                for (_, g) in h.built_grids() {
                    m.grids_built += 1;
                    m.pieces += g.sub_patch_count();
                    m.voxels += g.voxel_count();
                }
            }
        }
        m.bvh += self.top.memory_bytes();
        m.instances = self.instances.len() * size_of::<Instance>();
        m.placed_patch_count = self.world.patches.len()
            + self
                .instances
                .iter()
                .map(|i| self.objects[i.object as usize].patches.len())
                .sum::<usize>();
        m
    }

    /// The closest hit of one ray, with Newton seeded from the context's
    /// coherence (the caller manages it from ray to ray). `origin`, for a
    /// secondary ray, is the hit it leaves from. `fan`: the ray belongs to
    /// the fan whose leaves of the scene's own BVH are in `ctx.fan_leaves`.
    fn trace_closest(
        &self,
        ray: &Ray,
        origin: Option<&Hit>,
        fan: bool,
        ctx: &mut TraceContext,
    ) -> Option<Hit> {
        ctx.stats.rays += 1;
        ctx.coherence.start_ray();
        ctx.coherence.set_scope(0);
        let own = own_patch(origin);
        // The primitive the previous ray of the scanline hit (a context
        // reused with another accelerator may hold an index of that one's:
        // ignored).
        let lead = ctx
            .prev_lead
            .filter(|&l| (l as usize) < self.world.prims.len());
        let traced = Traced::new(ray, Query::Closest);
        let start = Start { own, lead, fan };
        let found = self.world.trace_closest(&traced, ray.tmax, start, ctx);
        ctx.cur_lead = found.map(|(_, i)| i);
        if lead.is_some() {
            ctx.stats.lead_tests += 1;
            if ctx.cur_lead == lead {
                ctx.stats.lead_kept += 1;
            }
        }
        let mut best = found.map(|(h, _)| h);
        if !self.instances.is_empty() {
            let tmax = best.map_or(ray.tmax, |h| h.t);
            if let Some(h) = self.trace_placed(ray, origin, tmax, ctx) {
                best = Some(h);
                ctx.cur_lead = None;
            }
        }
        best
    }

    /// The closest hit among the placements of instanced objects before
    /// `tmax`.
    fn trace_placed(
        &self,
        ray: &Ray,
        origin: Option<&Hit>,
        tmax: f64,
        ctx: &mut TraceContext,
    ) -> Option<Hit> {
        let mut best = None;
        self.top.traverse(ray, tmax, |k, tmax| {
            let inst = &self.instances[k];
            let local = inst.object_ray(ray);
            let traced = Traced::new(&local, Query::Closest);
            ctx.coherence.set_scope(k as u32 + 1);
            let own = own_in_placement(origin, k as u32);
            let start = Start {
                own,
                ..Start::default()
            };
            let found = self.objects[inst.object as usize].trace_closest(&traced, tmax, start, ctx);
            ctx.coherence.set_scope(0);
            let (h, _) = found?;
            let Prim::Patch(patch) = h.prim else {
                return None;
            };
            best = Some(Hit {
                prim: Prim::Placed {
                    instance: k as u32,
                    prim: patch,
                },
                ..h
            });
            Some(h.t)
        });
        best
    }

    /// Whether anything lies on `ray` before its `tmax`; `origin` is the hit
    /// a shadow ray leaves from, if any.
    fn any_hit(&self, ray: &Ray, origin: Option<&Hit>, ctx: &mut TraceContext) -> bool {
        ctx.stats.rays += 1;
        let traced = Traced::new(ray, Query::Any);
        let own = own_patch(origin);
        // Coherence for shadow rays (beyond the paper): the patch that
        // blocked the previous shadow ray of the scanline likely blocks this
        // one near the same root. Any root in range proves the ray blocked,
        // so Newton from there needs no verification; when it fails, the
        // walk decides as always.
        if self.opts.method == Method::Hybrid {
            if let Some((p, u, v)) = ctx.shadow_lead {
                if own.map(|(o, _)| o) != Some(p) {
                    ctx.stats.shadow_lead_tests += 1;
                    if let Some(h) = self.world.newton_any(p, ray, (u, v)) {
                        ctx.stats.shadow_lead_kept += 1;
                        ctx.shadow_lead = Some((p, h.u, h.v));
                        return true;
                    }
                }
            }
        }
        ctx.shadow_found = None;
        let blocked = self.world.occluded(&traced, ray.tmax, own, ctx);
        ctx.shadow_lead = ctx.shadow_found.filter(|_| blocked);
        if blocked {
            return true;
        }
        if self.instances.is_empty() {
            return false;
        }
        self.top.any(ray, |k| {
            let inst = &self.instances[k];
            let local = inst.object_ray(ray);
            let traced = Traced::new(&local, Query::Any);
            let own = own_in_placement(origin, k as u32);
            self.objects[inst.object as usize].occluded(&traced, ray.tmax, own, ctx)
        })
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
        self.any_hit(ray, None, ctx)
    }

    fn closest_hits(&self, rays: &[Ray], hits: &mut [Option<Hit>], ctx: &mut TraceContext) {
        // A scanline: seeds flow from each ray to the next (§4, Fig. 6).
        // Beyond the paper, runs of FAN_RAYS rays from one origin walk the
        // BVH together (the answer is the same, found with less work).
        ctx.start_scanline();
        for (rs, hs) in rays.chunks(FAN_RAYS).zip(hits.chunks_mut(FAN_RAYS)) {
            ctx.fan_leaves.clear();
            let fan = RayFan::new(rs);
            if let Some(f) = &fan {
                self.world.bvh.fan_leaves(f, &mut ctx.fan_leaves);
                // Each leaf's range in the fan's pencil of planes.
                for leaf in &mut ctx.fan_leaves {
                    leaf.pencil = f.pencil().range(&leaf.bounds);
                }
            }
            ctx.fan_pencil = fan.map(|f| *f.pencil());
            let fan = fan.is_some();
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
        self.any_hit(ray, Some(origin), ctx)
    }

    /// Grids only for patches about [`ExactOptions::grid_min_rays`] camera
    /// rays or more will meet; the others are clipped (both for the hybrid
    /// and for the §5 self-test). An instanced object's patch counts the
    /// rays of all its placements, shared out by the sizes of its patches.
    fn plan_view(&self, view: &CameraView) {
        let min = self.opts.grid_min_rays;
        self.world.plan_for_view(view, min);
        let mut rays = vec![0.0f64; self.objects.len()];
        for inst in &self.instances {
            rays[inst.object as usize] += view.expected_rays(&inst.world_box);
        }
        for (o, object) in self.objects.iter().enumerate() {
            let areas: Vec<f64> = object
                .patches
                .iter()
                .map(|p| p.patch.bounds().surface_area())
                .collect();
            let total = areas.iter().sum::<f64>().max(f64::MIN_POSITIVE);
            let r = rays[o];
            object.plan_grids(|p| min <= 0.0 || r * areas[p] / total >= min);
        }
    }

    fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        match hit.prim {
            Prim::Placed { instance, prim } => {
                let inst = &self.instances[instance as usize];
                let local = inst.object_ray(ray);
                let object = &self.objects[inst.object as usize];
                let h = Hit {
                    prim: Prim::Patch(prim),
                    ..*hit
                };
                inst.world_interaction(ray, hit.t, object.interaction(&local, &h))
            }
            _ => self.world.interaction(ray, hit),
        }
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }

    fn memory_bytes(&self) -> usize {
        self.memory().total()
    }
}
