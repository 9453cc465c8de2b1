//! Mitsuba's `spot` emitter: a point light at `to_world`'s origin shining along its `+z`
//! axis, with `intensity` (W/sr, default 1) inside `beam_width` (degrees, default
//! `cutoff_angle · 3/4`), none beyond `cutoff_angle` (degrees, default 20), and in between
//! Mitsuba's falloff, linear in the angle:
//! `(cutoff_angle − θ) / (cutoff_angle − beam_width)`.
//!
//! Like the point light, a Dirac delta in position: next-event estimation reaches it with
//! density 1 and rays never hit it. Mitsuba's projected `texture` is not supported.

use super::{toward_position, DeltaEmitter, DirectionSample};
use crate::math::{Mat4, Spectrum, Vec3};

/// A spot light.
#[derive(Debug)]
pub struct SpotEmitter {
    position: Vec3,
    /// World-to-light linear map, for the angle to the axis of a direction.
    to_local: glam::Mat3,
    intensity: Spectrum,
    falloff: SpotFalloff,
}

impl SpotEmitter {
    /// A spot light placed and aimed by `to_world`, of `intensity` at the centre of its beam.
    pub fn new(to_world: &Mat4, intensity: Spectrum, falloff: SpotFalloff) -> Result<Self, String> {
        let to_local = glam::Mat3::from_mat4(*to_world).inverse();
        if !to_local.is_finite() {
            return Err("to_world must be invertible".into());
        }
        Ok(Self {
            position: to_world.transform_point3a(Vec3::ZERO),
            to_local,
            intensity,
            falloff,
        })
    }
}

/// The angular profile of a spot light.
#[derive(Clone, Copy, Debug)]
pub struct SpotFalloff {
    /// Cutoff angle, radians.
    cutoff: f32,
    cos_cutoff: f32,
    /// Beam width, radians.
    beam_width: f32,
    cos_beam_width: f32,
}

impl SpotFalloff {
    /// The profile of Mitsuba's `cutoff_angle` and `beam_width` (degrees, `None` for
    /// Mitsuba's default `cutoff_angle · 3/4`). Fails unless
    /// `0 < cutoff_angle ≤ 180` and `0 ≤ beam_width ≤ cutoff_angle`.
    pub fn new(cutoff_angle: f32, beam_width: Option<f32>) -> Result<Self, String> {
        if !(cutoff_angle > 0.0 && cutoff_angle <= 180.0) {
            return Err(format!(
                "cutoff_angle must be in (0, 180] degrees, found {cutoff_angle}"
            ));
        }
        let beam_width = beam_width.unwrap_or(cutoff_angle * 0.75);
        if !(0.0..=cutoff_angle).contains(&beam_width) {
            return Err(format!(
                "beam_width must be in [0, cutoff_angle = {cutoff_angle}] degrees, found \
                 {beam_width}"
            ));
        }
        let (cutoff, beam_width) = (cutoff_angle.to_radians(), beam_width.to_radians());
        Ok(Self {
            cutoff,
            cos_cutoff: cutoff.cos(),
            beam_width,
            cos_beam_width: beam_width.cos(),
        })
    }

    /// The fraction of the intensity sent at angle `θ` from the axis, given `cos θ`: 1 within
    /// the beam, 0 from the cutoff on, linear in `θ` between them (Mitsuba's
    /// `falloff_curve`).
    pub fn eval(&self, cos_theta: f32) -> f32 {
        if cos_theta <= self.cos_cutoff {
            0.0
        } else if cos_theta >= self.cos_beam_width {
            1.0
        } else {
            let theta = cos_theta.clamp(-1.0, 1.0).acos();
            ((self.cutoff - theta) / (self.cutoff - self.beam_width)).clamp(0.0, 1.0)
        }
    }
}

impl DeltaEmitter for SpotEmitter {
    fn sample_toward(&self, ref_p: Vec3) -> Option<(DirectionSample, Spectrum)> {
        let (ds, dist2) = toward_position(self.position, ref_p)?;
        let local = (self.to_local * -ds.d).normalize_or_zero();
        let falloff = self.falloff.eval(local.z);
        if falloff == 0.0 {
            return None;
        }
        Some((ds, self.intensity * (falloff / dist2)))
    }
}
