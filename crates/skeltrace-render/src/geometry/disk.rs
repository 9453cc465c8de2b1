//! Mitsuba's analytic `disk`: the unit disk in the `z = 0` plane, normal `+z`, then
//! `to_world` (any affine map; the image is an ellipse).

use super::transform::{transform_normal, transform_point, transform_vector};
use super::{LocalGeometry, PositionSample};
use crate::math::{Mat4, Ray, Vec2, Vec3};
use std::f32::consts::{FRAC_PI_4, PI, TAU};

/// A disk in world space.
#[derive(Clone, Debug)]
pub struct Disk {
    to_world: Mat4,
    to_object: Mat4,
    /// World-space normal, `flip_normals` applied.
    n: Vec3,
    area: f32,
}

impl Disk {
    /// The unit disk mapped by `to_world`; fails if the map is singular in the disk's plane.
    pub fn new(to_world: &Mat4, flip_normals: bool) -> Result<Self, String> {
        let dx = transform_vector(to_world, Vec3::X);
        let dy = transform_vector(to_world, Vec3::Y);
        let area = PI * dx.cross(dy).length();
        let to_object = to_world.inverse();
        if !(area > 0.0 && area.is_finite() && to_object.is_finite()) {
            return Err("to_world must be invertible".into());
        }
        let n = transform_normal(to_world, Vec3::Z);
        Ok(Self {
            to_world: *to_world,
            to_object,
            n: if flip_normals { -n } else { n },
            area,
        })
    }

    /// Surface area (`π |T x × T y|`).
    pub fn surface_area(&self) -> f32 {
        self.area
    }

    /// World-space bounding box of the (elliptical) disk.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let c = transform_point(&self.to_world, Vec3::ZERO);
        let dx = transform_vector(&self.to_world, Vec3::X);
        let dy = transform_vector(&self.to_world, Vec3::Y);
        let ext = (dx * dx + dy * dy).powf(0.5);
        (c - ext, c + ext)
    }

    /// Intersection distance in `(0, ray.t_max)`: the ray is mapped to object space, where
    /// the affine map leaves the ray parameter unchanged.
    pub fn intersect(&self, ray: &Ray) -> Option<f32> {
        let o = transform_point(&self.to_object, ray.o);
        let d = transform_vector(&self.to_object, ray.d);
        let t = -o.z / d.z;
        let p = o + t * d;
        (t > 0.0 && t < ray.t_max && p.x * p.x + p.y * p.y <= 1.0).then_some(t)
    }

    /// Uniform point (Shirley–Chiu concentric mapping, as Mitsuba).
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        let q = concentric_disk(u);
        let g = self.local_geometry(transform_point(&self.to_world, Vec3::new(q.x, q.y, 0.0)));
        PositionSample {
            p: g.p,
            n: g.n,
            uv: g.uv,
            pdf: 1.0 / self.area,
        }
    }

    /// Geometry at a point of the disk; Mitsuba's uv `(r, φ / 2π)` in object space.
    pub(crate) fn local_geometry(&self, p: Vec3) -> LocalGeometry {
        let local = transform_point(&self.to_object, p);
        let mut phi = local.y.atan2(local.x);
        if phi < 0.0 {
            phi += TAU;
        }
        let r = local.truncate().length();
        // At the centre the direction of u is taken along x, as Mitsuba does.
        let radial = if r > 0.0 {
            Vec3::new(local.x / r, local.y / r, 0.0)
        } else {
            Vec3::X
        };
        LocalGeometry {
            p: transform_point(&self.to_world, Vec3::new(local.x, local.y, 0.0)),
            n: self.n,
            sh_n: self.n,
            uv: Vec2::new(r, phi / TAU),
            dp_du: transform_vector(&self.to_world, radial),
            dp_dv: transform_vector(&self.to_world, Vec3::new(-local.y, local.x, 0.0)) * TAU,
            sh_frame: None,
        }
    }
}

/// Shirley and Chiu's area-preserving map from the square to the unit disk.
pub(crate) fn concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let (r, theta) = if o.x.abs() > o.y.abs() {
        (o.x, FRAC_PI_4 * (o.y / o.x))
    } else {
        (o.y, 2.0 * FRAC_PI_4 - FRAC_PI_4 * (o.x / o.y))
    };
    let (s, c) = theta.sin_cos();
    Vec2::new(r * c, r * s)
}
