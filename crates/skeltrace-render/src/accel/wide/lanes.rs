//! Eight `f32` lanes with the few operations the box and triangle tests need, for each
//! instruction set the wide BVH is compiled for ([`Isa`]): [`Portable`], plain arrays and
//! loops that LLVM vectorizes with whatever the function is compiled for (SSE4.2 in the
//! default build), and `Avx2`, one AVX register per vector. Each lane computes exactly what
//! the scalar expression would, on every instruction set: IEEE operations, no fused
//! multiply-adds (Rust never contracts `a * b + c`, whatever the target features),
//! `max_or`/`min_or` with `maxps`/`minps`'s NaN rule in both.
//!
//! Nodes and packs store lanes as [`Row`]s, whatever instruction set reads them, so that one
//! tree serves every level of [`SimdLevel`](crate::accel::SimdLevel).

use std::fmt::Debug;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Not, Sub};

/// The number of lanes: children per BVH node and triangles per leaf pack.
pub(crate) const LANES: usize = 8;

/// Eight `f32` in memory, aligned as one AVX register, as nodes and packs hold them.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub(crate) struct Row(pub [f32; LANES]);

/// An instruction set for eight lanes, as a token: a value is a proof that the CPU runs the
/// set, so the lanes it makes ([`Isa::splat`], [`Isa::load`]) are sound to compute with.
/// Code generic over it runs fast only when inlined into a function compiled for the set
/// (`accel::simd`'s dispatch), hence `#[inline(always)]` on everything it calls.
pub(crate) trait Isa: Copy + Send + Sync + 'static {
    /// Eight lanes.
    type F8: Lanes<Mask = Self::M8>;
    /// Eight lane conditions.
    type M8: Mask;

    /// All lanes `x`.
    fn splat(self, x: f32) -> Self::F8;

    /// The lanes of `row`.
    fn load(self, row: &Row) -> Self::F8;

    /// The lanes `a`.
    #[inline(always)]
    fn load_array(self, a: [f32; LANES]) -> Self::F8 {
        self.load(&Row(a))
    }

    /// Lanes `lo..hi` set.
    #[inline(always)]
    fn range(self, lo: usize, hi: usize) -> Self::M8 {
        let index = self.load_array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        index.ge(self.splat(lo as f32)) & index.lt(self.splat(hi as f32))
    }
}

/// Eight `f32` values and their lane-wise operations.
pub(crate) trait Lanes:
    Copy + Debug + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// The lane conditions of comparisons.
    type Mask: Mask;

    /// The lanes as an array.
    fn to_array(self) -> [f32; LANES];

    /// Lane `i`.
    fn lane(self, i: usize) -> f32;

    /// Lane-wise absolute value.
    fn abs(self) -> Self;

    /// Lane-wise `self` where it is greater than `o`, else `o`: a NaN in `self` gives `o`
    /// (`maxps`'s rule).
    fn max_or(self, o: Self) -> Self;

    /// Lane-wise `self` where it is less than `o`, else `o`: a NaN in `self` gives `o`.
    fn min_or(self, o: Self) -> Self;

    /// Lanes `<`.
    fn lt(self, o: Self) -> Self::Mask;

    /// Lanes `<=`.
    fn le(self, o: Self) -> Self::Mask;

    /// Lanes `>`.
    fn gt(self, o: Self) -> Self::Mask;

    /// Lanes `>=`.
    fn ge(self, o: Self) -> Self::Mask;

    /// Lanes `==`.
    fn eq(self, o: Self) -> Self::Mask;

    /// Lanes that are NaN.
    fn is_nan(self) -> Self::Mask;

    /// The minimum of the lanes where `m` is set, and the first such lane; `None` if no
    /// lane is set.
    #[inline(always)]
    fn min_lane(self, m: Self::Mask) -> Option<(usize, f32)> {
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

/// Eight lane conditions and their logic.
pub(crate) trait Mask:
    Copy + Debug + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self>
{
    /// One bit per lane, lane 0 in bit 0.
    fn bits(self) -> u32;

    /// Whether any lane is set.
    #[inline(always)]
    fn any(self) -> bool {
        self.bits() != 0
    }

    /// The indices of the set lanes, in increasing order.
    #[inline(always)]
    fn lanes(self) -> SetLanes {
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

pub(crate) use portable::Portable;
#[cfg(target_arch = "x86_64")]
pub(crate) use x86::Avx2;

/// Plain arrays and loops, for any CPU.
mod portable {
    use super::{Add, BitAnd, BitOr, Div, Isa, Lanes, Mask, Mul, Not, Row, Sub, LANES};

    /// The instruction set of the build's target (SSE4.2 by default), through LLVM's
    /// vectorizer; always available.
    #[derive(Clone, Copy, Debug, Default)]
    pub(crate) struct Portable;

    /// Eight `f32` values.
    #[derive(Clone, Copy, Debug)]
    #[repr(C, align(32))]
    pub(crate) struct F8([f32; LANES]);

    /// Eight lane conditions, each all ones (true) or zero (false), as vector compares give
    /// them.
    #[derive(Clone, Copy, Debug)]
    #[repr(C, align(32))]
    pub(crate) struct M8([u32; LANES]);

    impl Isa for Portable {
        type F8 = F8;
        type M8 = M8;

        #[inline(always)]
        fn splat(self, x: f32) -> F8 {
            F8([x; LANES])
        }

        #[inline(always)]
        fn load(self, row: &Row) -> F8 {
            F8(row.0)
        }
    }

    impl F8 {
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
    }

    impl Lanes for F8 {
        type Mask = M8;

        #[inline(always)]
        fn to_array(self) -> [f32; LANES] {
            self.0
        }

        #[inline(always)]
        fn lane(self, i: usize) -> f32 {
            self.0[i]
        }

        #[inline(always)]
        fn abs(self) -> Self {
            self.zip(self, |a, _| a.abs())
        }

        #[inline(always)]
        fn max_or(self, o: Self) -> Self {
            self.zip(o, |a, b| if a > b { a } else { b })
        }

        #[inline(always)]
        fn min_or(self, o: Self) -> Self {
            self.zip(o, |a, b| if a < b { a } else { b })
        }

        #[inline(always)]
        fn lt(self, o: Self) -> M8 {
            self.test(o, |a, b| a < b)
        }

        #[inline(always)]
        fn le(self, o: Self) -> M8 {
            self.test(o, |a, b| a <= b)
        }

        #[inline(always)]
        fn gt(self, o: Self) -> M8 {
            self.test(o, |a, b| a > b)
        }

        #[inline(always)]
        fn ge(self, o: Self) -> M8 {
            self.test(o, |a, b| a >= b)
        }

        #[inline(always)]
        fn eq(self, o: Self) -> M8 {
            self.test(o, |a, b| a == b)
        }

        #[inline(always)]
        fn is_nan(self) -> M8 {
            self.test(self, |a, b| a != b)
        }
    }

    impl Mask for M8 {
        #[inline(always)]
        fn bits(self) -> u32 {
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

/// AVX2: one `__m256` per vector, each operation one intrinsic.
///
/// Soundness: an [`F8`] or [`M8`] is only made by an [`Avx2`] token, and a token only
/// exists on a CPU with AVX2 ([`Avx2::detect`], or the promise of
/// [`Avx2::new_unchecked`]'s caller), so every intrinsic below runs where it is supported.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::{Add, BitAnd, BitOr, Div, Isa, Lanes, Mask, Mul, Not, Row, Sub, LANES};
    use std::arch::x86_64::*;

    /// AVX2 (the AVX-512 level uses it too: eight lanes fill an AVX register).
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Avx2(());

    impl Avx2 {
        /// The token, if the CPU has AVX2 (for tests: the dispatch makes tokens).
        #[cfg(test)]
        pub(crate) fn detect() -> Option<Self> {
            is_x86_feature_detected!("avx2").then_some(Self(()))
        }

        /// The token, unchecked.
        ///
        /// # Safety
        /// The CPU must have AVX2.
        #[inline(always)]
        pub(crate) unsafe fn new_unchecked() -> Self {
            Self(())
        }
    }

    /// Eight `f32` values.
    #[derive(Clone, Copy)]
    #[repr(transparent)]
    pub(crate) struct F8(__m256);

    /// Eight lane conditions, each all ones (true) or zero (false).
    #[derive(Clone, Copy, Debug)]
    #[repr(transparent)]
    pub(crate) struct M8(__m256);

    impl std::fmt::Debug for F8 {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            self.to_array().fmt(f)
        }
    }

    impl Isa for Avx2 {
        type F8 = F8;
        type M8 = M8;

        #[inline(always)]
        fn splat(self, x: f32) -> F8 {
            // SAFETY: the token proves AVX2 (module doc).
            F8(unsafe { _mm256_set1_ps(x) })
        }

        #[inline(always)]
        fn load(self, row: &Row) -> F8 {
            // SAFETY: AVX2 (module doc); `row` is eight floats aligned to 32 bytes.
            F8(unsafe { _mm256_load_ps(row.0.as_ptr()) })
        }
    }

    impl F8 {
        #[inline(always)]
        fn cmp<const P: i32>(self, o: Self) -> M8 {
            // SAFETY: AVX2 (module doc).
            M8(unsafe { _mm256_cmp_ps::<P>(self.0, o.0) })
        }
    }

    impl Lanes for F8 {
        type Mask = M8;

        #[inline(always)]
        fn to_array(self) -> [f32; LANES] {
            let mut a = [0.0; LANES];
            // SAFETY: AVX2 (module doc); the store writes the eight floats of `a`.
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
            a
        }

        /// Lane `i`, moved within the register: through memory (`to_array()[i]`), the load
        /// of a hit's barycentrics waited on the vector's store, which took a quarter of the
        /// closest-hit time of some builds (eighth session, `perf annotate`).
        #[inline(always)]
        fn lane(self, i: usize) -> f32 {
            debug_assert!(i < LANES);
            // SAFETY: AVX2 (module doc); the index is reduced to a lane.
            unsafe {
                let index = _mm256_set1_epi32((i % LANES) as i32);
                _mm256_cvtss_f32(_mm256_permutevar8x32_ps(self.0, index))
            }
        }

        #[inline(always)]
        fn abs(self) -> Self {
            // SAFETY: AVX2 (module doc).
            Self(unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0) })
        }

        #[inline(always)]
        fn max_or(self, o: Self) -> Self {
            // SAFETY: AVX2 (module doc).
            Self(unsafe { _mm256_max_ps(self.0, o.0) })
        }

        #[inline(always)]
        fn min_or(self, o: Self) -> Self {
            // SAFETY: AVX2 (module doc).
            Self(unsafe { _mm256_min_ps(self.0, o.0) })
        }

        #[inline(always)]
        fn lt(self, o: Self) -> M8 {
            self.cmp::<_CMP_LT_OQ>(o)
        }

        #[inline(always)]
        fn le(self, o: Self) -> M8 {
            self.cmp::<_CMP_LE_OQ>(o)
        }

        #[inline(always)]
        fn gt(self, o: Self) -> M8 {
            self.cmp::<_CMP_GT_OQ>(o)
        }

        #[inline(always)]
        fn ge(self, o: Self) -> M8 {
            self.cmp::<_CMP_GE_OQ>(o)
        }

        #[inline(always)]
        fn eq(self, o: Self) -> M8 {
            self.cmp::<_CMP_EQ_OQ>(o)
        }

        #[inline(always)]
        fn is_nan(self) -> M8 {
            self.cmp::<_CMP_UNORD_Q>(self)
        }
    }

    impl Mask for M8 {
        #[inline(always)]
        fn bits(self) -> u32 {
            // SAFETY: AVX2 (module doc).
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
                    // SAFETY: AVX2 (module doc).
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
            // SAFETY: AVX2 (module doc).
            M8(unsafe { _mm256_xor_ps(self.0, _mm256_castsi256_ps(_mm256_set1_epi32(-1))) })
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
    fn same(a: impl Lanes, b: [f32; LANES]) -> bool {
        a.to_array()
            .iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    /// Each lane operation of `isa` is the scalar operation on that lane.
    fn check<I: Isa>(isa: I, a: [f32; LANES], b: [f32; LANES]) -> Result<(), TestCaseError> {
        let (x, y) = (isa.load_array(a), isa.load_array(b));
        for (i, v) in a.iter().enumerate() {
            prop_assert_eq!(x.lane(i).to_bits(), v.to_bits(), "lane {}", i);
        }
        prop_assert!(same(isa.load(&Row(a)), a));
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
            (0..LANES)
                .filter(|&i| f(a[i], b[i]))
                .map(|i| 1 << i)
                .sum::<u32>()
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
        prop_assert_eq!(isa.range(lo, hi).bits(), range);
        let set: Vec<usize> = (0..LANES).filter(|&i| a[i] < b[i]).collect();
        prop_assert_eq!(m.lanes().collect::<Vec<_>>(), set);
        // The smallest set lane, the lowest index among equals (set lanes are not NaN).
        let want = (0..LANES)
            .filter(|&i| a[i] < b[i])
            .min_by(|&i, &j| a[i].partial_cmp(&a[j]).unwrap().then(i.cmp(&j)));
        prop_assert_eq!(x.min_lane(m).map(|(i, _)| i), want);
        prop_assert!(want.is_none_or(|i| x.min_lane(m).unwrap().1.to_bits() == a[i].to_bits()));
        Ok(())
    }

    proptest! {
        /// Every instruction set the CPU has computes each lane as the scalar operation.
        #[test]
        fn lanes_compute_the_scalar_results(a in lanes(), b in lanes()) {
            check(Portable, a, b)?;
            #[cfg(target_arch = "x86_64")]
            if let Some(avx2) = Avx2::detect() {
                check(avx2, a, b)?;
            }
        }
    }
}
