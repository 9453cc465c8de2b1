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

    fn mean(&self) -> Spectrum {
        self.0
    }
}
