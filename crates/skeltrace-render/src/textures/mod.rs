//! Textures: spatially varying reflectance and other parameters, indexed by `uv`.

use crate::interaction::SurfaceInteraction;
use crate::math::{Mat4, Spectrum, Vec2};
use glam::Vec4;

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
