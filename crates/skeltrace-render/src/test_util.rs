//! Test-only helpers shared by the geometry, emitter and integrator tests: an independent
//! Lambertian BSDF (so that integrator tests do not depend on the BSDF module they would
//! otherwise test along), and small statistics.

use crate::bsdfs::{Bsdf, BsdfFlags, BsdfSample};
use crate::chi2::square_to_cosine_hemisphere;
use crate::interaction::SurfaceInteraction;
use crate::math::{Spectrum, Vec2, Vec3};
use std::f32::consts::FRAC_1_PI;

/// A one-sided Lambertian reflector of constant albedo.
#[derive(Debug)]
pub(crate) struct Lambert(pub Spectrum);

impl Bsdf for Lambert {
    fn sample(&self, _si: &SurfaceInteraction, wo: Vec3, _u1: f32, u2: Vec2) -> Option<BsdfSample> {
        let wi = square_to_cosine_hemisphere(u2);
        (wo.z > 0.0 && wi.z > 0.0).then_some(BsdfSample {
            wi,
            weight: self.0,
            pdf: wi.z * FRAC_1_PI,
            delta: false,
            eta: 1.0,
        })
    }

    fn eval(&self, _si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        if wo.z > 0.0 && wi.z > 0.0 {
            self.0 * wi.z * FRAC_1_PI
        } else {
            Spectrum::ZERO
        }
    }

    fn pdf(&self, _si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z > 0.0 && wi.z > 0.0 {
            wi.z * FRAC_1_PI
        } else {
            0.0
        }
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: false,
            smooth: true,
        }
    }
}

/// Running mean and variance (Welford).
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Stats {
    n: f64,
    mean: f64,
    m2: f64,
}

impl Stats {
    pub(crate) fn add(&mut self, x: f64) {
        self.n += 1.0;
        let d = x - self.mean;
        self.mean += d / self.n;
        self.m2 += d * (x - self.mean);
    }

    pub(crate) fn mean(&self) -> f64 {
        self.mean
    }

    /// Standard error of the mean.
    pub(crate) fn std_error(&self) -> f64 {
        (self.m2 / (self.n - 1.0) / self.n).sqrt()
    }

    /// Whether the mean is within `k` standard errors (plus a relative `rel` for
    /// near-deterministic estimators) of `expected`.
    pub(crate) fn agrees(&self, expected: f64, k: f64, rel: f64) -> bool {
        (self.mean - expected).abs() <= k * self.std_error() + rel * expected.abs()
    }
}
