//! How a path chooses its next direction at a surface: a replaceable strategy, so that a
//! guided lobe can be mixed with BSDF sampling without touching the integrator.

use crate::bsdfs::{Bsdf, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::math::Vec3;
use crate::sampler::Sampler;

/// A way of sampling the next direction of a path at a surface point.
///
/// What the strategy needs to know of a vertex (for a guide: the lobe toward its
/// importance point) is worked out once, by [`DirectionStrategy::at_vertex`], and handed
/// to `sample` and to each `pdf` at that vertex. `sample` returns a [`BsdfSample`] whose
/// `pdf` is the strategy's *full* density of `wi` (for a mixture: the mixture density) and
/// whose `weight` is `bsdf.eval(wo, wi) / pdf`; `pdf` must return that same density, because
/// the integrator's MIS weights for next-event estimation use it. Delta samples keep the
/// BSDF's meaning (no MIS). Directions are in the local shading frame of `si`.
pub trait DirectionStrategy: Send + Sync {
    /// What the strategy keeps of a vertex between its sample and its densities.
    type Vertex: Copy + Default;

    /// Works out what `sample` and `pdf` need at `si` with `bsdf`; draws no number.
    fn at_vertex(&self, si: &SurfaceInteraction, bsdf: &dyn Bsdf) -> Self::Vertex;

    /// Samples `wi` for outgoing direction `wo` at the vertex `at` (of `si`).
    fn sample(
        &self,
        at: &Self::Vertex,
        si: &SurfaceInteraction,
        bsdf: &dyn Bsdf,
        wo: Vec3,
        sampler: &mut dyn Sampler,
    ) -> Option<BsdfSample>;

    /// The density with which [`DirectionStrategy::sample`] returns `wi` at vertex `at`.
    fn pdf(
        &self,
        at: &Self::Vertex,
        si: &SurfaceInteraction,
        bsdf: &dyn Bsdf,
        wo: Vec3,
        wi: Vec3,
    ) -> f32;
}

/// Plain BSDF importance sampling (Mitsuba's `path`): one number for the lobe, two for the
/// direction.
#[derive(Clone, Copy, Debug, Default)]
pub struct BsdfSampling;

impl DirectionStrategy for BsdfSampling {
    type Vertex = ();

    #[inline]
    fn at_vertex(&self, _si: &SurfaceInteraction, _bsdf: &dyn Bsdf) {}

    #[inline]
    fn sample(
        &self,
        _at: &(),
        si: &SurfaceInteraction,
        bsdf: &dyn Bsdf,
        wo: Vec3,
        sampler: &mut dyn Sampler,
    ) -> Option<BsdfSample> {
        let u1 = sampler.next_1d();
        let u2 = sampler.next_2d();
        bsdf.sample(si, wo, u1, u2)
    }

    #[inline]
    fn pdf(&self, _at: &(), si: &SurfaceInteraction, bsdf: &dyn Bsdf, wo: Vec3, wi: Vec3) -> f32 {
        bsdf.pdf(si, wo, wi)
    }
}
