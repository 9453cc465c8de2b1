//! Rough dielectric (Mitsuba's `roughdielectric`): ground or etched glass, a microfacet
//! interface that reflects and refracts.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `distribution` | string | `beckmann` | Microfacet distribution: `beckmann` or `ggx` |
//! | `alpha` | float or texture | 0.1 | Isotropic roughness (RMS slope for Beckmann) |
//! | `alpha_u`, `alpha_v` | float or texture | 0.1 | Anisotropic roughness along the two tangents (instead of `alpha`) |
//! | `sample_visible` | boolean | true | Sample visible normals only (lower variance) |
//! | `int_ior` | float or string | `bk7` (1.5046) | IOR of the inside, a number or a name (see [`IOR_TABLE`](super::fresnel::IOR_TABLE)) |
//! | `ext_ior` | float or string | `air` (1.000277) | IOR of the outside; must differ from `int_ior` |
//! | `specular_reflectance` | rgb, float or texture | 1 | Multiplier of the reflected light; not physical |
//! | `specular_transmittance` | rgb, float or texture | 1 | Multiplier of the transmitted light; not physical |
//!
//! Walter et al.'s (2007) model with a single scattering event. For `wo` and `wi` on the same
//! side, `f = F D G / (4 |cos θo cos θi|)` with the half vector `m ∝ wo + wi`; on opposite
//! sides, with `η` the IOR of `wi`'s side over `wo`'s and `m ∝ wo + η wi` (the generalised
//! half vector),
//! `f = (1 − F) D G |wo·m| |wi·m| / (|cos θo cos θi| (wo·m + η wi·m)²)`: Walter's BTDF times
//! `1/η²`, the compression of radiance into the denser side (Mitsuba's
//! `TransportMode::Radiance`). `F` is the dielectric Fresnel term at `wo·m`, which also picks
//! reflection or refraction when sampling. Without `sample_visible`, normals are drawn from a
//! distribution widened by `1.2 − 0.2 √|cos θo|` (Walter et al.'s trick); the sample weight
//! then includes the ratio of the two distributions, which Mitsuba 3 omits (its weights
//! differ from `eval / pdf` in that mode). The normal points outside; both sides are handled.
//!
//! ```xml
//! <bsdf type="roughdielectric">
//!     <string name="distribution" value="ggx"/>
//!     <float name="alpha" value="0.2"/>
//!     <string name="int_ior" value="bk7"/>
//! </bsdf>
//! ```

use super::fresnel::{fresnel_dielectric, refract_about, relative_ior};
use super::microfacet::{MicrofacetDistribution, Roughness};
use super::{reflect_about, Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use crate::textures::Texture;
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// A rough dielectric interface.
#[derive(Debug)]
pub struct RoughDielectric {
    roughness: Roughness,
    /// Relative IOR, inside over outside.
    eta: f32,
    specular_reflectance: Arc<dyn Texture>,
    specular_transmittance: Arc<dyn Texture>,
}

/// The microfacet normal that scatters `wo` into `wi`, with what the model needs of the pair.
#[derive(Clone, Copy, Debug)]
struct HalfVector {
    /// The (generalised) half vector, in the upper hemisphere.
    m: Vec3,
    /// Whether `wo` and `wi` are on the same side.
    reflect: bool,
    /// IOR of `wi`'s side over `wo`'s (1 for reflection).
    eta: f32,
    wo_m: f32,
    wi_m: f32,
}

impl HalfVector {
    /// `|dm / dwi|`, the density of `wi` per density of `m`.
    #[inline]
    fn jacobian(&self) -> f32 {
        if self.reflect {
            1.0 / (4.0 * self.wi_m.abs())
        } else {
            let denom = self.wo_m + self.eta * self.wi_m;
            (self.eta * self.eta * self.wi_m / (denom * denom)).abs()
        }
    }
}

impl RoughDielectric {
    /// Builds the BSDF from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        loader.check_properties(
            obj,
            &[
                "distribution",
                "alpha",
                "alpha_u",
                "alpha_v",
                "sample_visible",
                "int_ior",
                "ext_ior",
                "specular_reflectance",
                "specular_transmittance",
            ],
        )?;
        let eta = relative_ior(obj)?;
        if eta == 1.0 {
            // The refraction half vector is undefined for an interface that does not refract.
            return Err(obj.error("the interior and exterior IORs must differ"));
        }
        Ok(Self {
            roughness: Roughness::from_object(obj, loader)?,
            eta,
            specular_reflectance: loader.texture(obj, "specular_reflectance", Vec3::ONE)?,
            specular_transmittance: loader.texture(obj, "specular_transmittance", Vec3::ONE)?,
        })
    }

    /// The pair's half vector, `None` where the model is zero: grazing `wo`, a degenerate
    /// half vector, or a microfacet seen from its back by either direction.
    #[inline]
    fn half_vector(&self, wo: Vec3, wi: Vec3) -> Option<HalfVector> {
        if wo.z == 0.0 {
            return None;
        }
        let reflect = wo.z * wi.z > 0.0;
        let eta = match (reflect, wo.z > 0.0) {
            (true, _) => 1.0,
            (false, true) => self.eta,
            (false, false) => 1.0 / self.eta,
        };
        let h = wo + wi * eta;
        let len2 = h.length_squared();
        if len2 == 0.0 || !len2.is_finite() {
            return None;
        }
        let m = h / (len2.sqrt() * h.z.signum());
        let (wo_m, wi_m) = (wo.dot(m), wi.dot(m));
        (wo_m * wo.z > 0.0 && wi_m * wi.z > 0.0).then_some(HalfVector {
            m,
            reflect,
            eta,
            wo_m,
            wi_m,
        })
    }
}

/// The distribution normals are drawn from at `wo`: the BSDF's own with visible-normal
/// sampling, otherwise one widened at grazing angles to lower the sample weights.
#[inline]
fn sampling_distribution(distr: &MicrofacetDistribution, wo: Vec3) -> MicrofacetDistribution {
    if distr.sample_visible {
        *distr
    } else {
        distr.scaled(1.2 - 0.2 * wo.z.abs().sqrt())
    }
}

impl Bsdf for RoughDielectric {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z == 0.0 {
            return None;
        }
        let distr = self.roughness.at(si);
        let sampling = sampling_distribution(&distr, wo);
        // Normals are sampled as seen from the side of `wo`.
        let (m, pdf_m) = sampling.sample(wo * wo.z.signum(), u2);
        if pdf_m <= 0.0 {
            return None;
        }
        let wo_m = wo.dot(m);
        let f = fresnel_dielectric(wo_m, self.eta);
        let reflect = u1 < f.r;
        let (wi, prob, mut weight, eta) = if reflect {
            let w = self.specular_reflectance.eval(si);
            (reflect_about(wo, m), f.r, w, 1.0)
        } else {
            let wi = refract_about(wo, m, f.cos_theta_t, f.eta_ti);
            // Radiance is compressed into the smaller solid angle of the denser side.
            let w = self.specular_transmittance.eval(si) * (f.eta_ti * f.eta_ti);
            (wi, 1.0 - f.r, w, f.eta_it)
        };
        let pair = HalfVector {
            m,
            reflect,
            eta,
            wo_m,
            wi_m: wi.dot(m),
        };
        // Reject what `pdf` gives no density: a refraction that stays on `wo`'s side, a
        // reflection that crosses, a facet facing away from either direction.
        let valid_side = (wo.z * wi.z > 0.0) == pair.reflect;
        if !valid_side || wo_m * wo.z <= 0.0 || pair.wi_m * wi.z <= 0.0 {
            return None;
        }
        // With visible normals, D and G1(wo) cancel from eval / pdf; otherwise the weight
        // keeps D over the sampled distribution's D.
        weight *= if distr.sample_visible {
            distr.smith_g1(wi, m)
        } else {
            distr.eval(m) / sampling.eval(m) * distr.g(wo, wi, m) * wo_m.abs() / (wo.z.abs() * m.z)
        };
        let pdf = pdf_m * prob * pair.jacobian();
        (pdf > 0.0).then_some(BsdfSample {
            wi,
            weight,
            pdf,
            delta: false,
            eta,
        })
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        let Some(h) = self.half_vector(wo, wi) else {
            return Spectrum::ZERO;
        };
        let distr = self.roughness.at(si);
        let d = distr.eval(h.m);
        if d == 0.0 {
            return Spectrum::ZERO;
        }
        let f = fresnel_dielectric(h.wo_m, self.eta).r;
        let g = distr.g(wo, wi, h.m);
        if h.reflect {
            self.specular_reflectance.eval(si) * (f * d * g / (4.0 * wo.z.abs()))
        } else {
            // Walter's η² and the radiance scale 1/η² cancel.
            let denom = h.wo_m + h.eta * h.wi_m;
            let value = (1.0 - f) * d * g * (h.wo_m * h.wi_m).abs() / (wo.z.abs() * denom * denom);
            self.specular_transmittance.eval(si) * value
        }
    }

    fn pdf(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        let Some(h) = self.half_vector(wo, wi) else {
            return 0.0;
        };
        let sampling = sampling_distribution(&self.roughness.at(si), wo);
        let f = fresnel_dielectric(h.wo_m, self.eta).r;
        let prob = if h.reflect { f } else { 1.0 - f };
        sampling.pdf(wo * wo.z.signum(), h.m) * prob * h.jacobian()
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: false,
            smooth: true,
        }
    }
}
