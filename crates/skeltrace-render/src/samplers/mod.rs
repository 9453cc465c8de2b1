//! Samplers: the sample generators named by a scene's `<sampler>` (Mitsuba 3's plugins).
//!
//! The [`Sampler`](crate::sampler::Sampler) trait that integrators draw from is in
//! [`crate::sampler`]; this module holds its implementations and the scene description of
//! which one to use and how many samples per pixel to take.

mod independent;

pub use independent::{IndependentSampler, Pcg32};

use skeltrace_scene::{Object, SceneError};

/// What a scene's `<sampler>` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SamplerDesc {
    /// Samples per pixel (`sample_count`, Mitsuba's default 4).
    pub sample_count: u32,
    /// Seed of the random streams (`seed`, default 0).
    pub seed: u64,
}

impl Default for SamplerDesc {
    /// Mitsuba's default sampler: `independent` with 4 samples per pixel, seed 0.
    fn default() -> Self {
        Self {
            sample_count: 4,
            seed: 0,
        }
    }
}

impl SamplerDesc {
    /// Reads a `<sampler>` object. Only `independent` is implemented; other Mitsuba samplers
    /// (`stratified`, `multijitter`, `ldsampler`, ...) are an error naming the supported one.
    pub fn from_object(obj: &Object) -> Result<Self, SceneError> {
        if obj.plugin != "independent" {
            return Err(obj.error(format!(
                "unsupported sampler '{}' (supported: independent)",
                obj.plugin
            )));
        }
        let defaults = Self::default();
        let sample_count = obj.int_or("sample_count", defaults.sample_count.into())?;
        let sample_count = u32::try_from(sample_count)
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| obj.property_error("sample_count", "expected a positive integer"))?;
        let seed = obj.int_or("seed", 0)?;
        let seed = u64::try_from(seed)
            .map_err(|_| obj.property_error("seed", "expected a non-negative integer"))?;
        Ok(Self { sample_count, seed })
    }
}
