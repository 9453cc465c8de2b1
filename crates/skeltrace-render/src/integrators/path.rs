//! Mitsuba 3's `path` integrator: unidirectional path tracing with next-event estimation
//! and multiple importance sampling (power heuristic).
//!
//! | parameter | type | meaning (default) |
//! |---|---|---|
//! | `max_depth` | integer | longest path, in segments; −1 is ∞, 1 shows only directly visible emitters, 2 direct illumination (−1) |
//! | `rr_depth` | integer | depth from which Russian roulette starts (5) |
//! | `hide_emitters` | boolean | hide directly visible emitters (false) |
//!
//! ```xml
//! <integrator type="path">
//!     <integer name="max_depth" value="8"/>
//! </integrator>
//! ```
//!
//! Beyond Mitsuba: the next direction is chosen by a [`DirectionStrategy`] (BSDF sampling by
//! default). Like Mitsuba 3 (and unlike Mitsuba 0.6's strict normals), directions are judged
//! against the shading frame only: a direction on different sides of the geometric and the
//! shading normal is not rejected.

use super::strategy::{BsdfSampling, DirectionStrategy};
use super::Integrator;
use crate::emitters::{DirectionSample, Emitter};
use crate::interaction::SurfaceInteraction;
use crate::math::{Ray, Spectrum, Vec3};
use crate::sampler::Sampler;
use crate::scene::Scene;
use skeltrace_scene::{Object, SceneError};

/// The path tracer, generic over the direction-sampling strategy.
#[derive(Clone, Debug)]
pub struct PathIntegrator<S: DirectionStrategy = BsdfSampling> {
    /// Longest path in segments (`u32::MAX` for Mitsuba's −1).
    pub max_depth: u32,
    /// Depth from which Russian roulette may end paths.
    pub rr_depth: u32,
    /// Whether directly visible emitters are hidden.
    pub hide_emitters: bool,
    /// Next-event estimation on (the default); off, emitters are found by BSDF sampling
    /// alone (for tests of the two estimators against each other).
    pub nee: bool,
    /// How the next direction is sampled.
    pub strategy: S,
}

impl Default for PathIntegrator {
    fn default() -> Self {
        Self {
            max_depth: u32::MAX,
            rr_depth: 5,
            hide_emitters: false,
            nee: true,
            strategy: BsdfSampling,
        }
    }
}

impl PathIntegrator {
    /// Reads `max_depth`, `rr_depth` and `hide_emitters` with Mitsuba's defaults.
    pub fn from_object(obj: &Object) -> Result<Self, SceneError> {
        let max_depth = obj.int_or("max_depth", -1)?;
        let rr_depth = obj.int_or("rr_depth", 5)?;
        if max_depth < -1 {
            return Err(obj.error(format!(
                "max_depth must be -1 (infinite) or >= 0, found {max_depth}"
            )));
        }
        if rr_depth <= 0 {
            return Err(obj.error(format!("rr_depth must be positive, found {rr_depth}")));
        }
        Ok(Self {
            max_depth: u32::try_from(max_depth).unwrap_or(u32::MAX),
            rr_depth: u32::try_from(rr_depth).unwrap_or(u32::MAX),
            hide_emitters: obj.bool_or("hide_emitters", false)?,
            ..Self::default()
        })
    }
}

impl<S: DirectionStrategy> PathIntegrator<S> {
    /// The same settings with another direction-sampling strategy.
    pub fn with_strategy<T: DirectionStrategy>(self, strategy: T) -> PathIntegrator<T> {
        PathIntegrator {
            max_depth: self.max_depth,
            rr_depth: self.rr_depth,
            hide_emitters: self.hide_emitters,
            nee: self.nee,
            strategy,
        }
    }

    /// MIS weight of emission found by a scattered ray: 1 after a delta sample or without
    /// next-event estimation, else the power heuristic against the emitter's density.
    #[inline]
    fn emission_weight(
        &self,
        scene: &Scene,
        prev: &Vertex,
        ds: &DirectionSample,
        e: &dyn Emitter,
    ) -> f32 {
        if prev.delta || !self.nee {
            return 1.0;
        }
        power_heuristic(prev.pdf, scene.pdf_emitter_direction(prev.p, ds, e))
    }

    /// Next-event estimation at `si`: `beta`-free contribution of one emitter sample.
    #[inline]
    fn sample_emitter(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        bsdf: &dyn crate::bsdfs::Bsdf,
        sampler: &mut dyn Sampler,
    ) -> Spectrum {
        let u = sampler.next_2d();
        let Some((ds, weight)) = scene.sample_emitter_direction(si, u) else {
            return Spectrum::ZERO;
        };
        let wi = si.to_local(ds.d);
        let f = bsdf.eval(si, si.wi, wi);
        // Visibility last: a sample the BSDF does not reflect (light behind the surface)
        // adds nothing whether it is seen or not, so its shadow ray is not traced. Tracing
        // draws no random numbers, so the image is the same, bit for bit.
        if f == Spectrum::ZERO || scene.occluded(&si.shadow_ray(&ds)) {
            return Spectrum::ZERO;
        }
        let mis = if ds.delta {
            1.0
        } else {
            power_heuristic(ds.pdf, self.strategy.pdf(si, bsdf, si.wi, wi))
        };
        f * weight * mis
    }
}

/// What the next vertex needs to know about the previous one for MIS.
#[derive(Clone, Copy, Debug)]
struct Vertex {
    p: Vec3,
    pdf: f32,
    delta: bool,
}

/// The power heuristic `a² / (a² + b²)` (β = 2), 0 when undefined.
#[inline]
fn power_heuristic(a: f32, b: f32) -> f32 {
    let (a2, b2) = (a * a, b * b);
    let w = a2 / (a2 + b2);
    if w.is_finite() {
        w
    } else {
        0.0
    }
}

impl<S: DirectionStrategy> Integrator for PathIntegrator<S> {
    fn li(&self, scene: &Scene, mut ray: Ray, sampler: &mut dyn Sampler) -> Spectrum {
        let mut result = Spectrum::ZERO;
        if self.max_depth == 0 {
            return result;
        }
        let mut beta = Spectrum::ONE;
        let mut eta = 1.0f32;
        let mut depth = 0u32;
        // The camera acts as a delta vertex: directly visible emitters get full weight.
        let mut prev = Vertex {
            p: ray.o,
            pdf: 1.0,
            delta: true,
        };
        loop {
            let show_emission = !(self.hide_emitters && depth == 0);
            // ---------------------- Direct emission ----------------------
            let Some(si) = scene.intersect(&ray) else {
                if let (Some(env), true) = (scene.environment(), show_emission) {
                    let ds = DirectionSample::at_infinity(ray.o, ray.d, 0.0);
                    let w = self.emission_weight(scene, &prev, &ds, env);
                    result += beta * env.eval(Vec3::ZERO, -ray.d) * w;
                }
                break;
            };
            let shape = scene.shape(&si);
            if let (Some(e), true) = (shape.emitter, show_emission) {
                let emitter = scene.emitters()[e as usize].as_ref();
                let ds = DirectionSample {
                    p: si.p,
                    n: si.sh_frame.n,
                    d: ray.d,
                    dist: si.t,
                    pdf: 0.0,
                    delta: false,
                };
                let w = self.emission_weight(scene, &prev, &ds, emitter);
                result += beta * emitter.eval(si.sh_frame.n, -ray.d) * w;
            }
            if depth + 1 >= self.max_depth {
                break;
            }
            let bsdf = shape.bsdf.as_ref();
            // ---------------------- Emitter sampling ----------------------
            if self.nee && bsdf.flags().smooth {
                result += beta * self.sample_emitter(scene, &si, bsdf, sampler);
            }
            // ---------------------- BSDF sampling ----------------------
            let Some(bs) = self.strategy.sample(&si, bsdf, si.wi, sampler) else {
                break;
            };
            let wi = si.to_world(bs.wi);
            beta *= bs.weight;
            eta *= bs.eta;
            prev = Vertex {
                p: si.p,
                pdf: bs.pdf,
                delta: bs.delta,
            };
            ray = si.spawn_ray(wi);
            depth += 1;
            // ---------------------- Russian roulette ----------------------
            let beta_max = beta.max_element();
            if beta_max <= 0.0 || beta_max.is_nan() {
                break;
            }
            if depth >= self.rr_depth {
                let q = (beta_max * eta * eta).min(0.95);
                if sampler.next_1d() >= q {
                    break;
                }
                beta /= q;
            }
        }
        result
    }
}
