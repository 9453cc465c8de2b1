//! Mitsuba 3's `perspective` sensor: an ideal pinhole camera.
//!
//! Camera space looks along +z with +y up. Mitsuba's `lookat` puts camera +x on the *left*
//! (`left = up × dir`), so the film's x axis, which runs to the right of the image, is camera
//! −x, and the film's y axis, which runs down, is camera −y.

use super::clip_range;
use crate::film::FilmDesc;
use crate::math::{Mat4, Ray, Vec2, Vec3};
use skeltrace_scene::{Object, SceneError};

/// Which film axis the `fov` property spans (Mitsuba's `fov_axis`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FovAxis {
    /// The horizontal axis (Mitsuba's default).
    X,
    /// The vertical axis.
    Y,
    /// The film's diagonal.
    Diagonal,
    /// The smaller of the two axes.
    Smaller,
    /// The larger of the two axes.
    Larger,
}

impl FovAxis {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "x" => FovAxis::X,
            "y" => FovAxis::Y,
            "diagonal" => FovAxis::Diagonal,
            "smaller" => FovAxis::Smaller,
            "larger" => FovAxis::Larger,
            _ => return None,
        })
    }

    /// The horizontal field of view (radians) equal to `fov` (radians) along this axis, for
    /// a film of aspect ratio `aspect` (width / height).
    pub fn to_fov_x(self, fov: f32, aspect: f32) -> f32 {
        let from_y = || 2.0 * ((0.5 * fov).tan() * aspect).atan();
        match self {
            FovAxis::X => fov,
            FovAxis::Y => from_y(),
            FovAxis::Diagonal => {
                let diagonal = 2.0 * (0.5 * fov).tan();
                let width = diagonal / (1.0 + 1.0 / (aspect * aspect)).sqrt();
                2.0 * (0.5 * width).atan()
            }
            FovAxis::Smaller if aspect > 1.0 => from_y(),
            FovAxis::Larger if aspect <= 1.0 => from_y(),
            FovAxis::Smaller | FovAxis::Larger => fov,
        }
    }
}

/// A pinhole camera generating primary rays for positions on the film.
#[derive(Clone, Copy, Debug)]
pub struct PerspectiveSensor {
    to_world: Mat4,
    /// `tan(fov_x / 2)`: half the width of the image plane at distance 1.
    tan_half_fov_x: f32,
    aspect: f32,
    near_clip: f32,
    far_clip: f32,
    /// Mitsuba's `principal_point_offset_x/_y`: the shift of the film's centre from the
    /// optical axis, in units of the film's width and height.
    principal_point_offset: Vec2,
}

/// Mitsuba's tolerance for "no scale" in a camera transform.
const SCALE_TOLERANCE: f32 = 1e-3;

impl PerspectiveSensor {
    /// A camera with horizontal field of view `fov_x` (radians) for a film of `aspect`.
    pub fn new(to_world: Mat4, fov_x: f32, aspect: f32, near_clip: f32, far_clip: f32) -> Self {
        Self {
            to_world,
            tan_half_fov_x: (0.5 * fov_x).tan(),
            aspect,
            near_clip,
            far_clip,
            principal_point_offset: Vec2::ZERO,
        }
    }

    /// This camera with its principal point moved by `offset` (fractions of the film's
    /// width and height; positive x moves the view to the right, positive y down).
    pub fn with_principal_point_offset(mut self, offset: Vec2) -> Self {
        self.principal_point_offset = offset;
        self
    }

    /// Reads a `<sensor type="perspective">` for `film`: the pinhole properties of
    /// [`PerspectiveSensor::pinhole_from_object`] and `principal_point_offset_x`,
    /// `principal_point_offset_y` (0).
    pub fn from_object(obj: &Object, film: &FilmDesc) -> Result<Self, SceneError> {
        let offset = Vec2::new(
            obj.float_or("principal_point_offset_x", 0.0)?,
            obj.float_or("principal_point_offset_y", 0.0)?,
        );
        Ok(Self::pinhole_from_object(obj, film)?.with_principal_point_offset(offset))
    }

    /// The pinhole of a `perspective` or `thinlens` sensor for `film`: `fov` (degrees) with
    /// `fov_axis`, or `focal_length` (`"50mm"` by default, over the 36 × 24 mm film
    /// diagonal, as Mitsuba), `near_clip` (1e-2), `far_clip` (1e4), `to_world` (rigid:
    /// scale is an error as in Mitsuba).
    pub fn pinhole_from_object(obj: &Object, film: &FilmDesc) -> Result<Self, SceneError> {
        let aspect = film.aspect();
        let fov_x = match (obj.float("fov")?, obj.string("focal_length")?) {
            (Some(_), Some(_)) => {
                return Err(obj.error("give either 'fov' or 'focal_length', not both"))
            }
            (Some(fov), None) => {
                if !(fov > 0.0 && fov < 180.0) {
                    return Err(obj.property_error("fov", "expected degrees in (0, 180)"));
                }
                let axis = obj.string("fov_axis")?.unwrap_or("x");
                let axis = FovAxis::parse(axis).ok_or_else(|| {
                    obj.property_error(
                        "fov_axis",
                        "expected one of x, y, diagonal, smaller, larger",
                    )
                })?;
                axis.to_fov_x(fov.to_radians(), aspect)
            }
            (None, focal) => {
                let mm = parse_millimetres(focal.unwrap_or("50mm")).ok_or_else(|| {
                    obj.property_error("focal_length", "expected a length like '50mm'")
                })?;
                let diagonal_mm = (36.0f32 * 36.0 + 24.0 * 24.0).sqrt();
                FovAxis::Diagonal.to_fov_x(2.0 * (0.5 * diagonal_mm / mm).atan(), aspect)
            }
        };
        let (near_clip, far_clip) = clip_range(obj)?;
        let to_world = obj.transform("to_world")?;
        let has_scale = [to_world.x_axis, to_world.y_axis, to_world.z_axis]
            .iter()
            .any(|c| (c.truncate().length() - 1.0).abs() > SCALE_TOLERANCE);
        if has_scale || !to_world.is_finite() {
            return Err(obj.property_error("to_world", "expected a rigid transform (scale factors in the camera-to-world transformation are not allowed)",
            ));
        }
        Ok(Self::new(to_world, fov_x, aspect, near_clip, far_clip))
    }

    /// The primary ray through `film_pos`, a position on the full frame normalised to
    /// `[0, 1]²` (`(0, 0)` top left, `(1, 1)` bottom right). It starts on the near clipping
    /// plane and ends on the far one, as in Mitsuba.
    #[inline]
    pub fn sample_ray(&self, film_pos: Vec2) -> Ray {
        let d_cam = self.image_plane_point(film_pos).normalize();
        let inv_z = 1.0 / d_cam.z;
        let d = self.to_world.transform_vector3a(d_cam).normalize();
        let o = Vec3::from(self.to_world.w_axis.truncate()) + d * (self.near_clip * inv_z);
        Ray {
            o,
            d,
            t_max: (self.far_clip - self.near_clip) * inv_z,
        }
    }

    /// The inverse of [`sample_ray`](Self::sample_ray): the normalised full-frame film
    /// position (`(0, 0)` top left, `(1, 1)` bottom right) whose primary ray passes through
    /// world point `p`, or `None` when `p` lies outside the camera-space depths
    /// `[near_clip, far_clip]` that primary rays cover (behind the camera, for one). A point
    /// outside the field of view gets a position outside `[0, 1]²`.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let q = self.to_world.inverse().transform_point3a(p);
        if !(q.z >= self.near_clip && q.z <= self.far_clip) {
            return None;
        }
        let (u, v) = (q.x / q.z, q.y / q.z);
        let film = Vec2::new(
            0.5 * (1.0 - u / self.tan_half_fov_x),
            0.5 * (1.0 - v * self.aspect / self.tan_half_fov_x),
        );
        Some(film - self.principal_point_offset)
    }

    /// The camera-space point of the image plane at distance 1 (`z = 1`) that `film_pos`
    /// looks through.
    #[inline]
    pub(super) fn image_plane_point(&self, film_pos: Vec2) -> Vec3 {
        let p = film_pos + self.principal_point_offset;
        let x = (1.0 - 2.0 * p.x) * self.tan_half_fov_x;
        let y = (1.0 - 2.0 * p.y) * self.tan_half_fov_x / self.aspect;
        Vec3::new(x, y, 1.0)
    }

    /// The camera-to-world transform (rigid).
    pub(super) fn camera_to_world(&self) -> &Mat4 {
        &self.to_world
    }

    /// The `(near_clip, far_clip)` distances along the optical axis.
    pub(super) fn clip_range(&self) -> (f32, f32) {
        (self.near_clip, self.far_clip)
    }

    /// The camera's position, world space.
    pub fn position(&self) -> Vec3 {
        Vec3::from(self.to_world.w_axis.truncate())
    }
}

/// `"35mm"` → 35; Mitsuba's focal lengths are strings with a `mm` unit.
fn parse_millimetres(s: &str) -> Option<f32> {
    let v: f32 = s.trim().strip_suffix("mm")?.trim().parse().ok()?;
    (v > 0.0 && v.is_finite()).then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samplers::Pcg32;
    use crate::scene::load::look_at;

    /// The image's right edge shows what lies to the camera's right, and its top what is up:
    /// in a right-handed world, right = forward × up, so a camera looking along +x with +y up
    /// has +z on its right.
    #[test]
    fn film_axes_are_not_mirrored() {
        let to_world = look_at(Vec3::ZERO, Vec3::X, Vec3::Y);
        let cam = PerspectiveSensor::new(to_world, 90f32.to_radians(), 1.0, 1e-2, 1e4);
        let right = cam.sample_ray(Vec2::new(1.0, 0.5)).d;
        let top = cam.sample_ray(Vec2::new(0.5, 0.0)).d;
        assert!(right.z > 0.5 && right.x > 0.5, "{right}");
        assert!(top.y > 0.5 && top.x > 0.5, "{top}");
        let centre = cam.sample_ray(Vec2::splat(0.5)).d;
        assert!((centre - Vec3::X).length() < 1e-6);
        // 90° horizontal fov: the right edge is at 45°.
        assert!((right.dot(Vec3::X) - std::f32::consts::FRAC_1_SQRT_2).abs() < 1e-5);
    }

    /// Rays start on the near plane, end on the far plane, and [`PerspectiveSensor::project`]
    /// takes their points back to their film positions, for random rigid cameras, fovs and
    /// aspect ratios.
    #[test]
    fn rays_project_back_to_their_film_position() {
        let mut rng = Pcg32::new(11, 0);
        let mut u = || rng.next_f32();
        for _ in 0..200 {
            let origin = Vec3::new(u(), u(), u()) * 10.0 - 5.0;
            let target = origin + Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5);
            let to_world = look_at(origin, target, Vec3::new(u() - 0.5, 1.0, u() - 0.5));
            let (fov, aspect) = ((10.0 + 150.0 * u()).to_radians(), 0.3 + 3.0 * u());
            let cam = PerspectiveSensor::new(to_world, fov, aspect, 0.05, 100.0);
            let pos = Vec2::new(u(), u());
            let ray = cam.sample_ray(pos);
            let view = (target - origin).normalize();
            assert!(((ray.o - origin).dot(view) - 0.05).abs() < 1e-4);
            assert!(((ray.at(ray.t_max) - origin).dot(view) - 100.0).abs() < 1e-2);
            assert!((cam.project(ray.at(1.0)).unwrap() - pos).length() < 1e-3);
        }
    }

    /// Conversions to the horizontal fov: the image-plane extents they imply agree with the
    /// definition of each axis.
    #[test]
    fn fov_axes_convert_as_defined() {
        let (fov, aspect) = (40f32.to_radians(), 16.0 / 9.0);
        let half = |f: f32| (0.5 * f).tan();
        let x = FovAxis::Y.to_fov_x(fov, aspect);
        assert!((half(x) / aspect - half(fov)).abs() < 1e-6);
        let d = FovAxis::Diagonal.to_fov_x(fov, aspect);
        let (w, h) = (half(d), half(d) / aspect);
        assert!(((w * w + h * h).sqrt() - half(fov)).abs() < 1e-6);
        assert_eq!(FovAxis::Smaller.to_fov_x(fov, aspect), x);
        assert_eq!(FovAxis::Larger.to_fov_x(fov, aspect), fov);
        assert_eq!(FovAxis::Smaller.to_fov_x(fov, 0.5), fov);
        assert_eq!(
            FovAxis::Larger.to_fov_x(fov, 0.5),
            FovAxis::Y.to_fov_x(fov, 0.5)
        );
    }

    #[test]
    fn focal_lengths_parse() {
        assert_eq!(parse_millimetres("50mm"), Some(50.0));
        assert_eq!(parse_millimetres(" 35 mm"), Some(35.0));
        assert_eq!(parse_millimetres("50"), None);
        assert_eq!(parse_millimetres("-5mm"), None);
    }
}
