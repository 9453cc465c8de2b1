//! Sensors (`<sensor>`): where primary rays come from, with the film and sampler they own.
//!
//! Sensors take positions on the full frame: a crop window ([`FilmDesc::crop`]) only chooses
//! which pixels are rendered, so that a crop is exactly a window onto the full image.

mod orthographic;
mod perspective;
mod thinlens;

pub use orthographic::OrthographicSensor;
pub use perspective::{FovAxis, PerspectiveSensor};
pub use thinlens::ThinLensSensor;

use crate::film::FilmDesc;
use crate::math::{Ray, Vec2, Vec3};
use crate::samplers::SamplerDesc;
use skeltrace_scene::{Object, ObjectKind, SceneError};
use std::sync::Arc;

/// Sensor plugins the loader builds.
pub const SUPPORTED_SENSORS: &[&str] = &["perspective", "thinlens", "orthographic"];

/// A camera model (Mitsuba's sensor plugins).
#[derive(Clone, Copy, Debug)]
pub enum Sensor {
    /// `perspective`: a pinhole.
    Perspective(PerspectiveSensor),
    /// `thinlens`: a perspective camera with a lens aperture (depth of field).
    ThinLens(ThinLensSensor),
    /// `orthographic`: parallel rays.
    Orthographic(OrthographicSensor),
}

impl Sensor {
    /// Reads a `<sensor>` of one of the [`SUPPORTED_SENSORS`] for `film`.
    pub fn from_object(obj: &Object, film: &FilmDesc) -> Result<Self, SceneError> {
        Ok(match obj.plugin.as_str() {
            "perspective" => Sensor::Perspective(PerspectiveSensor::from_object(obj, film)?),
            "thinlens" => Sensor::ThinLens(ThinLensSensor::from_object(obj, film)?),
            "orthographic" => Sensor::Orthographic(OrthographicSensor::from_object(obj, film)?),
            other => {
                return Err(obj.error(format!(
                    "unsupported sensor '{other}' (supported: {})",
                    SUPPORTED_SENSORS.join(", ")
                )))
            }
        })
    }

    /// Whether [`Sensor::sample_ray`] uses its aperture sample: the render loop draws one
    /// only then (after the film position, as Mitsuba), so that pinhole renders keep their
    /// random streams.
    #[inline]
    pub fn needs_aperture_sample(&self) -> bool {
        matches!(self, Sensor::ThinLens(_))
    }

    /// The primary ray through `film_pos`, a position on the full frame normalised to
    /// `[0, 1]²` (`(0, 0)` top left), through the aperture point of `aperture_sample`
    /// (`[0, 1)²`; ignored by pinhole and orthographic cameras).
    #[inline]
    pub fn sample_ray(&self, film_pos: Vec2, aperture_sample: Vec2) -> Ray {
        match self {
            Sensor::Perspective(s) => s.sample_ray(film_pos),
            Sensor::ThinLens(s) => s.sample_ray(film_pos, aperture_sample),
            Sensor::Orthographic(s) => s.sample_ray(film_pos),
        }
    }

    /// The inverse of [`sample_ray`](Self::sample_ray): the normalised full-frame film
    /// position whose primary ray passes through world point `p`, or `None` when `p` is
    /// outside the depths between the clipping planes (behind the camera, for one). For a
    /// thin lens, the ray through the lens centre ([`ThinLensSensor::project`]).
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        match self {
            Sensor::Perspective(s) => s.project(p),
            Sensor::ThinLens(s) => s.project(p),
            Sensor::Orthographic(s) => s.project(p),
        }
    }
}

impl From<PerspectiveSensor> for Sensor {
    fn from(s: PerspectiveSensor) -> Self {
        Sensor::Perspective(s)
    }
}

/// A scene's camera: the sensor with its `<film>` and `<sampler>` (Mitsuba nests both in the
/// `<sensor>`).
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// The camera model.
    pub sensor: Sensor,
    /// Resolution, crop window and reconstruction filter.
    pub film: FilmDesc,
    /// Sample count and seed.
    pub sampler: SamplerDesc,
}

impl Camera {
    /// Reads a `<sensor>` and its nested film and sampler (Mitsuba's defaults when absent).
    pub fn from_object(sensor: &Object) -> Result<Self, SceneError> {
        Self::read(sensor, false).map(|(camera, _)| camera)
    }

    /// The raster position of world point `p` in the rendered image: pixels from the top
    /// left corner of the crop window (pixel `(x, y)` covers `[x, x+1) × [y, y+1)`), the
    /// inverse of the render loop's `sample_ray(raster / frame size)`
    /// ([`Sensor::project`] scaled to the frame, minus the crop's offset). `None` as for
    /// [`Sensor::project`]; a point outside the image gets a position outside it.
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let film = self.sensor.project(p)?;
        let size = Vec2::new(self.film.width as f32, self.film.height as f32);
        let crop = Vec2::new(self.film.crop.x0 as f32, self.film.crop.y0 as f32);
        Some(film * size - crop)
    }

    /// [`from_object`](Self::from_object), with `lenient` as the scene loader's (an
    /// unsupported sampler becomes `independent`, see [`SamplerDesc::read`]); also returns
    /// the warnings to show (a lenient replacement, a rounded sample count).
    pub fn read(sensor: &Object, lenient: bool) -> Result<(Self, Vec<String>), SceneError> {
        let film = match nested(sensor, ObjectKind::Film, "film") {
            Some(f) => FilmDesc::from_object(f)?,
            None => FilmDesc::default(),
        };
        let (sampler, warnings) = match nested(sensor, ObjectKind::Sampler, "sampler") {
            Some(s) => SamplerDesc::read(s, lenient)?,
            None => (SamplerDesc::default(), Vec::new()),
        };
        let camera = Self {
            sensor: Sensor::from_object(sensor, &film)?,
            film,
            sampler,
        };
        Ok((camera, warnings))
    }
}

/// The first unnamed child of `kind`, or else the named property `name`.
fn nested<'a>(obj: &'a Object, kind: ObjectKind, name: &str) -> Option<&'a Arc<Object>> {
    obj.children_of(kind).next().or_else(|| obj.object(name))
}

/// `near_clip` (default 1e-2) and `far_clip` (1e4) of a projective sensor, checked as
/// Mitsuba: `0 < near_clip < far_clip`.
fn clip_range(obj: &Object) -> Result<(f32, f32), SceneError> {
    let near_clip = obj.float_or("near_clip", 1e-2)?;
    let far_clip = obj.float_or("far_clip", 1e4)?;
    if !(near_clip > 0.0 && near_clip.is_finite()) {
        return Err(obj.property_error("near_clip", "expected a positive number"));
    }
    if far_clip.partial_cmp(&near_clip) != Some(std::cmp::Ordering::Greater) {
        return Err(obj.property_error("far_clip", "expected a number above near_clip"));
    }
    Ok((near_clip, far_clip))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::film::{Filter, PixelRect};
    use skeltrace_scene::{load_str, MemorySource};
    use std::path::Path;

    fn camera(sensor_xml: &str) -> Camera {
        let xml = format!("<scene version=\"3.0.0\">{sensor_xml}</scene>");
        let root = load_str(&xml, Path::new("test.xml"), &[], &MemorySource::new()).unwrap();
        let sensor = root.children_of(ObjectKind::Sensor).next().unwrap();
        Camera::from_object(sensor).unwrap()
    }

    /// Primary rays against Mitsuba 3.9's own `sensor.sample_ray` (scalar_rgb) for the same
    /// sensor XML: a `lookat` camera, Veach Ajar's matrix camera, a principal point offset,
    /// a thin lens and a scaled orthographic camera. (With a crop window, Mitsuba maps
    /// crop-relative positions back to the full frame and gives the same rays.)
    #[test]
    fn rays_match_mitsuba() {
        let film = |w: u32, h: u32| {
            format!(
                r#"<film type="hdrfilm"><integer name="width" value="{w}"/><integer name="height" value="{h}"/></film>"#
            )
        };
        let lookat = camera(&format!(
            r#"<sensor type="perspective"><float name="fov" value="90"/>
            <transform name="to_world"><lookat origin="0,0,0" target="0,0,1" up="0,1,0"/></transform>
            {}</sensor>"#,
            film(8, 4)
        ));
        let veach = camera(&format!(
            r#"<sensor type="perspective"><float name="fov" value="60"/>
            <transform name="to_world"><matrix value="-0.137283 -0.0319925 -0.990015 4.05402 2.71355e-008 0.999478 -0.0322983 1.61647 0.990532 -0.00443408 -0.137213 -2.30652 0 0 0 1"/></transform>
            {}</sensor>"#,
            film(128, 72)
        ));
        let shifted = camera(&format!(
            r#"<sensor type="perspective"><float name="fov" value="60"/>
            <float name="principal_point_offset_x" value="0.1"/><float name="principal_point_offset_y" value="-0.2"/>
            <transform name="to_world"><lookat origin="0,0,0" target="0,0,1" up="0,1,0"/></transform>
            {}</sensor>"#,
            film(8, 4)
        ));
        let thin = camera(&format!(
            r#"<sensor type="thinlens"><float name="fov" value="70"/>
            <float name="aperture_radius" value="0.3"/><float name="focus_distance" value="2.5"/>
            <transform name="to_world"><lookat origin="1,2,3" target="0,0.5,-1" up="0,1,0"/></transform>
            {}</sensor>"#,
            film(8, 6)
        ));
        let ortho = camera(&format!(
            r#"<sensor type="orthographic"><float name="near_clip" value="0.5"/><float name="far_clip" value="20"/>
            <transform name="to_world"><scale x="2" y="3" z="4"/><lookat origin="1,2,3" target="0,0,1" up="0,1,0"/></transform>
            {}</sensor>"#,
            film(8, 4)
        ));
        let (a, b) = (((0.25, 0.1), (0.3, 0.8)), ((0.9, 0.6), (0.7, 0.15)));
        #[rustfmt::skip]
        let cases = [
            (&lookat, ((0.9, 0.5), (0.5, 0.5)), [-0.008, 0.0, 0.01], [-0.624695, 0.0, 0.780869], 12806.23),
            (&lookat, ((0.25, 0.1), (0.5, 0.5)), [0.005, 0.004, 0.01], [0.421076, 0.336861, 0.842152], 11874.33),
            (&veach, ((0.25, 0.1), (0.5, 0.5)), [4.04364, 1.61874, -2.30504], [-0.967549, 0.21195, 0.137566], 10727.68),
            (&shifted, a, [0.001732, 0.003464, 0.01], [0.161515, 0.323029, 0.932505], 10723.795),
            (&shifted, b, [-0.005774, 0.000577, 0.01], [-0.499376, 0.049938, 0.864945], 11561.417),
            (&thin, a, [1.068065, 2.146435, 2.917102], [-0.559397, -0.005017, -0.828884], 11300.769),
            (&thin, b, [0.930826, 1.818503, 3.074386], [0.303318, -0.317184, -0.89855], 11648.196),
            (&ortho, a, [-0.918865, 1.561094, 1.398339], [-0.333333, -0.666667, -0.666667], 19.5),
            (&ortho, b, [1.853859, 0.44306, 1.13001], [-0.333333, -0.666667, -0.666667], 19.5),
        ];
        for (cam, (pos, lens), o, d, t_max) in cases {
            let ray = cam
                .sensor
                .sample_ray(Vec2::new(pos.0, pos.1), Vec2::new(lens.0, lens.1));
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

    fn error(sensor_xml: &str) -> String {
        let xml = format!("<scene version=\"3.0.0\">{sensor_xml}</scene>");
        let root = load_str(&xml, Path::new("test.xml"), &[], &MemorySource::new()).unwrap();
        let sensor = root.children_of(ObjectKind::Sensor).next().unwrap();
        Camera::from_object(sensor).unwrap_err().to_string()
    }

    /// A camera of `kind` (0 perspective with a principal point offset, 1 thin lens, 2
    /// scaled orthographic) looking from `origin` along `view`, on a `width × height` frame
    /// cropped to `crop`.
    fn random_camera(
        kind: u8,
        origin: [f32; 3],
        view: [f32; 3],
        fov: f32,
        (width, height): (u32, u32),
        crop: PixelRect,
    ) -> Camera {
        let origin = Vec3::from(origin);
        let to_world = crate::scene::load::look_at(origin, origin + Vec3::from(view), Vec3::Y);
        let aspect = width as f32 / height as f32;
        let pinhole = PerspectiveSensor::new(to_world, fov.to_radians(), aspect, 0.05, 100.0);
        let sensor = match kind {
            0 => pinhole
                .with_principal_point_offset(Vec2::new(0.1, -0.15))
                .into(),
            1 => Sensor::ThinLens(ThinLensSensor::new(pinhole, 0.2, 3.0)),
            _ => {
                let scaled = to_world * crate::math::Mat4::from_scale([2.0, 3.0, 1.0].into());
                Sensor::Orthographic(OrthographicSensor::new(scaled, aspect, 0.05, 100.0))
            }
        };
        let mut film = FilmDesc::new(width, height, Filter::default());
        film.crop = crop;
        Camera {
            sensor,
            film,
            sampler: SamplerDesc::default(),
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(300))]
        /// `Camera::project` of any point of a generated primary ray is the raster position
        /// the ray was generated for (the render loop's `sample_ray(raster / frame size)`),
        /// in the crop window's pixels. For a thin lens, whose rays of one raster position
        /// meet only on the focal plane, the point is taken there.
        #[test]
        fn points_of_a_primary_ray_project_to_its_raster_position(
            kind in 0u8..3,
            origin in proptest::array::uniform3(-5.0f32..5.0),
            view in proptest::array::uniform3(-1.0f32..1.0),
            fov in 10.0f32..150.0,
            size in (1u32..400, 1u32..400),
            crop in (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0),
            raster in (0.0f32..1.0, 0.0f32..1.0),
            lens in (0.0f32..1.0, 0.0f32..1.0),
            depth in 0.0f32..1.0,
        ) {
            let view = Vec3::from(view);
            proptest::prop_assume!(view.length() > 0.1 && view.normalize().y.abs() < 0.95);
            let (width, height) = size;
            let x0 = (crop.0 * f64::from(width)) as u32;
            let y0 = (crop.1 * f64::from(height)) as u32;
            let crop = PixelRect {
                x0: x0 as i32,
                y0: y0 as i32,
                width: 1 + ((crop.2 * f64::from(width - x0 - 1)) as u32),
                height: 1 + ((crop.3 * f64::from(height - y0 - 1)) as u32),
            };
            let camera = random_camera(kind, origin, view.into(), fov, size, crop);
            let raster = Vec2::new(raster.0 * crop.width as f32, raster.1 * crop.height as f32);
            let frame = Vec2::new(width as f32, height as f32);
            let full = raster + Vec2::new(crop.x0 as f32, crop.y0 as f32);
            let ray = camera.sensor.sample_ray(full / frame, Vec2::new(lens.0, lens.1));
            let point = if kind == 1 {
                // Camera-space depth 3 (the focus distance) along the ray.
                let (o, axis) = (Vec3::from(origin), view.normalize());
                ray.at((3.0 - (ray.o - o).dot(axis)) / ray.d.dot(axis))
            } else {
                ray.at((0.001 + 0.998 * depth) * ray.t_max)
            };
            let projected = camera.project(point);
            proptest::prop_assert!(projected.is_some(), "{point} does not project");
            let error = (projected.unwrap() - raster).length();
            proptest::prop_assert!(error < 2e-2, "{raster} -> {point} -> {projected:?}");
        }
    }

    /// Points behind the camera, or nearer than its near clipping plane, have no raster
    /// position; points beside the field of view project outside the image.
    #[test]
    fn points_no_primary_ray_reaches_do_not_project_inside() {
        let crop = PixelRect {
            x0: 0,
            y0: 0,
            width: 40,
            height: 30,
        };
        for kind in 0..3 {
            let camera = random_camera(kind, [0.0; 3], [0.0, 0.0, 1.0], 60.0, (40, 30), crop);
            assert!(camera.project(Vec3::new(0.1, 0.2, -1.0)).is_none());
            assert!(camera.project(Vec3::new(0.0, 0.0, 0.01)).is_none());
            assert!(camera.project(Vec3::new(0.0, 0.0, 200.0)).is_none());
            let beside = camera.project(Vec3::new(50.0, 0.0, 1.0)).unwrap();
            assert!(beside.x < 0.0 || beside.x > 40.0, "{beside}");
        }
    }

    /// Bad sensor and crop values are errors naming the file, line and property.
    #[test]
    fn bad_values_are_located_errors() {
        let film = |props: &str| {
            format!(
                "<sensor type=\"perspective\">\n<film type=\"hdrfilm\"><integer name=\"width\" value=\"64\"/><integer name=\"height\" value=\"32\"/>\n{props}</film></sensor>"
            )
        };
        #[rustfmt::skip]
        let cases = [
            (film(r#"<integer name="crop_offset_x" value="40"/><integer name="crop_width" value="30"/>"#), "test.xml:3", "crop_width", "40 + 30 > width = 64"),
            (film(r#"<integer name="crop_offset_y" value="20"/>"#), "test.xml:3", "crop_offset_y", "20 + 32 > height = 32"),
            (film(r#"<integer name="crop_offset_x" value="-1"/>"#), "test.xml:3", "crop_offset_x", "expected an integer in 0..64"),
            (film(r#"<integer name="crop_height" value="0"/>"#), "test.xml:3", "crop_height", "positive"),
            ("<sensor type=\"thinlens\">\n<float name=\"aperture_radius\" value=\"-0.1\"/></sensor>".into(), "test.xml:2", "aperture_radius", "zero or more"),
            ("<sensor type=\"thinlens\">\n<float name=\"fov\" value=\"40\"/></sensor>".into(), "test.xml:1", "thinlens", "missing required property 'aperture_radius'"),
            ("<sensor type=\"thinlens\"><float name=\"aperture_radius\" value=\"1\"/>\n<float name=\"focus_distance\" value=\"0\"/></sensor>".into(), "test.xml:2", "focus_distance", "positive"),
            ("<sensor type=\"thinlens\"><float name=\"aperture_radius\" value=\"1\"/>\n<float name=\"principal_point_offset_x\" value=\"0.1\"/></sensor>".into(), "test.xml:2", "principal_point_offset_x", "not a thinlens property"),
            ("<sensor type=\"orthographic\">\n<transform name=\"to_world\"><scale x=\"0\"/></transform></sensor>".into(), "test.xml:2", "to_world", "invertible"),
            ("<sensor type=\"orthographic\">\n<float name=\"near_clip\" value=\"2\"/><float name=\"far_clip\" value=\"1\"/></sensor>".into(), "test.xml:2", "far_clip", "above near_clip"),
            ("<sensor type=\"fisheye\">\n</sensor>".into(), "test.xml:1", "fisheye", "supported: perspective, thinlens, orthographic"),
        ];
        for (xml, at, name, message) in cases {
            let e = error(&xml);
            assert!(
                e.contains(at) && e.contains(name) && e.contains(message),
                "{xml}\n -> {e}"
            );
        }
    }

    /// A crop window and `sample_border` are read as given, and the image has the crop's size.
    #[test]
    fn crop_windows_are_read() {
        let cam = camera(
            r#"<sensor type="perspective"><film type="hdrfilm">
            <integer name="width" value="64"/><integer name="height" value="32"/>
            <integer name="crop_offset_x" value="10"/><integer name="crop_offset_y" value="4"/>
            <integer name="crop_width" value="54"/><integer name="crop_height" value="7"/>
            <boolean name="sample_border" value="true"/></film></sensor>"#,
        );
        let f = cam.film;
        assert_eq!((f.width, f.height, f.image_size()), (64, 32, (54, 7)));
        assert_eq!((f.crop.x0, f.crop.y0, f.sample_border), (10, 4, true));
        let full = camera(r#"<sensor type="perspective"/>"#).film;
        assert_eq!(full, FilmDesc::new(768, 576, Filter::default()));
    }
}
