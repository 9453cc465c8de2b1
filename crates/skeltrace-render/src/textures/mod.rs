//! Textures: spatially varying reflectance and other parameters, indexed by `uv`.

use crate::interaction::SurfaceInteraction;
use crate::math::{Mat4, Spectrum, Vec2};
use glam::Vec4;
use std::sync::Arc;

pub mod bitmap;
pub mod checkerboard;
pub mod constant;

pub use bitmap::BitmapTexture;
pub use checkerboard::Checkerboard;
pub use constant::ConstantTexture;

/// A texture evaluated at a surface point.
pub trait Texture: Send + Sync + std::fmt::Debug {
    /// Linear RGB value at the point.
    fn eval(&self, si: &SurfaceInteraction) -> Spectrum;

    /// Scalar value at the point, for parameters such as roughness, weight or opacity
    /// (Mitsuba's `eval_1`): the luminance of [`eval`](Self::eval) unless the texture says
    /// otherwise, as Mitsuba's bitmaps do.
    #[inline]
    fn eval_1(&self, si: &SurfaceInteraction) -> f32 {
        crate::math::luminance(self.eval(si))
    }

    /// Gradient of [`eval_1`](Self::eval_1) with respect to `(u, v)` (Mitsuba's
    /// `eval_1_grad`), what a bump map needs; `None` for a texture Mitsuba 3.9 gives no
    /// gradient for (the checkerboard).
    #[inline]
    fn eval_1_grad(&self, _si: &SurfaceInteraction) -> Option<Vec2> {
        None
    }

    /// Mean value over the texture, for sampling weights.
    fn mean(&self) -> Spectrum;

    /// The texture's value if it is the same everywhere, so that [`TextureParam`] can read it
    /// without a virtual call; `None` (the default) for textures that vary.
    #[inline]
    fn constant(&self) -> Option<Spectrum> {
        None
    }
}

/// A BSDF's spectral texture parameter, with a constant value held inline: most materials
/// have constant colours, and reading one here costs a branch instead of a virtual call at
/// every sample and evaluation.
#[derive(Clone, Debug)]
pub enum TextureParam {
    /// A texture that is the same everywhere ([`Texture::constant`]).
    Constant(Spectrum),
    /// Any other texture.
    Varying(Arc<dyn Texture>),
}

impl TextureParam {
    /// Holds `texture` inline if it is constant.
    pub fn new(texture: Arc<dyn Texture>) -> Self {
        match texture.constant() {
            Some(value) => Self::Constant(value),
            None => Self::Varying(texture),
        }
    }

    /// The value at `si`, as [`Texture::eval`].
    #[inline]
    pub fn eval(&self, si: &SurfaceInteraction) -> Spectrum {
        match self {
            Self::Constant(value) => *value,
            Self::Varying(texture) => texture.eval(si),
        }
    }

    /// The value at texture coordinates `uv`, where nothing else of the point is known (an
    /// emitter's sampled point): [`TextureParam::eval`] of [`SurfaceInteraction::at_uv`],
    /// which a constant does not build.
    #[inline]
    pub fn eval_uv(&self, uv: Vec2) -> Spectrum {
        match self {
            Self::Constant(value) => *value,
            Self::Varying(texture) => texture.eval(&SurfaceInteraction::at_uv(uv)),
        }
    }
}

/// The `to_uv` transform of Mitsuba's textures: an affine map of texture coordinates, given
/// in the scene as a 4×4 `<transform>` applied to the point `(u, v, 0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UvTransform(Mat4);

impl UvTransform {
    /// The identity map.
    pub const IDENTITY: Self = Self(Mat4::IDENTITY);

    /// The map `(u, v) ↦ (m · (u, v, 0, 1)).xy`.
    pub fn new(m: Mat4) -> Self {
        Self(m)
    }

    /// A gradient with respect to the transformed coordinates, pulled back to the original
    /// ones (the transpose of the map's linear part times `g`).
    #[inline]
    pub fn pull_back(&self, g: Vec2) -> Vec2 {
        Vec2::new(
            self.0.x_axis.x * g.x + self.0.x_axis.y * g.y,
            self.0.y_axis.x * g.x + self.0.y_axis.y * g.y,
        )
    }

    /// Transformed texture coordinates.
    #[inline]
    pub fn apply(&self, uv: Vec2) -> Vec2 {
        let p = self.0 * Vec4::new(uv.x, uv.y, 0.0, 1.0);
        Vec2::new(p.x, p.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use proptest::prelude::*;

    proptest! {
        /// A parameter evaluates to what its texture does, at any uv; constants are held
        /// inline, the checkerboard (which varies) is not.
        #[test]
        fn texture_params_evaluate_as_their_textures(
            c0 in prop::array::uniform3(0f32..2.0),
            c1 in prop::array::uniform3(0f32..2.0),
            uv in prop::array::uniform2(-3f32..3.0),
        ) {
            let si = SurfaceInteraction::at_uv(Vec2::from_array(uv));
            let (c0, c1) = (Vec3::from_array(c0), Vec3::from_array(c1));
            let constant: Arc<dyn Texture> = Arc::new(ConstantTexture(c0));
            let param = TextureParam::new(constant.clone());
            prop_assert!(matches!(param, TextureParam::Constant(_)));
            prop_assert_eq!(param.eval(&si), constant.eval(&si));
            let board: Arc<dyn Texture> = Arc::new(Checkerboard::new(
                constant,
                Arc::new(ConstantTexture(c1)),
                UvTransform::IDENTITY,
            ));
            let param = TextureParam::new(board.clone());
            prop_assert!(matches!(param, TextureParam::Varying(_)));
            prop_assert_eq!(param.eval(&si), board.eval(&si));
        }
    }
}
