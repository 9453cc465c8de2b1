//! The setup of a packet's rays for traversal, computed for all of them at once.
//!
//! On a small tree the setup is a large part of a query: the inverse direction and the
//! watertight test's shear take four divisions, and the dominant axis, the permutation and
//! the box planes' order a few dozen scalar instructions. Laid out by component, the
//! packet's rays go through the same operations in vector lanes, each lane with the bits
//! of [`PreparedRay::new`].

use super::lanes::Isa;
use super::traverse::{BoxRay, PreparedRay};
use super::WideAccel;
use crate::accel::triangle::WatertightSetup;
use crate::accel::wide::pack::PackRay;
use crate::accel::PACKET;
use crate::math::{Ray, Vec3};

/// The per-ray numbers of up to [`PACKET`] rays, by component.
pub(crate) struct PacketSetup {
    /// `1 / d`, by axis.
    inv_d: [[f32; PACKET]; 3],
    /// The watertight test's dominant axis, permuted origin and shear.
    kz: [u8; PACKET],
    o: [[f32; PACKET]; 3],
    shear: [[f32; PACKET]; 3],
    /// Whether the ray's origin and direction are finite (else it hits no triangle).
    traceable: [bool; PACKET],
}

impl PacketSetup {
    /// The setup of `rays` (at most [`PACKET`]).
    #[inline(always)]
    pub fn new(rays: &[Ray]) -> Self {
        debug_assert!(rays.len() <= PACKET);
        // By component, padded with a harmless ray, so that the loop below has a fixed trip
        // count and runs in vector lanes.
        let mut o = [[0.0f32; PACKET]; 3];
        let mut d = [[1.0f32; PACKET]; 3];
        let mut setup = Self {
            inv_d: [[0.0; PACKET]; 3],
            kz: [0; PACKET],
            o: [[0.0; PACKET]; 3],
            shear: [[0.0; PACKET]; 3],
            traceable: [false; PACKET],
        };
        for (i, ray) in rays.iter().enumerate() {
            for a in 0..3 {
                o[a][i] = ray.o[a];
                d[a][i] = ray.d[a];
            }
            setup.traceable[i] = WideAccel::traceable(ray);
        }
        for i in 0..PACKET {
            let (oi, di) = ([o[0][i], o[1][i], o[2][i]], [d[0][i], d[1][i], d[2][i]]);
            let w = WatertightSetup::new(oi, di);
            setup.kz[i] = w.kz;
            for (a, &da) in di.iter().enumerate() {
                setup.inv_d[a][i] = 1.0 / da;
                setup.o[a][i] = w.o[a];
                setup.shear[a][i] = w.shear[a];
            }
        }
        setup
    }

    /// Whether ray `i` can hit a triangle (`WideAccel::traceable`).
    #[inline(always)]
    pub fn traceable(&self, i: usize) -> bool {
        self.traceable[i]
    }

    /// Ray `i` (which is `ray`) prepared for traversal with the lanes of `isa`.
    #[inline(always)]
    pub fn prepared<I: Isa>(&self, isa: I, i: usize, ray: &Ray) -> PreparedRay<I> {
        let inv = Vec3::new(self.inv_d[0][i], self.inv_d[1][i], self.inv_d[2][i]);
        let w = WatertightSetup {
            kz: self.kz[i],
            o: [self.o[0][i], self.o[1][i], self.o[2][i]],
            shear: [self.shear[0][i], self.shear[1][i], self.shear[2][i]],
        };
        PreparedRay {
            boxes: BoxRay::from_inverse(isa, ray, inv),
            tri: PackRay::from_setup(isa, &w),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::simd::{supported_dispatches, Kernel};
    use proptest::prelude::*;

    /// Components that are sometimes zeros of either sign, infinite or NaN.
    fn component() -> impl Strategy<Value = f32> {
        prop_oneof![
            6 => -4.0f32..4.0,
            1 => Just(0.0f32),
            1 => Just(-0.0f32),
            1 => Just(f32::INFINITY),
            1 => Just(f32::NAN),
        ]
    }

    fn ray() -> impl Strategy<Value = Ray> {
        (
            prop::array::uniform3(component()),
            prop::array::uniform3(component()),
        )
            .prop_map(|(o, d)| Ray {
                o: Vec3::from_array(o),
                d: Vec3::from_array(d),
                t_max: f32::INFINITY,
            })
    }

    /// Everything a prepared ray holds, as bits.
    fn bits<I: Isa>(p: &PreparedRay<I>) -> Vec<u32> {
        [p.boxes.fingerprint(), p.tri.fingerprint()].concat()
    }

    /// Each ray of a packet prepared together and alone, as bits, and whether it is
    /// traceable, at a SIMD level.
    struct Setups<'a>(&'a [Ray]);

    impl Kernel for Setups<'_> {
        type Output = Vec<(Vec<u32>, Vec<u32>, bool)>;

        #[inline(always)]
        fn run<I: Isa>(self, isa: I) -> Self::Output {
            let setup = PacketSetup::new(self.0);
            let each = self.0.iter().enumerate();
            each.map(|(i, ray)| {
                let together = bits(&setup.prepared(isa, i, ray));
                (
                    together,
                    bits(&PreparedRay::new(isa, ray)),
                    setup.traceable(i),
                )
            })
            .collect()
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(500))]

        /// Each ray of a packet is prepared with the bits of preparing it alone, and is
        /// traceable exactly when its origin and direction are finite, with the same bits at
        /// every SIMD level the CPU runs.
        #[test]
        fn a_packet_prepares_each_ray_as_alone(rays in prop::collection::vec(ray(), 1..=PACKET)) {
            let mut levels = supported_dispatches().map(|d| (d.level(), d.run(Setups(&rays))));
            let (_, first) = levels.next().expect("the baseline level");
            for (ray, (together, alone, traceable)) in rays.iter().zip(&first) {
                prop_assert_eq!(together, alone);
                prop_assert_eq!(*traceable, ray.o.is_finite() && ray.d.is_finite());
            }
            for (level, setups) in levels {
                prop_assert_eq!(&setups, &first, "{} against baseline", level);
            }
        }
    }
}
