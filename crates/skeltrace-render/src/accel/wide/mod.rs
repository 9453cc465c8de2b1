//! Our own backend: an eight-wide BVH traversed one ray at a time with eight-lane box and
//! triangle tests, as Embree's BVH8 and pbrt-v4 do it. Built by binned SAH and collapsed
//! into nodes of eight children ([`build`]); leaves hold triangles in packs of eight, tested
//! with the watertight test of [`WatertightRay`](super::WatertightRay) on every lane
//! ([`pack`]), so hits are those of the scalar test bit for bit; boxes are tested with Ize's
//! robust slab test ([`traverse`]). The analytic shapes stay in a list, as for the other
//! backends. The packet queries prepare their rays together in vector lanes ([`packet`]),
//! then walk the tree one ray at a time (one thread, best of 5: Cornell box 0.957×, Veach
//! Ajar 0.983× the time of preparing each ray alone).
//!
//! The queries are generic over the lanes' instruction set ([`lanes::Isa`]) and run at the
//! [`SimdLevel`] chosen when the accelerator is built ([`Dispatch`]): the default build is
//! portable, and the packet setup, traversal and tests are compiled for AVX2 and AVX-512
//! too. Every level gives the same bits (the tests compare them).
//!
//! Memory, not arithmetic, bounds big meshes: on a 1.2-million-triangle mesh a ray visits
//! about six nodes and 1.2 packs (the `--stats` of the trace_speed example), nearly one path
//! down the tree, each step a cache miss. So the nodes and packs live on huge pages
//! ([`huge`]), as Embree's do, and the nodes and first packs of the children a ray meets are
//! prefetched as soon as their boxes are tested ([`traverse`]).
//!
//! Measured single-thread with the trace_speed example (best of 3, interleaved, Mrays/s
//! primary / secondary / shadow; Embree 3.13.5 robust, high quality, in brackets): Cornell
//! box 10.5 / 11.7 / 21.1 (8.2 / 9.4 / 11.5); Veach Ajar 6.6 / 5.1 / 10.7 (6.1 / 5.1 / 5.7),
//! load and build 0.44 s (0.36 s); the blob of `scripts/make-bench-scene` at `--size 160`
//! (300 k triangles) 3.8 / 3.9 / 7.5 (3.9 / 4.0 / 6.8) and at the default size (1.2 M
//! triangles) 2.85 / 2.6 / 5.6 (2.8 / 2.8 / 4.4), load and build 0.74 s (0.52 s); over four
//! such runs on the blob the ratios to Embree were 0.89–1.03 / 0.86–0.94 / 1.18–1.27, and
//! before huge pages and prefetching 0.77 / 0.66 / 0.98. Tried and dropped: 64 centroid
//! bins (SAH cost 12.04 → 11.99, same work per ray); child boxes quantized to 8 bits per
//! plane (128-byte nodes): slower everywhere (blob 2.9 / 2.7 / 4.9, Cornell box shadow rays
//! 21.6 → 13.8), because the looser boxes make rays leaving a surface test twice as many
//! packs (shadow 0.51 → 1.22 per ray); sibling nodes side by side in memory: blob 5 % slower.

mod build;
mod huge;
pub(crate) mod lanes;
mod pack;
mod packet;
mod traverse;

use super::analytic::AnalyticList;
use super::simd::{Dispatch, Kernel, SimdLevel};
use super::{mesh_triangles, Accel, AccelError, Hit, PACKET};
use crate::geometry::{Geometry, PrimitiveHit};
use crate::math::Ray;
use huge::HugeArray;
use lanes::Isa;
use pack::TrianglePack;
use packet::PacketSetup;
use std::sync::Arc;
pub use traverse::TraversalStats;
use traverse::{Node, PreparedRay};

/// A child of a wide node: another node (its index), or a leaf (high bit set): a run of
/// consecutive triangle lanes (lane `8 p + l` is lane `l` of pack `p`), the count less one
/// in the next four bits, the first lane in the low 27.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ChildRef(u32);

impl ChildRef {
    const LEAF: u32 = 1 << 31;
    const FIRST_BITS: u32 = 27;
    /// An unused child slot; its box is empty, so no ray visits it.
    const EMPTY: ChildRef = ChildRef(u32::MAX);

    fn node(index: usize) -> Self {
        debug_assert!(index < Self::LEAF as usize);
        Self(index as u32)
    }

    fn leaf(first: usize, count: usize) -> Self {
        debug_assert!(count <= build::MAX_LEAF);
        debug_assert!(first < 1 << Self::FIRST_BITS && (1..=16).contains(&count));
        Self(Self::LEAF | ((count as u32 - 1) << Self::FIRST_BITS) | first as u32)
    }

    /// The first lane and the lane count, if a leaf.
    #[inline(always)]
    fn leaf_lanes(self) -> Option<(usize, usize)> {
        (self.0 & Self::LEAF != 0).then(|| {
            let first = self.0 & ((1 << Self::FIRST_BITS) - 1);
            let count = ((self.0 >> Self::FIRST_BITS) & 15) + 1;
            (first as usize, count as usize)
        })
    }
}

/// The most triangles a [`WideBvh`] can address: 27 bits of lane index, at least half of
/// the lanes holding triangles.
const MAX_TRIANGLES: usize = 1 << (ChildRef::FIRST_BITS - 1);

/// The eight-wide BVH over a scene's triangles.
pub(crate) struct WideBvh {
    /// Depth-first: a node's children come after it.
    nodes: HugeArray<Node>,
    packs: HugeArray<TrianglePack>,
    /// `(shape, triangle within shape)` of each lane (`u32::MAX` for padding).
    ids: Vec<(u32, u32)>,
    /// `None` for a scene without triangles.
    root: Option<ChildRef>,
}

/// The wide BVH over all triangles plus a list of analytic shapes, queried at one SIMD
/// level.
pub struct WideAccel {
    bvh: WideBvh,
    analytic: AnalyticList,
    simd: Dispatch,
}

impl WideAccel {
    /// Builds the structure over `shapes`, indexed as in the scene, for
    /// [`SimdLevel::selected`]; fails for a bad `SKELTRACE_SIMD` and for more triangles than
    /// the node layout addresses (67 million).
    pub fn new(shapes: &[Arc<Geometry>]) -> Result<Self, AccelError> {
        Self::with_level(shapes, SimdLevel::selected()?)
    }

    /// [`WideAccel::new`] at `level`; fails if the CPU does not run it.
    pub fn with_level(shapes: &[Arc<Geometry>], level: SimdLevel) -> Result<Self, AccelError> {
        let simd = Dispatch::new(level)?;
        let (triangles, ids) = mesh_triangles(shapes);
        if triangles.len() > MAX_TRIANGLES {
            return Err(AccelError::TooManyTriangles {
                count: triangles.len(),
                max: MAX_TRIANGLES,
            });
        }
        Ok(Self {
            bvh: build::build(&triangles, &ids),
            analytic: AnalyticList::new(shapes),
            simd,
        })
    }

    /// The SIMD level of the queries.
    pub fn simd_level(&self) -> SimdLevel {
        self.simd.level()
    }

    /// The traversal work of closest-hit (or, with `occlusion`, occlusion) queries of the
    /// triangles over `rays`, and the tree's SAH cost: for comparing builds.
    pub fn stats(&self, rays: &[Ray], occlusion: bool) -> TraversalStats {
        let rays: Vec<Ray> = rays.iter().copied().filter(Self::traceable).collect();
        self.bvh.stats(&rays, occlusion)
    }

    /// Whether the triangles can be hit at all: a ray with a NaN or infinite origin or
    /// direction hits nothing, as with Embree (and it would visit every node).
    #[inline]
    fn traceable(ray: &Ray) -> bool {
        ray.o.is_finite() && ray.d.is_finite()
    }
}

/// The queries at one SIMD level, in the dispatched kernels. No closures or iterator
/// adaptors on the way to the traversal: LLVM may keep those out of line, and code out of
/// line is compiled without the level's features (each lane operation becoming a call).
impl WideAccel {
    /// Ray `i` of `setup` (which is `ray`), prepared if it is traceable.
    #[inline(always)]
    fn prepare<I: Isa>(isa: I, setup: &PacketSetup, i: usize, ray: &Ray) -> Option<PreparedRay<I>> {
        if setup.traceable(i) {
            Some(setup.prepared(isa, i, ray))
        } else {
            None
        }
    }

    /// `ray` alone, prepared if it is traceable.
    #[inline(always)]
    fn prepare_alone<I: Isa>(isa: I, ray: &Ray) -> Option<PreparedRay<I>> {
        if Self::traceable(ray) {
            Some(PreparedRay::new(isa, ray))
        } else {
            None
        }
    }

    /// The closest hit of `ray`, prepared as `prepared` when it is traceable.
    #[inline(always)]
    fn closest_hit_prepared<I: Isa>(
        &self,
        ray: &Ray,
        prepared: Option<PreparedRay<I>>,
    ) -> Option<Hit> {
        let triangle = match prepared {
            Some(p) => self.bvh.closest_hit(ray, &p),
            None => None,
        };
        let triangle = triangle.map(|h| {
            let (shape, prim) = self.bvh.ids[h.index];
            Hit {
                shape,
                prim: PrimitiveHit {
                    t: h.t,
                    prim,
                    b: h.b,
                },
            }
        });
        self.analytic.closest_hit_before(ray, triangle)
    }

    /// Whether `ray`, prepared as `prepared` when it is traceable, is blocked.
    #[inline(always)]
    fn occluded_prepared<I: Isa>(&self, ray: &Ray, prepared: Option<PreparedRay<I>>) -> bool {
        let triangle = match prepared {
            Some(p) => self.bvh.occluded(ray, &p),
            None => false,
        };
        triangle || self.analytic.occluded(ray)
    }
}

/// The queries of [`Accel`] as kernels, run at the accelerator's SIMD level: the packet
/// queries prepare their rays together (`packet::PacketSetup`), the single-ray ones one by
/// one.
mod kernels {
    use super::*;

    /// [`Accel::closest_hit`].
    pub(super) struct ClosestHit<'a>(pub &'a WideAccel, pub &'a Ray);

    impl Kernel for ClosestHit<'_> {
        type Output = Option<Hit>;

        #[inline(always)]
        fn run<I: Isa>(self, isa: I) -> Option<Hit> {
            let Self(accel, ray) = self;
            accel.closest_hit_prepared(ray, WideAccel::prepare_alone(isa, ray))
        }
    }

    /// [`Accel::occluded`].
    pub(super) struct Occluded<'a>(pub &'a WideAccel, pub &'a Ray);

    impl Kernel for Occluded<'_> {
        type Output = bool;

        #[inline(always)]
        fn run<I: Isa>(self, isa: I) -> bool {
            let Self(accel, ray) = self;
            accel.occluded_prepared(ray, WideAccel::prepare_alone(isa, ray))
        }
    }

    /// [`Accel::closest_hits`].
    pub(super) struct ClosestHits<'a>(pub &'a WideAccel, pub &'a [Ray], pub &'a mut [Option<Hit>]);

    impl Kernel for ClosestHits<'_> {
        type Output = ();

        #[inline(always)]
        fn run<I: Isa>(self, isa: I) {
            let Self(accel, rays, hits) = self;
            let setup = PacketSetup::new(rays);
            for i in 0..rays.len() {
                let prepared = WideAccel::prepare(isa, &setup, i, &rays[i]);
                hits[i] = accel.closest_hit_prepared(&rays[i], prepared);
            }
        }
    }

    /// [`Accel::occluded_rays`].
    pub(super) struct OccludedRays<'a>(pub &'a WideAccel, pub &'a [Ray]);

    impl Kernel for OccludedRays<'_> {
        type Output = u32;

        #[inline(always)]
        fn run<I: Isa>(self, isa: I) -> u32 {
            let Self(accel, rays) = self;
            let setup = PacketSetup::new(rays);
            let mut mask = 0;
            for (i, ray) in rays.iter().enumerate() {
                let prepared = WideAccel::prepare(isa, &setup, i, ray);
                mask |= u32::from(accel.occluded_prepared(ray, prepared)) << i;
            }
            mask
        }
    }
}

impl Accel for WideAccel {
    fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        self.simd.run(kernels::ClosestHit(self, ray))
    }

    fn occluded(&self, ray: &Ray) -> bool {
        self.simd.run(kernels::Occluded(self, ray))
    }

    fn closest_hits(&self, rays: &[Ray], hits: &mut [Option<Hit>]) {
        debug_assert!(rays.len() <= PACKET && hits.len() == rays.len());
        self.simd.run(kernels::ClosestHits(self, rays, hits))
    }

    fn occluded_rays(&self, rays: &[Ray]) -> u32 {
        debug_assert!(rays.len() <= PACKET);
        self.simd.run(kernels::OccludedRays(self, rays))
    }
}

#[cfg(test)]
mod tests;
