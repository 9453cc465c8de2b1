//! Leaves' triangles in packs of eight, structure of arrays, and the watertight test of
//! [`WatertightRay::intersect`] on all eight at once: the same operations in the same order
//! on each lane, so each lane gives the scalar test's `t` and barycentrics bit for bit.

use super::lanes::{Isa, Lanes, Mask, Row, LANES};
use crate::accel::triangle::{edge_f64, gamma, WatertightRay, WatertightSetup};
use crate::math::{Ray, Vec3};

/// Up to eight triangles: `v[k][a]` holds coordinate `a` of vertex `k` of each lane. Unused
/// lanes are NaN, which every test rejects.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(32))]
pub(crate) struct TrianglePack {
    v: [[Row; 3]; 3],
}

impl TrianglePack {
    /// The pack of `tris` (at most [`LANES`]).
    pub fn new(tris: &[[Vec3; 3]]) -> Self {
        assert!(tris.len() <= LANES, "{} triangles in a pack", tris.len());
        let mut v = [[[f32::NAN; LANES]; 3]; 3];
        for (lane, tri) in tris.iter().enumerate() {
            for (k, p) in tri.iter().enumerate() {
                for a in 0..3 {
                    v[k][a][lane] = p[a];
                }
            }
        }
        Self {
            v: v.map(|vk| vk.map(Row)),
        }
    }

    /// Vertex `k` of lane `lane` (NaN for an unused lane).
    #[cfg(test)]
    pub fn vertex(&self, lane: usize, k: usize) -> Vec3 {
        Vec3::new(
            self.v[k][0].0[lane],
            self.v[k][1].0[lane],
            self.v[k][2].0[lane],
        )
    }
}

/// The hits of a ray on a pack: which lanes (at least one), and each lane's `t` and
/// barycentrics `(b1, b2)` (meaningful where the lane is set).
pub(crate) struct PackHits<I: Isa> {
    pub mask: I::M8,
    pub t: I::F8,
    pub b1: I::F8,
    pub b2: I::F8,
}

/// A [`WatertightRay`] with its origin and shear in every lane of `I`.
pub(crate) struct PackRay<I: Isa> {
    isa: I,
    axes: [usize; 3],
    o: [I::F8; 3],
    shear: [I::F8; 3],
}

impl<I: Isa> PackRay<I> {
    /// Prepares `ray`, with [`WatertightRay::new`]'s permutation and shear.
    #[inline(always)]
    pub fn new(isa: I, ray: &Ray) -> Self {
        Self::from_setup(
            isa,
            &WatertightSetup::new(ray.o.to_array(), ray.d.to_array()),
        )
    }

    /// The ray of a [`WatertightSetup`] (computed apart, for a packet's rays together).
    #[inline(always)]
    pub fn from_setup(isa: I, setup: &WatertightSetup) -> Self {
        let wr = WatertightRay::from_setup(setup);
        let (o, s) = (wr.origin(), wr.shear());
        Self {
            isa,
            axes: wr.axes(),
            o: [isa.splat(o.x), isa.splat(o.y), isa.splat(o.z)],
            shear: [isa.splat(s.x), isa.splat(s.y), isa.splat(s.z)],
        }
    }

    /// The bits of everything the ray holds, for tests that compare preparations.
    #[cfg(test)]
    pub fn fingerprint(&self) -> Vec<u32> {
        let lanes = self.o.iter().chain(&self.shear).flat_map(|v| v.to_array());
        let axes = self.axes.iter().map(|&i| i as u32);
        lanes.map(f32::to_bits).chain(axes).collect()
    }

    /// Vertex `k` of every lane, permuted, relative to the origin and sheared in `x`, `y`.
    #[inline(always)]
    fn transform(&self, pack: &TrianglePack, k: usize) -> [I::F8; 3] {
        let [ax, ay, az] = self.axes;
        let v = &pack.v[k];
        let qx = self.isa.load(&v[ax]) - self.o[0];
        let qy = self.isa.load(&v[ay]) - self.o[1];
        let qz = self.isa.load(&v[az]) - self.o[2];
        [qx + self.shear[0] * qz, qy + self.shear[1] * qz, qz]
    }

    /// The hits on the `lanes` of `pack` with `t` in `(0, t_max)`:
    /// [`WatertightRay::intersect`] per lane; `None` if no lane is hit. The test stops as soon as every lane has failed (after the
    /// edge functions, after the range of `t`), as the scalar test does: most packs a ray
    /// reaches are missed (trace_speed, one thread, best of 3, Mrays/s primary / secondary /
    /// shadow: Veach Ajar 6.10 / 4.46 / 11.1 → 6.35 / 4.97 / 10.9, Cornell box 10.8 / 12.1 /
    /// 21.4 → 11.0 / 12.3 / 22.8).
    #[inline(always)]
    pub fn intersect(&self, pack: &TrianglePack, lanes: I::M8, t_max: f32) -> Option<PackHits<I>> {
        let isa = self.isa;
        let (p0, p1, p2) = (
            self.transform(pack, 0),
            self.transform(pack, 1),
            self.transform(pack, 2),
        );
        let (mut e0, mut e1, mut e2) = (edge(&p1, &p2), edge(&p2, &p0), edge(&p0, &p1));
        let zero = isa.splat(0.0);
        let exact = e0.eq(zero) | e1.eq(zero) | e2.eq(zero);
        if exact.any() {
            // Edge functions exactly zero: recompute those lanes in double precision (rare,
            // so lane by lane).
            // No closures here: out of line they would lose the level's target features.
            let p = [
                [p0[0].to_array(), p0[1].to_array()],
                [p1[0].to_array(), p1[1].to_array()],
                [p2[0].to_array(), p2[1].to_array()],
            ];
            let mut e = [e0.to_array(), e1.to_array(), e2.to_array()];
            for i in exact.lanes() {
                let ef =
                    |a: usize, b: usize| edge_f64(p[a][0][i], p[a][1][i], p[b][0][i], p[b][1][i]);
                e[0][i] = ef(1, 2);
                e[1][i] = ef(2, 0);
                e[2][i] = ef(0, 1);
            }
            [e0, e1, e2] = [
                isa.load_array(e[0]),
                isa.load_array(e[1]),
                isa.load_array(e[2]),
            ];
        }
        let negative = e0.lt(zero) | e1.lt(zero) | e2.lt(zero);
        let positive = e0.gt(zero) | e1.gt(zero) | e2.gt(zero);
        let det = e0 + e1 + e2;
        let mut miss = !lanes | (negative & positive) | det.eq(zero);
        if !(!miss).any() {
            return None;
        }
        let sz = self.shear[2];
        let (z0, z1, z2) = (p0[2] * sz, p1[2] * sz, p2[2] * sz);
        let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
        let t_max = isa.splat(t_max);
        let bound = t_max * det;
        miss = miss
            | (det.lt(zero) & (t_scaled.ge(zero) | t_scaled.lt(bound)))
            | (det.gt(zero) & (t_scaled.le(zero) | t_scaled.gt(bound)));
        let inv_det = isa.splat(1.0) / det;
        let t = t_scaled * inv_det;
        miss = miss | t.ge(t_max) | t.is_nan();
        if !(!miss).any() {
            return None;
        }
        // Reject hits that are not certainly in front of the origin (pbrt-v4's bound).
        let max_z = max3(z0, z1, z2);
        let max_x = max3(p0[0], p1[0], p2[0]);
        let max_y = max3(p0[1], p1[1], p2[1]);
        let delta_z = isa.splat(gamma(3.0)) * max_z;
        let delta_x = isa.splat(gamma(5.0)) * (max_x + max_z);
        let delta_y = isa.splat(gamma(5.0)) * (max_y + max_z);
        let delta_e = isa.splat(2.0)
            * (isa.splat(gamma(2.0)) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = max3(e0, e1, e2);
        let delta_t = isa.splat(3.0)
            * (isa.splat(gamma(3.0)) * max_e * max_z + delta_e * max_z + delta_z * max_e)
            * inv_det.abs();
        let mask = !(miss | t.le(delta_t));
        mask.any().then(|| PackHits {
            mask,
            t,
            b1: e1 * inv_det,
            b2: e2 * inv_det,
        })
    }
}

/// The edge function of transformed vertices `a` and `b` in each lane.
#[inline(always)]
fn edge<F: Lanes>(a: &[F; 3], b: &[F; 3]) -> F {
    a[0] * b[1] - a[1] * b[0]
}

/// The largest magnitude of `a`, `b`, `c` in each lane.
#[inline(always)]
fn max3<F: Lanes>(a: F, b: F, c: F) -> F {
    a.abs().max_or(b.abs()).max_or(c.abs())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::simd::{supported_dispatches, Kernel};
    use proptest::prelude::*;

    /// Each lane's hit as bits of `(t, b1, b2)`.
    type LaneHits = [Option<(u32, u32, u32)>; LANES];

    /// The hits of `ray` on lanes `lo..hi` of `pack`, at a SIMD level.
    struct PackTest<'a> {
        pack: &'a TrianglePack,
        ray: &'a Ray,
        lanes: (usize, usize),
    }

    impl Kernel for PackTest<'_> {
        type Output = LaneHits;

        #[inline(always)]
        fn run<I: Isa>(self, isa: I) -> LaneHits {
            let lanes = isa.range(self.lanes.0, self.lanes.1);
            let hits = PackRay::new(isa, self.ray).intersect(self.pack, lanes, self.ray.t_max);
            std::array::from_fn(|lane| {
                let hit = hits.as_ref().filter(|h| h.mask.bits() & (1 << lane) != 0)?;
                let bits = |v: I::F8| v.lane(lane).to_bits();
                Some((bits(hit.t), bits(hit.b1), bits(hit.b2)))
            })
        }
    }

    /// The hits of `ray` on lanes `lo..hi` of `pack` at every SIMD level the CPU runs,
    /// which must agree bit for bit.
    fn pack_hits(pack: &TrianglePack, ray: &Ray, lo: usize, hi: usize) -> LaneHits {
        let test = || PackTest {
            pack,
            ray,
            lanes: (lo, hi),
        };
        let mut levels = supported_dispatches().map(|d| (d.level(), d.run(test())));
        let (_, first) = levels.next().expect("the baseline level");
        for (level, hits) in levels {
            assert_eq!(hits, first, "{level} against baseline, {ray:?}");
        }
        first
    }

    /// Points in `[-2, 2]³`, half of them on a grid of quarters, so that edge functions are
    /// sometimes exactly zero (the double-precision path).
    fn point() -> impl Strategy<Value = Vec3> {
        prop_oneof![
            prop::array::uniform3(-2.0f32..2.0).prop_map(Vec3::from),
            prop::array::uniform3(-8i32..8).prop_map(|a| Vec3::from(a.map(|x| x as f32 * 0.25))),
        ]
    }

    fn triangle() -> impl Strategy<Value = [Vec3; 3]> {
        prop_oneof![
            [point(), point(), point()],
            // Degenerate: two equal vertices.
            (point(), point()).prop_map(|(a, b)| [a, b, a]),
        ]
    }

    /// Rays from a random origin toward a random point of triangle `aim` of the pack (or
    /// anywhere), with direction components sometimes exactly zero, and random `t_max`.
    fn case() -> impl Strategy<Value = (Vec<[Vec3; 3]>, Ray)> {
        (
            prop::collection::vec(triangle(), 1..=LANES),
            point(),
            (0.0f32..1.0, 0.0f32..1.0, 0usize..LANES),
            point(),
            0usize..4,
            prop_oneof![Just(f32::INFINITY), 0.0f32..6.0],
        )
            .prop_map(|(tris, o, (u, v, aim), elsewhere, zero_axis, t_max)| {
                let [a, b, c] = tris[aim % tris.len()];
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                let target = if zero_axis == 3 {
                    elsewhere
                } else {
                    a + u * (b - a) + v * (c - a)
                };
                let mut d = target - o;
                if zero_axis < 2 {
                    d[zero_axis] = 0.0;
                }
                (
                    tris,
                    Ray {
                        o,
                        d: d.normalize_or(Vec3::Z),
                        t_max,
                    },
                )
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Each lane gives [`WatertightRay::intersect`]'s result bit for bit; padding lanes
        /// and lanes outside the range asked for never hit.
        #[test]
        fn lanes_equal_the_scalar_test((tris, ray) in case(), lo in 0usize..3, hi in 6usize..=LANES) {
            let pack = TrianglePack::new(&tris);
            let hits = pack_hits(&pack, &ray, lo, hi);
            let wr = WatertightRay::new(&ray);
            for (lane, &got) in hits.iter().enumerate() {
                let want = tris.get(lane).filter(|_| (lo..hi).contains(&lane))
                    .and_then(|t| wr.intersect(t, ray.t_max))
                    .map(|(t, b)| (t.to_bits(), b.x.to_bits(), b.y.to_bits()));
                prop_assert_eq!(got, want, "lane {}", lane);
            }
        }

        /// A ray through an edge shared by two triangles (lying on either side of it as seen
        /// along the ray) hits at least one of them.
        #[test]
        fn shared_edges_have_no_gaps(o in point(), s in 0.0f32..1.0, far in point(), near in point(), others in prop::collection::vec(triangle(), 0..6)) {
            let (p, q) = (Vec3::new(-1.0, -1.0, 0.3), Vec3::new(1.0, 1.2, -0.2));
            let origin = o + Vec3::new(0.0, 0.0, 5.0);
            let d = p + s * (q - p) - origin;
            let ray = Ray::new(origin, d.normalize());
            let t1 = [p, q, far + Vec3::new(3.0, -3.0, 0.0)];
            let t2 = [q, p, near + Vec3::new(-3.0, 3.0, 0.0)];
            let side = |x: Vec3| (q - p).cross(x - p).dot(ray.d);
            prop_assume!(side(t1[2]) * side(t2[2]) < 0.0);
            let mut tris = others;
            tris.splice(0..0, [t1, t2]);
            let pack = TrianglePack::new(&tris);
            let hits = pack_hits(&pack, &ray, 0, LANES);
            prop_assert!(hits[0].is_some() || hits[1].is_some());
        }
    }
}
