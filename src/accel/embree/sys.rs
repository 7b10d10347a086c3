//! Hand-written FFI for the part of Embree 3 (3.13.5, `libembree-dev`) the
//! baseline uses. Layouts follow `embree3/rtcore_*.h` with
//! `RTC_MAX_INSTANCE_LEVEL_COUNT == 1` and `RTC_MIN_WIDTH == 0` (Debian's
//! build); the `const` asserts below catch a mismatch at compile time.
#![allow(non_camel_case_types, missing_docs, dead_code)]

use std::os::raw::{c_char, c_int, c_uint, c_void};

pub type RTCDevice = *mut c_void;
pub type RTCScene = *mut c_void;
pub type RTCGeometry = *mut c_void;

pub const RTC_ERROR_NONE: c_int = 0;
pub const RTC_GEOMETRY_TYPE_TRIANGLE: c_int = 0;
pub const RTC_GEOMETRY_TYPE_INSTANCE: c_int = 121;
pub const RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR: c_int = 0x9234;
pub const RTC_BUFFER_TYPE_INDEX: c_int = 0;
pub const RTC_BUFFER_TYPE_VERTEX: c_int = 1;
pub const RTC_FORMAT_UINT3: c_int = 0x5003;
pub const RTC_FORMAT_FLOAT3: c_int = 0x9003;
pub const RTC_SCENE_FLAG_ROBUST: c_int = 1 << 2;
pub const RTC_BUILD_QUALITY_MEDIUM: c_int = 1;
pub const RTC_BUILD_QUALITY_HIGH: c_int = 2;
pub const RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT: c_int = 0;
pub const RTC_INTERSECT_CONTEXT_FLAG_COHERENT: c_int = 1;
pub const RTC_INVALID_GEOMETRY_ID: c_uint = u32::MAX;

/// `struct RTCRay`.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default)]
pub struct RTCRay {
    pub org_x: f32,
    pub org_y: f32,
    pub org_z: f32,
    pub tnear: f32,
    pub dir_x: f32,
    pub dir_y: f32,
    pub dir_z: f32,
    pub time: f32,
    pub tfar: f32,
    pub mask: c_uint,
    pub id: c_uint,
    pub flags: c_uint,
}

/// `struct RTCHit`.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default)]
pub struct RTCHit {
    pub ng_x: f32,
    pub ng_y: f32,
    pub ng_z: f32,
    pub u: f32,
    pub v: f32,
    pub prim_id: c_uint,
    pub geom_id: c_uint,
    pub inst_id: [c_uint; 1],
}

/// `struct RTCRayHit`.
#[repr(C, align(16))]
#[derive(Clone, Copy, Debug, Default)]
pub struct RTCRayHit {
    pub ray: RTCRay,
    pub hit: RTCHit,
}

/// `struct RTCRay16`: 16 rays, structure of arrays.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug)]
pub struct RTCRay16 {
    pub org_x: [f32; 16],
    pub org_y: [f32; 16],
    pub org_z: [f32; 16],
    pub tnear: [f32; 16],
    pub dir_x: [f32; 16],
    pub dir_y: [f32; 16],
    pub dir_z: [f32; 16],
    pub time: [f32; 16],
    pub tfar: [f32; 16],
    pub mask: [c_uint; 16],
    pub id: [c_uint; 16],
    pub flags: [c_uint; 16],
}

/// `struct RTCHit16`.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug)]
pub struct RTCHit16 {
    pub ng_x: [f32; 16],
    pub ng_y: [f32; 16],
    pub ng_z: [f32; 16],
    pub u: [f32; 16],
    pub v: [f32; 16],
    pub prim_id: [c_uint; 16],
    pub geom_id: [c_uint; 16],
    pub inst_id: [[c_uint; 16]; 1],
}

/// `struct RTCRayHit16`.
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug)]
pub struct RTCRayHit16 {
    pub ray: RTCRay16,
    pub hit: RTCHit16,
}

/// The `valid` mask of a 16-wide call: −1 for an active lane, 0 for an
/// unused one (64-byte aligned, as Embree requires).
#[repr(C, align(64))]
#[derive(Clone, Copy, Debug)]
pub struct Valid16(pub [c_int; 16]);

/// `struct RTCIntersectContext` (what the inline `rtcInitIntersectContext`
/// fills in).
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct RTCIntersectContext {
    pub flags: c_int,
    pub filter: Option<unsafe extern "C" fn(*const c_void)>,
    pub inst_id: [c_uint; 1],
}

impl RTCIntersectContext {
    /// `rtcInitIntersectContext` with the given flags.
    pub fn new(flags: c_int) -> Self {
        RTCIntersectContext {
            flags,
            filter: None,
            inst_id: [RTC_INVALID_GEOMETRY_ID],
        }
    }
}

const _: () = assert!(std::mem::size_of::<RTCRay>() == 48);
const _: () = assert!(std::mem::size_of::<RTCHit>() == 32);
const _: () = assert!(std::mem::size_of::<RTCRayHit>() == 80);
const _: () = assert!(std::mem::align_of::<RTCRayHit>() == 16);
const _: () = assert!(std::mem::size_of::<RTCIntersectContext>() == 24);
const _: () = assert!(std::mem::size_of::<RTCRay16>() == 768);
const _: () = assert!(std::mem::size_of::<RTCHit16>() == 512);
const _: () = assert!(std::mem::size_of::<RTCRayHit16>() == 1280);
const _: () = assert!(std::mem::align_of::<RTCRayHit16>() == 64);
const _: () = assert!(std::mem::align_of::<Valid16>() == 64);

/// `RTCMemoryMonitorFunction`: `(userPtr, bytes, post) -> continue`.
pub type RTCMemoryMonitorFunction =
    Option<unsafe extern "C" fn(user: *mut c_void, bytes: isize, post: bool) -> bool>;

#[link(name = "embree3")]
extern "C" {
    pub fn rtcNewDevice(config: *const c_char) -> RTCDevice;
    pub fn rtcReleaseDevice(device: RTCDevice);
    pub fn rtcGetDeviceError(device: RTCDevice) -> c_int;
    pub fn rtcSetDeviceMemoryMonitorFunction(
        device: RTCDevice,
        f: RTCMemoryMonitorFunction,
        user: *mut c_void,
    );
    pub fn rtcNewScene(device: RTCDevice) -> RTCScene;
    pub fn rtcSetSceneFlags(scene: RTCScene, flags: c_int);
    pub fn rtcSetSceneBuildQuality(scene: RTCScene, quality: c_int);
    pub fn rtcCommitScene(scene: RTCScene);
    pub fn rtcReleaseScene(scene: RTCScene);
    pub fn rtcNewGeometry(device: RTCDevice, kind: c_int) -> RTCGeometry;
    pub fn rtcSetSharedGeometryBuffer(
        geometry: RTCGeometry,
        kind: c_int,
        slot: c_uint,
        format: c_int,
        ptr: *const c_void,
        byte_offset: usize,
        byte_stride: usize,
        item_count: usize,
    );
    pub fn rtcCommitGeometry(geometry: RTCGeometry);
    pub fn rtcAttachGeometry(scene: RTCScene, geometry: RTCGeometry) -> c_uint;
    pub fn rtcReleaseGeometry(geometry: RTCGeometry);
    pub fn rtcSetGeometryInstancedScene(geometry: RTCGeometry, scene: RTCScene);
    pub fn rtcSetGeometryTransform(
        geometry: RTCGeometry,
        time_step: c_uint,
        format: c_int,
        xfm: *const c_void,
    );
    pub fn rtcIntersect1(scene: RTCScene, ctx: *mut RTCIntersectContext, rayhit: *mut RTCRayHit);
    pub fn rtcIntersect16(
        valid: *const c_int,
        scene: RTCScene,
        ctx: *mut RTCIntersectContext,
        rayhit: *mut RTCRayHit16,
    );
    pub fn rtcOccluded1(scene: RTCScene, ctx: *mut RTCIntersectContext, ray: *mut RTCRay);
}
