//! Blend of two BSDFs (Mitsuba's `blendbsdf`).
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `weight` | float or texture | required | Blending weight in [0, 1]: 0 is the first BSDF, 1 the second |
//! | (nested) | two bsdfs | — | The BSDFs blended, in file order |
//!
//! `f = (1 − w) f₀ + w f₁`, with `w` the weight texture's scalar value
//! ([`Texture::eval_1`]) clamped to [0, 1]. Sampling picks one BSDF with probability
//! `1 − w` or `w` and samples it; a sample from a lobe with a density is then given the
//! blend's full density `(1 − w) p₀ + w p₁` and weight `f / p`, so that the returned pdf is
//! [`pdf`](Bsdf::pdf), as Mitsuba 3.9.1's is too (measured on its samples). A delta sample keeps its weight, its probability scaled by the choice's, and
//! every sample its lobe's relative IOR. A blend of a transmissive BSDF renders as the
//! equivalent single BSDF (a rough dielectric blended with black diffuse as one with
//! reflectance and transmittance scaled by `1 − w`); Mitsuba 3.9.1's renders a rough glass
//! sphere about 2% brighter than its own equivalent, which skeltrace does not copy.
//!
//! ```xml
//! <bsdf type="blendbsdf">
//!     <float name="weight" value="0.3"/>
//!     <bsdf type="diffuse"/>
//!     <bsdf type="roughconductor"/>
//! </bsdf>
//! ```

use super::{unit_scalar, Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use crate::textures::Texture;
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// A linear blend of two BSDFs.
#[derive(Debug)]
pub struct BlendBsdf {
    weight: Arc<dyn Texture>,
    nested: [Arc<dyn Bsdf>; 2],
    flags: BsdfFlags,
}

impl BlendBsdf {
    /// Blends `first` (weight 0) and `second` (weight 1) by the scalar texture `weight`.
    pub fn new(weight: Arc<dyn Texture>, first: Arc<dyn Bsdf>, second: Arc<dyn Bsdf>) -> Self {
        let (a, b) = (first.flags(), second.flags());
        let flags = BsdfFlags {
            delta: a.delta || b.delta,
            smooth: a.smooth || b.smooth,
        };
        Self {
            weight,
            nested: [first, second],
            flags,
        }
    }

    /// Builds the blend from its scene object and its two nested BSDFs.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        let nested = loader.nested_bsdfs(obj, &["weight"], 2)?;
        if obj.value("weight").is_none() {
            return Err(obj.error("missing required property 'weight'"));
        }
        let weight = loader.texture(obj, "weight", Vec3::ZERO)?;
        Ok(Self::new(weight, nested[0].clone(), nested[1].clone()))
    }

    /// The probabilities (and blending weights) of the two BSDFs at `si`.
    #[inline]
    fn probabilities(&self, si: &SurfaceInteraction) -> [f32; 2] {
        let w = unit_scalar(&*self.weight, si);
        [1.0 - w, w]
    }
}

impl Bsdf for BlendBsdf {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        let prob = self.probabilities(si);
        // u1 < w picks the second BSDF; the rest of [0, 1) is rescaled for the chosen one.
        let (i, u1) = if u1 < prob[1] {
            (1, u1 / prob[1])
        } else {
            (0, (u1 - prob[1]) / prob[0])
        };
        let mut s = self.nested[i].sample(si, wo, u1.min(1.0 - f32::EPSILON), u2)?;
        let other = 1 - i;
        if s.delta || prob[other] == 0.0 {
            s.pdf *= prob[i];
            return Some(s);
        }
        // The chosen BSDF's eval is weight × pdf; the other one is evaluated.
        let f = s.weight * (s.pdf * prob[i]) + self.nested[other].eval(si, wo, s.wi) * prob[other];
        let pdf = s.pdf * prob[i] + self.nested[other].pdf(si, wo, s.wi) * prob[other];
        // The relative IOR stays the chosen lobe's (a refraction's), for Russian roulette.
        (pdf > 0.0).then(|| BsdfSample {
            eta: s.eta,
            ..BsdfSample::smooth(s.wi, f / pdf, pdf)
        })
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        let prob = self.probabilities(si);
        let mut f = Spectrum::ZERO;
        for (bsdf, p) in self.nested.iter().zip(prob) {
            if p > 0.0 {
                f += bsdf.eval(si, wo, wi) * p;
            }
        }
        f
    }

    fn pdf(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        let prob = self.probabilities(si);
        let mut pdf = 0.0;
        for (bsdf, p) in self.nested.iter().zip(prob) {
            if p > 0.0 {
                pdf += bsdf.pdf(si, wo, wi) * p;
            }
        }
        pdf
    }

    fn flags(&self) -> BsdfFlags {
        self.flags
    }

    fn null_transmission(&self, si: &SurfaceInteraction, wo: Vec3) -> Spectrum {
        let prob = self.probabilities(si);
        self.nested[0].null_transmission(si, wo) * prob[0]
            + self.nested[1].null_transmission(si, wo) * prob[1]
    }
}
