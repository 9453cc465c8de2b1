//! The Embree 3 backend (cargo feature `embree`): every mesh becomes an Embree triangle
//! geometry whose geometry ID is the shape's index, in one scene built with high quality and
//! in robust mode (watertight, like [`super::WatertightRay`]); the analytic shapes stay in a
//! list tested after it, as in [`super::ObvhsAccel`].
//!
//! Embree's hit `(u, v)` weighs vertices 1 and 2 — the point is `(1 − u − v) v0 + u v1 +
//! v v2` — which is the `(b1, b2)` convention of [`super::WatertightRay::intersect`].
//!
//! Embree picks its kernels (SSE, AVX, AVX2, AVX-512) at run time, at most those of the
//! [`SimdLevel`] (its `max_isa`), and their boundary cases differ: its test `t ≤ tfar` is
//! made before `t`'s last rounding, so some kernels report a hit at exactly `t_max`. The
//! wrapper enforces the renderer's contract itself, `t` in `(0, t_max)` whatever the kernel:
//! closest hits are checked after the query, and shadow rays reject such hits in a context
//! filter, so that a farther-off blocker still counts.

mod ffi;

use super::analytic::AnalyticList;
use super::{Accel, AccelError, Hit, SimdLevel};
use crate::geometry::{Geometry, Mesh, PrimitiveHit};
use crate::math::{Ray, Vec2, Vec3};
use std::ffi::CString;
use std::sync::Arc;

/// An Embree device and committed scene over all triangles, plus the analytic shapes.
pub struct EmbreeAccel {
    device: ffi::Device,
    /// Null only while [`EmbreeAccel::new`] fails.
    scene: ffi::Scene,
    analytic: AnalyticList,
}

// SAFETY: a committed Embree scene is read-only and its queries are thread-safe (Embree's
// documentation of rtcIntersect1/rtcOccluded1); nothing mutates it after `new`.
unsafe impl Send for EmbreeAccel {}
// SAFETY: as above.
unsafe impl Sync for EmbreeAccel {}

/// Whether a hit at `t` counts for a ray bounded by `t_max`: the contract of
/// [`Accel`], `t` in `(0, t_max)`.
#[inline(always)]
fn within(t: f32, t_max: f32) -> bool {
    t > 0.0 && t < t_max
}

/// The intersection context of a shadow ray: Embree's, then the ray's `t_max` for
/// [`keep_within_t_max`] (which gets a pointer to the first field, hence `repr(C)`).
#[repr(C)]
struct OcclusionContext {
    context: ffi::IntersectContext,
    t_max: f32,
}

/// Embree's context filter for shadow rays: rejects candidate hits outside `(0, t_max)`.
///
/// # Safety
/// Embree calls it with valid arguments, for queries given an [`OcclusionContext`].
unsafe extern "C" fn keep_within_t_max(args: *const ffi::FilterFunctionNArguments) {
    // SAFETY: Embree passes valid arguments for `n` rays; the context is the first field of
    // the `OcclusionContext` that `EmbreeAccel::occluded` passed.
    unsafe {
        let args = &*args;
        let t_max = (*args.context.cast::<OcclusionContext>()).t_max;
        let n = args.n as usize;
        for i in 0..n {
            // The candidate's distance is in the ray's tfar while the filter runs.
            if !within(*ffi::ray_n_tfar(args.ray, n, i), t_max) {
                *args.valid.add(i) = 0;
            }
        }
    }
}

/// Embree's name of the highest instruction set of `level` (`max_isa`).
fn embree_isa(level: SimdLevel) -> &'static str {
    match level {
        SimdLevel::Baseline => "sse4.2",
        SimdLevel::Avx2 => "avx2",
        SimdLevel::Avx512 => "avx512",
    }
}

impl EmbreeAccel {
    /// Builds the structure over `shapes`, indexed as in the scene, with Embree's kernels of
    /// at most [`SimdLevel::selected`]; fails for a bad `SKELTRACE_SIMD`, and with Embree's
    /// error code when the library cannot create the device or build the scene (an
    /// unsupported CPU, out of memory).
    pub fn new(shapes: &[Arc<Geometry>]) -> Result<Self, AccelError> {
        Self::with_max_isa(shapes, embree_isa(SimdLevel::selected()?))
    }

    /// [`EmbreeAccel::new`] with Embree's kernels of at most `max_isa` (Embree's names:
    /// `sse2`, `sse4.2`, `avx`, `avx2`, `avx512`).
    fn with_max_isa(shapes: &[Arc<Geometry>], max_isa: &str) -> Result<Self, AccelError> {
        let config = CString::new(format!("max_isa={max_isa}")).expect("no NUL in ISA names");
        // SAFETY: `config` is a NUL-terminated configuration string.
        let device = unsafe { ffi::rtcNewDevice(config.as_ptr()) };
        if device.is_null() {
            // SAFETY: a null device asks for the error of the failed rtcNewDevice.
            let code = unsafe { ffi::rtcGetDeviceError(std::ptr::null_mut()) };
            return Err(AccelError::Embree(format!(
                "cannot create a device ({})",
                ffi::error_name(code)
            )));
        }
        // From here on, Drop releases what was created.
        let mut accel = Self {
            device,
            scene: std::ptr::null_mut(),
            analytic: AnalyticList::new(shapes),
        };
        // SAFETY: `device` is valid.
        accel.scene = unsafe { ffi::rtcNewScene(device) };
        accel.check("creating the scene")?;
        if accel.scene.is_null() {
            return Err(AccelError::Embree("cannot create a scene".into()));
        }
        // SAFETY: `scene` is valid (checked above).
        unsafe {
            let flags = ffi::SCENE_FLAG_ROBUST | ffi::SCENE_FLAG_CONTEXT_FILTER_FUNCTION;
            ffi::rtcSetSceneFlags(accel.scene, flags);
            ffi::rtcSetSceneBuildQuality(accel.scene, ffi::BUILD_QUALITY_HIGH);
        }
        for (s, g) in shapes.iter().enumerate() {
            if let Geometry::Mesh(m) = g.as_ref() {
                accel.attach_mesh(s as u32, m)?;
            }
        }
        // SAFETY: `scene` is valid and every attached geometry committed.
        unsafe { ffi::rtcCommitScene(accel.scene) };
        accel.check("building the BVH")?;
        Ok(accel)
    }

    /// Adds `mesh` as geometry `id`: its triangles with their own three vertices each (the
    /// mesh exposes triangles, not its index buffer; shared vertices keep equal bits, so
    /// robust mode stays watertight).
    fn attach_mesh(&self, id: u32, mesh: &Mesh) -> Result<(), AccelError> {
        let n = mesh.triangle_count();
        let fail = |what: &str| AccelError::Embree(format!("shape {id} ({n} triangles): {what}"));
        if u32::try_from(3 * n).is_err() {
            return Err(fail("too many triangles for 32-bit vertex indices"));
        }
        // SAFETY: `device` is valid.
        let geometry = unsafe { ffi::rtcNewGeometry(self.device, ffi::GEOMETRY_TYPE_TRIANGLE) };
        if geometry.is_null() {
            self.check("creating a triangle geometry")?;
            return Err(fail("cannot create a triangle geometry"));
        }
        // SAFETY: `geometry` is valid; it is attached only once its buffers are filled, and
        // the scene holds its own reference afterwards.
        let filled = unsafe {
            let filled = Self::fill_buffers(geometry, mesh);
            if filled {
                ffi::rtcSetGeometryBuildQuality(geometry, ffi::BUILD_QUALITY_HIGH);
                ffi::rtcCommitGeometry(geometry);
                ffi::rtcAttachGeometryByID(self.scene, geometry, id);
            }
            ffi::rtcReleaseGeometry(geometry);
            filled
        };
        self.check(&format!("adding shape {id}"))?;
        filled
            .then_some(())
            .ok_or_else(|| fail("cannot allocate the vertex and index buffers"))
    }

    /// Creates and fills the vertex and index buffers of `geometry` with the triangles of
    /// `mesh`; false if Embree could not allocate them.
    ///
    /// # Safety
    /// `geometry` must be a valid triangle geometry, and `3 * mesh.triangle_count()` must
    /// fit in a `u32`.
    unsafe fn fill_buffers(geometry: ffi::Geometry, mesh: &Mesh) -> bool {
        let n = mesh.triangle_count();
        let stride = std::mem::size_of::<[f32; 3]>();
        let buffer = |kind, format, count| {
            // SAFETY: `geometry` is valid; Embree allocates (and pads) the buffer.
            unsafe { ffi::rtcSetNewGeometryBuffer(geometry, kind, 0, format, stride, count) }
        };
        let vertices = buffer(ffi::BUFFER_TYPE_VERTEX, ffi::FORMAT_FLOAT3, 3 * n) as *mut [f32; 3];
        let indices = buffer(ffi::BUFFER_TYPE_INDEX, ffi::FORMAT_UINT3, n) as *mut [u32; 3];
        if vertices.is_null() || indices.is_null() {
            return false;
        }
        // SAFETY: the buffers hold exactly `3 n` and `n` items of these types.
        let (vertices, indices) = unsafe {
            (
                std::slice::from_raw_parts_mut(vertices, 3 * n),
                std::slice::from_raw_parts_mut(indices, n),
            )
        };
        for (i, (tri, index)) in vertices.chunks_exact_mut(3).zip(indices).enumerate() {
            for (slot, p) in tri.iter_mut().zip(mesh.triangle(i)) {
                *slot = p.to_array();
            }
            let first = 3 * i as u32;
            *index = [first, first + 1, first + 2];
        }
        true
    }

    /// The device's pending error, if any, as an error about `what`.
    fn check(&self, what: &str) -> Result<(), AccelError> {
        // SAFETY: `device` is valid for the lifetime of `self`.
        match unsafe { ffi::rtcGetDeviceError(self.device) } {
            0 => Ok(()),
            code => Err(AccelError::Embree(format!(
                "{what}: {}",
                ffi::error_name(code)
            ))),
        }
    }

    /// Embree's ray for `ray`, or `None` if no `t` can be in `(0, t_max)`. `tfar` is
    /// `t_max`: Embree's own bound is inclusive and the callers apply the exclusive one
    /// ([`within`]). A ray whose origin or direction has a NaN or a component beyond
    /// Embree's `FLT_LARGE` (a degenerate or absurd camera) hits nothing, as with the other
    /// backends: Debian's Embree aborts the process on such a ray (its `RayK::valid`
    /// assertion).
    #[inline]
    fn embree_ray(ray: &Ray) -> Option<ffi::Ray> {
        // One comparison per lane; NaN compares false, so it is refused too.
        let within = |v: Vec3| v.abs().cmple(Vec3::splat(ffi::FLT_LARGE)).all();
        if !(within(ray.o) && within(ray.d)) {
            return None;
        }
        let tfar = match ray.t_max {
            t if t == f32::INFINITY => f32::MAX,
            t if t > 0.0 => t,
            _ => return None,
        };
        Some(ffi::Ray {
            org: ray.o.to_array(),
            tnear: 0.0,
            dir: ray.d.to_array(),
            time: 0.0,
            tfar,
            mask: u32::MAX,
            id: 0,
            flags: 0,
        })
    }

    /// The closest triangle hit, from Embree, if it is within `(0, t_max)` (when it is
    /// not, no other is: it is the closest).
    #[inline]
    fn triangle_hit(&self, ray: &Ray) -> Option<Hit> {
        let invalid = ffi::INVALID_GEOMETRY_ID;
        let mut rayhit = ffi::RayHit {
            ray: Self::embree_ray(ray)?,
            hit: ffi::Hit {
                ng: [0.0; 3],
                u: 0.0,
                v: 0.0,
                prim_id: invalid,
                geom_id: invalid,
                inst_id: [invalid],
            },
        };
        let mut context = ffi::IntersectContext::new(None);
        // SAFETY: the scene is committed; both structures are valid and aligned.
        unsafe { ffi::rtcIntersect1(self.scene, &mut context, &mut rayhit) };
        let hit = rayhit.hit;
        (hit.geom_id != invalid && within(rayhit.ray.tfar, ray.t_max)).then(|| Hit {
            shape: hit.geom_id,
            prim: PrimitiveHit {
                t: rayhit.ray.tfar,
                prim: hit.prim_id,
                b: Vec2::new(hit.u, hit.v),
            },
        })
    }
}

impl Accel for EmbreeAccel {
    fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        self.analytic
            .closest_hit_before(ray, self.triangle_hit(ray))
    }

    fn occluded(&self, ray: &Ray) -> bool {
        if let Some(mut eray) = Self::embree_ray(ray) {
            let mut context = OcclusionContext {
                context: ffi::IntersectContext::new(Some(keep_within_t_max)),
                t_max: ray.t_max,
            };
            // SAFETY: the scene is committed; the structures are valid and aligned, and the
            // filter gets the `OcclusionContext` it expects.
            unsafe { ffi::rtcOccluded1(self.scene, &mut context.context, &mut eray) };
            // Embree marks an occluded ray by setting tfar to -inf.
            if eray.tfar < 0.0 {
                return true;
            }
        }
        self.analytic.occluded(ray)
    }
}

impl Drop for EmbreeAccel {
    fn drop(&mut self) {
        // SAFETY: both handles were created by `new` and are released once; the scene
        // before the device it belongs to.
        unsafe {
            if !self.scene.is_null() {
                ffi::rtcReleaseScene(self.scene);
            }
            ffi::rtcReleaseDevice(self.device);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::test_scenes::{self, brute_force, random_rays, random_scene};
    use crate::accel::{AccelBackend, WatertightRay};
    use crate::geometry::Sphere;
    use crate::math::Mat4;

    fn embree(shapes: &[Arc<Geometry>]) -> EmbreeAccel {
        EmbreeAccel::new(shapes).unwrap()
    }

    /// Every instruction set Embree 3 has kernels for; Embree uses the best one below each
    /// that the CPU runs.
    const EMBREE_ISAS: [&str; 5] = ["sse2", "sse4.2", "avx", "avx2", "avx512"];

    #[test]
    fn closest_hit_and_occlusion_match_brute_force() {
        test_scenes::assert_matches_brute_force(|shapes| Box::new(embree(shapes)));
    }

    #[test]
    fn barycentrics_match_watertight_ray() {
        let shapes = random_scene(3);
        let accel = embree(&shapes);
        let mut compared = 0;
        for ray in random_rays(5, 2000) {
            let (Some(got), Some(want)) = (accel.closest_hit(&ray), brute_force(&shapes, &ray))
            else {
                continue;
            };
            let is_mesh = matches!(shapes[got.shape as usize].as_ref(), Geometry::Mesh(_));
            if is_mesh && (got.shape, got.prim.prim) == (want.shape, want.prim.prim) {
                let err = (got.prim.b - want.prim.b).abs().max_element();
                assert!(err <= 1e-5, "{got:?} vs {want:?} for {ray:?}");
                compared += 1;
            }
        }
        // Most rays end on a triangle (the cube encloses everything).
        assert!(compared > 1000, "only {compared} triangle hits compared");
    }

    /// `t_max` is exclusive, as for every backend: a hit at exactly `t_max` does not count.
    #[test]
    fn rays_with_nan_or_huge_parts_hit_nothing() {
        let accel = embree(&test_scenes::one_triangle_scene());
        let good = Ray::new(Vec3::new(0.25, 0.25, -1.0), Vec3::Z);
        assert!(accel.closest_hit(&good).is_some());
        for bad in [
            Ray::new(Vec3::new(f32::NAN, 0.25, -1.0), Vec3::Z),
            Ray::new(Vec3::new(0.25, 0.25, f32::NEG_INFINITY), Vec3::Z),
            Ray::new(Vec3::new(0.25, 0.25, -1.0), Vec3::new(0.0, f32::NAN, 1.0)),
            Ray::new(Vec3::new(0.25, 0.25, -2e18), Vec3::Z),
        ] {
            assert!(accel.closest_hit(&bad).is_none() && !accel.occluded(&bad));
        }
    }

    /// With every kernel: a hit at exactly `t_max` does not count, one just before does.
    /// Kernels may round the distance differently (SSE2's is an ulp below the watertight
    /// test's here), so each is bounded at its own.
    #[test]
    fn t_max_is_exclusive_and_empty_scenes_work() {
        let tri = test_scenes::UNIT_TRIANGLE;
        let ray = Ray::new(Vec3::new(0.2, 0.3, 1.0), -Vec3::Z);
        let (t_watertight, _) = WatertightRay::new(&ray)
            .intersect(&tri, f32::INFINITY)
            .unwrap();
        for isa in EMBREE_ISAS {
            let accel = EmbreeAccel::with_max_isa(&test_scenes::one_triangle_scene(), isa).unwrap();
            let t = accel.closest_hit(&ray).unwrap().prim.t;
            assert!((t - t_watertight).abs() <= 1e-6, "max_isa {isa}: t {t}");
            for t_max in [
                t,
                f32::from_bits(t.to_bits() + 1),
                f32::from_bits(t.to_bits() - 1),
                0.0,
            ] {
                let bounded = Ray { t_max, ..ray };
                let want = t_max > t;
                let at = format!("t_max {t_max}, t {t}, max_isa {isa}");
                assert_eq!(accel.closest_hit(&bounded).is_some(), want, "{at}");
                assert_eq!(accel.occluded(&bounded), want, "{at}");
            }
        }
        let empty = embree(&[]);
        assert!(empty.closest_hit(&ray).is_none() && !empty.occluded(&ray));
        let sphere = Sphere::new(Vec3::ZERO, 0.5, &Mat4::IDENTITY, false).unwrap();
        let only_analytic = embree(&[Arc::new(Geometry::Sphere(sphere))]);
        let h = only_analytic.closest_hit(&ray).unwrap();
        let t_sphere = 1.0 - (0.25f32 - 0.2 * 0.2 - 0.3 * 0.3).sqrt();
        assert!(h.shape == 0 && (h.prim.t - t_sphere).abs() < 1e-6);
        assert!(only_analytic.occluded(&ray));
    }

    /// With every kernel, on random rays bounded at Embree's own hit distances: no hit is
    /// reported at or beyond `t_max`, shadow rays agree with closest hits, and the hit
    /// counts once `t_max` is the next float.
    #[test]
    fn t_max_is_exclusive_for_every_kernel() {
        let shapes = random_scene(23);
        for isa in EMBREE_ISAS {
            let accel = EmbreeAccel::with_max_isa(&shapes, isa).unwrap();
            let mut hits = 0;
            for ray in random_rays(29, 1000) {
                let Some(hit) = accel.closest_hit(&ray) else {
                    continue;
                };
                hits += 1;
                let t = hit.prim.t;
                for t_max in [t, f32::from_bits(t.to_bits() + 1)] {
                    let bounded = Ray { t_max, ..ray };
                    let got = accel.closest_hit(&bounded);
                    let at = format!("max_isa {isa}, {bounded:?}");
                    assert!(got.is_none_or(|h| h.prim.t < t_max), "{at}: {got:?}");
                    assert_eq!(accel.occluded(&bounded), got.is_some(), "{at}");
                    if t_max > t {
                        assert!(got.is_some(), "{at}: the hit at {t} is lost");
                    }
                }
            }
            assert!(hits > 500, "max_isa {isa}: only {hits} hits");
        }
    }

    #[test]
    fn cornell_box_renders_the_same_with_both_backends() {
        test_scenes::assert_renders_alike(AccelBackend::Obvhs, AccelBackend::Embree);
    }
}
