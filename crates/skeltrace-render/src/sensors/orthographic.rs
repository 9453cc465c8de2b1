//! Mitsuba 3's `orthographic` sensor: parallel rays from a rectangle.
//!
//! In camera space the film covers `[−1, 1] × [−1/aspect, 1/aspect]` of the near clipping
//! plane `z = near_clip`, and every ray runs along `+z`; `to_world` (which may scale) places
//! that rectangle in the world, so its scale gives the extent the image covers. As for the
//! perspective camera, the film's x axis is camera −x and its y axis camera −y.

use crate::film::FilmDesc;
use crate::math::{Mat4, Ray, Vec2, Vec3};
use skeltrace_scene::{Object, SceneError};

/// A camera with parallel rays.
#[derive(Clone, Copy, Debug)]
pub struct OrthographicSensor {
    to_world: Mat4,
    /// The world-space direction of every ray.
    d: Vec3,
    aspect: f32,
    near_clip: f32,
    far_clip: f32,
}

impl OrthographicSensor {
    /// A camera whose film of `aspect` covers `to_world` of the camera-space rectangle
    /// `[−1, 1] × [−1/aspect, 1/aspect]` at depth `near_clip`.
    pub fn new(to_world: Mat4, aspect: f32, near_clip: f32, far_clip: f32) -> Self {
        Self {
            to_world,
            d: to_world.transform_vector3a(Vec3::Z).normalize(),
            aspect,
            near_clip,
            far_clip,
        }
    }

    /// Reads a `<sensor type="orthographic">` for `film`: `to_world` (any invertible affine
    /// transform), `near_clip` (1e-2), `far_clip` (1e4).
    pub fn from_object(obj: &Object, film: &FilmDesc) -> Result<Self, SceneError> {
        for name in [
            "principal_point_offset_x",
            "principal_point_offset_y",
            "fov",
        ] {
            if obj.value(name).is_some() {
                return Err(obj.property_error(name, "not an orthographic property"));
            }
        }
        let (near_clip, far_clip) = super::clip_range(obj)?;
        let to_world = obj.transform("to_world")?;
        let det = to_world.determinant();
        if !(to_world.is_finite() && det.is_normal()) || to_world.row(3) != Vec3::ZERO.extend(1.0) {
            return Err(obj.property_error("to_world", "expected an invertible affine transform"));
        }
        Ok(Self::new(to_world, film.aspect(), near_clip, far_clip))
    }

    /// The ray through `film_pos` (normalised full-frame position, `(0, 0)` top left): from
    /// the near plane, along the camera's axis, to the far plane.
    #[inline]
    pub fn sample_ray(&self, film_pos: Vec2) -> Ray {
        let x = 1.0 - 2.0 * film_pos.x;
        let y = (1.0 - 2.0 * film_pos.y) / self.aspect;
        Ray {
            o: self
                .to_world
                .transform_point3a(Vec3::new(x, y, self.near_clip)),
            d: self.d,
            t_max: self.far_clip - self.near_clip,
        }
    }

    /// The inverse of [`sample_ray`](Self::sample_ray): the normalised full-frame film
    /// position whose ray passes through world point `p`, or `None` when `p` lies outside
    /// the camera-space depths `[near_clip, far_clip]` the rays cover. A point outside the
    /// film's rectangle gets a position outside `[0, 1]²`.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let q = self.to_world.inverse().transform_point3a(p);
        if !(q.z >= self.near_clip && q.z <= self.far_clip) {
            return None;
        }
        Some(Vec2::new(
            0.5 * (1.0 - q.x),
            0.5 * (1.0 - q.y * self.aspect),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samplers::Pcg32;
    use crate::scene::load::look_at;

    /// For random cameras (scaled, rotated, moved): all rays are parallel to the camera's
    /// axis and start on the near plane; their origins fill the rectangle the scale states,
    /// `2·sx` wide and `2·sy/aspect` high, with the film's corners at its corners and film
    /// positions mapped linearly (the top-left corner of the image on the camera's +x, +y).
    #[test]
    fn rays_are_parallel_and_cover_the_stated_extent() {
        let mut rng = Pcg32::new(3, 7);
        let mut u = || rng.next_f32();
        for _ in 0..100 {
            let origin = Vec3::new(u(), u(), u()) * 8.0 - 4.0;
            let view = Vec3::new(u() - 0.5, u() - 0.5, u() - 0.5).normalize();
            let rigid = look_at(origin, origin + view, Vec3::new(u() - 0.5, 1.0, u() - 0.5));
            let (sx, sy, sz) = (0.1 + 5.0 * u(), 0.1 + 5.0 * u(), 0.2 + 2.0 * u());
            let to_world = rigid * Mat4::from_scale(glam::Vec3::new(sx, sy, sz));
            let (aspect, near) = (0.4 + 2.0 * u(), 0.01 + u());
            let cam = OrthographicSensor::new(to_world, aspect, near, 100.0);
            let (left, up) = (
                Vec3::from(rigid.x_axis.truncate()),
                Vec3::from(rigid.y_axis.truncate()),
            );
            let top_left = origin + view * (near * sz) + left * sx + up * (sy / aspect);
            for _ in 0..50 {
                let pos = Vec2::new(u(), u());
                let ray = cam.sample_ray(pos);
                assert!((ray.d - view).length() < 1e-5, "{} vs {view}", ray.d);
                let expected =
                    top_left - left * (2.0 * sx * pos.x) - up * (2.0 * sy / aspect * pos.y);
                assert!((ray.o - expected).length() < 1e-4 * (1.0 + sx + sy));
                assert!((ray.t_max - (100.0 - near)).abs() < 1e-4);
            }
            let corner = |x: f32, y: f32| cam.sample_ray(Vec2::new(x, y)).o;
            let (w, h) = (
                (corner(1.0, 0.0) - corner(0.0, 0.0)).length(),
                (corner(0.0, 1.0) - corner(0.0, 0.0)).length(),
            );
            assert!((w - 2.0 * sx).abs() < 1e-4 * sx && (h - 2.0 * sy / aspect).abs() < 1e-3);
        }
    }
}
