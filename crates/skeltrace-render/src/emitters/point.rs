//! Mitsuba's `point` emitter: `intensity` (W/sr) from `position` or `to_world`'s origin.

use super::{toward_position, DeltaEmitter, DirectionSample};
use crate::math::{Spectrum, Vec3};

/// An isotropic point light.
#[derive(Debug)]
pub struct PointEmitter {
    position: Vec3,
    intensity: Spectrum,
}

impl PointEmitter {
    /// A light of `intensity` at `position`.
    pub fn new(position: Vec3, intensity: Spectrum) -> Self {
        Self {
            position,
            intensity,
        }
    }
}

impl DeltaEmitter for PointEmitter {
    fn sample_toward(&self, ref_p: Vec3) -> Option<(DirectionSample, Spectrum)> {
        let (ds, dist2) = toward_position(self.position, ref_p)?;
        Some((ds, self.intensity / dist2))
    }
}
