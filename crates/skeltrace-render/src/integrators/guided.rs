//! Guided direction sampling (paper Sec. 5, NOTES §7): at a surface point, a power-cosine
//! lobe around the direction toward an *importance point* is mixed with BSDF sampling.
//!
//! The lobe alone is biased (it never reaches the far side of the hemisphere from its axis:
//! AFIG 2012 saw fireflies and dark corners), so the strategy is a one-sample mixture: with
//! probability `c` the lobe, otherwise the BSDF, and the density of a direction is
//! `c·p_lobe + (1 − c)·p_bsdf` whichever technique drew it. The integrator uses that same
//! density in its MIS weights against next-event estimation, so the estimate stays unbiased
//! for any guide, even one that points away from the light. Where the guide has nothing to
//! say, at BSDFs with a delta lobe, or at BSDFs without a lobe with a density, the strategy is
//! plain BSDF sampling.
//!
//! Beyond the paper, the lobe is folded into the hemisphere the path arrived from
//! ([`PowerCosineLobe::sample_folded`]): its directions below the surface are mirrored above
//! it instead of ending the path (a lobe along a floor loses half its samples otherwise).
//! Transmission stays reachable through the BSDF half of the mixture, so the estimate stays
//! unbiased; `docs/guiding.md` has the measurement.
//!
//! Where the importance points come from is the guide's business ([`ImportanceGuide`]); the
//! skeleton of the scene's void is one source (`skeltrace-guide`).

use super::strategy::DirectionStrategy;
use crate::bsdfs::{Bsdf, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::math::{sin_cos_turns, Frame, Spectrum, Vec2, Vec3};
use crate::sampler::Sampler;
use std::f32::consts::TAU;
use std::sync::Arc;

/// A source of importance points: where paths leaving a surface point should head for.
pub trait ImportanceGuide: Send + Sync + std::fmt::Debug {
    /// The importance point (world space) for paths leaving `si`, or `None` where the guide
    /// has none. Must depend on `si` alone: [`GuidedSampling`]'s `sample` and `pdf` both
    /// ask, and they must agree.
    fn importance_point(&self, si: &SurfaceInteraction) -> Option<Vec3>;
}

/// The power-cosine lobe `p(ω) = (s + 1)/(2π) · cos^s α` around a unit axis, `α` the angle
/// between `ω` and the axis, zero for `α ≥ π/2` (the paper's normalisation, Sec. 5).
#[derive(Clone, Copy, Debug)]
pub struct PowerCosineLobe {
    frame: Frame,
    exponent: f32,
    /// `exponent` when it is a small whole number: `cos^s` is then a few multiplications
    /// (`powi`) instead of a `powf`, which was 5 % of a guided render's time.
    whole_exponent: Option<i32>,
}

impl PowerCosineLobe {
    /// The lobe of exponent `s ≥ 0` around unit vector `axis`.
    pub fn new(axis: Vec3, exponent: f32) -> Self {
        let whole = exponent == exponent.round() && (0.0..=64.0).contains(&exponent);
        Self {
            frame: Frame::from_normal(axis),
            exponent,
            whole_exponent: whole.then_some(exponent as i32),
        }
    }

    /// `cos_alpha^s`.
    #[inline]
    fn cos_power(&self, cos_alpha: f32) -> f32 {
        match self.whole_exponent {
            Some(n) => cos_alpha.powi(n),
            None => cos_alpha.powf(self.exponent),
        }
    }

    /// A direction drawn with density [`PowerCosineLobe::pdf`] from `u ∈ [0, 1)²`:
    /// `cos α = (1 − u.x)^(1/(s+1))` (inverting the lobe's CDF in `cos α`), `φ = 2π u.y`.
    #[inline]
    pub fn sample(&self, u: Vec2) -> Vec3 {
        let cos_alpha = (1.0 - u.x).powf(1.0 / (self.exponent + 1.0));
        let sin_alpha = (1.0 - cos_alpha * cos_alpha).max(0.0).sqrt();
        let (s, c) = sin_cos_turns(u.y);
        self.frame
            .to_world(Vec3::new(sin_alpha * c, sin_alpha * s, cos_alpha))
    }

    /// The solid-angle density of unit direction `w`.
    #[inline]
    pub fn pdf(&self, w: Vec3) -> f32 {
        let cos_alpha = w.dot(self.frame.n);
        if cos_alpha <= 0.0 {
            return 0.0;
        }
        (self.exponent + 1.0) / TAU * self.cos_power(cos_alpha)
    }

    /// [`PowerCosineLobe::sample`] folded into the local hemisphere of sign `side` (`z` of
    /// the same sign): a direction drawn on the other side is mirrored across the surface's
    /// plane (`z → −z`). A lobe toward a point seen at a grazing angle puts half its mass
    /// below the surface, where a reflecting BSDF gives nothing and the path would end;
    /// folded, that mass samples the mirror directions instead.
    #[inline]
    pub fn sample_folded(&self, u: Vec2, side: f32) -> Vec3 {
        let w = self.sample(u);
        if w.z * side < 0.0 {
            Vec3::new(w.x, w.y, -w.z)
        } else {
            w
        }
    }

    /// The density of [`PowerCosineLobe::sample_folded`]: `p(w) + p(mirror of w)` on the side
    /// `side`, zero on the other.
    #[inline]
    pub fn pdf_folded(&self, w: Vec3, side: f32) -> f32 {
        if w.z * side < 0.0 {
            return 0.0;
        }
        self.pdf(w) + self.pdf(Vec3::new(w.x, w.y, -w.z))
    }
}

/// The settings of [`GuidedSampling`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuidingSettings {
    /// Probability `c` of sampling the lobe instead of the BSDF, in `[0, 1)`.
    pub guide_prob: f32,
    /// The lobe's exponent `s` (the paper's "strength"): larger is narrower.
    pub exponent: f32,
}

impl Default for GuidingSettings {
    /// `c = 0.25`, `s = 8`, chosen by measurement (`scripts/sweep-guiding`): at equal
    /// samples per pixel, near the benchmark's sample counts (1024 spp), it had the lowest
    /// 8-bit MSE of the seven settings tried on the corridor, a variant of it that is not in
    /// `../shared` and Veach Ajar, 4-5 % under AFIG 2012's `c = 0.5`, `s = 2` (NOTES §7);
    /// at 128 spp it was within 0.7 % of the best (geometric mean over four guided scenes).
    /// `docs/guiding.md`.
    fn default() -> Self {
        Self {
            guide_prob: 0.25,
            exponent: 8.0,
        }
    }
}

impl GuidingSettings {
    /// Checks that `c ∈ [0, 1)` (a mixture that never samples the BSDF would be biased) and
    /// `s ≥ 0`, both finite.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.guide_prob >= 0.0 && self.guide_prob < 1.0) {
            return Err(format!(
                "the guiding probability must be in [0, 1) (1 would never sample the BSDF, \
                 which is biased), found {}",
                self.guide_prob
            ));
        }
        if !(self.exponent >= 0.0 && self.exponent.is_finite()) {
            return Err(format!(
                "the lobe's exponent (skeleton strength) must be finite and >= 0, found {}",
                self.exponent
            ));
        }
        Ok(())
    }
}

/// Mixture of a [`PowerCosineLobe`] toward the guide's importance point and BSDF sampling.
#[derive(Clone, Debug)]
pub struct GuidedSampling {
    guide: Arc<dyn ImportanceGuide>,
    settings: GuidingSettings,
}

impl GuidedSampling {
    /// The strategy for `guide` with `settings` (checked by [`GuidingSettings::validate`]).
    pub fn new(guide: Arc<dyn ImportanceGuide>, settings: GuidingSettings) -> Result<Self, String> {
        settings.validate()?;
        Ok(Self { guide, settings })
    }

    /// The lobe for paths leaving `si` through `bsdf` (local shading frame), or `None` where
    /// the strategy is plain BSDF sampling.
    #[inline]
    fn lobe(&self, si: &SurfaceInteraction, bsdf: &dyn Bsdf) -> Option<PowerCosineLobe> {
        let flags = bsdf.flags();
        if flags.delta || !flags.smooth || self.settings.guide_prob <= 0.0 {
            return None;
        }
        let target = self.guide.importance_point(si)?;
        let axis = si.to_local(target - si.p).normalize_or_zero();
        (axis != Vec3::ZERO).then(|| PowerCosineLobe::new(axis, self.settings.exponent))
    }

    /// The mixture density of `wi` given the lobe's and the BSDF's densities.
    #[inline]
    fn mixture_pdf(&self, lobe_pdf: f32, bsdf_pdf: f32) -> f32 {
        let c = self.settings.guide_prob;
        c * lobe_pdf + (1.0 - c) * bsdf_pdf
    }
}

impl DirectionStrategy for GuidedSampling {
    /// The vertex's lobe toward its importance point (`None`: plain BSDF sampling there).
    type Vertex = Option<PowerCosineLobe>;

    /// Looks up the importance point, once per vertex: the nearest-node grid's load is
    /// usually a cache miss, and the sample and the light sample's MIS weight both need it.
    #[inline]
    fn at_vertex(&self, si: &SurfaceInteraction, bsdf: &dyn Bsdf) -> Option<PowerCosineLobe> {
        self.lobe(si, bsdf)
    }

    /// Draws the same three numbers as [`super::BsdfSampling`]: the first chooses the
    /// technique and, rescaled, the BSDF's lobe; the pair gives the direction.
    fn sample(
        &self,
        at: &Option<PowerCosineLobe>,
        si: &SurfaceInteraction,
        bsdf: &dyn Bsdf,
        wo: Vec3,
        sampler: &mut dyn Sampler,
    ) -> Option<BsdfSample> {
        let u1 = sampler.next_1d();
        let u2 = sampler.next_2d();
        let Some(lobe) = at else {
            return bsdf.sample(si, wo, u1, u2);
        };
        let c = self.settings.guide_prob;
        // The relative IOR only steers Russian roulette: a lobe direction through a rough
        // dielectric keeps 1, which leaves the estimate unbiased.
        let side = wo.z;
        let (wi, f, bsdf_pdf, eta) = if u1 < c {
            let wi = lobe.sample_folded(u2, side);
            (wi, bsdf.eval(si, wo, wi), bsdf.pdf(si, wo, wi), 1.0)
        } else {
            let u1 = ((u1 - c) / (1.0 - c)).min(1.0 - f32::EPSILON / 2.0);
            let bs = bsdf.sample(si, wo, u1, u2)?;
            if bs.delta {
                return Some(bs);
            }
            (bs.wi, bs.weight * bs.pdf, bs.pdf, bs.eta)
        };
        let pdf = self.mixture_pdf(lobe.pdf_folded(wi, side), bsdf_pdf);
        if pdf.is_nan() || pdf <= 0.0 || f == Spectrum::ZERO {
            return None;
        }
        Some(BsdfSample {
            eta,
            ..BsdfSample::smooth(wi, f / pdf, pdf)
        })
    }

    fn pdf(
        &self,
        at: &Option<PowerCosineLobe>,
        si: &SurfaceInteraction,
        bsdf: &dyn Bsdf,
        wo: Vec3,
        wi: Vec3,
    ) -> f32 {
        let bsdf_pdf = bsdf.pdf(si, wo, wi);
        match at {
            Some(lobe) => self.mixture_pdf(lobe.pdf_folded(wi, wo.z), bsdf_pdf),
            None => bsdf_pdf,
        }
    }
}

#[cfg(test)]
mod tests;
