//! The few declarations of Embree 3's C API (`/usr/include/embree3/*.h`, version 3.13) that
//! [`super::EmbreeAccel`] uses, written by hand. Linking is set up by the crate's
//! `build.rs`. Enumerations are passed as their `u32` values.

use std::ffi::{c_char, c_uint, c_void};

/// `RTCDevice`, an opaque handle.
pub type Device = *mut c_void;
/// `RTCScene`, an opaque handle.
pub type Scene = *mut c_void;
/// `RTCGeometry`, an opaque handle.
pub type Geometry = *mut c_void;

/// `RTC_INVALID_GEOMETRY_ID`.
pub const INVALID_GEOMETRY_ID: c_uint = c_uint::MAX;
/// `RTC_GEOMETRY_TYPE_TRIANGLE`.
pub const GEOMETRY_TYPE_TRIANGLE: u32 = 0;
/// `RTC_BUFFER_TYPE_INDEX`.
pub const BUFFER_TYPE_INDEX: u32 = 0;
/// `RTC_BUFFER_TYPE_VERTEX`.
pub const BUFFER_TYPE_VERTEX: u32 = 1;
/// `RTC_FORMAT_UINT3`.
pub const FORMAT_UINT3: u32 = 0x5003;
/// `RTC_FORMAT_FLOAT3`.
pub const FORMAT_FLOAT3: u32 = 0x9003;
/// `RTC_BUILD_QUALITY_HIGH`.
pub const BUILD_QUALITY_HIGH: u32 = 2;
/// `RTC_SCENE_FLAG_ROBUST`: no cracks between triangles sharing an edge.
pub const SCENE_FLAG_ROBUST: u32 = 1 << 2;
/// `RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION`: queries call [`IntersectContext::filter`] on
/// each hit, when it is set.
pub const SCENE_FLAG_CONTEXT_FILTER_FUNCTION: u32 = 1 << 3;
/// Embree's `FLT_LARGE` (`common/math/constants.h`): a ray whose origin or direction has a
/// larger component fails Embree's validity check.
pub const FLT_LARGE: f32 = 1.844e18;
/// `RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT`.
pub const INTERSECT_CONTEXT_FLAG_INCOHERENT: u32 = 0;

/// `RTCIntersectContext` for `RTC_MAX_INSTANCE_LEVEL_COUNT == 1` and `RTC_MIN_WIDTH == 0`
/// (Debian's build, see `rtcore_config.h`).
#[repr(C)]
pub struct IntersectContext {
    pub flags: u32,
    pub filter: Option<FilterFunctionN>,
    pub inst_id: [c_uint; 1],
}

impl IntersectContext {
    /// What the inline `rtcInitIntersectContext` of `rtcore_common.h` sets, with `filter`.
    pub fn new(filter: Option<FilterFunctionN>) -> Self {
        Self {
            flags: INTERSECT_CONTEXT_FLAG_INCOHERENT,
            filter,
            inst_id: [INVALID_GEOMETRY_ID],
        }
    }
}

/// `RTCFilterFunctionN`: called on a candidate hit; clearing `valid[i]` rejects it.
pub type FilterFunctionN = unsafe extern "C" fn(args: *const FilterFunctionNArguments);

/// `RTCFilterFunctionNArguments`: `N` candidate hits of `N` rays, whose `tfar` holds the
/// candidate's distance (rays and hits in the layout of `RTCRayN`/`RTCHitN`).
#[repr(C)]
pub struct FilterFunctionNArguments {
    pub valid: *mut i32,
    pub geometry_user_ptr: *mut c_void,
    pub context: *mut IntersectContext,
    pub ray: *mut f32,
    pub hit: *mut c_void,
    pub n: c_uint,
}

/// `RTCRayN_tfar`: the address of ray `i`'s `tfar` in a packet of `n` rays.
///
/// # Safety
/// `ray` must point to an `RTCRayN` of `n` rays, and `i < n`.
pub unsafe fn ray_n_tfar(ray: *mut f32, n: usize, i: usize) -> *mut f32 {
    // SAFETY: `RTCRayN` holds eight arrays of `n` floats before `tfar[n]` (the caller's
    // guarantee).
    unsafe { ray.add(8 * n + i) }
}

/// `RTCRay`.
#[repr(C, align(16))]
#[derive(Clone, Copy)]
pub struct Ray {
    pub org: [f32; 3],
    pub tnear: f32,
    pub dir: [f32; 3],
    pub time: f32,
    pub tfar: f32,
    pub mask: c_uint,
    pub id: c_uint,
    pub flags: c_uint,
}

/// `RTCHit`.
#[repr(C, align(16))]
#[derive(Clone, Copy)]
pub struct Hit {
    pub ng: [f32; 3],
    pub u: f32,
    pub v: f32,
    pub prim_id: c_uint,
    pub geom_id: c_uint,
    pub inst_id: [c_uint; 1],
}

/// `RTCRayHit`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct RayHit {
    pub ray: Ray,
    pub hit: Hit,
}

// The layouts of `rtcore_ray.h`, checked at compile time.
const _: () = assert!(std::mem::size_of::<Ray>() == 48 && std::mem::align_of::<Ray>() == 16);
const _: () = assert!(std::mem::size_of::<Hit>() == 32 && std::mem::align_of::<Hit>() == 16);
const _: () = assert!(std::mem::size_of::<RayHit>() == 80);
const _: () = assert!(std::mem::size_of::<IntersectContext>() == 24);

extern "C" {
    pub fn rtcNewDevice(config: *const c_char) -> Device;
    pub fn rtcReleaseDevice(device: Device);
    /// Returns an `RTCError` code; with a null device, the error of the last failed
    /// `rtcNewDevice` on this thread.
    pub fn rtcGetDeviceError(device: Device) -> u32;
    pub fn rtcNewScene(device: Device) -> Scene;
    pub fn rtcReleaseScene(scene: Scene);
    pub fn rtcSetSceneFlags(scene: Scene, flags: u32);
    pub fn rtcSetSceneBuildQuality(scene: Scene, quality: u32);
    pub fn rtcCommitScene(scene: Scene);
    pub fn rtcNewGeometry(device: Device, kind: u32) -> Geometry;
    pub fn rtcReleaseGeometry(geometry: Geometry);
    pub fn rtcSetGeometryBuildQuality(geometry: Geometry, quality: u32);
    pub fn rtcSetNewGeometryBuffer(
        geometry: Geometry,
        kind: u32,
        slot: c_uint,
        format: u32,
        byte_stride: usize,
        item_count: usize,
    ) -> *mut c_void;
    pub fn rtcCommitGeometry(geometry: Geometry);
    pub fn rtcAttachGeometryByID(scene: Scene, geometry: Geometry, geom_id: c_uint);
    pub fn rtcIntersect1(scene: Scene, context: *mut IntersectContext, rayhit: *mut RayHit);
    pub fn rtcOccluded1(scene: Scene, context: *mut IntersectContext, ray: *mut Ray);
}

/// The name of an `RTCError` code, as in `rtcore_device.h`.
pub fn error_name(code: u32) -> &'static str {
    match code {
        0 => "RTC_ERROR_NONE",
        1 => "RTC_ERROR_UNKNOWN",
        2 => "RTC_ERROR_INVALID_ARGUMENT",
        3 => "RTC_ERROR_INVALID_OPERATION",
        4 => "RTC_ERROR_OUT_OF_MEMORY",
        5 => "RTC_ERROR_UNSUPPORTED_CPU",
        6 => "RTC_ERROR_CANCELLED",
        _ => "unknown RTCError",
    }
}
