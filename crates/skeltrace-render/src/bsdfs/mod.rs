//! BSDFs: how light scatters at a surface, in Mitsuba 3's conventions.
//!
//! Directions are unit vectors in the local shading frame (`z` = shading normal) and both
//! point away from the surface: `wo` toward the viewer (the path's previous vertex), `wi`
//! toward the light. As in Mitsuba, the frame is not flipped to the side the ray came from:
//! a one-sided BSDF returns zero when `wo.z <= 0` or `wi.z <= 0`.

use crate::interaction::SurfaceInteraction;
use crate::math::{Spectrum, Vec2, Vec3};

/// A sampled incident direction.
#[derive(Clone, Copy, Debug)]
pub struct BsdfSample {
    /// Sampled direction, local frame.
    pub wi: Vec3,
    /// `eval(wo, wi) / pdf`, or the delta lobe's weight for a delta sample.
    pub weight: Spectrum,
    /// Solid-angle density of `wi` (for a delta sample: the discrete probability of the lobe).
    pub pdf: f32,
    /// Whether `wi` was chosen from a Dirac delta lobe.
    pub delta: bool,
    /// Relative index of refraction along `wi` (1 for reflection), for Russian roulette.
    pub eta: f32,
}

/// What a BSDF contains, for integrators that treat lobes differently.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BsdfFlags {
    /// Has a Dirac delta lobe (smooth conductor, dielectric, smooth plastic's coating).
    pub delta: bool,
    /// Has a lobe with a density (diffuse, rough).
    pub smooth: bool,
}

/// A BSDF at a surface point; `si` supplies texture coordinates.
pub trait Bsdf: Send + Sync + std::fmt::Debug {
    /// Samples `wi` given `wo`, a number `u1` to choose a lobe and `u2` for the direction.
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample>;

    /// The BSDF times `|cos θ_wi|`; zero for delta lobes.
    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum;

    /// Solid-angle density with which `sample` returns `wi`; zero for delta lobes.
    fn pdf(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32;

    /// The lobes this BSDF has.
    fn flags(&self) -> BsdfFlags;
}
