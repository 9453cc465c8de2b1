//! Ray–scene intersection behind a small trait, so that backends can be swapped: our own
//! eight-wide BVH ([`WideAccel`]), obvhs's compressed wide BVH ([`ObvhsAccel`]), and Intel
//! Embree 3 (`EmbreeAccel`, with the cargo feature `embree`), chosen by [`AccelBackend`];
//! the SIMD level of their hot code, chosen at run time ([`SimdLevel`]); and the robust ray
//! offsets every backend relies on.

mod analytic;
#[cfg(feature = "embree")]
mod embree;
mod obvhs;
mod simd;
#[cfg(test)]
pub(crate) mod test_scenes;
mod triangle;
mod wide;

#[cfg(feature = "embree")]
pub use self::embree::EmbreeAccel;
pub use self::obvhs::ObvhsAccel;
pub use simd::{SimdError, SimdLevel, SIMD_ENV};
pub use triangle::WatertightRay;
pub use wide::WideAccel;

use crate::geometry::{Geometry, PrimitiveHit};
use crate::interaction::SurfaceInteraction;
use crate::math::{Ray, Vec3};
use std::sync::Arc;

/// A ray's closest hit: which shape and primitive, where along the ray, and the barycentric
/// coordinates for triangles.
#[derive(Clone, Copy, Debug)]
pub struct Hit {
    /// Index of the shape in the scene's shape list.
    pub shape: u32,
    /// The primitive, the distance and barycentrics.
    pub prim: PrimitiveHit,
}

/// The most rays that [`Accel::closest_hits`] and [`Accel::occluded_rays`] take at once.
pub const PACKET: usize = 16;

/// An acceleration structure over all shapes of a scene.
///
/// The packet queries trace up to [`PACKET`] rays at once; their results are those of the
/// single-ray queries, ray by ray, except that between two hits at the very same `t` either
/// may be returned (a backend may share node fetches and traversal decisions among them).
/// The default implementations loop over the single-ray queries inside the backend (one
/// dynamic call per packet, the traversal inlined in the loop). With the surface
/// interactions built in a second loop
/// ([`Scene::intersect_packet`](crate::scene::Scene::intersect_packet)), the Cornell box
/// renders 12 % faster than with one `Scene::intersect` after the other (sixth session, one
/// thread, best of 6: 0.91 s against 1.03 s). Packet traversals of the wide BVH and
/// Embree's 16-ray packets were measured and dropped: faster on coherent camera and shadow
/// rays alone, but no faster or slower in the render, whose packets are incoherent after
/// the first bounce. Interleaving the packet's single-ray walks of the wide BVH (one node
/// or leaf of each ray in turn, so that the node one ray has prefetched arrives while the
/// others work) was slower too (eighth session, one thread, CPU time, best of 5: Cornell box
/// 1.25×, Veach Ajar 1.18×). In the trace_speed example's packet timing even pairs of rays
/// lost to one ray at a time on Veach Ajar's secondary rays, which points at branch
/// prediction: a walk's branches follow from its own history, not from an interleaving.
pub trait Accel: Send + Sync {
    /// The closest hit with `t` in `(0, ray.t_max)`.
    fn closest_hit(&self, ray: &Ray) -> Option<Hit>;

    /// Whether anything is hit with `t` in `(0, ray.t_max)`.
    fn occluded(&self, ray: &Ray) -> bool;

    /// `hits[i] = closest_hit(&rays[i])` for at most [`PACKET`] rays (`hits` is as long as
    /// `rays`).
    fn closest_hits(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        debug_assert!(rays.len() <= PACKET && hits.len() == rays.len());
        for (ray, hit) in rays.iter().zip(hits) {
            *hit = self.closest_hit(ray);
        }
    }

    /// Occlusion of at most [`PACKET`] rays: bit `i` is set when `rays[i]` is occluded.
    fn occluded_rays(&self, rays: &[Ray]) -> u32 {
        debug_assert!(rays.len() <= PACKET);
        rays.iter().enumerate().fold(0, |mask, (i, ray)| {
            mask | (u32::from(self.occluded(ray)) << i)
        })
    }
}

/// The acceleration structure backends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AccelBackend {
    /// [`ObvhsAccel`], always available.
    Obvhs,
    /// `EmbreeAccel`, in builds with the cargo feature `embree`.
    Embree,
    /// [`WideAccel`], always available.
    Wide,
}

impl Default for AccelBackend {
    /// [`WideAccel`], the fastest (faster than Debian's Embree 3 on single rays: measured
    /// with the trace_speed example and `skeltrace render`, see `accel/wide`).
    fn default() -> Self {
        AccelBackend::Wide
    }
}

impl AccelBackend {
    /// The name used on the command line and in render sidecars.
    pub fn name(self) -> &'static str {
        match self {
            AccelBackend::Obvhs => "obvhs",
            AccelBackend::Embree => "embree",
            AccelBackend::Wide => "wide",
        }
    }

    /// Builds this backend's structure over `shapes`, indexed as in the scene.
    /// Fails for a bad `SKELTRACE_SIMD` whatever the backend, so that a typo is never
    /// ignored.
    pub fn build(self, shapes: &[Arc<Geometry>]) -> Result<Box<dyn Accel>, AccelError> {
        SimdLevel::selected()?;
        match self {
            AccelBackend::Obvhs => Ok(Box::new(ObvhsAccel::new(shapes))),
            AccelBackend::Wide => Ok(Box::new(WideAccel::new(shapes)?)),
            #[cfg(feature = "embree")]
            AccelBackend::Embree => Ok(Box::new(EmbreeAccel::new(shapes)?)),
            #[cfg(not(feature = "embree"))]
            AccelBackend::Embree => Err(AccelError::NotBuilt(self)),
        }
    }
}

impl std::str::FromStr for AccelBackend {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "obvhs" => Ok(AccelBackend::Obvhs),
            "embree" => Ok(AccelBackend::Embree),
            "wide" => Ok(AccelBackend::Wide),
            _ => Err(format!(
                "unknown acceleration backend '{s}' (expected wide, obvhs or embree)"
            )),
        }
    }
}

/// Why an acceleration structure could not be built.
#[derive(Debug, thiserror::Error)]
pub enum AccelError {
    /// The backend is not compiled into this build.
    #[error("this build has no {} backend (rebuild with --features embree)", .0.name())]
    NotBuilt(AccelBackend),
    /// Embree reported an error.
    #[error("Embree: {0}")]
    Embree(String),
    /// The SIMD level asked for cannot be used.
    #[error(transparent)]
    Simd(#[from] SimdError),
    /// The scene has more triangles than the backend's structure can address.
    #[error("{count} triangles, more than the {max} the wide BVH can hold")]
    TooManyTriangles {
        /// The scene's triangle count.
        count: usize,
        /// The backend's limit.
        max: usize,
    },
}

/// Every triangle of every mesh among `shapes`, with its `(shape index, triangle index
/// within the shape)`.
pub(crate) fn mesh_triangles(shapes: &[Arc<Geometry>]) -> (Vec<[Vec3; 3]>, Vec<(u32, u32)>) {
    let mut triangles = Vec::new();
    let mut ids = Vec::new();
    for (s, g) in shapes.iter().enumerate() {
        if let Geometry::Mesh(m) = g.as_ref() {
            for i in 0..m.triangle_count() {
                triangles.push(m.triangle(i));
                ids.push((s as u32, i as u32));
            }
        }
    }
    (triangles, ids)
}

/// Relative size of ray-origin offsets, Mitsuba's `math::RayEpsilon` (1500 ulp at 1).
pub const RAY_EPSILON: f32 = f32::EPSILON * 0.5 * 1500.0;
/// Shadow rays stop this fraction short of their target, Mitsuba's `math::ShadowEpsilon`.
pub const SHADOW_EPSILON: f32 = RAY_EPSILON * 10.0;

/// `p` moved off the surface with geometric normal `n`, to the side of direction `d`, by an
/// amount proportional to the magnitude of `p` (floating-point error grows with it).
#[inline]
pub fn offset_origin(p: Vec3, n: Vec3, d: Vec3) -> Vec3 {
    let mag = (1.0 + p.abs().max_element()) * RAY_EPSILON;
    p + n * mag.copysign(n.dot(d))
}

impl SurfaceInteraction {
    /// A ray leaving the surface in world direction `d`, origin offset off the surface.
    #[inline]
    pub fn spawn_ray(&self, d: Vec3) -> Ray {
        Ray::new(offset_origin(self.p, self.n, d), d)
    }

    /// A shadow ray from the surface toward point `target`, stopping just short of it.
    #[inline]
    pub fn spawn_ray_to(&self, target: Vec3) -> Ray {
        let o = offset_origin(self.p, self.n, target - self.p);
        let d = target - o;
        let dist = d.length();
        Ray {
            o,
            d: d / dist,
            t_max: dist * (1.0 - SHADOW_EPSILON),
        }
    }
}
