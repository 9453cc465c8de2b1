//! Rough plastic (Mitsuba's `roughplastic`): a diffuse base under a rough dielectric coating.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `distribution` | string | `beckmann` | Microfacet distribution of the coating: `beckmann` or `ggx` |
//! | `alpha` | float | 0.1 | Roughness of the coating (isotropic only) |
//! | `sample_visible` | boolean | true | Sample visible normals only |
//! | `diffuse_reflectance` | rgb, float or texture | 0.5 | Albedo of the diffuse base |
//! | `specular_reflectance` | rgb, float or texture | 1 | Multiplier of the coating's reflection |
//! | `int_ior` | float or string | `polypropylene` (1.49) | IOR of the coating |
//! | `ext_ior` | float or string | `air` (1.000277) | IOR of the outside |
//! | `nonlinear` | boolean | false | Account for the colour shift of internal scattering |
//!
//! Mitsuba 3's model: a microfacet reflection lobe for the coating (as `roughconductor`, with
//! the dielectric Fresnel term) plus the `plastic` diffuse term, in which the coating's smooth
//! Fresnel transmittances are replaced by the rough interface's, `T(μ)`, tabulated over 64
//! values of `μ = cos θ` when the material is built, and its internal diffuse reflectance by
//! the cosine-weighted mean of the rough reflectance from inside. One-sided.
//!
//! ```xml
//! <bsdf type="roughplastic">
//!     <string name="distribution" value="ggx"/>
//!     <float name="alpha" value="0.3"/>
//!     <rgb name="diffuse_reflectance" value="0.1, 0.1, 0.4"/>
//! </bsdf>
//! ```

use super::fresnel::fresnel_dielectric;
use super::microfacet::{eval_reflectance, eval_transmittance, MicrofacetDistribution};
use super::plastic::Coating;
use super::{reflect_about, square_to_cosine_hemisphere, square_to_cosine_hemisphere_pdf};
use super::{Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use rayon::prelude::*;
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// Number of tabulated values of the coating's transmittance (Mitsuba's
/// `MI_ROUGH_TRANSMITTANCE_RES`).
const TRANSMITTANCE_RES: usize = 64;

/// The rough coating's precomputed scattering: it depends only on the distribution's shape
/// and roughness and on the IOR, so materials sharing those share one table.
#[derive(Debug)]
pub(crate) struct CoatingTables {
    /// Rough transmittance of the coating from outside at `cos θ = i / (RES − 1)`.
    external_transmittance: Vec<f32>,
    /// Diffuse reflectance of the coating's inside.
    internal_reflectance: f32,
}

impl CoatingTables {
    /// Integrates the rough interface's transmittance from outside (64 angles) and its
    /// cosine-weighted reflectance from inside, as Mitsuba does when building the material.
    pub(crate) fn compute(distr: &MicrofacetDistribution, eta: f32) -> Self {
        let directions: Vec<Vec3> = (0..TRANSMITTANCE_RES)
            .map(|i| {
                let mu = (i as f32 / (TRANSMITTANCE_RES - 1) as f32).max(1e-6);
                Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu)
            })
            .collect();
        let external_transmittance = directions
            .par_iter()
            .map(|&w| eval_transmittance(distr, w, eta))
            .collect();
        let internal_sum: f32 = directions
            .par_iter()
            .map(|&w| eval_reflectance(distr, w, 1.0 / eta) * w.z)
            .sum();
        Self {
            external_transmittance,
            internal_reflectance: 2.0 * internal_sum / TRANSMITTANCE_RES as f32,
        }
    }
}

/// A rough plastic.
#[derive(Debug)]
pub struct RoughPlastic {
    coating: Coating,
    distr: MicrofacetDistribution,
    tables: Arc<CoatingTables>,
}

impl RoughPlastic {
    /// Builds the BSDF from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        let mut known = vec!["distribution", "alpha", "sample_visible"];
        known.extend(Coating::PROPERTIES);
        loader.check_properties(obj, &known)?;
        let coating = Coating::from_object(obj, loader)?;
        let distr = MicrofacetDistribution::from_object(obj, false)?;
        let tables = loader.coating_tables(&distr, coating.eta);
        Ok(Self {
            coating,
            distr,
            tables,
        })
    }

    /// The tabulated transmittance at `cos_theta`, linearly interpolated.
    fn transmittance(&self, cos_theta: f32) -> f32 {
        let x = cos_theta * (TRANSMITTANCE_RES - 1) as f32;
        let i = (x.max(0.0) as usize).min(TRANSMITTANCE_RES - 2);
        let (v0, v1) = (
            self.tables.external_transmittance[i],
            self.tables.external_transmittance[i + 1],
        );
        v0 + (v1 - v0) * (x - i as f32)
    }
}

impl Bsdf for RoughPlastic {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let prob_specular = self.coating.prob_specular(self.transmittance(wo.z));
        let wi = if u1 < prob_specular {
            reflect_about(wo, self.distr.sample(wo, u2).0)
        } else {
            square_to_cosine_hemisphere(u2)
        };
        // Both lobes can produce any direction: the weight uses the combined density.
        let pdf = self.pdf(si, wo, wi);
        if pdf <= 0.0 {
            return None;
        }
        Some(BsdfSample::smooth(wi, self.eval(si, wo, wi) / pdf, pdf))
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Spectrum::ZERO;
        }
        let h = (wo + wi).normalize();
        let f = fresnel_dielectric(wo.dot(h), self.coating.eta).r;
        let specular = f * self.distr.eval(h) * self.distr.g(wo, wi, h) / (4.0 * wo.z);
        let (t_o, t_i) = (self.transmittance(wo.z), self.transmittance(wi.z));
        let eta2 = self.coating.eta * self.coating.eta;
        let diffuse = self.coating.diffuse(si, self.tables.internal_reflectance)
            * (std::f32::consts::FRAC_1_PI * wi.z * t_o * t_i / eta2);
        self.coating.specular_reflectance.eval(si) * specular + diffuse
    }

    fn pdf(&self, _si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let prob_specular = self.coating.prob_specular(self.transmittance(wo.z));
        let h = (wo + wi).normalize();
        let wi_h = wi.dot(h);
        let specular = if wi_h > 0.0 {
            self.distr.pdf(wo, h) / (4.0 * wi_h)
        } else {
            0.0
        };
        prob_specular * specular + (1.0 - prob_specular) * square_to_cosine_hemisphere_pdf(wi)
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: false,
            smooth: true,
        }
    }
}
