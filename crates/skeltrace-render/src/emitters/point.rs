//! Mitsuba's `point` emitter: `intensity` (W/sr) from `position` or `to_world`'s origin.

use super::{DirectionSample, Emitter, EmitterFlags};
use crate::math::{Spectrum, Vec2, Vec3};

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

impl Emitter for PointEmitter {
    fn sample_direction(&self, ref_p: Vec3, _u: Vec2) -> Option<(DirectionSample, Spectrum)> {
        let to = self.position - ref_p;
        let dist2 = to.length_squared();
        if dist2 == 0.0 {
            return None;
        }
        let dist = dist2.sqrt();
        let d = to / dist;
        let ds = DirectionSample {
            p: self.position,
            n: -d,
            d,
            dist,
            pdf: 1.0,
            delta: true,
        };
        Some((ds, self.intensity / dist2))
    }

    fn pdf_direction(&self, _ref_p: Vec3, _ds: &DirectionSample) -> f32 {
        0.0
    }

    fn eval(&self, _n: Vec3, _wo: Vec3) -> Spectrum {
        Spectrum::ZERO
    }

    fn flags(&self) -> EmitterFlags {
        EmitterFlags {
            delta: true,
            infinite: false,
        }
    }
}
