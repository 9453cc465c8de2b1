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
//! Paths are traced in packets of up to [`PACKET`] (the renderer's camera samples of a pixel,
//! or of a block of neighbouring pixels): one vertex of every path of the packet at a time,
//! so that their rays and their shadow rays go to the acceleration structure together
//! ([`Scene::intersect_packet`], [`Scene::occluded_packet`]), and each step of a vertex
//! (emission, emitter sample, next direction) runs over the whole packet before the next.
//! Each path draws from its own sampler in the order it would alone, and
//! [`Integrator::li`] is a packet of one, so a path's estimate does not depend on its
//! packet, bit for bit.
//!
//! Beyond Mitsuba: the next direction is chosen by a [`DirectionStrategy`] (BSDF sampling by
//! default). Like Mitsuba 3 (and unlike Mitsuba 0.6's strict normals), directions are judged
//! against the shading frame only: a direction on different sides of the geometric and the
//! shading normal is not rejected.

use super::strategy::{BsdfSampling, DirectionStrategy};
use super::Integrator;
use crate::accel::PACKET;
use crate::bsdfs::Bsdf;
use crate::emitters::{DirectionSample, Emitter};
use crate::interaction::SurfaceInteraction;
use crate::math::{Ray, Spectrum, Vec2, Vec3};
use crate::sampler::Sampler;
use crate::samplers::PixelSampler;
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

    /// Next-event estimation at `si`: draws one emitter sample and, when the BSDF reflects
    /// it, returns its shadow ray and what its contribution needs once the ray is traced.
    #[inline]
    fn sample_emitter(
        &self,
        scene: &Scene,
        si: &SurfaceInteraction,
        bsdf: &dyn Bsdf,
        beta: Spectrum,
        sampler: &mut dyn Sampler,
    ) -> Option<EmitterSample> {
        let u = sampler.next_2d();
        let (ds, weight) = scene.sample_emitter_direction(si, u)?;
        let wi = si.to_local(ds.d);
        let f = bsdf.eval(si, si.wi, wi);
        // A sample the BSDF does not reflect (light behind the surface) adds nothing whether
        // it is seen or not, so its shadow ray is not traced.
        (f != Spectrum::ZERO).then(|| EmitterSample {
            shadow_ray: si.shadow_ray(&ds),
            beta,
            f_weight: f * weight,
            wi,
            pdf: ds.pdf,
            delta: ds.delta,
        })
    }

    /// The contribution of an emitter sample whose shadow ray was not blocked: the MIS
    /// weight is computed only now, since blocked samples do not need it.
    #[inline]
    fn emitter_contribution(
        &self,
        at: &S::Vertex,
        si: &SurfaceInteraction,
        bsdf: &dyn Bsdf,
        sample: &EmitterSample,
    ) -> Spectrum {
        let mis = if sample.delta {
            1.0
        } else {
            power_heuristic(
                sample.pdf,
                self.strategy.pdf(at, si, bsdf, si.wi, sample.wi),
            )
        };
        sample.beta * (sample.f_weight * mis)
    }

    /// The first step at a path's vertex: adds the emission that `si` shows (or, when the
    /// ray escaped, the environment's). Returns whether the path scatters at `si`.
    #[inline]
    fn add_emission(
        &self,
        scene: &Scene,
        path: &mut PathState,
        si: Option<&SurfaceInteraction>,
        depth: u32,
    ) -> bool {
        let show_emission = !(self.hide_emitters && depth == 0);
        let ray = path.ray;
        let Some(si) = si else {
            if let (Some(env), true) = (scene.environment(), show_emission) {
                let ds = DirectionSample::at_infinity(ray.o, ray.d, 0.0);
                let w = self.emission_weight(scene, &path.prev, &ds, env);
                path.result += path.beta * env.eval(Vec3::ZERO, Vec2::ZERO, -ray.d) * w;
            }
            return false;
        };
        if let (Some(e), true) = (scene.shape(si).emitter, show_emission) {
            let emitter = scene.emitters()[e as usize].as_ref();
            let ds = DirectionSample {
                p: si.p,
                n: si.sh_frame.n,
                d: ray.d,
                dist: si.t,
                pdf: 0.0,
                delta: false,
            };
            let w = self.emission_weight(scene, &path.prev, &ds, emitter);
            path.result += path.beta * emitter.eval(si.sh_frame.n, si.uv, -ray.d) * w;
        }
        depth + 1 < self.max_depth
    }

    /// The last step at a path's vertex, after the emitter sample: draws the next direction
    /// and applies Russian roulette. Returns whether the path goes on; `path.ray` is then its
    /// next ray.
    #[inline]
    fn scatter(
        &self,
        scene: &Scene,
        path: &mut PathState,
        (si, at): (&SurfaceInteraction, &S::Vertex),
        depth: u32,
        sampler: &mut dyn Sampler,
    ) -> bool {
        let bsdf = scene.shape(si).bsdf.as_ref();
        let Some(bs) = self.strategy.sample(at, si, bsdf, si.wi, sampler) else {
            return false;
        };
        let wi = si.to_world(bs.wi);
        path.beta *= bs.weight;
        path.eta *= bs.eta;
        path.prev = Vertex {
            p: si.p,
            pdf: bs.pdf,
            delta: bs.delta,
        };
        path.ray = si.spawn_ray(wi);
        // ---------------------- Russian roulette ----------------------
        let beta_max = path.beta.max_element();
        if beta_max <= 0.0 || beta_max.is_nan() {
            return false;
        }
        if depth + 1 >= self.rr_depth {
            let q = (beta_max * path.eta * path.eta).min(0.95);
            if sampler.next_1d() >= q {
                return false;
            }
            path.beta /= q;
        }
        true
    }

    /// Traces a packet of paths in lockstep, one vertex of all of them at a time, so that
    /// their rays and shadow rays are traced together ([`Scene::intersect_packet`]). Each
    /// path draws from its own sampler in the same order as alone, so `out[i]` does not
    /// depend on the other paths of the packet.
    fn trace_paths<T: Sampler>(
        &self,
        scene: &Scene,
        rays: &[Ray],
        samplers: &mut [T],
        out: &mut [Spectrum],
    ) {
        assert!(rays.len() <= PACKET && samplers.len() == rays.len() && out.len() == rays.len());
        let mut paths = [PathState::default(); PACKET];
        for (path, ray) in paths.iter_mut().zip(rays) {
            *path = PathState::new(*ray);
        }
        let mut live = if self.max_depth == 0 {
            0
        } else {
            (1u32 << rays.len()) - 1
        };
        let mut depth = 0;
        let mut lanes = [0usize; PACKET];
        let mut packet = [Ray::new(Vec3::ZERO, Vec3::Z); PACKET];
        let mut hits = [None; PACKET];
        while live != 0 {
            let n = gather_rays(live, &paths, &mut lanes, &mut packet);
            scene.intersect_packet(&packet[..n], &mut hits[..n]);
            // Each step runs over the whole packet before the next: the shape that shading
            // in vector lanes needs (measured level with finishing each path's vertex at
            // once). A path's order of draws is the same either way.
            let mut scattering = [0usize; PACKET];
            let mut m = 0;
            for (k, &lane) in lanes[..n].iter().enumerate() {
                if self.add_emission(scene, &mut paths[lane], hits[k].as_ref(), depth) {
                    scattering[m] = k;
                    m += 1;
                } else {
                    live &= !(1 << lane);
                }
            }
            let scattering = &scattering[..m];
            let mut samples: [Option<EmitterSample>; PACKET] = [None; PACKET];
            if self.nee {
                for &k in scattering {
                    let (lane, si) = (lanes[k], hit_at(&hits, k));
                    let bsdf = scene.shape(si).bsdf.as_ref();
                    if bsdf.flags().smooth {
                        let (beta, sampler) = (paths[lane].beta, &mut samplers[lane]);
                        samples[lane] = self.sample_emitter(scene, si, bsdf, beta, sampler);
                    }
                }
            }
            // What the strategy works out at a vertex serves its sample here and the MIS
            // weight of its light sample below.
            let mut at = [S::Vertex::default(); PACKET];
            for &k in scattering {
                let (lane, si) = (lanes[k], hit_at(&hits, k));
                at[lane] = self.strategy.at_vertex(si, scene.shape(si).bsdf.as_ref());
                let sampler = &mut samplers[lane];
                if !self.scatter(scene, &mut paths[lane], (si, &at[lane]), depth, sampler) {
                    live &= !(1 << lane);
                }
            }
            self.add_unblocked(scene, (&hits, &at), &lanes[..n], &samples, &mut paths);
            depth += 1;
        }
        for (o, path) in out.iter_mut().zip(&paths) {
            *o = path.result;
        }
    }

    /// Traces the shadow rays of the packet's emitter samples together and adds the
    /// contributions of those not blocked. `hits[k]` is the hit of lane `lanes[k]`, `at[lane]`
    /// the strategy's vertex there.
    fn add_unblocked(
        &self,
        scene: &Scene,
        (hits, at): (&[Option<SurfaceInteraction>; PACKET], &[S::Vertex; PACKET]),
        lanes: &[usize],
        samples: &[Option<EmitterSample>; PACKET],
        paths: &mut [PathState; PACKET],
    ) {
        let mut shadow_lanes = [0usize; PACKET];
        let mut shadow_rays = [Ray::new(Vec3::ZERO, Vec3::Z); PACKET];
        let mut hit_of = [0usize; PACKET];
        let mut m = 0;
        for (k, &lane) in lanes.iter().enumerate() {
            if let Some(sample) = &samples[lane] {
                shadow_lanes[m] = lane;
                shadow_rays[m] = sample.shadow_ray;
                hit_of[m] = k;
                m += 1;
            }
        }
        if m == 0 {
            return;
        }
        let blocked = scene.occluded_packet(&shadow_rays[..m]);
        for j in (0..m).filter(|j| blocked & (1 << j) == 0) {
            let (lane, si) = (shadow_lanes[j], hit_at(hits, hit_of[j]));
            let sample = samples[lane].as_ref().expect("a shadow ray has its sample");
            let bsdf = scene.shape(si).bsdf.as_ref();
            paths[lane].result += self.emitter_contribution(&at[lane], si, bsdf, sample);
        }
    }
}

/// The surface of a path that scatters (only paths at a hit do, so only they draw
/// emitter samples).
#[inline]
fn hit_at(hits: &[Option<SurfaceInteraction>; PACKET], k: usize) -> &SurfaceInteraction {
    hits[k]
        .as_ref()
        .expect("only paths that hit a surface scatter")
}

/// Copies the next rays of the live paths (bit `i` of `live` for `paths[i]`) to the front
/// of `packet`, their indices to the front of `lanes`, and returns how many there are.
#[inline]
fn gather_rays(
    live: u32,
    paths: &[PathState; PACKET],
    lanes: &mut [usize; PACKET],
    packet: &mut [Ray; PACKET],
) -> usize {
    let mut n = 0;
    let mut bits = live;
    while bits != 0 {
        let lane = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        lanes[n] = lane;
        packet[n] = paths[lane].ray;
        n += 1;
    }
    n
}

/// One path of a packet between vertices.
#[derive(Clone, Copy, Debug)]
struct PathState {
    /// The ray to trace next.
    ray: Ray,
    /// Throughput: the product of `f·cos/pdf` (and Russian roulette's `1/q`) so far.
    beta: Spectrum,
    /// Product of the relative indices of refraction crossed (for Russian roulette).
    eta: f32,
    /// The last vertex, for MIS of the emission found next.
    prev: Vertex,
    /// Radiance gathered so far.
    result: Spectrum,
}

impl PathState {
    /// A path starting along camera ray `ray`. The camera acts as a delta vertex: directly
    /// visible emitters get full weight.
    fn new(ray: Ray) -> Self {
        Self {
            ray,
            beta: Spectrum::ONE,
            eta: 1.0,
            prev: Vertex {
                p: ray.o,
                pdf: 1.0,
                delta: true,
            },
            result: Spectrum::ZERO,
        }
    }
}

impl Default for PathState {
    fn default() -> Self {
        Self::new(Ray::new(Vec3::ZERO, Vec3::Z))
    }
}

/// An emitter sample of next-event estimation, waiting for its shadow ray.
#[derive(Clone, Copy, Debug)]
struct EmitterSample {
    /// The ray whose blocking discards the sample.
    shadow_ray: Ray,
    /// The path's throughput at the vertex.
    beta: Spectrum,
    /// `f · radiance / pdf`: the contribution before `beta` and the MIS weight.
    f_weight: Spectrum,
    /// The direction toward the emitter, in the local shading frame.
    wi: Vec3,
    /// The emitter sample's density (solid angle).
    pdf: f32,
    /// Whether the emitter is a delta light (no MIS).
    delta: bool,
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
    fn li(&self, scene: &Scene, ray: Ray, sampler: &mut dyn Sampler) -> Spectrum {
        let mut out = [Spectrum::ZERO];
        self.trace_paths(scene, &[ray], &mut [sampler], &mut out);
        out[0]
    }

    fn li_packet(
        &self,
        scene: &Scene,
        rays: &[Ray],
        samplers: &mut [PixelSampler],
        out: &mut [Spectrum],
    ) {
        self.trace_paths(scene, rays, samplers, out);
    }
}
