//! Mitsuba's analytic `sphere`: `center`, `radius`, `to_world` (rigid motion and uniform
//! scale only), `flip_normals`.

use super::transform::transform_point;
use super::{LocalGeometry, PositionSample};
use crate::math::{Mat4, Ray, Vec2, Vec3};
use glam::{DVec3, Mat3};
use std::f32::consts::{PI, TAU};

/// A sphere in world space.
#[derive(Clone, Debug)]
pub struct Sphere {
    center: Vec3,
    radius: f32,
    /// World-to-object rotation, for the uv parameterisation.
    to_object: Mat3,
    flip_normals: bool,
}

impl Sphere {
    /// The sphere of `radius` around `center`, both in object space, then `to_world`.
    /// Fails for a non-uniform scale or shear, which would make an ellipsoid.
    pub fn new(
        center: Vec3,
        radius: f32,
        to_world: &Mat4,
        flip_normals: bool,
    ) -> Result<Self, String> {
        let lin = Mat3::from_mat4(*to_world);
        let scales = [
            lin.x_axis.length(),
            lin.y_axis.length(),
            lin.z_axis.length(),
        ];
        let s = scales[0];
        let orthogonal = lin.x_axis.dot(lin.y_axis).abs()
            + lin.x_axis.dot(lin.z_axis).abs()
            + lin.y_axis.dot(lin.z_axis).abs();
        if scales.iter().any(|&k| (k - s).abs() > 1e-4 * s) || orthogonal > 1e-4 * s * s {
            return Err("to_world must be a rotation, translation and uniform scale".into());
        }
        let radius = radius * s;
        if !(radius > 0.0 && radius.is_finite() && center.is_finite()) {
            return Err(format!(
                "radius must be positive and finite, found {radius}"
            ));
        }
        Ok(Self {
            center: transform_point(to_world, center),
            radius,
            to_object: (lin * (1.0 / s)).transpose(),
            flip_normals,
        })
    }

    /// Surface area `4πr²`.
    pub fn surface_area(&self) -> f32 {
        4.0 * PI * self.radius * self.radius
    }

    /// World-space bounding box.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        (self.center - self.radius, self.center + self.radius)
    }

    /// Nearest intersection distance in `(0, ray.t_max)`, in double precision with the
    /// cancellation-free discriminant of Haines et al. (Ray Tracing Gems, ch. 7).
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        let f = ray.o.as_dvec3() - self.center.as_dvec3();
        let d = ray.d.as_dvec3();
        let r = self.radius as f64;
        let b = f.dot(d);
        let perp: DVec3 = f - b * d;
        let disc = r * r - perp.dot(perp);
        if disc < 0.0 {
            return None;
        }
        let c = f.dot(f) - r * r;
        let q = -b - disc.sqrt().copysign(b);
        let (mut t0, mut t1) = (c / q, q);
        if t0 > t1 {
            std::mem::swap(&mut t0, &mut t1);
        }
        // The bound applies to the distance returned: a root just below `t_max` in double
        // precision can round to `t_max` itself.
        [t0, t1]
            .into_iter()
            .map(|t| t as f32)
            .find(|&t| t > 0.0 && t < ray.t_max)
    }

    /// Uniform point on the sphere.
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let z = 1.0 - 2.0 * u.x;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let (s, c) = (TAU * u.y).sin_cos();
        let dir = self.to_object.transpose() * Vec3::new(r * c, r * s, z);
        let g = self.local_geometry(self.center + dir * self.radius);
        PositionSample {
            p: g.p,
            n: g.n,
            uv: g.uv,
            pdf: 1.0 / self.surface_area(),
        }
    }

    /// A point of the cap visible from `ref_p`, by uniform sampling of the cone of
    /// directions the sphere subtends; `None` when `ref_p` is inside (or on) the sphere.
    pub(crate) fn sample_cone(&self, ref_p: Vec3, u: Vec2) -> Option<PositionSample> {
        let pdf = self.cone_pdf(ref_p)?;
        let to_center = self.center - ref_p;
        let dist = to_center.length();
        let cos_max = self.cos_max(dist)?;
        let cos_theta = (1.0 - u.x) + u.x * cos_max;
        let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
        let (s, c) = (TAU * u.y).sin_cos();
        let frame = crate::math::Frame::from_normal(to_center / dist);
        let d = frame.to_world(Vec3::new(sin_theta * c, sin_theta * s, cos_theta));
        // Nearest intersection of the sampled direction with the sphere.
        let r = self.radius;
        let half_chord = (r * r - dist * dist * sin_theta * sin_theta)
            .max(0.0)
            .sqrt();
        let g = self.local_geometry(ref_p + d * (dist * cos_theta - half_chord));
        Some(PositionSample {
            p: g.p,
            n: g.n,
            uv: g.uv,
            pdf,
        })
    }

    /// The uniform solid-angle density of [`Sphere::sample_cone`] from `ref_p`, if outside.
    pub(crate) fn cone_pdf(&self, ref_p: Vec3) -> Option<f32> {
        let cos_max = self.cos_max((self.center - ref_p).length())?;
        Some(1.0 / (TAU * (1.0 - cos_max)))
    }

    /// Cosine of the cone's half-angle from distance `dist` to the centre, if outside (with
    /// a margin, so that points on the surface fall back to area sampling).
    fn cos_max(&self, dist: f32) -> Option<f32> {
        let sin_max = self.radius / dist;
        (sin_max < 1.0 - 1e-4).then(|| (1.0 - sin_max * sin_max).sqrt())
    }

    /// Geometry at a point on (or numerically near) the sphere; Mitsuba's uv
    /// `(φ / 2π, θ / π)` in object space.
    pub(crate) fn local_geometry(&self, p: Vec3) -> LocalGeometry {
        let dir = (p - self.center).normalize();
        let local = self.to_object * dir;
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += TAU;
        }
        let theta = local.z.clamp(-1.0, 1.0).acos();
        let n = if self.flip_normals { -dir } else { dir };
        // d/dφ and d/dθ of the point, scaled by the chain rule to u = φ/2π, v = θ/π; at a
        // pole φ is taken as 0, as Mitsuba does.
        let rd = local.truncate().length();
        let (cos_phi, sin_phi) = if rd > 0.0 {
            (local.x / rd, local.y / rd)
        } else {
            (1.0, 0.0)
        };
        let to_world = self.to_object.transpose();
        let dp_du = to_world * Vec3::new(-local.y, local.x, 0.0) * (TAU * self.radius);
        let dp_dv =
            to_world * Vec3::new(local.z * cos_phi, local.z * sin_phi, -rd) * (PI * self.radius);
        LocalGeometry {
            p: self.center + dir * self.radius,
            n,
            sh_n: n,
            uv: Vec2::new(phi / TAU, theta / PI),
            dp_du,
            dp_dv,
            sh_frame: None,
        }
    }
}
