//! Mitsuba's analytic `cylinder`: an open tube (no caps) of `radius` (default 1) around the
//! segment from `p0` (default `(0, 0, 0)`) to `p1` (default `(0, 0, 1)`), then `to_world`
//! (rotation, translation, a scale that is uniform across the axis, any scale along it).
//!
//! As in Mitsuba, the cylinder's frame is `to_world · translate(p0) · to_frame(p1 − p0) ·
//! scale(radius, radius, |p1 − p0|)`, where `to_frame` is the frame of
//! [`Frame::from_normal`] (Mitsuba's `coordinate_system`); texture coordinates are
//! `(φ / 2π, z / length)` in that frame (mirrored with it when `to_world` mirrors), and
//! normals point away from the axis, toward it with `flip_normals` (whether or not
//! `to_world` mirrors, as Mitsuba 3.9's).

use super::{LocalGeometry, PositionSample};
use crate::math::{Frame, Mat4, Ray, Vec2, Vec3};
use glam::{DVec3, Mat3A as Mat3};
use std::f32::consts::TAU;

/// A cylinder in world space.
#[derive(Clone, Debug)]
pub struct Cylinder {
    /// World position of the axis's start.
    origin: Vec3,
    /// Columns: the world directions of the cylinder's local axes (orthonormal; a
    /// reflection when `to_world` mirrors).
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
            origin: to_world.transform_point3a(p0),
            rotation,
            radius,
            length,
            inward: flip_normals,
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
        let length = self.length as f64;
        // The bound applies to the distance returned, which is rounded (as the sphere's).
        let within = |t: f64| (t as f32) > 0.0 && (t as f32) < ray.t_max;
        [along - half, along + half]
            .into_iter()
            .find(|&t| within(t) && (0.0..=length).contains(&(o.z + t * d.z)))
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
            dp_du: self.rotation * Vec3::new(-on_surface.y, on_surface.x, 0.0) * TAU,
            dp_dv: self.rotation * Vec3::new(0.0, 0.0, self.length),
            sh_frame: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;
    use proptest::prelude::*;

    /// Mitsuba 3.9.1 (`scalar_rgb`) on the cylinder `p0 = (1, 0, 0)`, `p1 = (1, 2, 0.5)`,
    /// `radius = 0.3`: `sample_position(0, (0.25, 0.1))` and the interaction of a ray that
    /// hits that point along its normal.
    #[test]
    fn sampling_uv_and_normals_match_mitsuba() {
        let c = Cylinder::new(
            Vec3::X,
            Vec3::new(1.0, 2.0, 0.5),
            0.3,
            &Mat4::IDENTITY,
            false,
        )
        .unwrap();
        assert!((c.surface_area() - 3.885_935_8).abs() < 1e-5);
        let ps = c.sample_position(Vec2::new(0.25, 0.1));
        let close = |a: Vec3, b: Vec3| (a - b).abs().max_element() < 2e-5;
        assert!(
            close(ps.p, Vec3::new(1.24271, 0.542768, -0.0460707)),
            "{ps:?}"
        );
        assert!(
            close(ps.n, Vec3::new(0.809017, 0.142559, -0.570235)),
            "{ps:?}"
        );
        assert!((ps.uv - Vec2::new(0.1, 0.25)).abs().max_element() < 1e-5);
        assert!((ps.pdf - 1.0 / 3.885_935_8).abs() < 1e-5);
        let ray = Ray::new(ps.p + ps.n, -ps.n);
        let t = c.intersect(&ray).unwrap();
        assert!((t - 1.0).abs() < 1e-5);
        let g = c.local_geometry(ray.at(t));
        assert!(close(g.n, ps.n) && (g.uv - ps.uv).abs().max_element() < 1e-5);
        let flipped = Cylinder::new(
            Vec3::X,
            Vec3::new(1.0, 2.0, 0.5),
            0.3,
            &Mat4::IDENTITY,
            true,
        );
        let ps2 = flipped.unwrap().sample_position(Vec2::new(0.25, 0.1));
        assert!(close(ps2.n, -ps.n) && close(ps2.p, ps.p));
    }

    /// Mitsuba 3.9.1 on the default cylinder mirrored by `to_world = scale(s)`: the ray
    /// from `(3, 0.2 |s.x|, z)` along `−x` hits at `(…, z)` with the outward normal
    /// `(0.979796, 0.2, 0)` and the uv below, or misses.
    #[test]
    fn mirrored_cylinders_keep_outward_normals_and_mirror_their_uv() {
        let cases = [
            ([1.0, 1.0, -1.0], 0.5, None),
            ([1.0, 1.0, -1.0], -0.5, Some([0.0320471, 0.5])),
            ([1.0, -1.0, 1.0], 0.5, Some([0.967953, 0.5])),
            ([1.0, -1.0, 1.0], -0.5, None),
            ([-2.0, 2.0, 3.0], 0.5, Some([0.467953, 0.166667])),
            ([-2.0, 2.0, 3.0], -0.5, None),
        ];
        for (scale, z, want) in cases {
            let m = Mat4::from_scale(glam::Vec3::from_array(scale));
            let c = Cylinder::new(Vec3::ZERO, Vec3::Z, 1.0, &m, false).unwrap();
            let ray = Ray::new(Vec3::new(3.0, 0.2 * scale[0].abs(), z), -Vec3::X);
            let got = c.intersect(&ray).map(|t| c.local_geometry(ray.at(t)));
            match (got, want) {
                (Some(g), Some(uv)) => {
                    let n = Vec3::new(0.979796, 0.2, 0.0);
                    assert!((g.n - n).length() < 1e-5, "{scale:?} {z}: {g:?}");
                    assert!((g.uv - Vec2::from_array(uv)).abs().max_element() < 1e-5);
                    assert!((g.p.z - z).abs() < 1e-6, "{g:?}");
                }
                (None, None) => {}
                other => panic!("{scale:?} {z}: {other:?}"),
            }
        }
    }

    #[test]
    fn bad_parameters_are_refused() {
        let m = Mat4::IDENTITY;
        let err = |r: Result<Cylinder, String>| r.unwrap_err();
        assert!(err(Cylinder::new(Vec3::ZERO, Vec3::Z, -1.0, &m, false)).contains("radius"));
        assert!(err(Cylinder::new(Vec3::ZERO, Vec3::Z, 0.0, &m, false)).contains("radius"));
        assert!(err(Cylinder::new(Vec3::Z, Vec3::Z, 1.0, &m, false)).contains("distinct"));
        let across = Mat4::from_scale(glam::Vec3::new(1.0, 2.0, 1.0));
        assert!(err(Cylinder::new(Vec3::ZERO, Vec3::Z, 1.0, &across, false)).contains("uniform"));
        // A scale along the axis only stretches the tube.
        let along = Mat4::from_scale(glam::Vec3::new(2.0, 2.0, 5.0));
        let c = Cylinder::new(Vec3::ZERO, Vec3::Z, 1.0, &along, false).unwrap();
        assert!((c.surface_area() - TAU * 2.0 * 5.0).abs() < 1e-4);
    }

    /// The implicit form of a world-space tube: squared distance to the axis line minus
    /// `r²`, and the axial coordinate in `[0, 1]` between the end circles.
    struct Implicit {
        p0: DVec3,
        axis: DVec3,
        r: f64,
    }

    impl Implicit {
        fn eval(&self, p: DVec3) -> (f64, f64) {
            let q = p - self.p0;
            let z = q.dot(self.axis) / self.axis.length_squared();
            let radial = q - z * self.axis;
            (radial.length_squared() - self.r * self.r, z)
        }
    }

    fn vec3() -> impl Strategy<Value = Vec3> {
        (-2.0f32..2.0, -2.0f32..2.0, -2.0f32..2.0).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        /// Against a brute-force march along the ray through the implicit form (with the
        /// cylinder placed by `to_world`, mapped by hand): a hit lies on the tube between its
        /// ends, nothing is crossed before it, and a clear crossing is never missed.
        #[test]
        fn intersection_agrees_with_the_implicit_form(
            p0 in vec3(), p1 in vec3(), r in 0.1f32..1.0, o in vec3(), d in vec3(),
            angle in 0.0f32..6.3, scale in 0.5f32..2.0, shift in vec3(),
            t_max in prop_oneof![Just(f32::INFINITY), 0.5f32..6.0],
        ) {
            prop_assume!((p1 - p0).length() > 0.2 && d.length() > 0.1);
            let m = Mat4::from_translation(glam::Vec3::from(shift))
                * Mat4::from_axis_angle(glam::Vec3::new(1.0, 2.0, -0.5).normalize(), angle)
                * Mat4::from_scale(glam::Vec3::splat(scale));
            let c = Cylinder::new(p0, p1, r, &m, false).unwrap();
            let (w0, w1) = (m.transform_point3a(p0).as_dvec3(), m.transform_point3a(p1).as_dvec3());
            let tube = Implicit { p0: w0, axis: w1 - w0, r: (r * scale) as f64 };
            let ray = Ray { o, d: d.normalize(), t_max };
            let at = |t: f64| ray.o.as_dvec3() + t * ray.d.as_dvec3();
            let end = (t_max as f64).min(12.0);
            let steps = 6000;
            let dt = end / steps as f64;
            // The first clear crossing: the sign changes well inside the tube's length.
            let first = (0..steps).find_map(|i| {
                let (t0, t1) = (i as f64 * dt, (i + 1) as f64 * dt);
                let ((f0, _), (f1, z)) = (tube.eval(at(t0)), tube.eval(at(t1)));
                ((f0 < 0.0) != (f1 < 0.0) && (0.01..=0.99).contains(&z) && t0 > dt)
                    .then_some(t1)
            });
            match c.intersect(&ray) {
                Some(t) => {
                    let t = t as f64;
                    let (f, z) = tube.eval(at(t));
                    prop_assert!(f.abs() < 1e-3 * (1.0 + tube.r), "f = {} at t = {}", f, t);
                    prop_assert!((-1e-4..=1.0 + 1e-4).contains(&z), "z = {}", z);
                    prop_assert!(t > 0.0 && t < t_max as f64);
                    if let Some(tc) = first {
                        prop_assert!(t <= tc + dt, "hit at {} after a crossing at {}", t, tc);
                    }
                }
                None => prop_assert!(first.is_none(), "missed a crossing at {:?}", first),
            }
        }

        /// Sampled points lie on the tube, with the texture coordinates `(u.y, u.x)` and the
        /// outward normal that a ray hit there reports.
        #[test]
        fn samples_are_on_the_surface_with_their_uv(
            p0 in vec3(), p1 in vec3(), r in 0.1f32..1.0, u in (0.0f32..1.0, 0.0f32..1.0),
        ) {
            prop_assume!((p1 - p0).length() > 0.2);
            let c = Cylinder::new(p0, p1, r, &Mat4::IDENTITY, false).unwrap();
            let ps = c.sample_position(Vec2::new(u.0, u.1));
            let tube = Implicit { p0: p0.as_dvec3(), axis: (p1 - p0).as_dvec3(), r: r as f64 };
            let (f, z) = tube.eval(ps.p.as_dvec3());
            prop_assert!(f.abs() < 1e-4 && (z - u.0 as f64).abs() < 1e-4, "{} {}", f, z);
            let uv = c.local_geometry(ps.p).uv;
            let du = (uv.x - u.1).abs();
            prop_assert!(du.min(1.0 - du) < 1e-4 && (uv.y - u.0).abs() < 1e-4, "{:?}", uv);
            let q = ps.p - p0;
            let radial = q - q.dot(p1 - p0) / (p1 - p0).length_squared() * (p1 - p0);
            prop_assert!((radial.normalize() - ps.n).length() < 1e-3);
        }
    }
}
