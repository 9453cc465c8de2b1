//! Smooth dielectric (Mitsuba's `dielectric`): glass, water, and other clear interfaces.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `int_ior` | float or string | `bk7` (1.5046) | IOR of the inside, a number or a name (see [`IOR_TABLE`](super::fresnel::IOR_TABLE)) |
//! | `ext_ior` | float or string | `air` (1.000277) | IOR of the outside |
//! | `specular_reflectance` | rgb, float or texture | 1 | Multiplier of the reflected light; not physical |
//! | `specular_transmittance` | rgb, float or texture | 1 | Multiplier of the transmitted light; not physical |
//!
//! Two delta lobes, reflection and refraction, chosen with the Fresnel probabilities, so a
//! sample's weight is the lobe's multiplier alone; refracted radiance is scaled by
//! `1 / η²` (radiance transport, as Mitsuba's `TransportMode::Radiance`). The normal points
//! outside; both sides are handled.
//!
//! ```xml
//! <bsdf type="dielectric">
//!     <string name="int_ior" value="water"/>
//!     <string name="ext_ior" value="air"/>
//! </bsdf>
//! ```

use super::fresnel::{fresnel_dielectric, refract, relative_ior};
use super::{reflect, Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use crate::textures::Texture;
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// The parameters of the smooth dielectrics, `dielectric` and `thindielectric`.
#[derive(Debug)]
pub(crate) struct SmoothDielectricParameters {
    /// Relative index of refraction, `int_ior / ext_ior`.
    pub eta: f32,
    /// `specular_reflectance`.
    pub specular_reflectance: Arc<dyn Texture>,
    /// `specular_transmittance`.
    pub specular_transmittance: Arc<dyn Texture>,
}

/// Reads [`SmoothDielectricParameters`] with Mitsuba's defaults.
pub(crate) fn smooth_dielectric_parameters(
    obj: &Object,
    loader: &mut MaterialLoader,
) -> Result<SmoothDielectricParameters, SceneError> {
    loader.check_properties(
        obj,
        &[
            "int_ior",
            "ext_ior",
            "specular_reflectance",
            "specular_transmittance",
        ],
    )?;
    Ok(SmoothDielectricParameters {
        eta: relative_ior(obj)?,
        specular_reflectance: loader.texture(obj, "specular_reflectance", Vec3::ONE)?,
        specular_transmittance: loader.texture(obj, "specular_transmittance", Vec3::ONE)?,
    })
}

/// A smooth dielectric interface.
#[derive(Debug)]
pub struct Dielectric(SmoothDielectricParameters);

impl Dielectric {
    /// Builds the BSDF from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        smooth_dielectric_parameters(obj, loader).map(Self)
    }
}

impl Bsdf for Dielectric {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, _u2: Vec2) -> Option<BsdfSample> {
        let f = fresnel_dielectric(wo.z, self.0.eta);
        if u1 < f.r {
            let weight = self.0.specular_reflectance.eval(si);
            return Some(BsdfSample::delta(reflect(wo), weight, f.r, 1.0));
        }
        let wi = refract(wo, f.cos_theta_t, f.eta_ti);
        // Radiance is compressed into the smaller solid angle of the denser side.
        let weight = self.0.specular_transmittance.eval(si) * (f.eta_ti * f.eta_ti);
        Some(BsdfSample::delta(wi, weight, 1.0 - f.r, f.eta_it))
    }

    fn eval(&self, _si: &SurfaceInteraction, _wo: Vec3, _wi: Vec3) -> Spectrum {
        Spectrum::ZERO
    }

    fn pdf(&self, _si: &SurfaceInteraction, _wo: Vec3, _wi: Vec3) -> f32 {
        0.0
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: true,
            smooth: false,
        }
    }
}
