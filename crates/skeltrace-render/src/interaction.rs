//! What a ray hit: the surface point and its local geometry.

use crate::emitters::DirectionSample;
use crate::math::{Frame, Ray, Vec2, Vec3};

/// A ray's closest hit with the scene's surfaces.
#[derive(Clone, Copy, Debug)]
pub struct SurfaceInteraction {
    /// Hit point, world space.
    pub p: Vec3,
    /// Distance along the ray.
    pub t: f32,
    /// Geometric normal (unit, world space; `flip_normals` already applied).
    pub n: Vec3,
    /// Shading frame: interpolated normal, on the same side as `n`.
    pub sh_frame: Frame,
    /// Texture coordinates.
    pub uv: Vec2,
    /// Derivative of the position along `u` (Mitsuba's `si.dp_du`), world space, not
    /// normalized; for meshes without texture coordinates (or with a degenerate uv
    /// triangle), Mitsuba's stand-in: the first tangent of `coordinate_system` of the
    /// triangle's unflipped face normal.
    pub dp_du: Vec3,
    /// Derivative of the position along `v` (Mitsuba's `si.dp_dv`), likewise.
    pub dp_dv: Vec3,
    /// Direction toward the ray's origin, in the shading frame (Mitsuba's `si.wi`).
    pub wi: Vec3,
    /// Index of the shape hit in the scene's shape list.
    pub shape: u32,
    /// Index of the primitive (triangle) hit within the shape.
    pub prim: u32,
}

impl SurfaceInteraction {
    /// An interaction on the plane `z = 0` (normal `+z`, `dp_du = x`, `dp_dv = y`) at
    /// texture coordinates `uv`, for probing textures.
    pub fn at_uv(uv: Vec2) -> Self {
        Self {
            p: Vec3::ZERO,
            t: 1.0,
            n: Vec3::Z,
            sh_frame: Frame::from_normal(Vec3::Z),
            uv,
            dp_du: Vec3::X,
            dp_dv: Vec3::Y,
            wi: Vec3::Z,
            shape: 0,
            prim: 0,
        }
    }

    /// Local shading-frame coordinates of a world direction.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        self.sh_frame.to_local(v)
    }

    /// World coordinates of a local shading-frame direction.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.sh_frame.to_world(v)
    }

    /// The shadow ray that tests the visibility of emitter sample `ds`: toward its point, or
    /// along its direction for an emitter at infinity.
    #[inline]
    pub fn shadow_ray(&self, ds: &DirectionSample) -> Ray {
        if ds.dist.is_infinite() {
            self.spawn_ray(ds.d)
        } else {
            self.spawn_ray_to(ds.p)
        }
    }
}
