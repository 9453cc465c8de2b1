//! Mitsuba's analytic `cylinder`: an open tube (no caps) of `radius` (default 1) around the
//! segment from `p0` (default `(0, 0, 0)`) to `p1` (default `(0, 0, 1)`), then `to_world`
//! (rotation, translation, a scale that is uniform across the axis, any scale along it).
//!
//! As in Mitsuba, the cylinder's frame is `to_world · translate(p0) · to_frame(p1 − p0) ·
//! scale(radius, radius, |p1 − p0|)`, where `to_frame` is the frame of
//! [`Frame::from_normal`] (Mitsuba's `coordinate_system`); texture coordinates are
//! `(φ / 2π, z / length)` in that frame, normals point away from the axis (toward it with
//! `flip_normals`, or when `to_world` mirrors, as Mitsuba's cross-product normals do).

use super::{LocalGeometry, PositionSample};
use crate::math::{Frame, Mat4, Ray, Vec2, Vec3};
use glam::{DVec3, Mat3};
use std::f32::consts::TAU;

/// A cylinder in world space.
#[derive(Clone, Debug)]
pub struct Cylinder {
    /// World position of the axis's start.
    origin: Vec3,
    /// Columns: the world directions of the cylinder's local axes (orthonormal).
    rotation: Mat3,
    radius: f32,
    length: f32,
    /// Whether normals point toward the axis.
    inward: bool,
}

impl Cylinder {
    /// The cylinder of `radius` around `p0 → p1` (object space), then `to_world`. Fails for
    /// a radius that is not positive, `p0 == p1`, or a `to_world` that shears the cylinder
    /// or scales it unequally across its axis (which would make an elliptic tube).
    pub fn new(
        p0: Vec3,
        p1: Vec3,
        radius: f32,
        to_world: &Mat4,
        flip_normals: bool,
    ) -> Result<Self, String> {
        if !(radius > 0.0 && radius.is_finite()) {
            return Err(format!(
                "radius must be positive and finite, found {radius}"
            ));
        }
        let axis = p1 - p0;
        let length = axis.length();
        if !(length > 0.0 && length.is_finite()) {
            return Err(format!(
                "p0 and p1 must be distinct finite points, found {p0} and {p1}"
            ));
        }
        let frame = Frame::from_normal(axis / length);
        let lin = Mat3::from_mat4(*to_world)
            * Mat3::from_cols(frame.s * radius, frame.t * radius, frame.n * length);
        let (ax, ay, az) = (lin.x_axis, lin.y_axis, lin.z_axis);
        let (radius, length) = (ax.length(), az.length());
        let tol = 1e-4 * (radius * radius + radius * length);
        let sheared = ax.dot(ay).abs() + ax.dot(az).abs() + ay.dot(az).abs() > tol;
        if sheared || (ay.length() - radius).abs() > 1e-4 * radius {
            return Err(
                "to_world must be a rotation, translation and scale that is uniform across the \
                 cylinder's axis"
                    .into(),
            );
        }
        let rotation = Mat3::from_cols(ax / radius, ay / radius, az / length);
        if !(radius > 0.0 && length > 0.0 && rotation.is_finite()) {
            return Err("to_world must be invertible".into());
        }
        Ok(Self {
            origin: to_world.transform_point3(p0),
            rotation,
            radius,
            length,
            inward: flip_normals ^ (rotation.determinant() < 0.0),
        })
    }

    /// Surface area `2π r l`.
    pub fn surface_area(&self) -> f32 {
        TAU * self.radius * self.length
    }

    /// World-space bounding box: that of the two end circles.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let (cx, cy) = (self.rotation.x_axis, self.rotation.y_axis);
        let ext = (cx * cx + cy * cy).powf(0.5) * self.radius;
        let end = self.origin + self.rotation.z_axis * self.length;
        (
            (self.origin - ext).min(end - ext),
            (self.origin + ext).max(end + ext),
        )
    }

    /// Nearest intersection distance in `(0, ray.t_max)` with the tube between its end
    /// circles, in double precision in the cylinder's frame (a rigid map, so the ray
    /// parameter is unchanged). A ray parallel to the axis never hits.
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        let rot = self.rotation.as_dmat3().transpose();
        let o: DVec3 = rot * (ray.o.as_dvec3() - self.origin.as_dvec3());
        let d: DVec3 = rot * ray.d.as_dvec3();
        let r = self.radius as f64;
        let a = d.x * d.x + d.y * d.y;
        let b = d.x * o.x + d.y * o.y;
        // The distance from the axis to the line, squared, without cancellation (as the
        // sphere's discriminant).
        let along = -b / a;
        let (px, py) = (o.x + along * d.x, o.y + along * d.y);
        let disc = r * r - (px * px + py * py);
        if !(a > 0.0 && disc >= 0.0) {
            return None;
        }
        let half = (disc / a).sqrt();
        let (length, t_max) = (self.length as f64, ray.t_max as f64);
        [along - half, along + half]
            .into_iter()
            .find(|&t| t > 0.0 && t < t_max && (0.0..=length).contains(&(o.z + t * d.z)))
            .map(|t| t as f32)
    }

    /// Uniform point on the tube: `u.x` along the axis, `u.y` around it (as Mitsuba).
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let (s, c) = (TAU * u.y).sin_cos();
        let local = Vec3::new(c * self.radius, s * self.radius, u.x * self.length);
        let g = self.local_geometry(self.origin + self.rotation * local);
        PositionSample {
            p: g.p,
            n: g.n,
            uv: g.uv,
            pdf: 1.0 / self.surface_area(),
        }
    }

    /// Geometry at a point on (or numerically near) the tube, moved onto it radially.
    pub(crate) fn local_geometry(&self, p: Vec3) -> LocalGeometry {
        let local = self.rotation.transpose() * (p - self.origin);
        let radial = Vec3::new(local.x, local.y, 0.0).normalize_or(Vec3::X);
        let mut phi = radial.y.atan2(radial.x);
        if phi < 0.0 {
            phi += TAU;
        }
        let on_surface = radial * self.radius + Vec3::Z * local.z;
        let outward = self.rotation * radial;
        let n = if self.inward { -outward } else { outward };
        LocalGeometry {
            p: self.origin + self.rotation * on_surface,
            n,
            sh_n: n,
            uv: Vec2::new(phi / TAU, local.z / self.length),
        }
    }
}
