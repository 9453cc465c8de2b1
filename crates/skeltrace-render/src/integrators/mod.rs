//! Integrators: estimators of the radiance arriving along a camera ray.

mod guided;
mod path;
mod strategy;

pub use guided::{GuidedSampling, GuidingSettings, ImportanceGuide, PowerCosineLobe};
pub use path::PathIntegrator;
pub use strategy::{BsdfSampling, DirectionStrategy};

use crate::math::{Ray, Spectrum};
use crate::sampler::Sampler;
use crate::samplers::PixelSampler;
use crate::scene::Scene;
use skeltrace_scene::{Object, SceneError};

/// An estimator of the radiance `L_i` arriving at a ray's origin from its direction.
pub trait Integrator: Send + Sync {
    /// One Monte Carlo estimate of the radiance along `ray`, drawing numbers from `sampler`.
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut dyn Sampler) -> Spectrum;

    /// `out[i]`: [`Integrator::li`] of `rays[i]` drawing from `samplers[i]`, for at most
    /// [`PACKET`](crate::accel::PACKET) rays (all three slices are as long). An integrator
    /// may trace the paths together; each estimate must still be the one `li` would
    /// return. By default, one `li` after the other.
    fn li_packet(
        &self,
        scene: &Scene,
        rays: &[Ray],
        samplers: &mut [PixelSampler],
        out: &mut [Spectrum],
    ) {
        for ((ray, sampler), o) in rays.iter().zip(samplers).zip(out) {
            *o = self.li(scene, *ray, sampler);
        }
    }
}

/// The integrator plugins this renderer implements.
pub const SUPPORTED: &[&str] = &["path"];

/// Builds the integrator described by a scene file's `<integrator>` element.
pub fn from_object(obj: &Object) -> Result<Box<dyn Integrator>, SceneError> {
    match obj.plugin.as_str() {
        "path" => Ok(Box::new(PathIntegrator::from_object(obj)?)),
        other => Err(obj.error(format!(
            "unsupported integrator '{other}' (supported: {})",
            SUPPORTED.join(", ")
        ))),
    }
}

/// The integrator of a loaded scene: its `<integrator>` element, or Mitsuba's default (a
/// `path` integrator with default parameters) when the file has none.
pub fn from_scene(scene: &Scene) -> Result<Box<dyn Integrator>, SceneError> {
    match &scene.integrator {
        Some(obj) => from_object(obj),
        None => Ok(Box::new(PathIntegrator::default())),
    }
}

#[cfg(test)]
mod tests;
