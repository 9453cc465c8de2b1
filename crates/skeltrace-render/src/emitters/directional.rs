//! Mitsuba's `directional` emitter: a distant light of `irradiance` (W/m², default 1) arriving
//! along one direction, `direction` or `to_world`'s `+z` axis (default `(0, 0, 1)`); the two
//! are exclusive, as in Mitsuba.
//!
//! A Dirac delta in direction: next-event estimation reaches it with certainty (density 1,
//! weight `irradiance`, no MIS), and no ray ever hits it. Its shadow rays are unbounded
//! (Mitsuba's stop at twice the scene's bounding-sphere radius, which is the same thing for a
//! point inside the scene). It is not an environment ([`EmitterFlags::infinite`](super::EmitterFlags::infinite) is false),
//! so a scene may have one alongside an `envmap` or `constant` emitter.

use super::{DeltaEmitter, DirectionSample};
use crate::math::{Spectrum, Vec3};

/// A distant directional light.
#[derive(Debug)]
pub struct DirectionalEmitter {
    /// Unit direction in which the light travels.
    direction: Vec3,
    irradiance: Spectrum,
}

impl DirectionalEmitter {
    /// Light of `irradiance` travelling along `direction` (any non-zero length); fails on a
    /// zero or non-finite direction.
    pub fn new(direction: Vec3, irradiance: Spectrum) -> Result<Self, String> {
        let direction = direction.normalize_or_zero();
        if direction == Vec3::ZERO || !direction.is_finite() {
            return Err("the direction must be a non-zero finite vector".into());
        }
        Ok(Self {
            direction,
            irradiance,
        })
    }
}

impl DeltaEmitter for DirectionalEmitter {
    fn sample_toward(&self, ref_p: Vec3) -> Option<(DirectionSample, Spectrum)> {
        let d = -self.direction;
        let ds = DirectionSample {
            delta: true,
            ..DirectionSample::at_infinity(ref_p, d, 1.0)
        };
        Some((ds, self.irradiance))
    }
}
