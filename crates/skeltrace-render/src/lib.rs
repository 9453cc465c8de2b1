//! A physically based CPU path tracer for Mitsuba 3 scene files.
//!
//! Conventions follow Mitsuba 3 so that the same file renders the same in both: colours are
//! linear RGB ([`Spectrum`]), BSDFs work in a local shading frame whose z axis is the shading
//! normal, `eval` returns the BSDF times the cosine of the incident direction, and a sample's
//! weight is `eval / pdf`.
#![deny(missing_docs)]

pub mod accel;
pub mod bsdfs;
pub mod builtin;
#[cfg(test)]
pub(crate) mod chi2;
pub mod convergence;
pub mod digest;
pub mod emitters;
pub mod film;
pub mod geometry;
pub mod image_io;
pub mod integrators;
pub mod interaction;
pub mod job;
pub mod materials;
pub mod math;
pub mod metrics;
pub mod render;
pub mod sampler;
pub mod samplers;
pub mod scene;
pub mod sensors;
#[cfg(test)]
pub(crate) mod test_util;
pub mod textures;

pub use math::{Frame, Ray, Spectrum};
