//! The renderable scene: shapes with their BSDFs and emitters, the emitters, and the
//! acceleration structure; and its assembly from a parsed Mitsuba scene tree.

pub(crate) mod load;

pub use load::{default_sensor, SceneOptions, SUPPORTED_EMITTERS, SUPPORTED_SHAPES};

use crate::accel::{Accel, AccelBackend, AccelError, Hit, ObvhsAccel, PACKET};
use crate::bsdfs::Bsdf;
use crate::emitters::{AreaEmitter, DirectionSample, Emitter};
use crate::geometry::Geometry;
use crate::interaction::SurfaceInteraction;
use crate::math::{Ray, Spectrum, Vec2, Vec3};
use crate::textures::TextureParam;
use skeltrace_scene::Object;
use std::sync::Arc;

/// A shape of the scene: its geometry, its BSDF and optionally the area emitter on it.
#[derive(Debug)]
pub struct Shape {
    /// World-space geometry.
    pub geometry: Arc<Geometry>,
    /// The BSDF at every point of the shape.
    pub bsdf: Arc<dyn Bsdf>,
    /// Index of the shape's area emitter in [`Scene::emitters`].
    pub emitter: Option<u32>,
}

/// Collects shapes and emitters, then builds a [`Scene`].
#[derive(Default)]
pub struct SceneBuilder {
    shapes: Vec<Shape>,
    emitters: Vec<Arc<dyn Emitter>>,
    environment: Option<u32>,
}

/// An area light to attach to a shape.
#[derive(Clone, Debug)]
pub struct AreaLight {
    /// Emitted radiance: a colour, or a texture over the shape's uv.
    pub radiance: TextureParam,
    /// Whether both sides emit (Mitsuba's `area` is one-sided).
    pub two_sided: bool,
}

impl SceneBuilder {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a shape with `bsdf` and optionally an area light; returns its index.
    pub fn add_shape(
        &mut self,
        geometry: Geometry,
        bsdf: Arc<dyn Bsdf>,
        light: Option<AreaLight>,
    ) -> u32 {
        let geometry = Arc::new(geometry);
        let emitter = light.map(|l| {
            let e = AreaEmitter::new(geometry.clone(), l.radiance, l.two_sided);
            self.emitters.push(Arc::new(e));
            (self.emitters.len() - 1) as u32
        });
        self.shapes.push(Shape {
            geometry,
            bsdf,
            emitter,
        });
        (self.shapes.len() - 1) as u32
    }

    /// Adds an emitter that is not attached to a shape (point, constant, envmap). As in
    /// Mitsuba, a scene has at most one environment emitter; a second one is an error.
    pub fn add_emitter(&mut self, emitter: Arc<dyn Emitter>) -> Result<(), String> {
        if emitter.flags().infinite {
            if self.environment.is_some() {
                return Err("only one environment emitter (constant, envmap) is supported".into());
            }
            self.environment = Some(self.emitters.len() as u32);
        }
        self.emitters.push(emitter);
        Ok(())
    }

    /// Builds the acceleration structure ([`AccelBackend::default`]) and the scene. Should
    /// the default backend fail (more triangles than its nodes address), obvhs is used
    /// instead, with a warning.
    pub fn build(self) -> Scene {
        let backend = AccelBackend::default();
        let geometry = self.geometry();
        match backend.build(&geometry) {
            Ok(accel) => self.finish(accel, backend),
            Err(e) => {
                let accel = Box::new(ObvhsAccel::new(&geometry));
                let mut scene = self.finish(accel, AccelBackend::Obvhs);
                scene.warnings.push(format!("{e}; using obvhs instead"));
                scene
            }
        }
    }

    /// Builds the scene with the acceleration structure of `backend`.
    pub fn build_with(self, backend: AccelBackend) -> Result<Scene, AccelError> {
        let accel = backend.build(&self.geometry())?;
        Ok(self.finish(accel, backend))
    }

    fn geometry(&self) -> Vec<Arc<Geometry>> {
        self.shapes.iter().map(|s| s.geometry.clone()).collect()
    }

    fn finish(self, accel: Box<dyn Accel>, backend: AccelBackend) -> Scene {
        let bounds = self
            .shapes
            .iter()
            .map(|s| s.geometry.bounds())
            .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), (a, b)| {
                (lo.min(a), hi.max(b))
            });
        Scene {
            emitter_pmf: 1.0 / self.emitters.len() as f32,
            accel,
            backend,
            shapes: self.shapes,
            emitters: self.emitters,
            environment: self.environment,
            bounds,
            sensor: None,
            integrator: None,
            warnings: Vec::new(),
        }
    }
}

/// A scene ready to render.
pub struct Scene {
    shapes: Vec<Shape>,
    emitters: Vec<Arc<dyn Emitter>>,
    environment: Option<u32>,
    /// Probability of choosing any one emitter: uniform, as Mitsuba (kept rather than
    /// divided out at every emitter sample).
    emitter_pmf: f32,
    accel: Box<dyn Accel>,
    backend: AccelBackend,
    bounds: (Vec3, Vec3),
    /// The scene file's `<sensor>` (with its film and sampler), for the render driver.
    pub sensor: Option<Arc<Object>>,
    /// The scene file's `<integrator>`, for [`crate::integrators::from_object`].
    pub integrator: Option<Arc<Object>>,
    /// Things the loader accepted but the user should know about (dropped triangles,
    /// lenient replacements).
    pub warnings: Vec<String>,
}

impl std::fmt::Debug for Scene {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Scene")
            .field("shapes", &self.shapes.len())
            .field("emitters", &self.emitters.len())
            .field("bounds", &self.bounds)
            .field("accel", &self.backend)
            .finish()
    }
}

impl Scene {
    /// The shapes, indexed as in [`SurfaceInteraction::shape`].
    pub fn shapes(&self) -> &[Shape] {
        &self.shapes
    }

    /// All emitters (area emitters included).
    pub fn emitters(&self) -> &[Arc<dyn Emitter>] {
        &self.emitters
    }

    /// The environment emitter, seen by rays that leave the scene.
    pub fn environment(&self) -> Option<&dyn Emitter> {
        self.environment.map(|i| self.emitters[i as usize].as_ref())
    }

    /// The backend of the acceleration structure.
    pub fn accel_backend(&self) -> AccelBackend {
        self.backend
    }

    /// World-space bounding box `(min, max)` of the shapes.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }

    /// The closest surface hit by `ray`.
    #[inline]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfaceInteraction> {
        self.accel
            .closest_hit(ray)
            .map(|hit| self.interaction(ray, &hit))
    }

    /// The surface interaction of `ray` at its hit `hit`.
    #[inline]
    fn interaction(&self, ray: &Ray, hit: &Hit) -> SurfaceInteraction {
        let shape = &self.shapes[hit.shape as usize];
        shape.geometry.interaction(ray, &hit.prim, hit.shape)
    }

    /// Whether anything blocks `ray` before `ray.t_max`.
    #[inline]
    pub fn occluded(&self, ray: &Ray) -> bool {
        self.accel.occluded(ray)
    }

    /// [`Scene::intersect`] of at most [`PACKET`] rays traced together: `out[i]` for
    /// `rays[i]` (`out` is as long as `rays`).
    pub fn intersect_packet(&self, rays: &[Ray], out: &mut [Option<SurfaceInteraction>]) {
        let mut hits = [None; PACKET];
        let hits = &mut hits[..rays.len()];
        self.accel.closest_hits(rays, hits);
        for ((ray, hit), si) in rays.iter().zip(hits.iter()).zip(out) {
            *si = hit.map(|hit| self.interaction(ray, &hit));
        }
    }

    /// [`Scene::occluded`] of at most [`PACKET`] rays traced together: bit `i` is set when
    /// `rays[i]` is blocked.
    #[inline]
    pub fn occluded_packet(&self, rays: &[Ray]) -> u32 {
        self.accel.occluded_rays(rays)
    }

    /// The shape hit at `si`.
    #[inline]
    pub fn shape(&self, si: &SurfaceInteraction) -> &Shape {
        &self.shapes[si.shape as usize]
    }

    /// Next-event estimation from `si`: chooses an emitter uniformly (reusing `u.x`) and
    /// samples a direction toward it, without testing visibility (the caller traces
    /// [`SurfaceInteraction::shadow_ray`] when the contribution is worth it). Returns the
    /// sample (its `pdf` includes the emitter choice) and `radiance / pdf`.
    pub fn sample_emitter_direction(
        &self,
        si: &SurfaceInteraction,
        u: Vec2,
    ) -> Option<(DirectionSample, Spectrum)> {
        if self.emitters.is_empty() {
            return None;
        }
        let n = self.emitters.len();
        let scaled = u.x * n as f32;
        let index = (scaled as usize).min(n - 1);
        let u = Vec2::new((scaled - index as f32).min(1.0 - f32::EPSILON), u.y);
        let (mut ds, weight) = self.emitters[index].sample_direction(si.p, u)?;
        ds.pdf *= self.emitter_pmf;
        Some((ds, weight * n as f32))
    }

    /// Density with which [`Scene::sample_emitter_direction`] from `ref_p` picks emitter
    /// `emitter` and returns `ds`.
    pub fn pdf_emitter_direction(
        &self,
        ref_p: Vec3,
        ds: &DirectionSample,
        emitter: &dyn Emitter,
    ) -> f32 {
        emitter.pdf_direction(ref_p, ds) * self.emitter_pmf
    }
}

#[cfg(test)]
mod tests;
