//! How a path chooses its next direction at a surface: a replaceable strategy, so that a
//! guided lobe can be mixed with BSDF sampling without touching the integrator.

use crate::bsdfs::{Bsdf, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::math::Vec3;
use crate::sampler::Sampler;

/// A way of sampling the next direction of a path at a surface point.
///
/// `sample` returns a [`BsdfSample`] whose `pdf` is the strategy's *full* density of `wi`
/// (for a mixture: the mixture density) and whose `weight` is `bsdf.eval(wo, wi) / pdf`;
/// `pdf` must return that same density, because the integrator's MIS weights for next-event
/// estimation use it. Delta samples keep the BSDF's meaning (no MIS). Directions are in the
/// local shading frame of `si`.
pub trait DirectionStrategy: Send + Sync {
    /// Samples `wi` for outgoing direction `wo`.
    fn sample(
        &self,
        si: &SurfaceInteraction,
        bsdf: &dyn Bsdf,
        wo: Vec3,
        sampler: &mut dyn Sampler,
    ) -> Option<BsdfSample>;

    /// The density with which [`DirectionStrategy::sample`] returns `wi`.
    fn pdf(&self, si: &SurfaceInteraction, bsdf: &dyn Bsdf, wo: Vec3, wi: Vec3) -> f32;
}

/// Plain BSDF importance sampling (Mitsuba's `path`): one number for the lobe, two for the
/// direction.
#[derive(Clone, Copy, Debug, Default)]
pub struct BsdfSampling;

impl DirectionStrategy for BsdfSampling {
    #[inline]
    fn sample(
        &self,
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
    fn pdf(&self, si: &SurfaceInteraction, bsdf: &dyn Bsdf, wo: Vec3, wi: Vec3) -> f32 {
        bsdf.pdf(si, wo, wi)
    }
}
