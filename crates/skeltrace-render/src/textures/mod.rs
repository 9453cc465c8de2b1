//! Textures: spatially varying reflectance and other parameters, indexed by `uv`.

use crate::interaction::SurfaceInteraction;
use crate::math::Spectrum;

/// A texture evaluated at a surface point.
pub trait Texture: Send + Sync + std::fmt::Debug {
    /// Linear RGB value at the point.
    fn eval(&self, si: &SurfaceInteraction) -> Spectrum;

    /// Mean value over the texture, for sampling weights.
    fn mean(&self) -> Spectrum;
}
