//! Mitsuba's `constant` emitter: the same `radiance` from every direction at infinity.

use super::{uniform_sphere, DirectionSample, Emitter, EmitterFlags};
use crate::math::{Spectrum, Vec2, Vec3};
use std::f32::consts::PI;

/// A uniform environment, sampled uniformly over the sphere as in Mitsuba.
#[derive(Debug)]
pub struct ConstantEmitter {
    radiance: Spectrum,
}

impl ConstantEmitter {
    /// An environment of `radiance`.
    pub fn new(radiance: Spectrum) -> Self {
        Self { radiance }
    }
}

impl Emitter for ConstantEmitter {
    fn sample_direction(&self, ref_p: Vec3, u: Vec2) -> Option<(DirectionSample, Spectrum)> {
        let d = uniform_sphere(u);
        let pdf = 1.0 / (4.0 * PI);
        let ds = DirectionSample::at_infinity(ref_p, d, pdf);
        Some((ds, self.radiance / pdf))
    }

    fn pdf_direction(&self, _ref_p: Vec3, _ds: &DirectionSample) -> f32 {
        1.0 / (4.0 * PI)
    }

    fn eval(&self, _n: Vec3, _uv: Vec2, _wo: Vec3) -> Spectrum {
        self.radiance
    }

    fn flags(&self) -> EmitterFlags {
        EmitterFlags {
            delta: false,
            infinite: true,
        }
    }
}
