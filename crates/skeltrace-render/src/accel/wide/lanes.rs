//! Eight `f32` lanes with the few operations the box and triangle tests need: AVX
//! intrinsics when the build targets AVX (`target-cpu=native` on this machine), else plain
//! arrays and loops (any CPU, stable Rust; LLVM vectorizes what it can). Each lane computes
//! exactly what the scalar expression would: IEEE operations, no fused multiply-adds (Rust
//! never contracts `a * b + c`), `max_or`/`min_or` with `maxps`/`minps`'s NaN rule in both.

use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

/// The number of lanes: children per BVH node and triangles per leaf pack.
pub(crate) const LANES: usize = 8;

pub(crate) use imp::{F8, M8};

impl F8 {
    /// The minimum of the lanes where `m` is set, and the first such lane; `None` if no lane
    /// is set.
    #[inline]
    pub fn min_lane(self, m: M8) -> Option<(usize, f32)> {
        let v = self.to_array();
        let mut best: Option<(usize, f32)> = None;
        for i in m.lanes() {
            if best.is_none_or(|(_, t)| v[i] < t) {
                best = Some((i, v[i]));
            }
        }
        best
    }
}

impl std::fmt::Debug for F8 {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.to_array().fmt(f)
    }
}

impl M8 {
    /// Lanes `lo..hi` set.
    #[inline(always)]
    pub fn range(lo: usize, hi: usize) -> Self {
        let index = F8::from_array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        index.ge(F8::splat(lo as f32)) & index.lt(F8::splat(hi as f32))
    }

    /// Whether any lane is set.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.bits() != 0
    }

    /// The indices of the set lanes, in increasing order.
    #[inline(always)]
    pub fn lanes(self) -> SetLanes {
        SetLanes(self.bits())
    }
}

/// The set bits of a lane mask, lowest first.
pub(crate) struct SetLanes(pub u32);

impl Iterator for SetLanes {
    type Item = usize;

    #[inline(always)]
    fn next(&mut self) -> Option<usize> {
        (self.0 != 0).then(|| {
            let i = self.0.trailing_zeros() as usize;
            self.0 &= self.0 - 1;
            i
        })
    }
}

/// AVX: one `__m256` per vector. Every intrinsic used needs only AVX, which this module is
/// compiled for (the `cfg`), so each `unsafe` call below is sound.
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
mod imp {
    use super::{Add, BitAnd, BitOr, Div, Mul, Not, Sub, LANES};
    use std::arch::x86_64::*;

    /// Eight `f32` values.
    #[derive(Clone, Copy)]
    #[repr(transparent)]
    pub(crate) struct F8(__m256);

    /// Eight lane conditions, each all ones (true) or zero (false).
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub(crate) struct M8(__m256);

    impl F8 {
        /// All lanes `x`.
        #[inline(always)]
        pub fn splat(x: f32) -> Self {
            // SAFETY: AVX is enabled (module cfg).
            Self(unsafe { _mm256_set1_ps(x) })
        }

        /// The lanes `a`.
        #[inline(always)]
        pub fn from_array(a: [f32; LANES]) -> Self {
            // SAFETY: AVX is enabled; the load reads the eight floats of `a`.
            Self(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }

        /// The lanes as an array.
        #[inline(always)]
        pub fn to_array(self) -> [f32; LANES] {
            let mut a = [0.0; LANES];
            // SAFETY: AVX is enabled; the store writes the eight floats of `a`.
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
            a
        }

        /// Lane `i`, moved within the register with AVX2: through memory (`to_array()[i]`),
        /// the load of a hit's barycentrics waited on the vector's store, which took a
        /// quarter of the closest-hit time of some builds (eighth session, `perf annotate`).
        #[inline(always)]
        pub fn lane(self, i: usize) -> f32 {
            #[cfg(target_feature = "avx2")]
            {
                debug_assert!(i < LANES);
                // SAFETY: AVX2 is enabled (cfg); the index is reduced to a lane.
                unsafe {
                    let index = _mm256_set1_epi32((i % LANES) as i32);
                    _mm256_cvtss_f32(_mm256_permutevar8x32_ps(self.0, index))
                }
            }
            #[cfg(not(target_feature = "avx2"))]
            {
                self.to_array()[i]
            }
        }

        /// Lane-wise absolute value.
        #[inline(always)]
        pub fn abs(self) -> Self {
            // SAFETY: AVX is enabled (module cfg).
            Self(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
        }

        /// Lane-wise `self` where it is greater than `o`, else `o`: a NaN in `self` gives
        /// `o` (`maxps`'s rule).
        #[inline(always)]
        pub fn max_or(self, o: Self) -> Self {
            // SAFETY: AVX is enabled (module cfg).
            Self(unsafe { _mm256_max_ps(self.0, o.0) })
        }

        /// Lane-wise `self` where it is less than `o`, else `o`: a NaN in `self` gives `o`.
        #[inline(always)]
        pub fn min_or(self, o: Self) -> Self {
            // SAFETY: AVX is enabled (module cfg).
            Self(unsafe { _mm256_min_ps(self.0, o.0) })
        }

        #[inline(always)]
        fn cmp<const P: i32>(self, o: Self) -> M8 {
            // SAFETY: AVX is enabled (module cfg).
            M8(unsafe { _mm256_cmp_ps::<P>(self.0, o.0) })
        }

        /// Lanes `<`.
        #[inline(always)]
        pub fn lt(self, o: Self) -> M8 {
            self.cmp::<_CMP_LT_OQ>(o)
        }

        /// Lanes `<=`.
        #[inline(always)]
        pub fn le(self, o: Self) -> M8 {
            self.cmp::<_CMP_LE_OQ>(o)
        }

        /// Lanes `>`.
        #[inline(always)]
        pub fn gt(self, o: Self) -> M8 {
            self.cmp::<_CMP_GT_OQ>(o)
        }

        /// Lanes `>=`.
        #[inline(always)]
        pub fn ge(self, o: Self) -> M8 {
            self.cmp::<_CMP_GE_OQ>(o)
        }

        /// Lanes `==`.
        #[inline(always)]
        pub fn eq(self, o: Self) -> M8 {
            self.cmp::<_CMP_EQ_OQ>(o)
        }

        /// Lanes that are NaN.
        #[inline(always)]
        pub fn is_nan(self) -> M8 {
            self.cmp::<_CMP_UNORD_Q>(self)
        }
    }

    impl M8 {
        /// One bit per lane, lane 0 in bit 0.
        #[inline(always)]
        pub fn bits(self) -> u32 {
            // SAFETY: AVX is enabled (module cfg).
            unsafe { _mm256_movemask_ps(self.0) as u32 }
        }
    }

    /// Lane-wise operators as one intrinsic each.
    macro_rules! op {
        ($ty:ident, $trait:ident, $fn:ident, $intrinsic:ident) => {
            impl $trait for $ty {
                type Output = $ty;
                #[inline(always)]
                fn $fn(self, o: $ty) -> $ty {
                    // SAFETY: AVX is enabled (module cfg).
                    $ty(unsafe { $intrinsic(self.0, o.0) })
                }
            }
        };
    }
    op!(F8, Add, add, _mm256_add_ps);
    op!(F8, Sub, sub, _mm256_sub_ps);
    op!(F8, Mul, mul, _mm256_mul_ps);
    op!(F8, Div, div, _mm256_div_ps);
    op!(M8, BitAnd, bitand, _mm256_and_ps);
    op!(M8, BitOr, bitor, _mm256_or_ps);

    impl Not for M8 {
        type Output = M8;
        #[inline(always)]
        fn not(self) -> M8 {
            // SAFETY: AVX is enabled (module cfg).
            M8(unsafe { _mm256_xor_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) })
        }
    }
}

/// Portable: plain arrays and loops that LLVM vectorizes where it can.
#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
mod imp {
    use super::{Add, BitAnd, BitOr, Div, Mul, Not, Sub, LANES};

    /// Eight `f32` values.
    #[derive(Clone, Copy)]
    #[repr(C, align(32))]
    pub(crate) struct F8([f32; LANES]);

    /// Eight lane conditions, each all ones (true) or zero (false), as vector compares give
    /// them.
    #[derive(Clone, Copy, Debug)]
    #[repr(C, align(32))]
    pub(crate) struct M8([u32; LANES]);

    impl F8 {
        /// All lanes `x`.
        #[inline(always)]
        pub fn splat(x: f32) -> Self {
            Self([x; LANES])
        }

        /// The lanes `a`.
        #[inline(always)]
        pub fn from_array(a: [f32; LANES]) -> Self {
            Self(a)
        }

        /// The lanes as an array.
        #[inline(always)]
        pub fn to_array(self) -> [f32; LANES] {
            self.0
        }

        /// Lane `i`.
        #[inline(always)]
        pub fn lane(self, i: usize) -> f32 {
            self.0[i]
        }

        /// `f` of each pair of lanes.
        #[inline(always)]
        fn zip(self, o: Self, f: impl Fn(f32, f32) -> f32) -> Self {
            let mut r = self.0;
            for (x, y) in r.iter_mut().zip(o.0) {
                *x = f(*x, y);
            }
            Self(r)
        }

        /// Lane-wise condition `f`.
        #[inline(always)]
        fn test(self, o: Self, f: impl Fn(f32, f32) -> bool) -> M8 {
            let mut r = [0u32; LANES];
            for ((m, x), y) in r.iter_mut().zip(self.0).zip(o.0) {
                *m = if f(x, y) { u32::MAX } else { 0 };
            }
            M8(r)
        }

        /// Lane-wise absolute value.
        #[inline(always)]
        pub fn abs(self) -> Self {
            self.zip(self, |a, _| a.abs())
        }

        /// Lane-wise `self` where it is greater than `o`, else `o`: a NaN in `self` gives
        /// `o` (`maxps`'s rule).
        #[inline(always)]
        pub fn max_or(self, o: Self) -> Self {
            self.zip(o, |a, b| if a > b { a } else { b })
        }

        /// Lane-wise `self` where it is less than `o`, else `o`: a NaN in `self` gives `o`.
        #[inline(always)]
        pub fn min_or(self, o: Self) -> Self {
            self.zip(o, |a, b| if a < b { a } else { b })
        }

        /// Lanes `<`.
        #[inline(always)]
        pub fn lt(self, o: Self) -> M8 {
            self.test(o, |a, b| a < b)
        }

        /// Lanes `<=`.
        #[inline(always)]
        pub fn le(self, o: Self) -> M8 {
            self.test(o, |a, b| a <= b)
        }

        /// Lanes `>`.
        #[inline(always)]
        pub fn gt(self, o: Self) -> M8 {
            self.test(o, |a, b| a > b)
        }

        /// Lanes `>=`.
        #[inline(always)]
        pub fn ge(self, o: Self) -> M8 {
            self.test(o, |a, b| a >= b)
        }

        /// Lanes `==`.
        #[inline(always)]
        pub fn eq(self, o: Self) -> M8 {
            self.test(o, |a, b| a == b)
        }

        /// Lanes that are NaN.
        #[inline(always)]
        pub fn is_nan(self) -> M8 {
            self.test(self, |a, b| a != b)
        }
    }

    impl M8 {
        /// One bit per lane, lane 0 in bit 0.
        #[inline(always)]
        pub fn bits(self) -> u32 {
            let mut b = 0;
            for (i, m) in self.0.iter().enumerate() {
                b |= (m >> 31) << i;
            }
            b
        }
    }

    /// Lane-wise arithmetic operators on [`F8`].
    macro_rules! lane_op {
        ($trait:ident, $fn:ident, $op:tt) => {
            impl $trait for F8 {
                type Output = F8;
                #[inline(always)]
                fn $fn(self, o: F8) -> F8 {
                    self.zip(o, |a, b| a $op b)
                }
            }
        };
    }
    lane_op!(Add, add, +);
    lane_op!(Sub, sub, -);
    lane_op!(Mul, mul, *);
    lane_op!(Div, div, /);

    /// Lane-wise logical operators on [`M8`].
    macro_rules! mask_op {
        ($trait:ident, $fn:ident, $op:tt) => {
            impl $trait for M8 {
                type Output = M8;
                #[inline(always)]
                fn $fn(self, o: M8) -> M8 {
                    let mut r = self.0;
                    for (x, y) in r.iter_mut().zip(o.0) {
                        *x $op y;
                    }
                    M8(r)
                }
            }
        };
    }
    mask_op!(BitAnd, bitand, &=);
    mask_op!(BitOr, bitor, |=);

    impl Not for M8 {
        type Output = M8;
        #[inline(always)]
        fn not(self) -> M8 {
            M8(self.0.map(|m| !m))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn lanes() -> impl Strategy<Value = [f32; LANES]> {
        prop::array::uniform8(prop_oneof![
            -10.0f32..10.0,
            Just(0.0),
            Just(-0.0),
            Just(f32::NAN),
            Just(f32::INFINITY),
            Just(f32::NEG_INFINITY)
        ])
    }

    /// Bit pattern equality, so that NaN lanes compare equal and ±0 differ.
    fn same(a: F8, b: [f32; LANES]) -> bool {
        a.to_array()
            .iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    proptest! {
        /// Each lane operation is the scalar operation on that lane.
        #[test]
        fn lanes_compute_the_scalar_results(a in lanes(), b in lanes()) {
            let (x, y) = (F8::from_array(a), F8::from_array(b));
            for (i, v) in a.iter().enumerate() {
                prop_assert_eq!(x.lane(i).to_bits(), v.to_bits(), "lane {}", i);
            }
            let each = |f: &dyn Fn(f32, f32) -> f32| std::array::from_fn(|i| f(a[i], b[i]));
            prop_assert!(same(x + y, each(&|p, q| p + q)));
            prop_assert!(same(x - y, each(&|p, q| p - q)));
            prop_assert!(same(x * y, each(&|p, q| p * q)));
            prop_assert!(same(x / y, each(&|p, q| p / q)));
            prop_assert!(same(x.abs(), each(&|p, _| p.abs())));
            let max = each(&|p, q| if p > q { p } else { q });
            prop_assert!(same(x.max_or(y), max));
            let min = each(&|p, q| if p < q { p } else { q });
            prop_assert!(same(x.min_or(y), min));
            let bits = |f: &dyn Fn(f32, f32) -> bool| {
                (0..LANES).filter(|&i| f(a[i], b[i])).map(|i| 1 << i).sum::<u32>()
            };
            prop_assert_eq!(x.lt(y).bits(), bits(&|p, q| p < q));
            prop_assert_eq!(x.le(y).bits(), bits(&|p, q| p <= q));
            prop_assert_eq!(x.gt(y).bits(), bits(&|p, q| p > q));
            prop_assert_eq!(x.ge(y).bits(), bits(&|p, q| p >= q));
            prop_assert_eq!(x.eq(y).bits(), bits(&|p, q| p == q));
            prop_assert_eq!(x.is_nan().bits(), bits(&|p, _| p.is_nan()));
            let (m, n) = (x.lt(y), x.is_nan());
            prop_assert_eq!((m & n).bits(), m.bits() & n.bits());
            prop_assert_eq!((m | n).bits(), m.bits() | n.bits());
            prop_assert_eq!((!m).bits(), !m.bits() & 0xff);
            let (lo, hi) = (a[0].abs() as usize % 9, b[0].abs() as usize % 9);
            let range = (lo..hi).map(|i| 1 << i).sum::<u32>();
            prop_assert_eq!(M8::range(lo, hi).bits(), range);
            prop_assert_eq!(m.lanes().collect::<Vec<_>>(), (0..LANES).filter(|&i| a[i] < b[i]).collect::<Vec<_>>());
            // The smallest set lane, the lowest index among equals (set lanes are not NaN).
            let want = (0..LANES)
                .filter(|&i| a[i] < b[i])
                .min_by(|&i, &j| a[i].partial_cmp(&a[j]).unwrap().then(i.cmp(&j)));
            prop_assert_eq!(x.min_lane(m).map(|(i, _)| i), want);
            prop_assert!(want.is_none_or(|i| x.min_lane(m).unwrap().1.to_bits() == a[i].to_bits()));
        }
    }
}
