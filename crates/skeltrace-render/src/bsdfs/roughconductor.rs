//! Rough conductor (Mitsuba's `roughconductor`): a microfacet metal.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `distribution` | string | `beckmann` | Microfacet distribution: `beckmann` or `ggx` |
//! | `alpha` | float or texture | 0.1 | Isotropic roughness (RMS slope for Beckmann) |
//! | `alpha_u`, `alpha_v` | float or texture | 0.1 | Anisotropic roughness along the two tangents (instead of `alpha`) |
//! | `sample_visible` | boolean | true | Sample visible normals only (lower variance) |
//! | `material` | string | `none` | A conductor preset (see `conductor`); `none` reflects everything |
//! | `eta`, `k` | rgb, float or texture | 0, 1 | Complex IOR (instead of `material`) |
//! | `specular_reflectance` | rgb, float or texture | 1 | Multiplier of the reflectance |
//!
//! The Cook–Torrance model of Walter et al. (2007) with a single scattering event:
//! `f = F(wo·h) D(h) G(wo, wi, h) / (4 cos θo cos θi)`, `h` the half vector. Light scattered
//! more than once between microfacets is lost, so even `material = none` reflects less than
//! everything at high roughness or grazing angles. One-sided. A textured roughness is read
//! by the texture's scalar value ([`Texture::eval_1`](crate::textures::Texture::eval_1)).
//!
//! ```xml
//! <bsdf type="roughconductor">
//!     <string name="distribution" value="ggx"/>
//!     <float name="alpha" value="0.1"/>
//!     <string name="material" value="Al"/>
//! </bsdf>
//! ```

use super::conductor::ConductorIor;
use super::microfacet::Roughness;
use super::{reflect_about, Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use skeltrace_scene::{Object, SceneError};

/// A rough conductor.
#[derive(Debug)]
pub struct RoughConductor {
    roughness: Roughness,
    ior: ConductorIor,
}

impl RoughConductor {
    /// Builds the BSDF from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        let mut known = vec![
            "distribution",
            "alpha",
            "alpha_u",
            "alpha_v",
            "sample_visible",
        ];
        known.extend(ConductorIor::PROPERTIES);
        loader.check_properties(obj, &known)?;
        Ok(Self {
            roughness: Roughness::from_object(obj, loader)?,
            ior: ConductorIor::from_object(obj, loader)?,
        })
    }
}

impl Bsdf for RoughConductor {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, _u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let distr = self.roughness.at(si);
        let (m, pdf_m) = distr.sample(wo, u2);
        let wi = reflect_about(wo, m);
        let wo_m = wo.dot(m);
        if wi.z <= 0.0 || pdf_m <= 0.0 || wo_m <= 0.0 {
            return None;
        }
        // With visible normals, D and G1(wo) cancel: the weight is G1(wi) F.
        let shadowing = if distr.sample_visible {
            distr.smith_g1(wi, m)
        } else {
            distr.g(wo, wi, m) * wo_m / (wo.z * m.z)
        };
        let weight = self.ior.reflectance(si, wo_m) * shadowing;
        Some(BsdfSample::smooth(wi, weight, pdf_m / (4.0 * wo_m)))
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Spectrum::ZERO;
        }
        let distr = self.roughness.at(si);
        let h = (wo + wi).normalize();
        let d = distr.eval(h);
        if d == 0.0 {
            return Spectrum::ZERO;
        }
        let g = distr.g(wo, wi, h);
        self.ior.reflectance(si, wo.dot(h)) * (d * g / (4.0 * wo.z))
    }

    fn pdf(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize();
        let wi_h = wi.dot(h);
        if wi_h <= 0.0 {
            return 0.0;
        }
        self.roughness.at(si).pdf(wo, h) / (4.0 * wi_h)
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: false,
            smooth: true,
        }
    }
}
