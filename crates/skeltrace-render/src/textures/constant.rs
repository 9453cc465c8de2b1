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

    /// The mean of the three channels, as Mitsuba's `rgb` values answer `eval_1`; a grey
    /// (what a `<float>` becomes) gives its value exactly.
    #[inline]
    fn eval_1(&self, _si: &SurfaceInteraction) -> f32 {
        let [x, y, z] = self.0.to_array();
        if x == y && y == z {
            x
        } else {
            (x + y + z) / 3.0
        }
    }

    fn mean(&self) -> Spectrum {
        self.0
    }

    fn constant(&self) -> Option<Spectrum> {
        Some(self.0)
    }
}
