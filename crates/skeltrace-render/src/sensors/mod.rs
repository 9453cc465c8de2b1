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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::{Vec2, Vec3};
    use skeltrace_scene::{load_str, MemorySource};
    use std::path::Path;

    fn camera(sensor_xml: &str) -> Camera {
        let xml = format!("<scene version=\"3.0.0\">{sensor_xml}</scene>");
        let root = load_str(&xml, Path::new("test.xml"), &[], &MemorySource::new()).unwrap();
        let sensor = root.children_of(ObjectKind::Sensor).next().unwrap();
        Camera::from_object(sensor).unwrap()
    }

    /// Primary rays against Mitsuba 3.9's own `sensor.sample_ray` (scalar_rgb) for the same
    /// sensor XML: a `lookat` camera and Veach Ajar's matrix camera.
    #[test]
    fn rays_match_mitsuba() {
        let lookat = camera(
            r#"<sensor type="perspective"><float name="fov" value="90"/>
            <transform name="to_world"><lookat origin="0,0,0" target="0,0,1" up="0,1,0"/></transform>
            <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="4"/></film>
            </sensor>"#,
        );
        let veach = camera(
            r#"<sensor type="perspective"><float name="fov" value="60"/>
            <transform name="to_world"><matrix value="-0.137283 -0.0319925 -0.990015 4.05402 2.71355e-008 0.999478 -0.0322983 1.61647 0.990532 -0.00443408 -0.137213 -2.30652 0 0 0 1"/></transform>
            <film type="hdrfilm"><integer name="width" value="128"/><integer name="height" value="72"/></film>
            </sensor>"#,
        );
        let cases = [
            (
                &lookat,
                (0.9, 0.5),
                [-0.008, 0.0, 0.01],
                [-0.624695, 0.0, 0.780869],
                12806.23,
            ),
            (
                &lookat,
                (0.25, 0.1),
                [0.005, 0.004, 0.01],
                [0.421076, 0.336861, 0.842152],
                11874.33,
            ),
            (
                &veach,
                (0.25, 0.1),
                [4.04364, 1.61874, -2.30504],
                [-0.967549, 0.21195, 0.137566],
                10727.68,
            ),
        ];
        for (cam, pos, o, d, t_max) in cases {
            let ray = cam.sensor.sample_ray(Vec2::new(pos.0, pos.1));
            assert!(
                (ray.o - Vec3::from(o)).length() < 1e-4,
                "{pos:?}: o = {}",
                ray.o
            );
            assert!(
                (ray.d - Vec3::from(d)).length() < 1e-4,
                "{pos:?}: d = {}",
                ray.d
            );
            assert!(
                (ray.t_max / t_max - 1.0).abs() < 1e-4,
                "{pos:?}: t_max = {}",
                ray.t_max
            );
        }
    }
}
