//! Checkerboard texture (Mitsuba's `checkerboard`).
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `color0` | rgb, float or texture | 0.4 | Colour of the squares whose `u` and `v` halves agree |
//! | `color1` | rgb, float or texture | 0.2 | Colour of the other squares |
//! | `to_uv` | transform | identity | Map applied to the texture coordinates first |
//!
//! In transformed coordinates each unit square holds 2×2 checks: `color0` where the
//! fractional parts of `u` and `v` are both at most ½ or both above ½, `color1` elsewhere.
//!
//! ```xml
//! <texture type="checkerboard" name="reflectance">
//!     <rgb name="color0" value="0.8"/>
//!     <rgb name="color1" value="0.2"/>
//!     <transform name="to_uv"><scale x="10" y="10"/></transform>
//! </texture>
//! ```

use super::{Texture, UvTransform};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec3};
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// A two-colour checkerboard.
#[derive(Debug)]
pub struct Checkerboard {
    color0: Arc<dyn Texture>,
    color1: Arc<dyn Texture>,
    to_uv: UvTransform,
}

impl Checkerboard {
    /// A checkerboard of two textures.
    pub fn new(color0: Arc<dyn Texture>, color1: Arc<dyn Texture>, to_uv: UvTransform) -> Self {
        Self {
            color0,
            color1,
            to_uv,
        }
    }

    /// Builds the texture from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        loader.check_properties(obj, &["color0", "color1", "to_uv"])?;
        Ok(Self::new(
            loader.texture(obj, "color0", Vec3::splat(0.4))?,
            loader.texture(obj, "color1", Vec3::splat(0.2))?,
            UvTransform::new(obj.transform("to_uv")?),
        ))
    }

    /// The colour texture of the check containing `si`.
    fn check(&self, si: &SurfaceInteraction) -> &dyn Texture {
        let uv = self.to_uv.apply(si.uv);
        let upper_u = uv.x - uv.x.floor() > 0.5;
        let upper_v = uv.y - uv.y.floor() > 0.5;
        if upper_u == upper_v {
            &*self.color0
        } else {
            &*self.color1
        }
    }
}

impl Texture for Checkerboard {
    fn eval(&self, si: &SurfaceInteraction) -> Spectrum {
        self.check(si).eval(si)
    }

    /// The scalar value of the check's own texture, consistent with `eval` (Mitsuba 3.9's
    /// `eval_1` swaps the two colours).
    fn eval_1(&self, si: &SurfaceInteraction) -> f32 {
        self.check(si).eval_1(si)
    }

    fn mean(&self) -> Spectrum {
        0.5 * (self.color0.mean() + self.color1.mean())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::materials::tests::si_at;
    use crate::math::Vec2;
    use crate::textures::ConstantTexture;
    use proptest::prelude::*;

    proptest! {
        /// Moving by one check flips the colour; moving by a whole square keeps it.
        #[test]
        fn checks_alternate(u in -3.0f32..3.0, v in -3.0f32..3.0) {
            // Stay away from check edges, where rounding decides.
            let near_edge = |x: f32| ((x * 2.0) - (x * 2.0).round()).abs() < 1e-3;
            prop_assume!(!near_edge(u) && !near_edge(v));
            let (c0, c1) = (Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 1.0));
            let tex = Checkerboard::new(
                Arc::new(ConstantTexture(c0)),
                Arc::new(ConstantTexture(c1)),
                UvTransform::IDENTITY,
            );
            let at = |du: f32, dv: f32| tex.eval(&si_at(Vec2::new(u + du, v + dv)));
            let here = at(0.0, 0.0);
            prop_assert!(here == c0 || here == c1);
            prop_assert_ne!(at(0.5, 0.0), here);
            prop_assert_ne!(at(0.0, 0.5), here);
            prop_assert_eq!(at(0.5, 0.5), here);
            prop_assert_eq!(at(1.0, -2.0), here);
            prop_assert_eq!(tex.mean(), 0.5 * (c0 + c1));
        }
    }
}
