//! Mitsuba 3's `thinlens` sensor: a perspective camera whose aperture is a disk with an
//! ideal thin lens, giving depth of field.
//!
//! The lens sits at the camera's origin in the `z = 0` plane; it focuses the plane
//! `z = focus_distance` (camera space) onto the film. A ray leaves a point of the aperture
//! disk towards the point of the focal plane that the pinhole ray of the same film position
//! reaches, so points on the focal plane are sharp, and a point at depth `z` spreads over a
//! disk of radius `aperture_radius · |1/focus_distance − 1/z|` on the image plane at
//! distance 1 (the thin-lens circle of confusion).

use super::perspective::PerspectiveSensor;
use crate::bsdfs::square_to_uniform_disk_concentric;
use crate::film::FilmDesc;
use crate::math::{Ray, Vec2, Vec3};
use skeltrace_scene::{Object, SceneError};

/// A thin-lens camera.
#[derive(Clone, Copy, Debug)]
pub struct ThinLensSensor {
    pinhole: PerspectiveSensor,
    aperture_radius: f32,
    focus_distance: f32,
}

impl ThinLensSensor {
    /// A thin lens of `aperture_radius` focused at `focus_distance` (camera-space depth) in
    /// front of `pinhole`, whose principal point offset must be zero (Mitsuba's `thinlens`
    /// has none).
    pub fn new(pinhole: PerspectiveSensor, aperture_radius: f32, focus_distance: f32) -> Self {
        Self {
            pinhole,
            aperture_radius,
            focus_distance,
        }
    }

    /// Reads a `<sensor type="thinlens">` for `film`: the pinhole properties of
    /// [`PerspectiveSensor::pinhole_from_object`], `aperture_radius` (required, scene units,
    /// not negative; zero is a pinhole) and `focus_distance` (default `far_clip`, as
    /// Mitsuba).
    pub fn from_object(obj: &Object, film: &FilmDesc) -> Result<Self, SceneError> {
        for name in ["principal_point_offset_x", "principal_point_offset_y"] {
            if obj.value(name).is_some() {
                return Err(obj.property_error(
                    name,
                    "not a thinlens property (only 'perspective' has a principal point offset)",
                ));
            }
        }
        let pinhole = PerspectiveSensor::pinhole_from_object(obj, film)?;
        let aperture_radius = obj
            .float("aperture_radius")?
            .ok_or_else(|| obj.error("missing required property 'aperture_radius'"))?;
        if aperture_radius < 0.0 {
            return Err(obj.property_error(
                "aperture_radius",
                "expected a radius of zero or more (scene units)",
            ));
        }
        let focus_distance = obj.float_or("focus_distance", pinhole.clip_range().1)?;
        if focus_distance <= 0.0 {
            return Err(obj.property_error("focus_distance", "expected a positive distance"));
        }
        Ok(Self::new(pinhole, aperture_radius, focus_distance))
    }

    /// The film position (normalised full frame) of world point `p` through the centre of
    /// the lens: [`PerspectiveSensor::project`] of the pinhole. Every ray of that position
    /// passes through `p` when `p` lies on the focal plane; elsewhere the rays of `p` spread
    /// over the circle of confusion around it.
    #[inline]
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        self.pinhole.project(p)
    }

    /// The primary ray through `film_pos` (normalised full-frame position, as
    /// [`PerspectiveSensor::sample_ray`]) from the aperture point `aperture_sample ∈ [0, 1)²`
    /// maps to (Shirley–Chiu, as Mitsuba). It starts on the near clipping plane and ends on
    /// the far one.
    #[inline]
    pub fn sample_ray(&self, film_pos: Vec2, aperture_sample: Vec2) -> Ray {
        let lens = self.aperture_radius * square_to_uniform_disk_concentric(aperture_sample);
        let lens = Vec3::new(lens.x, lens.y, 0.0);
        let focus = self.pinhole.image_plane_point(film_pos) * self.focus_distance;
        let d_cam = (focus - lens).normalize();
        let inv_z = 1.0 / d_cam.z;
        let to_world = self.pinhole.camera_to_world();
        let (near_clip, far_clip) = self.pinhole.clip_range();
        let d = to_world.transform_vector3a(d_cam).normalize();
        let o = to_world.transform_point3a(lens) + d * (near_clip * inv_z);
        Ray {
            o,
            d,
            t_max: (far_clip - near_clip) * inv_z,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samplers::Pcg32;
    use crate::scene::load::look_at;

    fn random_camera(rng: &mut Pcg32) -> (PerspectiveSensor, Vec3, Vec3) {
        let mut u = || rng.next_f32();
        let origin = Vec3::new(u(), u(), u()) * 6.0 - 3.0;
        let view = Vec3::new(u() - 0.5, u() - 0.5, u() + 0.2).normalize();
        let to_world = look_at(origin, origin + view, Vec3::new(u() - 0.5, 1.0, u() - 0.5));
        let (fov, aspect) = ((20.0 + 100.0 * u()).to_radians(), 0.5 + 1.5 * u());
        let pinhole = PerspectiveSensor::new(to_world, fov, aspect, 1e-2, 1e4);
        (pinhole, origin, view)
    }

    /// The world point at camera depth `z` (distance along the view axis) that `ray` reaches.
    fn at_depth(ray: &Ray, origin: Vec3, view: Vec3, z: f32) -> Vec3 {
        let t = (z - (ray.o - origin).dot(view)) / ray.d.dot(view);
        ray.at(t)
    }

    /// Brute-force depth of field, over random cameras and film positions: the rays of one
    /// film position through many lens points meet at one point of the focal plane (the
    /// pinhole ray's), and cross a plane at another depth `z` within a disk centred on the
    /// pinhole ray, whose radius, measured over the samples, is the thin-lens circle of
    /// confusion `R·|1 − z/F|` (world units on that plane). Every ray leaves the lens disk.
    #[test]
    fn focal_plane_is_sharp_and_blur_follows_the_thin_lens_formula() {
        let mut rng = Pcg32::new(5, 2);
        for _ in 0..40 {
            let (pinhole, origin, view) = random_camera(&mut rng);
            let (radius, focus) = (0.05 + 0.5 * rng.next_f32(), 0.5 + 8.0 * rng.next_f32());
            let lens = ThinLensSensor::new(pinhole, radius, focus);
            let film_pos = Vec2::new(rng.next_f32(), rng.next_f32());
            let centre_ray = pinhole.sample_ray(film_pos);
            let depth = 0.2 + 12.0 * rng.next_f32();
            let (sharp, centre) = (
                at_depth(&centre_ray, origin, view, focus),
                at_depth(&centre_ray, origin, view, depth),
            );
            let mut spread = 0.0f32;
            for _ in 0..400 {
                let ray = lens.sample_ray(film_pos, Vec2::new(rng.next_f32(), rng.next_f32()));
                let on_lens = at_depth(&ray, origin, view, 0.0);
                assert!((on_lens - origin).length() <= radius * (1.0 + 1e-4) + 1e-5);
                let miss = (at_depth(&ray, origin, view, focus) - sharp).length();
                assert!(miss <= 1e-4 * focus.max(1.0), "{miss} off the focal point");
                spread = spread.max((at_depth(&ray, origin, view, depth) - centre).length());
            }
            let coc = radius * (1.0 - depth / focus).abs();
            // 400 concentric samples reach within ~5% of the disk's edge.
            assert!(
                spread <= coc * 1.001 + 1e-4 && spread >= 0.9 * coc - 1e-4,
                "spread {spread} vs circle of confusion {coc} (R {radius}, F {focus}, z {depth})"
            );
        }
    }

    /// With a zero aperture, the thin lens is the pinhole for any lens sample.
    #[test]
    fn zero_aperture_is_the_pinhole() {
        let mut rng = Pcg32::new(8, 1);
        for _ in 0..200 {
            let (pinhole, _, _) = random_camera(&mut rng);
            let lens = ThinLensSensor::new(pinhole, 0.0, 0.3 + 10.0 * rng.next_f32());
            let film_pos = Vec2::new(rng.next_f32(), rng.next_f32());
            let (a, b) = (
                pinhole.sample_ray(film_pos),
                lens.sample_ray(film_pos, Vec2::new(rng.next_f32(), rng.next_f32())),
            );
            assert!((a.o - b.o).length() < 1e-5 && (a.d - b.d).length() < 1e-5);
            assert!((a.t_max / b.t_max - 1.0).abs() < 1e-5);
        }
    }
}
