//! Embree's device and scenes as owned handles: creation with every call
//! checked, the memory monitor, the triangle buffers Embree shares, and the
//! release order.

use super::sys;
use crate::tessellate::TessellatedScene;
use glam::DAffine3;
use std::os::raw::c_void;
use std::sync::atomic::{AtomicIsize, Ordering};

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

/// Bytes Embree reports through its memory monitor (current and peak).
#[derive(Debug, Default)]
pub(super) struct MemoryCounter {
    pub current: AtomicIsize,
    pub peak: AtomicIsize,
}

unsafe extern "C" fn monitor(user: *mut c_void, bytes: isize, _post: bool) -> bool {
    // SAFETY: `user` is the `MemoryCounter` boxed in `EmbreeAccel`, which
    // outlives the device (released first in `Drop`).
    let m = unsafe { &*(user as *const MemoryCounter) };
    let now = m.current.fetch_add(bytes, Ordering::Relaxed) + bytes;
    m.peak.fetch_max(now, Ordering::Relaxed);
    true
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

/// A tessellation's vertices and indices in the form Embree shares (f32
/// positions with one float of padding, `u32` triples).
pub(super) struct TriangleBuffers {
    pub vertices: Vec<f32>,
    pub indices: Vec<u32>,
}

impl TriangleBuffers {
    /// The buffers of `mesh`.
    ///
    /// # Errors
    /// [`EmbreeError::TooLarge`] beyond 32-bit indices.
    pub fn of(mesh: &TessellatedScene) -> Result<Self, EmbreeError> {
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
        let indices = mesh.triangles.iter().flatten().copied().collect();
        Ok(TriangleBuffers { vertices, indices })
    }

    fn vertex_count(&self) -> usize {
        (self.vertices.len() - 1) / 3
    }

    fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Bytes held.
    pub fn bytes(&self) -> usize {
        self.vertices.capacity() * 4 + self.indices.capacity() * 4
    }
}

/// The device, the top-level scene and the instanced objects' scenes.
pub(super) struct Handles {
    device: sys::RTCDevice,
    /// The scene rays are traced in.
    pub top: sys::RTCScene,
    /// The instanced objects' scenes (each referenced by its instances).
    objects: Vec<sys::RTCScene>,
}

// SAFETY: a committed Embree scene may be queried (rtcIntersect*/rtcOccluded*)
// from any number of threads at once; it is never modified after building,
// and the handles are released only in `Drop` (exclusive access).
unsafe impl Send for Handles {}
// SAFETY: see `Send`.
unsafe impl Sync for Handles {}

impl Drop for Handles {
    fn drop(&mut self) {
        // SAFETY: handles were created by `Handles::new`/`object_scene` and
        // are released once; scenes before their device.
        unsafe {
            if !self.top.is_null() {
                sys::rtcReleaseScene(self.top);
            }
            for &s in &self.objects {
                sys::rtcReleaseScene(s);
            }
            if !self.device.is_null() {
                sys::rtcReleaseDevice(self.device);
            }
        }
    }
}

impl Handles {
    /// A device reporting its allocations to `memory`, with an empty
    /// top-level scene.
    ///
    /// The top scene has `RTC_SCENE_FLAG_ROBUST`: with Embree's default
    /// triangle test, closed meshes leak a few rays per million through
    /// shared edges even when the vertices match bit for bit (3–10 rays per
    /// million, measured on closed spheres with Embree 3.13.5); the robust
    /// test closes them for 7–21% of throughput. Objects' scenes have it too.
    ///
    /// # Safety
    /// `memory` must outlive the handles.
    pub unsafe fn new(memory: &MemoryCounter) -> Result<Self, EmbreeError> {
        // SAFETY: plain Embree API use, every call checked; `memory`
        // outlives the device (the caller's promise).
        unsafe {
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
                top: std::ptr::null_mut(),
                objects: Vec::new(),
            };
            sys::rtcSetDeviceMemoryMonitorFunction(
                device,
                Some(monitor),
                memory as *const MemoryCounter as *mut c_void,
            );
            h.top = h.new_scene()?;
            Ok(h)
        }
    }

    fn new_scene(&self) -> Result<sys::RTCScene, EmbreeError> {
        // SAFETY: a live device; the scene is returned to an owner that
        // releases it.
        unsafe {
            let s = sys::rtcNewScene(self.device);
            check(self.device, "rtcNewScene")?;
            sys::rtcSetSceneFlags(s, sys::RTC_SCENE_FLAG_ROBUST);
            sys::rtcSetSceneBuildQuality(s, sys::RTC_BUILD_QUALITY_MEDIUM);
            Ok(s)
        }
    }

    /// Attach `buffers` to `scene` as one triangle geometry (nothing for an
    /// empty tessellation); returns its geometry ID.
    ///
    /// # Safety
    /// `buffers` must outlive the handles (Embree shares them).
    unsafe fn attach_triangles(
        &self,
        scene: sys::RTCScene,
        buffers: &TriangleBuffers,
    ) -> Result<Option<u32>, EmbreeError> {
        if buffers.triangle_count() == 0 {
            return Ok(None);
        }
        let device = self.device;
        // SAFETY: a live device and scene; the buffers outlive the scene
        // (the caller's promise) and hold what the counts say.
        unsafe {
            let g = sys::rtcNewGeometry(device, sys::RTC_GEOMETRY_TYPE_TRIANGLE);
            check(device, "rtcNewGeometry")?;
            sys::rtcSetSharedGeometryBuffer(
                g,
                sys::RTC_BUFFER_TYPE_VERTEX,
                0,
                sys::RTC_FORMAT_FLOAT3,
                buffers.vertices.as_ptr() as *const c_void,
                0,
                12,
                buffers.vertex_count(),
            );
            sys::rtcSetSharedGeometryBuffer(
                g,
                sys::RTC_BUFFER_TYPE_INDEX,
                0,
                sys::RTC_FORMAT_UINT3,
                buffers.indices.as_ptr() as *const c_void,
                0,
                12,
                buffers.triangle_count(),
            );
            self.commit_and_attach(scene, g).map(Some)
        }
    }

    /// Commit geometry `g`, attach it to `scene` and drop our reference.
    unsafe fn commit_and_attach(
        &self,
        scene: sys::RTCScene,
        g: sys::RTCGeometry,
    ) -> Result<u32, EmbreeError> {
        // SAFETY: a live device, scene and geometry.
        unsafe {
            sys::rtcCommitGeometry(g);
            let r = check(self.device, "rtcCommitGeometry");
            let id = if r.is_ok() {
                sys::rtcAttachGeometry(scene, g)
            } else {
                sys::RTC_INVALID_GEOMETRY_ID
            };
            // The scene holds its own reference.
            sys::rtcReleaseGeometry(g);
            r?;
            check(self.device, "rtcAttachGeometry")?;
            Ok(id)
        }
    }

    /// The world's own triangles in the top scene; returns the geometry ID.
    ///
    /// # Safety
    /// As [`Handles::attach_triangles`].
    pub unsafe fn attach_world(
        &self,
        buffers: &TriangleBuffers,
    ) -> Result<Option<u32>, EmbreeError> {
        // SAFETY: forwarded.
        unsafe { self.attach_triangles(self.top, buffers) }
    }

    /// A committed scene of an instanced object's triangles; returns its
    /// index for [`Handles::attach_instance`].
    ///
    /// # Safety
    /// As [`Handles::attach_triangles`].
    pub unsafe fn object_scene(&mut self, buffers: &TriangleBuffers) -> Result<usize, EmbreeError> {
        let s = self.new_scene()?;
        self.objects.push(s);
        // SAFETY: forwarded; a live scene.
        unsafe {
            self.attach_triangles(s, buffers)?;
            sys::rtcCommitScene(s);
        }
        check(self.device, "rtcCommitScene")?;
        Ok(self.objects.len() - 1)
    }

    /// Place object scene `object` in the top scene by `to_world`; returns
    /// the instance's geometry ID.
    pub fn attach_instance(&self, object: usize, to_world: &DAffine3) -> Result<u32, EmbreeError> {
        // Embree's 3×4 column-major layout: the linear part's columns, then
        // the translation.
        let m = to_world.matrix3;
        let mut xfm = [0f32; 12];
        for (k, c) in [m.x_axis, m.y_axis, m.z_axis, to_world.translation]
            .iter()
            .enumerate()
        {
            xfm[3 * k..3 * k + 3].copy_from_slice(&[c.x as f32, c.y as f32, c.z as f32]);
        }
        // SAFETY: a live device, committed object scene and top scene; Embree
        // copies the transform.
        unsafe {
            let g = sys::rtcNewGeometry(self.device, sys::RTC_GEOMETRY_TYPE_INSTANCE);
            check(self.device, "rtcNewGeometry")?;
            sys::rtcSetGeometryInstancedScene(g, self.objects[object]);
            sys::rtcSetGeometryTransform(
                g,
                0,
                sys::RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR,
                xfm.as_ptr() as *const c_void,
            );
            self.commit_and_attach(self.top, g)
        }
    }

    /// Build the top scene's BVH (after everything is attached).
    pub fn commit(&self) -> Result<(), EmbreeError> {
        // SAFETY: a live scene, committed once before any query.
        unsafe { sys::rtcCommitScene(self.top) };
        check(self.device, "rtcCommitScene")
    }
}
