//! Watertight ray–triangle intersection (Woop, Benthin and Wald 2013, with pbrt-v4's
//! conservative bound on `t`): no ray slips through a shared edge or vertex.

use crate::math::{Ray, Vec2, Vec3};
use glam::Vec3Swizzles;

/// A ray prepared for watertight triangle tests: the permutation that makes `z` its dominant
/// axis and the shear that aligns it with `+z`, computed once per ray.
#[derive(Clone, Copy, Debug)]
pub struct WatertightRay {
    /// The origin, already permuted.
    o: Vec3,
    /// The dominant axis of the direction, which becomes `z`.
    kz: Axis,
    shear: Vec3,
}

/// Which axis is permuted to `z`, the next one (cyclically) becoming `x`.
#[derive(Clone, Copy, Debug)]
enum Axis {
    X,
    Y,
    Z,
}

impl Axis {
    /// The source axis of each permuted axis.
    #[inline(always)]
    fn axes(self) -> [usize; 3] {
        match self {
            Axis::X => [1, 2, 0],
            Axis::Y => [2, 0, 1],
            Axis::Z => [0, 1, 2],
        }
    }

    /// The vertices of a triangle with their axes permuted (`x, y, z` of [`Axis::axes`]),
    /// with one branch.
    #[inline(always)]
    fn permute3(self, v: &[Vec3; 3]) -> [Vec3; 3] {
        match self {
            Axis::X => v.map(|p| p.yzx()),
            Axis::Y => v.map(|p| p.zxy()),
            Axis::Z => *v,
        }
    }
}

/// `γ(n) = n ε / (1 − n ε)`, Higham's bound on `n` rounding errors.
#[inline]
pub(crate) const fn gamma(n: f32) -> f32 {
    let e = f32::EPSILON * 0.5;
    n * e / (1.0 - n * e)
}

/// The edge function `ax by − ay bx` in double precision, rounded to `f32`: exact where the
/// single-precision one gave zero.
#[inline]
pub(crate) fn edge_f64(ax: f32, ay: f32, bx: f32, by: f32) -> f32 {
    (ax as f64 * by as f64 - ay as f64 * bx as f64) as f32
}

/// What [`WatertightRay::new`] derives from a ray, as plain numbers: the dominant axis (as
/// [`Axis`] codes 0, 1, 2 for X, Y, Z), the permuted origin and the shear. Computed with
/// selects only, no branch and no table, so that a loop over a packet's rays runs in vector
/// lanes (the wide BVH's packet setup) with each lane's bits those of the scalar call.
#[derive(Clone, Copy, Debug)]
pub(crate) struct WatertightSetup {
    pub kz: u8,
    pub o: [f32; 3],
    pub shear: [f32; 3],
}

impl WatertightSetup {
    /// The setup of the ray with origin `o` and direction `d`.
    #[inline(always)]
    pub fn new(o: [f32; 3], d: [f32; 3]) -> Self {
        let a = d.map(f32::abs);
        // `&` rather than `&&`: both sides are cheap, and a branch would stop vectorising.
        let x_major = (a[0] > a[1]) & (a[0] > a[2]);
        let y_major = !x_major & (a[1] > a[2]);
        // The permutation puts the dominant axis last and keeps the cyclic order.
        let permute = |v: [f32; 3]| {
            if x_major {
                [v[1], v[2], v[0]]
            } else if y_major {
                [v[2], v[0], v[1]]
            } else {
                v
            }
        };
        let pd = permute(d);
        Self {
            kz: if x_major {
                0
            } else if y_major {
                1
            } else {
                2
            },
            o: permute(o),
            shear: [-pd[0] / pd[2], -pd[1] / pd[2], 1.0 / pd[2]],
        }
    }
}

impl WatertightRay {
    /// Prepares `ray`. The dominant axis is chosen without branches, since on incoherent
    /// rays a branch on it goes either way at random.
    #[inline]
    pub fn new(ray: &Ray) -> Self {
        Self::from_setup(&WatertightSetup::new(ray.o.to_array(), ray.d.to_array()))
    }

    /// The ray of a [`WatertightSetup`].
    #[inline(always)]
    pub(crate) fn from_setup(setup: &WatertightSetup) -> Self {
        Self {
            o: Vec3::from_array(setup.o),
            kz: [Axis::X, Axis::Y, Axis::Z][usize::from(setup.kz.min(2))],
            shear: Vec3::from_array(setup.shear),
        }
    }

    /// Which axes of a point become the permuted `x`, `y` and `z` (so that the permuted `p`
    /// is `(p[a[0]], p[a[1]], p[a[2]])`), for tests that permute their own data layout.
    pub(crate) fn axes(&self) -> [usize; 3] {
        self.kz.axes()
    }

    /// The permuted origin.
    pub(crate) fn origin(&self) -> Vec3 {
        self.o
    }

    /// The shear: `x += shear.x z`, `y += shear.y z`, then `z *= shear.z`.
    pub(crate) fn shear(&self) -> Vec3 {
        self.shear
    }

    /// `p` (already permuted) relative to the origin, sheared so that the ray is `+z`.
    #[inline(always)]
    fn transform(&self, p: Vec3) -> Vec3 {
        // Permuting before subtracting gives the same bits as after: both are per component.
        let q = p - self.o;
        Vec3::new(q.x + self.shear.x * q.z, q.y + self.shear.y * q.z, q.z)
    }

    /// Distance and barycentrics `(b1, b2)` of the hit with triangle `v`, if `t` is in
    /// `(0, t_max)`. Always inlined: it is the body of the BVH's leaf loops, where a call
    /// and an `Option` returned through memory cost more than the test's early exits.
    #[inline(always)]
    pub fn intersect(&self, v: &[Vec3; 3], t_max: f32) -> Option<(f32, Vec2)> {
        let [mut p0, mut p1, mut p2] = self.kz.permute3(v).map(|p| self.transform(p));
        let mut e0 = p1.x * p2.y - p1.y * p2.x;
        let mut e1 = p2.x * p0.y - p2.y * p0.x;
        let mut e2 = p0.x * p1.y - p0.y * p1.x;
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            // Edge functions exactly zero: recompute in double precision.
            let ef = |a: Vec3, b: Vec3| edge_f64(a.x, a.y, b.x, b.y);
            e0 = ef(p1, p2);
            e1 = ef(p2, p0);
            e2 = ef(p0, p1);
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        p0.z *= self.shear.z;
        p1.z *= self.shear.z;
        p2.z *= self.shear.z;
        let t_scaled = e0 * p0.z + e1 * p1.z + e2 * p2.z;
        if (det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det))
            || (det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det))
        {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        if t >= t_max || t.is_nan() {
            return None;
        }
        // Reject hits that are not certainly in front of the origin (pbrt-v4's bound).
        let max_z = p0.z.abs().max(p1.z.abs()).max(p2.z.abs());
        let max_x = p0.x.abs().max(p1.x.abs()).max(p2.x.abs());
        let max_y = p0.y.abs().max(p1.y.abs()).max(p2.y.abs());
        let delta_z = gamma(3.0) * max_z;
        let delta_x = gamma(5.0) * (max_x + max_z);
        let delta_y = gamma(5.0) * (max_y + max_z);
        let delta_e = 2.0 * (gamma(2.0) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t =
            3.0 * (gamma(3.0) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det.abs();
        if t <= delta_t {
            return None;
        }
        Some((t, Vec2::new(e1 * inv_det, e2 * inv_det)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Möller–Trumbore in double precision, as an independent oracle.
    fn reference(ray: &Ray, v: &[Vec3; 3]) -> Option<(f64, f64, f64)> {
        let [a, b, c] = v.map(|p| p.as_dvec3());
        let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3());
        let (e1, e2) = (b - a, c - a);
        let pv = d.cross(e2);
        let det = e1.dot(pv);
        if det.abs() < 1e-12 {
            return None;
        }
        let tv = o - a;
        let u = tv.dot(pv) / det;
        let qv = tv.cross(e1);
        let w = d.dot(qv) / det;
        let t = e2.dot(qv) / det;
        (u >= 0.0 && w >= 0.0 && u + w <= 1.0 && t > 0.0).then_some((t, u, w))
    }

    fn vec3() -> impl Strategy<Value = Vec3> {
        prop::array::uniform3(-2.0f32..2.0).prop_map(Vec3::from)
    }

    proptest! {
        /// Hits agree with a double-precision oracle away from edges.
        #[test]
        fn agrees_with_oracle(o in vec3(), d in vec3(), a in vec3(), b in vec3(), c in vec3()) {
            prop_assume!(d.length() > 0.1);
            let ray = Ray::new(o, d.normalize());
            let v = [a, b, c];
            prop_assume!((b - a).cross(c - a).length() > 1e-2);
            let got = WatertightRay::new(&ray).intersect(&v, f32::INFINITY);
            match (got, reference(&ray, &v)) {
                (Some((t, bc)), Some((rt, u, w))) => {
                    prop_assert!((t as f64 - rt).abs() < 1e-3 * (1.0 + rt));
                    prop_assert!((bc.x as f64 - u).abs() < 1e-3 && (bc.y as f64 - w).abs() < 1e-3);
                }
                (None, None) => {}
                (Some(_), None) | (None, Some(_)) => {
                    // Only allowed within rounding distance of an edge or of t = 0.
                    let (t, u, w) = reference_loose(&ray, &v);
                    prop_assert!(u.abs() < 1e-4 || w.abs() < 1e-4 || (1.0 - u - w).abs() < 1e-4
                        || t.abs() < 1e-4, "disagreement far from an edge: {t} {u} {w}");
                }
            }
        }

        /// Rays through a shared edge hit exactly one of the two triangles or both, never
        /// neither (watertightness).
        #[test]
        fn shared_edges_have_no_gaps(o in vec3(), s in 0.0f32..1.0, far in vec3(), near in vec3()) {
            let (p, q) = (Vec3::new(-1.0, -1.0, 0.3), Vec3::new(1.0, 1.2, -0.2));
            let target = p + s * (q - p);
            let d = target - (o + Vec3::new(0.0, 0.0, 5.0));
            prop_assume!(d.length() > 0.1);
            let ray = Ray::new(o + Vec3::new(0.0, 0.0, 5.0), d.normalize());
            let t1 = [p, q, far + Vec3::new(3.0, -3.0, 0.0)];
            let t2 = [q, p, near + Vec3::new(-3.0, 3.0, 0.0)];
            let wr = WatertightRay::new(&ray);
            // Only meaningful when the two triangles lie on opposite sides of the edge as
            // seen along the ray.
            let side = |x: Vec3| (q - p).cross(x - p).dot(ray.d);
            prop_assume!(side(t1[2]) * side(t2[2]) < 0.0);
            prop_assert!(wr.intersect(&t1, f32::INFINITY).is_some()
                || wr.intersect(&t2, f32::INFINITY).is_some());
        }
    }

    fn reference_loose(ray: &Ray, v: &[Vec3; 3]) -> (f64, f64, f64) {
        let [a, b, c] = v.map(|p| p.as_dvec3());
        let (o, d) = (ray.o.as_dvec3(), ray.d.as_dvec3());
        let (e1, e2) = (b - a, c - a);
        let pv = d.cross(e2);
        let det = e1.dot(pv);
        let tv = o - a;
        let qv = tv.cross(e1);
        (e2.dot(qv) / det, tv.dot(pv) / det, d.dot(qv) / det)
    }
}
