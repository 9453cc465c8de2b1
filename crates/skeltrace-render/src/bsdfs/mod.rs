//! BSDFs: how light scatters at a surface, in Mitsuba 3's conventions.
//!
//! Directions are unit vectors in the local shading frame (`z` = shading normal) and both
//! point away from the surface: `wo` toward the viewer (the path's previous vertex), `wi`
//! toward the light. As in Mitsuba, the frame is not flipped to the side the ray came from:
//! a one-sided BSDF returns zero when `wo.z <= 0` or `wi.z <= 0`.
//!
//! Plugins (one file each, named as in Mitsuba): [`diffuse`], [`twosided`], [`conductor`],
//! [`roughconductor`], [`dielectric`], [`roughdielectric`], [`thindielectric`], [`plastic`],
//! [`roughplastic`], [`blendbsdf`], [`mask`], [`bumpmap`], [`normalmap`] (sharing
//! [`perturbed`]); shared models in [`fresnel`] and
//! [`microfacet`]. [`crate::materials::MaterialLoader`] builds them from scene
//! objects.

use crate::interaction::SurfaceInteraction;
use crate::math::{sin_cos_quarter, Spectrum, Vec2, Vec3};
use crate::textures::Texture;

pub mod blendbsdf;
pub mod bumpmap;
pub mod conductor;
pub mod dielectric;
pub mod diffuse;
pub mod fresnel;
pub mod mask;
pub mod microfacet;
pub mod normalmap;
pub mod perturbed;
pub mod plastic;
pub mod roughconductor;
pub mod roughdielectric;
pub mod roughplastic;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_ext;
#[cfg(test)]
mod tests_perturbed;
pub mod thindielectric;
pub mod twosided;

pub use blendbsdf::BlendBsdf;
pub use bumpmap::BumpMap;
pub use conductor::Conductor;
pub use dielectric::Dielectric;
pub use diffuse::Diffuse;
pub use mask::Mask;
pub use normalmap::NormalMap;
pub use plastic::Plastic;
pub use roughconductor::RoughConductor;
pub use roughdielectric::RoughDielectric;
pub use roughplastic::RoughPlastic;
pub use thindielectric::ThinDielectric;
pub use twosided::TwoSided;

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

    /// Fraction of the light arriving along `-wo` that continues straight through the surface
    /// as if it were not there (Mitsuba's `eval_null_transmission`): `1 − opacity` for a
    /// `mask`, the straight transmission of a `thindielectric`; zero for everything else.
    /// [`sample`](Self::sample) returns this event as a delta sample along `-wo` with
    /// relative IOR 1. A shadow ray may be continued through such a surface with this weight.
    #[inline]
    fn null_transmission(&self, _si: &SurfaceInteraction, _wo: Vec3) -> Spectrum {
        Spectrum::ZERO
    }
}

impl BsdfSample {
    /// A sample from a lobe with a density: `weight = eval / pdf`, relative IOR 1.
    pub fn smooth(wi: Vec3, weight: Spectrum, pdf: f32) -> Self {
        Self {
            wi,
            weight,
            pdf,
            delta: false,
            eta: 1.0,
        }
    }

    /// A sample from a Dirac delta lobe chosen with discrete probability `pdf`.
    pub fn delta(wi: Vec3, weight: Spectrum, pdf: f32, eta: f32) -> Self {
        Self {
            wi,
            weight,
            pdf,
            delta: true,
            eta,
        }
    }
}

/// A scalar texture read as a fraction (blending weight, opacity): its
/// [`eval_1`](Texture::eval_1) clamped to [0, 1], NaN as 0.
#[inline]
pub(crate) fn unit_scalar(texture: &dyn Texture, si: &SurfaceInteraction) -> f32 {
    let v = texture.eval_1(si);
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

/// Mirror reflection of a local direction about the normal.
#[inline]
pub fn reflect(w: Vec3) -> Vec3 {
    Vec3::new(-w.x, -w.y, w.z)
}

/// Mirror reflection of `w` about the unit vector `m` (a microfacet normal).
#[inline]
pub fn reflect_about(w: Vec3, m: Vec3) -> Vec3 {
    2.0 * w.dot(m) * m - w
}

/// Shirley–Chiu concentric map from the unit square to the unit disk (Mitsuba's
/// `square_to_uniform_disk_concentric`). The angle is `(π/4)·(y/x)` in the sectors where
/// `|x| > |y|`, else `π/2 − (π/4)·(x/y)`, whose sine and cosine are the cosine and sine of
/// `(π/4)·(x/y)`: both sectors need [`sin_cos_quarter`] of one angle in `[−π/4, π/4]`, and
/// the sector is chosen by selects rather than a branch that would go either way at random.
#[inline]
pub fn square_to_uniform_disk_concentric(u: Vec2) -> Vec2 {
    let (x, y) = (2.0 * u.x - 1.0, 2.0 * u.y - 1.0);
    if x == 0.0 && y == 0.0 {
        return Vec2::ZERO;
    }
    let wide = x.abs() > y.abs();
    let (r, other) = if wide { (x, y) } else { (y, x) };
    let (sin, cos) = sin_cos_quarter(std::f32::consts::FRAC_PI_4 * (other / r));
    let (cx, cy) = if wide { (cos, sin) } else { (sin, cos) };
    Vec2::new(r * cx, r * cy)
}

/// Cosine-weighted direction on the upper hemisphere (Malley's method on the concentric disk).
#[inline]
pub fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let p = square_to_uniform_disk_concentric(u);
    let z = (1.0 - p.length_squared()).max(0.0).sqrt();
    Vec3::new(p.x, p.y, z)
}

/// Density of [`square_to_cosine_hemisphere`]: `cos θ / π` on the upper hemisphere.
#[inline]
pub fn square_to_cosine_hemisphere_pdf(w: Vec3) -> f32 {
    if w.z > 0.0 {
        w.z * std::f32::consts::FRAC_1_PI
    } else {
        0.0
    }
}
