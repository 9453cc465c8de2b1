//! Emitters: area lights on shapes, point, spot and directional lights and environment lights, with Mitsuba 3's
//! sampling interface (a direction from a reference point, its solid-angle density, and the
//! radiance of a hit or escaped ray).

mod area;
mod constant;
mod directional;
mod distribution;
mod envmap;
mod point;
mod spot;

pub use area::AreaEmitter;
pub use constant::ConstantEmitter;
pub use directional::DirectionalEmitter;
pub use distribution::{AliasTable, Distribution1D, Distribution2D};
pub use envmap::EnvironmentMap;
pub use point::PointEmitter;
pub use spot::{SpotEmitter, SpotFalloff};

use crate::digest::ContentHasher;
use crate::math::{Spectrum, Vec2, Vec3};

/// A direction toward an emitter, sampled from a reference point or found by a ray.
#[derive(Clone, Copy, Debug)]
pub struct DirectionSample {
    /// The point on the emitter (unused for infinite emitters).
    pub p: Vec3,
    /// The emitter's normal there (the shading normal, as Mitsuba's `si.sh_frame.n`).
    pub n: Vec3,
    /// Unit direction from the reference point toward `p`.
    pub d: Vec3,
    /// Distance to `p`; infinite for environment emitters.
    pub dist: f32,
    /// Solid-angle density of `d` (1 for a delta emitter, whose sample is certain).
    pub pdf: f32,
    /// Whether the emitter is a Dirac delta (in position: point, spot; in direction:
    /// directional).
    pub delta: bool,
}

impl DirectionSample {
    /// The direction `d` (unit) from `ref_p` toward an infinitely distant emitter, with
    /// solid-angle density `pdf`; `p` is one unit along `d` and `n` faces back along it.
    pub fn at_infinity(ref_p: Vec3, d: Vec3, pdf: f32) -> Self {
        Self {
            p: ref_p + d,
            n: -d,
            d,
            dist: f32::INFINITY,
            pdf,
            delta: false,
        }
    }
}

/// What kind of emitter this is, for integrators that treat them differently.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EmitterFlags {
    /// A delta position or direction (point, spot, directional): cannot be hit by rays, no
    /// MIS.
    pub delta: bool,
    /// At infinity (constant, envmap): seen by rays that escape the scene.
    pub infinite: bool,
}

/// A light source.
pub trait Emitter: Send + Sync + std::fmt::Debug {
    /// Samples a direction from `ref_p` toward the emitter with the uniform sample `u`;
    /// returns the sample and the weight `radiance / pdf` arriving at `ref_p`, visibility not
    /// tested. `None` when the sample carries no light (e.g. the back of a one-sided light).
    fn sample_direction(&self, ref_p: Vec3, u: Vec2) -> Option<(DirectionSample, Spectrum)>;

    /// Solid-angle density with which [`Emitter::sample_direction`] from `ref_p` returns
    /// `ds` (its `p`, `n`, `d` and `dist` are read); zero for delta emitters.
    fn pdf_direction(&self, ref_p: Vec3, ds: &DirectionSample) -> f32;

    /// Radiance leaving the emitter toward unit direction `wo`. For surface emitters `n` is
    /// the normal and `uv` the texture coordinates at the emitting point (a textured
    /// radiance is evaluated there); for infinite emitters both are ignored and `-wo` is the
    /// direction toward the environment. Zero for delta emitters.
    fn eval(&self, n: Vec3, uv: Vec2, wo: Vec3) -> Spectrum;

    /// The emitter's kind.
    fn flags(&self) -> EmitterFlags;

    /// Adds what defines the emitter to a digest ([`Scene::content_digest`]): by default its
    /// `Debug` form, which shows all of a small emitter's parameters exactly; emitters that
    /// hold large data (a shape, an image) add it raw instead.
    ///
    /// [`Scene::content_digest`]: crate::scene::Scene::content_digest
    fn hash_content(&self, h: &mut ContentHasher) {
        h.debug(self);
    }
}

/// A light that only next-event estimation reaches (Mitsuba's delta emitters: `point`,
/// `spot`, `directional`): one direction from each point, no density, never hit by a ray.
/// Its [`Emitter`] methods follow from [`DeltaEmitter::sample_toward`].
pub trait DeltaEmitter: Send + Sync + std::fmt::Debug {
    /// The direction from `ref_p` toward the light and the radiance weight arriving along
    /// it, visibility not tested; `None` when no light arrives.
    fn sample_toward(&self, ref_p: Vec3) -> Option<(DirectionSample, Spectrum)>;
}

impl<T: DeltaEmitter> Emitter for T {
    fn sample_direction(&self, ref_p: Vec3, _u: Vec2) -> Option<(DirectionSample, Spectrum)> {
        self.sample_toward(ref_p)
    }

    fn pdf_direction(&self, _ref_p: Vec3, _ds: &DirectionSample) -> f32 {
        0.0
    }

    fn eval(&self, _n: Vec3, _uv: Vec2, _wo: Vec3) -> Spectrum {
        Spectrum::ZERO
    }

    fn flags(&self) -> EmitterFlags {
        EmitterFlags {
            delta: true,
            infinite: false,
        }
    }
}

/// The delta sample from `ref_p` toward a light at `position`, and the squared distance
/// (for the inverse-square law); `None` at the light itself.
pub(crate) fn toward_position(position: Vec3, ref_p: Vec3) -> Option<(DirectionSample, f32)> {
    let to = position - ref_p;
    let dist2 = to.length_squared();
    if dist2 == 0.0 {
        return None;
    }
    let dist = dist2.sqrt();
    let d = to / dist;
    let ds = DirectionSample {
        p: position,
        n: -d,
        d,
        dist,
        pdf: 1.0,
        delta: true,
    };
    Some((ds, dist2))
}

/// A uniformly distributed direction on the unit sphere.
#[inline]
pub(crate) fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (std::f32::consts::TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

#[cfg(test)]
mod tests;
