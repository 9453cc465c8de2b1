//! Sensors (`<sensor>`): where primary rays come from, with the film and sampler they own.

mod perspective;

pub use perspective::{FovAxis, PerspectiveSensor};

use crate::film::FilmDesc;
use crate::samplers::SamplerDesc;
use skeltrace_scene::{Object, ObjectKind, SceneError};
use std::sync::Arc;

/// A scene's camera: the sensor with its `<film>` and `<sampler>` (Mitsuba nests both in the
/// `<sensor>`).
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// The pinhole camera.
    pub sensor: PerspectiveSensor,
    /// Resolution and reconstruction filter.
    pub film: FilmDesc,
    /// Sample count and seed.
    pub sampler: SamplerDesc,
}

impl Camera {
    /// Reads a `<sensor>` and its nested film and sampler (Mitsuba's defaults when absent).
    pub fn from_object(sensor: &Object) -> Result<Self, SceneError> {
        let film = match nested(sensor, ObjectKind::Film, "film") {
            Some(f) => FilmDesc::from_object(f)?,
            None => FilmDesc::default(),
        };
        let sampler = match nested(sensor, ObjectKind::Sampler, "sampler") {
            Some(s) => SamplerDesc::from_object(s)?,
            None => SamplerDesc::default(),
        };
        Ok(Self {
            sensor: PerspectiveSensor::from_object(sensor, &film)?,
            film,
            sampler,
        })
    }
}

/// The first unnamed child of `kind`, or else the named property `name`.
fn nested<'a>(obj: &'a Object, kind: ObjectKind, name: &str) -> Option<&'a Arc<Object>> {
    obj.children_of(kind).next().or_else(|| obj.object(name))
}
