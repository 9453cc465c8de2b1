//! Smooth diffuse (Lambertian) material (Mitsuba's `diffuse`).
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `reflectance` | rgb, float or texture | 0.5 | Diffuse albedo |
//!
//! An ideally diffuse, one-sided surface: `f = reflectance / π` above the surface, zero below.
//! Directions are sampled from the cosine-weighted hemisphere, so a sample's weight is the
//! reflectance itself. Wrap it in `twosided` to make both faces reflect.
//!
//! ```xml
//! <bsdf type="diffuse">
//!     <rgb name="reflectance" value="0.2, 0.25, 0.7"/>
//! </bsdf>
//! ```

use super::{square_to_cosine_hemisphere, square_to_cosine_hemisphere_pdf};
use super::{Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use crate::textures::{Texture, TextureParam};
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// A Lambertian reflector.
#[derive(Debug)]
pub struct Diffuse {
    reflectance: TextureParam,
}

impl Diffuse {
    /// A diffuse BSDF with the given albedo.
    pub fn new(reflectance: Arc<dyn Texture>) -> Self {
        Self {
            reflectance: TextureParam::new(reflectance),
        }
    }

    /// Builds the BSDF from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        loader.check_properties(obj, &["reflectance"])?;
        Ok(Self::new(loader.texture(
            obj,
            "reflectance",
            Vec3::splat(0.5),
        )?))
    }
}

impl Bsdf for Diffuse {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, _u1: f32, u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        let wi = square_to_cosine_hemisphere(u2);
        let pdf = square_to_cosine_hemisphere_pdf(wi);
        (pdf > 0.0).then(|| BsdfSample::smooth(wi, self.reflectance.eval(si), pdf))
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Spectrum::ZERO;
        }
        self.reflectance.eval(si) * (wi.z * std::f32::consts::FRAC_1_PI)
    }

    fn pdf(&self, _si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 {
            return 0.0;
        }
        square_to_cosine_hemisphere_pdf(wi)
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: false,
            smooth: true,
        }
    }
}
