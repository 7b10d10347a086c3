//! The baseline: Embree 3 on a dense, crack-free tessellation of the scene
//! ([`crate::tessellate::tessellate_scene`]).
//!
//! Every triangle is one Embree triangle (one geometry, `primID` = index
//! into the tessellation). Hits are reported as
//! `Prim::Triangle { mesh: TESSELLATION_MESH, tri }` with Embree's
//! barycentrics; [`EmbreeAccel::interaction`] maps them back to the exact
//! patch's surface and material, the patch parameters and the f64 vertex
//! data. Embree itself sees f32 vertices (its accuracy floor, about 1e-6 of
//! the scene size).

use super::embree_sys as sys;
use super::{Accelerator, Hit, Prim, SurfaceInteraction, TraceContext};
use crate::geometry::{Aabb, Ray};
use crate::scene::{Scene, ScenePatch};
use crate::tessellate::{tessellate_scene, TessellatedScene, NO_INDEX};
use glam::DVec3;
use std::os::raw::c_void;
use std::sync::atomic::{AtomicIsize, Ordering};
use std::time::Instant;

/// The `mesh` of every [`Prim::Triangle`] this backend returns: `tri` then
/// indexes the tessellation's triangles (not `Scene::meshes`).
pub const TESSELLATION_MESH: u32 = u32::MAX;

/// What went wrong creating the Embree scene.
#[derive(Debug, thiserror::Error)]
pub enum EmbreeError {
    /// An Embree call failed; `code` is Embree's `RTCError`.
    #[error("Embree: {call} failed: {} (RTCError {code})", error_name(*code))]
    Call {
        /// The API function.
        call: &'static str,
        /// Embree's error code.
        code: i32,
    },
    /// More vertices or triangles than 32-bit indices address.
    #[error("Embree: tessellation too large ({0} vertices or triangles)")]
    TooLarge(usize),
    /// The scene could not be prepared (a placed surface out of range).
    #[error("Embree: {0}")]
    Scene(#[from] crate::surface::SurfaceError),
}

fn error_name(code: i32) -> &'static str {
    match code {
        0 => "no error recorded",
        1 => "unknown error",
        2 => "invalid argument",
        3 => "invalid operation",
        4 => "out of memory",
        5 => "unsupported CPU",
        6 => "cancelled",
        _ => "unrecognised error code",
    }
}

/// Where a hit of this backend lies on the input scene.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HitSource {
    /// On the tessellation of patch `patch`, at piece-local `(u, v)`
    /// interpolated from the triangle's vertices.
    Patch {
        /// Index into `Scene::patches`.
        patch: u32,
        /// Piece-local u.
        u: f64,
        /// Piece-local v.
        v: f64,
    },
    /// On triangle `tri` of plain mesh `mesh`.
    Mesh {
        /// Index into `Scene::meshes`.
        mesh: u32,
        /// Triangle index within the mesh.
        tri: u32,
    },
}

/// Bytes Embree reports through its memory monitor (current and peak).
#[derive(Debug, Default)]
struct MemoryCounter {
    current: AtomicIsize,
    peak: AtomicIsize,
}

unsafe extern "C" fn monitor(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: `user` is the `MemoryCounter` boxed in `EmbreeAccel`, which
    // outlives the device (released first in `Drop`).
    let m = unsafe { &*(user as *const MemoryCounter) };
    let now = m.current.fetch_add(bytes, Ordering::Relaxed) + bytes;
    m.peak.fetch_max(now, Ordering::Relaxed);
    true
}

/// Raw Embree handles.
struct Handles {
    device: sys::RTCDevice,
    scene: sys::RTCScene,
}

// SAFETY: a committed Embree scene may be queried (rtcIntersect*/rtcOccluded*)
// from any number of threads at once; it is never modified after `new`, and
// the handles are released only in `Drop` (exclusive access).
unsafe impl Send for Handles {}
// SAFETY: see `Send`.
unsafe impl Sync for Handles {}

impl Drop for Handles {
    fn drop(&mut self) {
        // SAFETY: handles were created by `EmbreeAccel::new` and are released
        // once; the scene before its device.
        unsafe {
            if !self.scene.is_null() {
                sys::rtcReleaseScene(self.scene);
            }
            if !self.device.is_null() {
                sys::rtcReleaseDevice(self.device);
            }
        }
    }
}

/// Embree 3 over a tessellation of the scene.
pub struct EmbreeAccel {
    // Field order matters: `handles` drops first (scene, device), then the
    // buffers Embree shared, then the memory counter it reported to.
    handles: Handles,
    vertices: Vec<f32>,
    indices: Vec<u32>,
    memory: Box<MemoryCounter>,
    mesh: TessellatedScene,
    patches: Vec<ScenePatch>,
    surface_material: Vec<usize>,
    mesh_material: Vec<usize>,
    bounds: Aabb,
    tessellation_seconds: f64,
    build_seconds: f64,
}

fn check(device: sys::RTCDevice, call: &'static str) -> Result<(), EmbreeError> {
    // SAFETY: querying the error of a device (or of the global state with null).
    let code = unsafe { sys::rtcGetDeviceError(device) };
    if code == sys::RTC_ERROR_NONE {
        Ok(())
    } else {
        Err(EmbreeError::Call { call, code })
    }
}

impl EmbreeAccel {
    /// Tessellate `scene` within `tess_tolerance_rel ·` (scene diagonal) and
    /// build an Embree scene of it.
    ///
    /// The scene has `RTC_SCENE_FLAG_ROBUST`: with Embree's default triangle
    /// test, closed meshes leak a few rays per million through shared edges
    /// even when the vertices match bit for bit (3–10 rays per million,
    /// measured on closed spheres with Embree 3.13.5); the robust test closes
    /// them for 7–21% of throughput. Embree builds on its own TBB threads: build before
    /// rendering, not while rayon is busy.
    ///
    /// # Errors
    /// [`EmbreeError`] when Embree cannot create the device (e.g. an
    /// unsupported CPU), runs out of memory, or the tessellation exceeds
    /// 32-bit indices.
    pub fn new(scene: &Scene, tess_tolerance_rel: f64) -> Result<Self, EmbreeError> {
        let t0 = Instant::now();
        // Placements are copied out for now: one flat tessellation.
        let flat;
        let scene = if scene.instanced.is_empty() {
            scene
        } else {
            flat = scene.flattened()?;
            &flat
        };
        let mesh = tessellate_scene(scene, tess_tolerance_rel);
        let tessellation_seconds = t0.elapsed().as_secs_f64();
        Self::from_tessellation(scene, mesh, tessellation_seconds)
    }

    /// Build from an existing tessellation of `scene`.
    ///
    /// # Errors
    /// As [`EmbreeAccel::new`].
    pub fn from_tessellation(
        scene: &Scene,
        mesh: TessellatedScene,
        tessellation_seconds: f64,
    ) -> Result<Self, EmbreeError> {
        let n = mesh.positions.len().max(mesh.triangles.len());
        if n >= u32::MAX as usize {
            return Err(EmbreeError::TooLarge(n));
        }
        // One padding float: Embree reads vertices with 16-byte loads.
        let mut vertices = Vec::with_capacity(3 * mesh.positions.len() + 1);
        for p in &mesh.positions {
            vertices.extend([p.x as f32, p.y as f32, p.z as f32]);
        }
        vertices.push(0.0);
        let indices: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
        let memory = Box::<MemoryCounter>::default();

        let t0 = Instant::now();
        // SAFETY: plain Embree API use; every handle is checked, owned by
        // `Handles` (released in its Drop) and the shared buffers live in
        // `self` beside it, outliving the scene.
        let handles = unsafe {
            let device = sys::rtcNewDevice(std::ptr::null());
            if device.is_null() {
                check(std::ptr::null_mut(), "rtcNewDevice")?;
                return Err(EmbreeError::Call {
                    call: "rtcNewDevice",
                    code: 1,
                });
            }
            let mut h = Handles {
                device,
                scene: std::ptr::null_mut(),
            };
            sys::rtcSetDeviceMemoryMonitorFunction(
                device,
                Some(monitor),
                &*memory as *const MemoryCounter as *mut c_void,
            );
            h.scene = sys::rtcNewScene(device);
            check(device, "rtcNewScene")?;
            sys::rtcSetSceneFlags(h.scene, sys::RTC_SCENE_FLAG_ROBUST);
            sys::rtcSetSceneBuildQuality(h.scene, sys::RTC_BUILD_QUALITY_MEDIUM);
            if !mesh.triangles.is_empty() {
                let g = sys::rtcNewGeometry(device, sys::RTC_GEOMETRY_TYPE_TRIANGLE);
                check(device, "rtcNewGeometry")?;
                sys::rtcSetSharedGeometryBuffer(
                    g,
                    sys::RTC_BUFFER_TYPE_VERTEX,
                    0,
                    sys::RTC_FORMAT_FLOAT3,
                    vertices.as_ptr() as *const c_void,
                    0,
                    12,
                    mesh.positions.len(),
                );
                sys::rtcSetSharedGeometryBuffer(
                    g,
                    sys::RTC_BUFFER_TYPE_INDEX,
                    0,
                    sys::RTC_FORMAT_UINT3,
                    indices.as_ptr() as *const c_void,
                    0,
                    12,
                    mesh.triangles.len(),
                );
                sys::rtcCommitGeometry(g);
                let r = check(device, "rtcCommitGeometry");
                if r.is_ok() {
                    sys::rtcAttachGeometry(h.scene, g);
                }
                // The scene holds its own reference.
                sys::rtcReleaseGeometry(g);
                r?;
                check(device, "rtcAttachGeometry")?;
            }
            sys::rtcCommitScene(h.scene);
            check(device, "rtcCommitScene")?;
            h
        };
        let build_seconds = t0.elapsed().as_secs_f64();
        let bounds = Aabb::from_points(mesh.positions.iter().copied());
        Ok(EmbreeAccel {
            handles,
            vertices,
            indices,
            memory,
            patches: scene.patches.clone(),
            surface_material: scene.surfaces.iter().map(|s| s.material).collect(),
            mesh_material: scene.meshes.iter().map(|m| m.material).collect(),
            mesh,
            bounds,
            tessellation_seconds,
            build_seconds,
        })
    }

    /// The tessellation traced.
    pub fn tessellation(&self) -> &TessellatedScene {
        &self.mesh
    }

    /// Seconds spent tessellating.
    pub fn tessellation_seconds(&self) -> f64 {
        self.tessellation_seconds
    }

    /// Seconds Embree spent building its BVH (`rtcCommitScene` and setup).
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

    /// Where a hit of this backend lies on the input scene.
    pub fn source(&self, hit: &Hit) -> Option<HitSource> {
        let Prim::Triangle {
            mesh: TESSELLATION_MESH,
            tri,
        } = hit.prim
        else {
            return None;
        };
        let t = tri as usize;
        let p = *self.mesh.tri_patch.get(t)?;
        if p == NO_INDEX {
            return Some(HitSource::Mesh {
                mesh: self.mesh.tri_mesh[t],
                tri: self.mesh.tri_in_mesh[t],
            });
        }
        let [a, b, c] = self.mesh.triangles[t].map(|k| self.mesh.uv[k as usize]);
        let (b1, b2) = (hit.u, hit.v);
        let b0 = 1.0 - b1 - b2;
        Some(HitSource::Patch {
            patch: p,
            u: b0 * a.0 + b1 * b.0 + b2 * c.0,
            v: b0 * a.1 + b1 * b.1 + b2 * c.1,
        })
    }

    /// The ray in Embree's form, or `None` for a ray Embree must not see
    /// (the Debian build aborts on NaN/Inf directions or negative `tnear`):
    /// non-finite or zero direction, non-finite origin, empty interval.
    /// A negative `tmin` is raised to 0.
    fn embree_ray(ray: &Ray) -> Option<sys::RTCRay> {
        if !ray.is_valid() {
            return None;
        }
        let o = ray.o.as_vec3();
        let d = ray.d.as_vec3();
        if !o.is_finite() || !d.is_finite() || d.length_squared() == 0.0 {
            return None;
        }
        let tnear = ray.tmin.max(0.0) as f32;
        let tfar = ray.tmax as f32;
        if !tnear.is_finite() || tfar.is_nan() || tfar <= tnear {
            return None;
        }
        Some(sys::RTCRay {
            org_x: o.x,
            org_y: o.y,
            org_z: o.z,
            tnear,
            dir_x: d.x,
            dir_y: d.y,
            dir_z: d.z,
            time: 0.0,
            tfar,
            mask: u32::MAX,
            id: 0,
            flags: 0,
        })
    }

    fn intersect(&self, ray: &Ray, flags: i32, ctx: &mut TraceContext) -> Option<Hit> {
        ctx.stats.rays += 1;
        let r = Self::embree_ray(ray)?;
        let mut rh = sys::RTCRayHit {
            ray: r,
            hit: sys::RTCHit {
                geom_id: sys::RTC_INVALID_GEOMETRY_ID,
                prim_id: sys::RTC_INVALID_GEOMETRY_ID,
                inst_id: [sys::RTC_INVALID_GEOMETRY_ID],
                ..Default::default()
            },
        };
        let mut c = sys::RTCIntersectContext::new(flags);
        // SAFETY: a committed scene, a valid (sanitised) ray and context.
        unsafe { sys::rtcIntersect1(self.handles.scene, &mut c, &mut rh) };
        if rh.hit.geom_id == sys::RTC_INVALID_GEOMETRY_ID {
            return None;
        }
        Some(tessellation_hit(
            rh.ray.tfar,
            rh.hit.prim_id,
            rh.hit.u,
            rh.hit.v,
        ))
    }

    /// Up to 16 coherent rays in one `rtcIntersect16` call; rays Embree must
    /// not see (see [`EmbreeAccel::embree_ray`]) get inactive lanes and no
    /// hit, as with one ray at a time.
    fn intersect16(&self, rays: &[Ray], hits: &mut [Option<Hit>], ctx: &mut TraceContext) {
        debug_assert!(rays.len() <= 16 && rays.len() == hits.len());
        ctx.stats.rays += rays.len() as u64;
        let mut valid = sys::Valid16([0; 16]);
        let mut rh = sys::RTCRayHit16 {
            ray: sys::RTCRay16 {
                org_x: [0.0; 16],
                org_y: [0.0; 16],
                org_z: [0.0; 16],
                tnear: [0.0; 16],
                dir_x: [0.0; 16],
                dir_y: [0.0; 16],
                dir_z: [1.0; 16],
                time: [0.0; 16],
                tfar: [0.0; 16],
                mask: [u32::MAX; 16],
                id: [0; 16],
                flags: [0; 16],
            },
            hit: sys::RTCHit16 {
                ng_x: [0.0; 16],
                ng_y: [0.0; 16],
                ng_z: [0.0; 16],
                u: [0.0; 16],
                v: [0.0; 16],
                prim_id: [sys::RTC_INVALID_GEOMETRY_ID; 16],
                geom_id: [sys::RTC_INVALID_GEOMETRY_ID; 16],
                inst_id: [[sys::RTC_INVALID_GEOMETRY_ID; 16]],
            },
        };
        for (l, ray) in rays.iter().enumerate() {
            let Some(r) = Self::embree_ray(ray) else {
                continue;
            };
            valid.0[l] = -1;
            let q = &mut rh.ray;
            (q.org_x[l], q.org_y[l], q.org_z[l]) = (r.org_x, r.org_y, r.org_z);
            (q.dir_x[l], q.dir_y[l], q.dir_z[l]) = (r.dir_x, r.dir_y, r.dir_z);
            (q.tnear[l], q.tfar[l]) = (r.tnear, r.tfar);
        }
        let mut c = sys::RTCIntersectContext::new(sys::RTC_INTERSECT_CONTEXT_FLAG_COHERENT);
        // SAFETY: a committed scene; a 64-byte aligned mask and packet whose
        // active lanes hold sanitised rays; a valid context.
        unsafe { sys::rtcIntersect16(valid.0.as_ptr(), self.handles.scene, &mut c, &mut rh) };
        for (l, h) in hits.iter_mut().enumerate() {
            let hit = valid.0[l] != 0 && rh.hit.geom_id[l] != sys::RTC_INVALID_GEOMETRY_ID;
            *h = hit.then(|| {
                tessellation_hit(rh.ray.tfar[l], rh.hit.prim_id[l], rh.hit.u[l], rh.hit.v[l])
            });
        }
    }
}

/// The hit Embree reports on triangle `tri` of the tessellation, at `t`
/// with barycentrics `(u, v)`.
fn tessellation_hit(t: f32, tri: u32, u: f32, v: f32) -> Hit {
    Hit {
        t: t as f64,
        prim: Prim::Triangle {
            mesh: TESSELLATION_MESH,
            tri,
        },
        u: u as f64,
        v: v as f64,
    }
}

impl Accelerator for EmbreeAccel {
    fn closest_hit(&self, ray: &Ray, ctx: &mut TraceContext) -> Option<Hit> {
        self.intersect(ray, sys::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT, ctx)
    }

    fn occluded(&self, ray: &Ray, ctx: &mut TraceContext) -> bool {
        ctx.stats.rays += 1;
        let Some(mut r) = Self::embree_ray(ray) else {
            return false;
        };
        let mut c = sys::RTCIntersectContext::new(sys::RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT);
        // SAFETY: as in `intersect`.
        unsafe { sys::rtcOccluded1(self.handles.scene, &mut c, &mut r) };
        r.tfar == f32::NEG_INFINITY
    }

    fn closest_hits(&self, rays: &[Ray], hits: &mut [Option<Hit>], ctx: &mut TraceContext) {
        // Embree's own answer to a coherent batch: 16-wide packets (its
        // fastest path for primary rays, as fans are patchtrace's).
        for (rs, hs) in rays.chunks(16).zip(hits.chunks_mut(16)) {
            self.intersect16(rs, hs, ctx);
        }
    }

    fn interaction(&self, _ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let Prim::Triangle { tri, .. } = hit.prim else {
            panic!("EmbreeAccel::interaction: not a hit of this backend: {hit:?}");
        };
        let t = self.mesh.triangles[tri as usize];
        let [a, b, c] = t.map(|k| self.mesh.positions[k as usize]);
        let (b1, b2) = (hit.u, hit.v);
        let b0 = 1.0 - b1 - b2;
        let p = b0 * a + b1 * b + b2 * c;
        let ng = (b - a).cross(c - a).normalize_or(DVec3::Z);
        let [na, nb, nc] = t.map(|k| self.mesh.normals[k as usize]);
        let ns = (b0 * na + b1 * nb + b2 * nc).normalize_or(ng);
        // Embree traced the f32 rounding of the vertices (≤ 2⁻²⁴ relative
        // per coordinate) with f32 arithmetic: a few f32 ulps of the
        // coordinates' magnitude bound how far its triangle is from `p`.
        let mag = a.abs().max(b.abs()).max(c.abs()).max(p.abs()).max_element();
        let p_error = 8.0 * f32::EPSILON as f64 * mag;
        let (material, surface, uv) = match self.source(hit) {
            Some(HitSource::Patch { patch, u, v }) => {
                let sp = &self.patches[patch as usize];
                (
                    self.surface_material[sp.surface],
                    Some(sp.surface),
                    sp.to_surface_uv(u, v),
                )
            }
            Some(HitSource::Mesh { mesh, .. }) => {
                (self.mesh_material[mesh as usize], None, (b1, b2))
            }
            None => (0, None, (b1, b2)),
        };
        SurfaceInteraction {
            p,
            ng,
            ns,
            material,
            surface,
            uv,
            p_error,
        }
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }

    fn memory_bytes(&self) -> usize {
        self.embree_bytes()
            + self.vertices.capacity() * 4
            + self.indices.capacity() * 4
            + self.mesh.memory_bytes()
    }
}
