//! The baseline: Embree 3 on a dense, crack-free tessellation of the scene
//! ([`crate::tessellate::tessellate_scene`]).
//!
//! The world's own patches and meshes are one Embree triangle geometry
//! (`primID` = index into the tessellation); each instanced object is
//! tessellated once, in its own space, into a scene of its own that
//! Embree's instance geometry places once per placement, as the exact
//! backend's two-level BVH does. Hits are reported as
//! `Prim::Triangle { mesh: TESSELLATION_MESH, tri }` or
//! `Prim::Placed { instance, prim: tri }` with Embree's barycentrics;
//! [`EmbreeAccel::interaction`] maps them back to the exact patch's surface
//! and material, the patch parameters and the f64 vertex data (placed into
//! the world as the exact backend places its hits). Embree itself sees f32
//! vertices and transforms (its accuracy floor, about 1e-6 of the scene
//! size).

mod device;
mod rays;
mod sys;

pub use device::EmbreeError;

use super::instance::{largest_stretch, Instance};
use super::texcoord::{surface_maps, triangle_texture_frame};
use super::{Accelerator, Hit, Prim, SurfaceInteraction, TraceContext};
use crate::geometry::{Aabb, Ray};
use crate::scene::{Scene, ScenePatch};
use crate::tessellate::{tessellate_scene, TessellatedScene, NO_INDEX};
use device::{Handles, MemoryCounter, TriangleBuffers};
use glam::{DAffine2, DVec2, DVec3, DVec4};
use std::sync::atomic::Ordering;
use std::time::Instant;

/// The `mesh` of every [`Prim::Triangle`] this backend returns: `tri` then
/// indexes the tessellation's triangles (not `Scene::meshes`).
pub const TESSELLATION_MESH: u32 = u32::MAX;

/// One tessellation Embree traces, with the way back to its exact surfaces:
/// the world's own, or an instanced object's in object space.
struct Tessellated {
    mesh: TessellatedScene,
    buffers: TriangleBuffers,
    /// The Bézier pieces `mesh.tri_patch` indexes.
    patches: Vec<ScenePatch>,
    /// Material of each surface the pieces name.
    surface_material: Vec<usize>,
    /// Each surface's map from `(u, v)` to texture coordinates; empty when
    /// no surface is textured.
    uv_to_st: Vec<DAffine2>,
    /// Tangent of each vertex of a plain mesh with `TANGENT`s (zero for
    /// other vertices); empty when no mesh has them.
    tangents: Vec<DVec4>,
}

impl Tessellated {
    fn bytes(&self) -> usize {
        self.mesh.memory_bytes()
            + self.buffers.bytes()
            + self.patches.capacity() * std::mem::size_of::<ScenePatch>()
    }

    /// The surface data at barycentrics `(b1, b2)` of triangle `tri`, in
    /// this tessellation's space.
    fn interaction(
        &self,
        tri: u32,
        b1: f64,
        b2: f64,
        mesh_material: &[usize],
        mesh_texcoords: &[bool],
    ) -> SurfaceInteraction {
        let m = &self.mesh;
        let t = tri as usize;
        let corners = m.triangles[t];
        let [a, b, c] = corners.map(|k| m.positions[k as usize]);
        let b0 = 1.0 - b1 - b2;
        let p = b0 * a + b1 * b + b2 * c;
        let ng = (b - a).cross(c - a).normalize_or(DVec3::Z);
        let [na, nb, nc] = corners.map(|k| m.normals[k as usize]);
        let ns = (b0 * na + b1 * nb + b2 * nc).normalize_or(ng);
        // Embree traced the f32 rounding of the vertices (≤ 2⁻²⁴ relative
        // per coordinate) with f32 arithmetic: a few f32 ulps of the
        // coordinates' magnitude bound how far its triangle is from `p`.
        let mag = a.abs().max(b.abs()).max(c.abs()).max(p.abs()).max_element();
        let p_error = 8.0 * f32::EPSILON as f64 * mag;
        let patch = m.tri_patch[t];
        let corner_uv = corners.map(|k| m.uv[k as usize]);
        let (material, surface, uv, frame) = if patch == NO_INDEX {
            // Plain meshes: their TEXCOORD_0 rides in the tessellation's uv.
            let mesh = m.tri_mesh[t] as usize;
            let st = mesh_texcoords
                .get(mesh)
                .copied()
                .unwrap_or(false)
                .then(|| corner_uv.map(|(s, t)| DVec2::new(s, t)));
            let tangents = (!self.tangents.is_empty())
                .then(|| corners.map(|k| self.tangents[k as usize]))
                .filter(|t| t.iter().all(|t| t.w != 0.0));
            (
                mesh_material.get(mesh).copied().unwrap_or(0),
                None,
                (b1, b2),
                triangle_texture_frame([a, b, c], st, tangents, b1, b2, ns),
            )
        } else {
            let [ua, ub, uc] = corner_uv;
            let (u, v) = (
                b0 * ua.0 + b1 * ub.0 + b2 * uc.0,
                b0 * ua.1 + b1 * ub.1 + b2 * uc.1,
            );
            let sp = &self.patches[patch as usize];
            // Texture coordinates at the corners, interpolated as the exact
            // backend's would be at the same (u, v).
            let st = self.uv_to_st.get(sp.surface).map(|map| {
                corner_uv.map(|(u, v)| {
                    let (u, v) = sp.to_surface_uv(u, v);
                    map.transform_point2(DVec2::new(u, v))
                })
            });
            (
                self.surface_material[sp.surface],
                Some(sp.surface),
                sp.to_surface_uv(u, v),
                triangle_texture_frame([a, b, c], st, None, b1, b2, ns),
            )
        };
        let (st, dpds, dpdt) = frame;
        SurfaceInteraction {
            p,
            ng,
            ns,
            material,
            surface,
            uv,
            p_error,
            st,
            dpds,
            dpdt,
        }
    }
}

/// The `TANGENT` of each vertex of `mesh` (a tessellation of `scene`'s own
/// geometry) that comes from a plain mesh with tangents, zero for the other
/// vertices; empty when no mesh has tangents.
fn mesh_tangents(scene: &Scene, mesh: &TessellatedScene) -> Vec<DVec4> {
    if scene.meshes.iter().all(|m| m.tangents.is_none()) {
        return Vec::new();
    }
    // The meshes' vertices follow the patches', mesh by mesh.
    let mesh_vertices: usize = scene.meshes.iter().map(|m| m.positions.len()).sum();
    let mut out = vec![DVec4::ZERO; mesh.positions.len() - mesh_vertices];
    for m in &scene.meshes {
        match &m.tangents {
            Some(t) if t.len() == m.positions.len() => out.extend(t),
            _ => out.extend(std::iter::repeat_n(DVec4::ZERO, m.positions.len())),
        }
    }
    out
}

/// Embree 3 over a tessellation of the scene.
pub struct EmbreeAccel {
    // Field order matters: `handles` drops first (scenes, device), then the
    // buffers Embree shared, then the memory counter it reported to.
    handles: Handles,
    world: Tessellated,
    objects: Vec<Tessellated>,
    instances: Vec<Instance>,
    /// Instance of each top-level geometry ID (`u32::MAX` for the world's
    /// own triangles).
    instance_of_geometry: Vec<u32>,
    memory: Box<MemoryCounter>,
    mesh_material: Vec<usize>,
    /// Whether each plain mesh has texture coordinates.
    mesh_texcoords: Vec<bool>,
    bounds: Aabb,
    tessellation_seconds: f64,
    build_seconds: f64,
}

impl EmbreeAccel {
    /// Tessellate `scene` within `tess_tolerance_rel ·` (scene diagonal) and
    /// build an Embree scene of it.
    ///
    /// An instanced object is tessellated once, finely enough for its most
    /// stretching placement: within the world tolerance divided by the
    /// largest singular value of the placements' linear maps. The scenes
    /// have `RTC_SCENE_FLAG_ROBUST`: without it closed meshes leak a few rays
    /// per million through shared edges. Embree builds on its own TBB threads: build
    /// before rendering, not while rayon is busy.
    ///
    /// # Errors
    /// [`EmbreeError`] when Embree cannot create the device (e.g. an
    /// unsupported CPU), runs out of memory, or a tessellation exceeds
    /// 32-bit indices.
    pub fn new(scene: &Scene, tess_tolerance_rel: f64) -> Result<Self, EmbreeError> {
        // Tessellate the world's own geometry, then each instanced object.
        let t0 = Instant::now();
        let world_mesh = tessellate_scene(scene, tess_tolerance_rel);
        let tol_world = world_mesh.tolerance_abs;
        let objects: Vec<TessellatedScene> = scene
            .instanced
            .iter()
            .map(|o| {
                let stretch = o
                    .placements
                    .iter()
                    .map(|pl| largest_stretch(&pl.to_world.matrix3))
                    .fold(0.0, f64::max);
                let own = Scene {
                    patches: o.patches.clone(),
                    ..Scene::default()
                };
                let diag = own.bounds().diagonal();
                let tol_rel = if stretch > 0.0 && diag > 0.0 {
                    tol_world / stretch / diag
                } else {
                    tess_tolerance_rel
                };
                tessellate_scene(&own, tol_rel)
            })
            .collect();
        let tessellation_seconds = t0.elapsed().as_secs_f64();
        let mut acc = Self::from_tessellations(scene, world_mesh, objects)?;
        acc.tessellation_seconds = tessellation_seconds;
        Ok(acc)
    }

    /// Build from a tessellation of the world's own geometry and one of each
    /// instanced object (in `scene.instanced` order, object space).
    fn from_tessellations(
        scene: &Scene,
        world_mesh: TessellatedScene,
        object_meshes: Vec<TessellatedScene>,
    ) -> Result<Self, EmbreeError> {
        let world = Tessellated {
            buffers: TriangleBuffers::of(&world_mesh)?,
            tangents: mesh_tangents(scene, &world_mesh),
            mesh: world_mesh,
            patches: scene.patches.clone(),
            surface_material: scene.surfaces.iter().map(|s| s.material).collect(),
            uv_to_st: surface_maps(&scene.surfaces, &scene.materials),
        };
        let mut objects = Vec::with_capacity(object_meshes.len());
        for (o, mesh) in scene.instanced.iter().zip(object_meshes) {
            objects.push(Tessellated {
                buffers: TriangleBuffers::of(&mesh)?,
                mesh,
                patches: o.patches.clone(),
                surface_material: o.surfaces.iter().map(|s| s.material).collect(),
                uv_to_st: surface_maps(&o.surfaces, &scene.materials),
                tangents: Vec::new(),
            });
        }
        let memory = Box::<MemoryCounter>::default();

        // Build the world's triangles, the objects' scenes and their
        // placements into the top scene.
        let t0 = Instant::now();
        // SAFETY: `memory` is boxed in the accelerator, which drops it after
        // the handles.
        let mut handles = unsafe { Handles::new(&memory)? };
        let mut instance_of_geometry = Vec::new();
        // SAFETY: the world's buffers live in the accelerator beside the
        // handles and are dropped after them.
        if let Some(id) = unsafe { handles.attach_world(&world.buffers)? } {
            record(&mut instance_of_geometry, id, u32::MAX);
        }
        let mut instances = Vec::new();
        let mut bounds = Aabb::from_points(world.mesh.positions.iter().copied());
        for (k, (o, t)) in scene.instanced.iter().zip(&objects).enumerate() {
            // SAFETY: as for the world's buffers.
            let s = unsafe { handles.object_scene(&t.buffers)? };
            let object_box = Aabb::from_points(t.mesh.positions.iter().copied());
            for pl in &o.placements {
                let inst = Instance::new(k as u32, pl, &object_box);
                bounds = bounds.union(inst.world_box);
                let id = handles.attach_instance(s, &pl.to_world)?;
                record(&mut instance_of_geometry, id, instances.len() as u32);
                instances.push(inst);
            }
        }
        handles.commit()?;
        let build_seconds = t0.elapsed().as_secs_f64();
        Ok(EmbreeAccel {
            handles,
            world,
            objects,
            instances,
            instance_of_geometry,
            memory,
            mesh_material: scene.meshes.iter().map(|m| m.material).collect(),
            mesh_texcoords: scene.meshes.iter().map(|m| m.texcoords.is_some()).collect(),
            bounds,
            tessellation_seconds: 0.0,
            build_seconds,
        })
    }

    /// The tessellation of the world's own patches and meshes (instanced
    /// objects have their own, see [`EmbreeAccel::triangle_count`]).
    pub fn tessellation(&self) -> &TessellatedScene {
        &self.world.mesh
    }

    /// Triangles Embree stores: the world's and each instanced object's
    /// once.
    pub fn triangle_count(&self) -> usize {
        self.world.mesh.triangle_count()
            + self
                .objects
                .iter()
                .map(|o| o.mesh.triangle_count())
                .sum::<usize>()
    }

    /// Triangles in the world: instanced objects' once per placement.
    pub fn placed_triangle_count(&self) -> usize {
        self.world.mesh.triangle_count()
            + self
                .instances
                .iter()
                .map(|i| self.objects[i.object as usize].mesh.triangle_count())
                .sum::<usize>()
    }

    /// Seconds spent tessellating.
    pub fn tessellation_seconds(&self) -> f64 {
        self.tessellation_seconds
    }

    /// Seconds Embree spent building its BVHs (`rtcCommitScene` and setup).
    pub fn build_seconds(&self) -> f64 {
        self.build_seconds
    }

    /// Bytes Embree holds now, from its memory monitor.
    pub fn embree_bytes(&self) -> usize {
        self.memory.current.load(Ordering::Relaxed).max(0) as usize
    }

    /// Most bytes Embree held at once (the build's peak).
    pub fn embree_peak_bytes(&self) -> usize {
        self.memory.peak.load(Ordering::Relaxed).max(0) as usize
    }
}

/// Note that top-level geometry `id` is `instance`.
fn record(instance_of_geometry: &mut Vec<u32>, id: u32, instance: u32) {
    let id = id as usize;
    if instance_of_geometry.len() <= id {
        instance_of_geometry.resize(id + 1, u32::MAX);
    }
    instance_of_geometry[id] = instance;
}

impl Accelerator for EmbreeAccel {
    fn closest_hit(&self, ray: &Ray, ctx: &mut TraceContext) -> Option<Hit> {
        self.intersect(ray, sys::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT, ctx)
    }

    fn occluded(&self, ray: &Ray, ctx: &mut TraceContext) -> bool {
        self.occluded1(ray, ctx)
    }

    fn closest_hits(&self, rays: &[Ray], hits: &mut [Option<Hit>], ctx: &mut TraceContext) {
        // Embree's own answer to a coherent batch: 16-wide packets (its
        // fastest path for primary rays, as fans are patchtrace's).
        // Runs of FAN_RAYS start packets too: the renderer's crop windows
        // rely on it (`render::traced_pixels`).
        const _: () = assert!(crate::accel::FAN_RAYS % 16 == 0);
        for (rs, hs) in rays.chunks(16).zip(hits.chunks_mut(16)) {
            self.intersect16(rs, hs, ctx);
        }
    }

    fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        match hit.prim {
            Prim::Triangle { tri, .. } => {
                self.world
                    .interaction(tri, hit.u, hit.v, &self.mesh_material, &self.mesh_texcoords)
            }
            Prim::Placed { instance, prim } => {
                let inst = &self.instances[instance as usize];
                let object = &self.objects[inst.object as usize];
                let local = object.interaction(
                    prim,
                    hit.u,
                    hit.v,
                    &self.mesh_material,
                    &self.mesh_texcoords,
                );
                let mut si = inst.world_interaction(ray, hit.t, local);
                // Embree placed the ray with an f32 copy of the transform.
                si.p_error += 8.0 * f32::EPSILON as f64 * si.p.abs().max_element();
                si
            }
            Prim::Patch(_) => {
                panic!("EmbreeAccel::interaction: not a hit of this backend: {hit:?}")
            }
        }
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }

    fn memory_bytes(&self) -> usize {
        self.embree_bytes()
            + self.world.bytes()
            + self.objects.iter().map(Tessellated::bytes).sum::<usize>()
            + self.instances.capacity() * std::mem::size_of::<Instance>()
            + self.instance_of_geometry.capacity() * 4
    }
}
