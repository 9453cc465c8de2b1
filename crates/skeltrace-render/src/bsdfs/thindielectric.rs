//! Thin dielectric (Mitsuba's `thindielectric`): a window pane or soap film, a slab so thin
//! that light leaves it where it entered.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `int_ior` | float or string | `bk7` (1.5046) | IOR of the slab, a number or a name (see [`IOR_TABLE`](super::fresnel::IOR_TABLE)) |
//! | `ext_ior` | float or string | `air` (1.000277) | IOR of the surroundings |
//! | `specular_reflectance` | rgb, float or texture | 1 | Multiplier of the reflected light; not physical |
//! | `specular_transmittance` | rgb, float or texture | 1 | Multiplier of the transmitted light; not physical |
//!
//! Two delta lobes. Light reflected by either face, after any number of internal
//! reflections, leaves as a mirror reflection with probability
//! `R = r + t² r (1 + r² + r⁴ + …) = 2r / (1 + r)` (`r` the Fresnel reflectance of one face,
//! `t = 1 − r`); the rest, `1 − R`, passes straight through (the refractions at the two faces
//! cancel), with no change of IOR. Both sides behave alike.
//!
//! ```xml
//! <bsdf type="thindielectric">
//!     <string name="int_ior" value="bk7"/>
//! </bsdf>
//! ```

use super::dielectric::{smooth_dielectric_parameters, SmoothDielectricParameters};
use super::fresnel::fresnel_dielectric;
use super::{reflect, Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use skeltrace_scene::{Object, SceneError};

/// A thin dielectric slab.
#[derive(Debug)]
pub struct ThinDielectric(SmoothDielectricParameters);

impl ThinDielectric {
    /// Builds the BSDF from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        smooth_dielectric_parameters(obj, loader).map(Self)
    }

    /// The slab's total reflectance at incidence `wo`, internal reflections included.
    #[inline]
    fn reflectance(&self, wo: Vec3) -> f32 {
        let r = fresnel_dielectric(wo.z.abs(), self.0.eta).r;
        2.0 * r / (1.0 + r)
    }
}

impl Bsdf for ThinDielectric {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, _u2: Vec2) -> Option<BsdfSample> {
        let r = self.reflectance(wo);
        if u1 < r {
            let weight = self.0.specular_reflectance.eval(si);
            return Some(BsdfSample::delta(reflect(wo), weight, r, 1.0));
        }
        let weight = self.0.specular_transmittance.eval(si);
        Some(BsdfSample::delta(-wo, weight, 1.0 - r, 1.0))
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

    fn null_transmission(&self, si: &SurfaceInteraction, wo: Vec3) -> Spectrum {
        self.0.specular_transmittance.eval(si) * (1.0 - self.reflectance(wo))
    }
}
