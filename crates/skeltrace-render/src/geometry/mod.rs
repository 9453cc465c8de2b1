//! Shapes: triangle meshes (`obj`, `ply`, `rectangle`, `cube`) and the analytic `sphere`,
//! `disk` and `cylinder`, all stored in world space.
//!
//! Each shape knows how to turn a ray hit into a [`SurfaceInteraction`] and how to sample a
//! point uniformly by area (what area emitters and next-event estimation need). BSDFs and
//! emitters are attached to shapes by the scene ([`crate::scene::Shape`]).

mod cylinder;
mod disk;
mod mesh;
mod sphere;
mod transform;

pub use cylinder::Cylinder;
pub use disk::Disk;
pub use mesh::Mesh;
pub use sphere::Sphere;
pub use transform::{transform_normal, transform_point, transform_vector};

use crate::digest::ContentHasher;
use crate::interaction::SurfaceInteraction;
use crate::math::{Frame, Ray, Vec2, Vec3};

/// A point sampled on a shape's surface.
#[derive(Clone, Copy, Debug)]
pub struct PositionSample {
    /// The point, world space.
    pub p: Vec3,
    /// Its normal (the shading normal for meshes with vertex normals, as in Mitsuba).
    pub n: Vec3,
    /// Its texture coordinates.
    pub uv: Vec2,
    /// Area density of the sample (`1 / surface area` for uniform sampling).
    pub pdf: f32,
}

/// Where a ray met a primitive, as found by the acceleration structure.
#[derive(Clone, Copy, Debug)]
pub struct PrimitiveHit {
    /// Distance along the ray.
    pub t: f32,
    /// Index of the primitive within its shape (the triangle; 0 for analytic shapes).
    pub prim: u32,
    /// Barycentric coordinates `(b1, b2)` of the hit for triangles; unused otherwise.
    pub b: Vec2,
}

/// The geometry of one shape.
#[derive(Debug)]
pub enum Geometry {
    /// A triangle mesh.
    Mesh(Mesh),
    /// An analytic sphere.
    Sphere(Sphere),
    /// An analytic disk.
    Disk(Disk),
    /// An analytic open cylinder.
    Cylinder(Cylinder),
}

impl Geometry {
    /// Adds the geometry's content to a digest ([`Scene::content_digest`]): a mesh's raw
    /// vertex data and triangles, an analytic shape's parameters.
    ///
    /// [`Scene::content_digest`]: crate::scene::Scene::content_digest
    pub fn hash_content(&self, h: &mut ContentHasher) {
        match self {
            Geometry::Mesh(m) => m.hash_content(h),
            Geometry::Sphere(s) => h.debug(s),
            Geometry::Disk(d) => h.debug(d),
            Geometry::Cylinder(c) => h.debug(c),
        }
    }

    /// Total surface area.
    pub fn surface_area(&self) -> f32 {
        match self {
            Geometry::Mesh(m) => m.surface_area(),
            Geometry::Sphere(s) => s.surface_area(),
            Geometry::Disk(d) => d.surface_area(),
            Geometry::Cylinder(c) => c.surface_area(),
        }
    }

    /// A point chosen uniformly by area from the uniform sample `u`.
    pub fn sample_position(&self, u: Vec2) -> PositionSample {
        match self {
            Geometry::Mesh(m) => m.sample_position(u),
            Geometry::Sphere(s) => s.sample_position(u),
            Geometry::Disk(d) => d.sample_position(u),
            Geometry::Cylinder(c) => c.sample_position(u),
        }
    }

    /// A point seen from `ref_p`, sampled by solid angle: spheres sample the cone they
    /// subtend from outside (as Mitsuba), other shapes sample by area. The sample's `pdf` is
    /// per solid angle at `ref_p`; `None` if the sample cannot be seen (grazing, or `ref_p`
    /// on the surface).
    pub fn sample_direction(&self, ref_p: Vec3, u: Vec2) -> Option<PositionSample> {
        if let Geometry::Sphere(s) = self {
            if let Some(ps) = s.sample_cone(ref_p, u) {
                return Some(ps);
            }
        }
        let mut ps = self.sample_position(u);
        ps.pdf = area_to_solid_angle(ps.pdf, ref_p, ps.p, ps.n)?;
        Some(ps)
    }

    /// The solid-angle density with which [`Geometry::sample_direction`] from `ref_p`
    /// returns the point `p` with normal `n`.
    pub fn pdf_direction(&self, ref_p: Vec3, p: Vec3, n: Vec3) -> f32 {
        if let Geometry::Sphere(s) = self {
            if let Some(pdf) = s.cone_pdf(ref_p) {
                return pdf;
            }
        }
        area_to_solid_angle(1.0 / self.surface_area(), ref_p, p, n).unwrap_or(0.0)
    }

    /// The surface interaction of a hit found by the acceleration structure; `shape` is the
    /// shape's index in the scene, stored in the interaction. Always inlined: it runs at
    /// every hit, and inlining lets the compiler fold it into the integrator's bounce.
    #[inline(always)]
    pub fn interaction(&self, ray: &Ray, hit: &PrimitiveHit, shape: u32) -> SurfaceInteraction {
        // Each arm finishes its own interaction: merging the arms' local geometry first put
        // it on the stack, and reading its frame back field by field from the wider copies
        // stalled store forwarding (a third of this function's time on the Cornell box).
        match self {
            Geometry::Mesh(m) => {
                local_to_interaction(m.local_geometry(hit.prim, hit.b), ray, hit, shape)
            }
            Geometry::Sphere(s) => {
                local_to_interaction(s.local_geometry(ray.at(hit.t)), ray, hit, shape)
            }
            Geometry::Disk(d) => {
                local_to_interaction(d.local_geometry(ray.at(hit.t)), ray, hit, shape)
            }
            Geometry::Cylinder(c) => {
                local_to_interaction(c.local_geometry(ray.at(hit.t)), ray, hit, shape)
            }
        }
    }

    /// The hit distance in `(0, ray.t_max)` on an analytic shape; `None` for meshes, whose
    /// triangles the acceleration structures intersect.
    #[inline]
    pub fn intersect_analytic(&self, ray: &Ray) -> Option<f32> {
        match self {
            Geometry::Sphere(s) => s.intersect(ray),
            Geometry::Disk(d) => d.intersect(ray),
            Geometry::Cylinder(c) => c.intersect(ray),
            Geometry::Mesh(_) => None,
        }
    }

    /// The world-space bounding box `(min, max)`.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        match self {
            Geometry::Mesh(m) => m.bounds(),
            Geometry::Sphere(s) => s.bounds(),
            Geometry::Disk(d) => d.bounds(),
            Geometry::Cylinder(c) => c.bounds(),
        }
    }

    /// An error unless the shape lies within [`MAX_COORDINATE`] of the origin on every axis.
    pub fn check_extent(&self) -> Result<(), String> {
        let (lo, hi) = self.bounds();
        let reach = lo.abs().max(hi.abs()).max_element();
        if reach <= MAX_COORDINATE {
            Ok(())
        } else {
            Err(format!(
                "the shape reaches {reach:e} from the origin; coordinates must be within \
                 ±{MAX_COORDINATE:e} (check its to_world scale)"
            ))
        }
    }
}

/// The largest world coordinate a shape may have: beyond it, squared distances and the
/// bounding-box areas that BVH builders weigh overflow `f32` (10¹⁷ squared, times the
/// builders' factors, stays below `f32::MAX` ≈ 3.4·10³⁸).
pub const MAX_COORDINATE: f32 = 1e17;

/// The local geometry at a surface point, before the shading frame is built.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LocalGeometry {
    pub p: Vec3,
    /// Geometric normal, on the same side as `sh_n`.
    pub n: Vec3,
    /// Shading normal.
    pub sh_n: Vec3,
    pub uv: Vec2,
    /// Position derivatives along `u` and `v` (see [`SurfaceInteraction::dp_du`]).
    pub dp_du: Vec3,
    pub dp_dv: Vec3,
    /// `Frame::from_normal_tangent(sh_n, dp_du)`, when the shape has it at hand (flat mesh
    /// faces).
    pub sh_frame: Option<Frame>,
}

impl LocalGeometry {
    /// The shading frame: Mitsuba's, whose first tangent follows `dp_du` (see
    /// [`Frame::from_normal_tangent`]).
    #[inline(always)]
    fn shading_frame(&self) -> Frame {
        self.sh_frame
            .unwrap_or_else(|| Frame::from_normal_tangent(self.sh_n, self.dp_du))
    }
}

/// The surface interaction at `local`, hit by `ray` at `hit` on shape `shape`.
#[inline(always)]
fn local_to_interaction(
    local: LocalGeometry,
    ray: &Ray,
    hit: &PrimitiveHit,
    shape: u32,
) -> SurfaceInteraction {
    let sh_frame = local.shading_frame();
    SurfaceInteraction {
        p: local.p,
        t: hit.t,
        n: local.n,
        sh_frame,
        uv: local.uv,
        dp_du: local.dp_du,
        dp_dv: local.dp_dv,
        wi: sh_frame.to_local(-ray.d),
        shape,
        prim: hit.prim,
    }
}

/// An area density at `p` (normal `n`) as a solid-angle density at `ref_p`:
/// `pdf_area · dist² / cos θ` with `cos θ = |n·to| / dist`, computed as
/// `pdf_area · dist² · dist / |n·to|`, one division instead of two (it runs at every emitter
/// sample).
#[inline]
fn area_to_solid_angle(pdf_area: f32, ref_p: Vec3, p: Vec3, n: Vec3) -> Option<f32> {
    let to = p - ref_p;
    let dist2 = to.length_squared();
    let n_to = n.dot(to).abs();
    (n_to > 0.0 && dist2 > 0.0).then(|| pdf_area * dist2 * dist2.sqrt() / n_to)
}

/// Orients the geometric normal `n` to the side of the shading normal `sh_n`, as the shared
/// [`SurfaceInteraction`] contract requires.
#[inline]
pub(crate) fn face_forward(n: Vec3, sh_n: Vec3) -> Vec3 {
    if n.dot(sh_n) < 0.0 {
        -n
    } else {
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Mat4;
    use glam::Quat;
    use proptest::prelude::*;
    use skeltrace_scene::TriangleMesh;

    /// A rigid motion with uniform scale `s`, from an axis-angle rotation.
    fn motion(axis: [f32; 3], angle: f32, s: f32, t: [f32; 3]) -> Mat4 {
        let axis = Vec3::from_array(axis).normalize_or(Vec3::Z);
        Mat4::from_scale_rotation_translation(
            glam::Vec3::splat(s),
            Quat::from_axis_angle(axis.into(), angle),
            glam::Vec3::from_array(t),
        )
    }

    /// The local geometry of the analytic shape `g` at the point sampled from `u`, or of
    /// the one-triangle mesh `g` at barycentrics `u`.
    fn local_at(g: &Geometry, u: Vec2) -> LocalGeometry {
        match g {
            Geometry::Mesh(m) => m.local_geometry(0, u),
            Geometry::Sphere(s) => s.local_geometry(s.sample_position(u).p),
            Geometry::Disk(d) => d.local_geometry(d.sample_position(u).p),
            Geometry::Cylinder(c) => c.local_geometry(c.sample_position(u).p),
        }
    }

    /// Checks `p(b) − p(a) ≈ dp_du·Δu + dp_dv·Δv` (central: derivatives at the midpoint
    /// sample) for two nearby points of `g`, relative to the step.
    fn check_first_order(g: &Geometry, u: Vec2, step: Vec2) -> Result<(), TestCaseError> {
        let (a, mid, b) = (local_at(g, u - step), local_at(g, u), local_at(g, u + step));
        let duv = b.uv - a.uv;
        // Across the seam of φ the texture coordinates jump: nothing to compare.
        prop_assume!(duv.abs().max_element() < 0.25);
        let predicted = mid.dp_du * duv.x + mid.dp_dv * duv.y;
        let moved = b.p - a.p;
        prop_assume!(moved.length() > 1e-4);
        let err = (predicted - moved).length() / moved.length();
        prop_assert!(
            err < 2e-2,
            "moved {moved}, predicted {predicted} (error {err})"
        );
        Ok(())
    }

    /// Mitsuba 3.9.1's shading frames (scalar_rgb, `scene.ray_intersect`): the first
    /// tangent of a sphere's frame at the hit of the ray from (0.3, 0.45, 5) along
    /// (0, −0.1, −1) on the sphere of radius 0.7 around (0.2, 0.1, 0), and of the cube's
    /// `+z` face, whose `dp_du` is `+y`.
    #[test]
    fn shading_frames_follow_dp_du_as_mitsuba() {
        let sphere = Sphere::new(Vec3::new(0.2, 0.1, 0.0), 0.7, &Mat4::IDENTITY, false).unwrap();
        let ray = Ray::new(
            Vec3::new(0.3, 0.45, 5.0),
            Vec3::new(0.0, -0.1, -1.0).normalize(),
        );
        let t = sphere.intersect(&ray).unwrap();
        let f = sphere.local_geometry(ray.at(t)).shading_frame();
        assert!((f.n - Vec3::new(0.142857, -0.115993, 0.982923)).length() < 1e-4);
        assert!(
            (f.s - Vec3::new(0.630337, 0.776321, 0.0)).length() < 1e-4,
            "{}",
            f.s
        );
        let cube = Mesh::cube(&Mat4::IDENTITY, false).unwrap();
        let top = (0..12)
            .map(|prim| cube.local_geometry(prim, Vec2::splat(0.3)))
            .find(|g| g.n.z > 0.9)
            .unwrap();
        assert!((top.shading_frame().s - Vec3::Y).length() < 1e-6);
    }

    proptest! {
        /// The frame is orthonormal, right-handed, and its first tangent is `dp_du`'s part
        /// orthogonal to the normal, on every shape.
        #[test]
        fn shading_frames_are_orthonormal_along_dp_du(
            m in rigid(), flip: bool, u in unit2(), kind in 0usize..4
        ) {
            let g = match kind {
                0 => Geometry::Sphere(Sphere::new(Vec3::ZERO, 1.0, &m, flip).unwrap()),
                1 => Geometry::Disk(Disk::new(&m, flip).unwrap()),
                2 => Geometry::Cylinder(Cylinder::new(Vec3::ZERO, Vec3::Z, 0.5, &m, flip).unwrap()),
                _ => Geometry::Mesh(Mesh::rectangle(&m, flip).unwrap()),
            };
            let local = local_at(&g, u);
            let f = local.shading_frame();
            prop_assert!((f.n - local.sh_n).length() < 1e-6);
            prop_assert!((f.s.length() - 1.0).abs() < 1e-5 && f.s.dot(f.n).abs() < 1e-5);
            prop_assert!((f.t - f.n.cross(f.s)).length() < 1e-5);
            let tangential = local.dp_du - f.n * f.n.dot(local.dp_du);
            prop_assert!(tangential.cross(f.s).length() <= 1e-4 * tangential.length());
            prop_assert!(tangential.dot(f.s) > 0.0);
        }
    }

    fn unit2() -> impl Strategy<Value = Vec2> {
        (0.05f32..0.95, 0.05f32..0.95).prop_map(|(x, y)| Vec2::new(x, y))
    }

    fn step() -> impl Strategy<Value = Vec2> {
        (-1f32..1.0, -1f32..1.0).prop_map(|(x, y)| Vec2::new(x, y) * 2e-3)
    }

    fn rigid() -> impl Strategy<Value = Mat4> {
        (
            prop::array::uniform3(-1f32..1.0),
            0f32..6.3,
            0.3f32..3.0,
            prop::array::uniform3(-5f32..5.0),
        )
            .prop_map(|(axis, angle, s, t)| motion(axis, angle, s, t))
    }

    proptest! {
        #[test]
        fn sphere_dp_duv_are_derivatives(
            m in rigid(), r in 0.2f32..3.0, flip: bool, u in unit2(), du in step()
        ) {
            let g = Geometry::Sphere(Sphere::new(Vec3::new(0.5, -1.0, 2.0), r, &m, flip).unwrap());
            check_first_order(&g, u, du)?;
        }

        #[test]
        fn disk_dp_duv_are_derivatives(m in rigid(), flip: bool, u in unit2(), du in step()) {
            // Near the centre the polar uv bends within a step: first order is not enough.
            prop_assume!((u - 0.5).abs().max_element() > 0.1);
            let g = Geometry::Disk(Disk::new(&m, flip).unwrap());
            check_first_order(&g, u, du)?;
        }

        #[test]
        fn cylinder_dp_duv_are_derivatives(
            m in rigid(), r in 0.2f32..2.0, flip: bool, u in unit2(), du in step()
        ) {
            let c = Cylinder::new(Vec3::ZERO, Vec3::new(0.3, 1.5, -0.4), r, &m, flip).unwrap();
            check_first_order(&Geometry::Cylinder(c), u, du)?;
        }

        #[test]
        fn triangle_dp_duv_are_derivatives(
            p in prop::array::uniform3(prop::array::uniform3(-3f32..3.0)),
            uv in prop::array::uniform3(prop::array::uniform2(-2f32..2.0)),
            flip: bool, b in (0.05f32..0.45, 0.05f32..0.45), db in step()
        ) {
            let positions = p.map(Vec3::from_array).to_vec();
            let uvs = uv.map(Vec2::from_array);
            let (duv0, duv1) = (uvs[1] - uvs[0], uvs[2] - uvs[0]);
            prop_assume!((duv0.x * duv1.y - duv0.y * duv1.x).abs() > 0.05);
            let (e0, e1) = (positions[1] - positions[0], positions[2] - positions[0]);
            prop_assume!(e0.cross(e1).length() > 0.05);
            let data = TriangleMesh {
                positions: positions.iter().map(|&p| p.into()).collect(),
                normals: None,
                uvs: Some(uvs.to_vec()),
                indices: vec![[0, 1, 2]],
                degenerate_dropped: 0,
            };
            let g = Geometry::Mesh(Mesh::new(data, &Mat4::IDENTITY, true, flip).unwrap());
            check_first_order(&g, Vec2::new(b.0, b.1), db * 10.0)?;
        }
    }

    /// Without texture coordinates (or with a degenerate uv triangle) Mitsuba 3.9.1 gives
    /// `coordinate_system` of the face normal, before `flip_normals`.
    #[test]
    fn mesh_without_usable_uvs_uses_mitsubas_stand_in() {
        let positions = [
            Vec3::ZERO,
            Vec3::new(2.0, 0.0, 1.0),
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let face_n = (positions[1] - positions[0])
            .cross(positions[2] - positions[0])
            .normalize();
        let want = Frame::from_normal(face_n);
        for (uvs, flip) in [
            (None, false),
            (None, true),
            (Some(vec![Vec2::ZERO, Vec2::ONE, Vec2::splat(2.0)]), false),
        ] {
            let data = TriangleMesh {
                positions: positions.iter().map(|&p| p.into()).collect(),
                normals: None,
                uvs,
                indices: vec![[0, 1, 2]],
                degenerate_dropped: 0,
            };
            let m = Mesh::new(data, &Mat4::IDENTITY, true, flip).unwrap();
            let g = m.local_geometry(0, Vec2::new(0.2, 0.3));
            assert!(
                (g.dp_du - want.s).length() < 1e-6,
                "{} vs {}",
                g.dp_du,
                want.s
            );
            assert!(
                (g.dp_dv - want.t).length() < 1e-6,
                "{} vs {}",
                g.dp_dv,
                want.t
            );
        }
    }
}
