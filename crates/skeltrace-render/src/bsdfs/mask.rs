//! Opacity mask (Mitsuba's `mask`): a surface that is partly not there, such as a leaf cut
//! out of a textured quad.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `opacity` | float or texture | 0.5 | Opacity in [0, 1]: 1 is the nested BSDF, 0 no surface at all |
//! | (nested) | bsdf | — | The BSDF of the opaque part |
//!
//! `f = α f_nested` plus a pass-through event of weight `1 − α`, `α` the opacity texture's
//! scalar value ([`Texture::eval_1`]) clamped to [0, 1]. Sampling passes straight through
//! (a delta sample along `-wo`, relative IOR 1, weight 1) with probability `1 − α` and
//! samples the nested BSDF otherwise, its pdf scaled by `α`, so a masked surface of opacity 0
//! is invisible to paths that hit it. [`null_transmission`](Bsdf::null_transmission) reports
//! the pass-through, for shadow rays that continue through such surfaces.
//!
//! ```xml
//! <bsdf type="mask">
//!     <texture type="checkerboard" name="opacity">
//!         <float name="color0" value="1"/>
//!         <float name="color1" value="0"/>
//!     </texture>
//!     <bsdf type="twosided">
//!         <bsdf type="diffuse"/>
//!     </bsdf>
//! </bsdf>
//! ```

use super::{unit_scalar, Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use crate::textures::Texture;
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// A BSDF with an opacity mask.
#[derive(Debug)]
pub struct Mask {
    opacity: Arc<dyn Texture>,
    nested: Arc<dyn Bsdf>,
    flags: BsdfFlags,
}

impl Mask {
    /// Masks `nested` by the scalar texture `opacity`.
    pub fn new(opacity: Arc<dyn Texture>, nested: Arc<dyn Bsdf>) -> Self {
        let flags = BsdfFlags {
            delta: true,
            ..nested.flags()
        };
        Self {
            opacity,
            nested,
            flags,
        }
    }

    /// Builds the mask from its scene object and its nested BSDF.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        let nested = loader.nested_bsdfs(obj, &["opacity"], 1)?;
        let opacity = loader.texture(obj, "opacity", Vec3::splat(0.5))?;
        Ok(Self::new(opacity, nested[0].clone()))
    }
}

impl Bsdf for Mask {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        let opacity = unit_scalar(&*self.opacity, si);
        if u1 >= opacity {
            return Some(BsdfSample::delta(-wo, Spectrum::ONE, 1.0 - opacity, 1.0));
        }
        // α f / (α p) is the nested weight; only the density is scaled.
        let mut s = self.nested.sample(si, wo, u1 / opacity, u2)?;
        s.pdf *= opacity;
        Some(s)
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        let opacity = unit_scalar(&*self.opacity, si);
        if opacity == 0.0 {
            return Spectrum::ZERO;
        }
        self.nested.eval(si, wo, wi) * opacity
    }

    fn pdf(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        let opacity = unit_scalar(&*self.opacity, si);
        if opacity == 0.0 {
            return 0.0;
        }
        self.nested.pdf(si, wo, wi) * opacity
    }

    fn flags(&self) -> BsdfFlags {
        self.flags
    }

    fn null_transmission(&self, si: &SurfaceInteraction, wo: Vec3) -> Spectrum {
        let opacity = unit_scalar(&*self.opacity, si);
        Spectrum::ONE - (Spectrum::ONE - self.nested.null_transmission(si, wo)) * opacity
    }
}
