//! Smooth plastic (Mitsuba's `plastic`): a diffuse base under a smooth dielectric coating.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `diffuse_reflectance` | rgb, float or texture | 0.5 | Albedo of the diffuse base |
//! | `specular_reflectance` | rgb, float or texture | 1 | Multiplier of the coating's reflection; not physical |
//! | `int_ior` | float or string | `polypropylene` (1.49) | IOR of the coating |
//! | `ext_ior` | float or string | `air` (1.000277) | IOR of the outside |
//! | `nonlinear` | boolean | false | Account for the colour shift of light bouncing inside the coating |
//!
//! Mitsuba 3's model: light is either reflected by the smooth coating (a delta lobe, Fresnel
//! `F(θo)`) or refracted into it, scattered by the diffuse base, possibly several times between
//! base and coating, and refracted out: `f = (1 − F(θo)) (1 − F(θi)) ρ / (π η² (1 − ρ' F_dr))`,
//! where `F_dr` is the coating's diffuse internal reflectance and `ρ' = ρ` with `nonlinear`,
//! `1` otherwise. The lobe is chosen with probabilities proportional to the Fresnel terms,
//! steered by the reflectances' means. One-sided.
//!
//! ```xml
//! <bsdf type="plastic">
//!     <rgb name="diffuse_reflectance" value="0.1, 0.27, 0.36"/>
//!     <float name="int_ior" value="1.9"/>
//! </bsdf>
//! ```

use super::fresnel::{fresnel_dielectric, fresnel_diffuse_reflectance, ior_property};
use super::{reflect, square_to_cosine_hemisphere, square_to_cosine_hemisphere_pdf};
use super::{Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use crate::textures::Texture;
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// What `plastic` and `roughplastic` share: a diffuse base under a dielectric coating.
#[derive(Debug)]
pub(crate) struct Coating {
    pub(crate) diffuse_reflectance: Arc<dyn Texture>,
    pub(crate) specular_reflectance: Arc<dyn Texture>,
    /// Relative IOR of the coating, inside over outside.
    pub(crate) eta: f32,
    pub(crate) nonlinear: bool,
    /// Share of samples given to the coating's reflection, before the Fresnel factors.
    specular_sampling_weight: f32,
}

impl Coating {
    /// The properties every coated material reads.
    pub(crate) const PROPERTIES: [&'static str; 5] = [
        "diffuse_reflectance",
        "specular_reflectance",
        "int_ior",
        "ext_ior",
        "nonlinear",
    ];

    pub(crate) fn from_object(
        obj: &Object,
        loader: &mut MaterialLoader,
    ) -> Result<Self, SceneError> {
        let int_ior = ior_property(obj, "int_ior", "polypropylene")?;
        let ext_ior = ior_property(obj, "ext_ior", "air")?;
        if int_ior == ext_ior {
            return Err(obj.error("the interior and exterior IORs must differ"));
        }
        let diffuse_reflectance = loader.texture(obj, "diffuse_reflectance", Vec3::splat(0.5))?;
        let specular_reflectance = loader.texture(obj, "specular_reflectance", Vec3::ONE)?;
        // Mitsuba weighs the lobes by the plain channel means of the reflectances.
        let d_mean = diffuse_reflectance.mean().element_sum() / 3.0;
        let s_mean = specular_reflectance.mean().element_sum() / 3.0;
        let total = d_mean + s_mean;
        Ok(Self {
            diffuse_reflectance,
            specular_reflectance,
            eta: int_ior / ext_ior,
            nonlinear: obj.bool_or("nonlinear", false)?,
            specular_sampling_weight: if total > 0.0 { s_mean / total } else { 0.5 },
        })
    }

    /// Probability of sampling the coating's reflection when its Fresnel transmittance
    /// toward the viewer is `t_o`.
    pub(crate) fn prob_specular(&self, t_o: f32) -> f32 {
        let s = (1.0 - t_o) * self.specular_sampling_weight;
        let d = t_o * (1.0 - self.specular_sampling_weight);
        if s + d > 0.0 {
            s / (s + d)
        } else {
            0.0
        }
    }

    /// The diffuse base's albedo corrected for inter-reflection with the coating, whose
    /// internal diffuse reflectance is `internal`.
    pub(crate) fn diffuse(&self, si: &SurfaceInteraction, internal: f32) -> Spectrum {
        let rho = self.diffuse_reflectance.eval(si);
        let denom = if self.nonlinear {
            Vec3::ONE - rho * internal
        } else {
            Vec3::splat(1.0 - internal)
        };
        rho / denom
    }
}

/// A smooth plastic.
#[derive(Debug)]
pub struct Plastic {
    coating: Coating,
    /// Diffuse reflectance of the coating's inside (light hitting it from the base).
    fdr_int: f32,
}

impl Plastic {
    /// Builds the BSDF from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        loader.check_properties(obj, &Coating::PROPERTIES)?;
        let coating = Coating::from_object(obj, loader)?;
        Ok(Self {
            fdr_int: fresnel_diffuse_reflectance(1.0 / coating.eta),
            coating,
        })
    }

    /// Fresnel transmittance of the coating toward the outside along `w`.
    fn transmittance(&self, w: Vec3) -> f32 {
        1.0 - fresnel_dielectric(w.z, self.coating.eta).r
    }

    fn eval_diffuse(&self, si: &SurfaceInteraction, t_o: f32, wi: Vec3) -> Spectrum {
        let t_i = self.transmittance(wi);
        let eta2 = self.coating.eta * self.coating.eta;
        self.coating.diffuse(si, self.fdr_int)
            * (square_to_cosine_hemisphere_pdf(wi) * t_o * t_i / eta2)
    }
}

impl Bsdf for Plastic {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let t_o = self.transmittance(wo);
        let prob_specular = self.coating.prob_specular(t_o);
        if u1 < prob_specular {
            let weight = self.coating.specular_reflectance.eval(si) * ((1.0 - t_o) / prob_specular);
            return Some(BsdfSample::delta(reflect(wo), weight, prob_specular, 1.0));
        }
        let wi = square_to_cosine_hemisphere(u2);
        let pdf = (1.0 - prob_specular) * square_to_cosine_hemisphere_pdf(wi);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample::smooth(
            wi,
            self.eval_diffuse(si, t_o, wi) / pdf,
            pdf,
        ))
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Spectrum::ZERO;
        }
        self.eval_diffuse(si, self.transmittance(wo), wi)
    }

    fn pdf(&self, _si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let prob_diffuse = 1.0 - self.coating.prob_specular(self.transmittance(wo));
        prob_diffuse * square_to_cosine_hemisphere_pdf(wi)
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: true,
            smooth: true,
        }
    }
}
