//! A texture with the same value everywhere: what an `<rgb>` or `<float>` property becomes.

use super::Texture;
use crate::interaction::SurfaceInteraction;
use crate::math::Spectrum;

/// A uniform texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantTexture(pub Spectrum);

impl Texture for ConstantTexture {
    fn eval(&self, _si: &SurfaceInteraction) -> Spectrum {
        self.0
    }

    /// The mean of the three channels, as Mitsuba's `rgb` values answer `eval_1` (a
    /// `<float>` gives its own value).
    #[inline]
    fn eval_1(&self, _si: &SurfaceInteraction) -> f32 {
        (self.0.x + self.0.y + self.0.z) / 3.0
    }

    fn mean(&self) -> Spectrum {
        self.0
    }
}
