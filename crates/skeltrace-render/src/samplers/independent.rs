//! Mitsuba 3's `independent` sampler: uniform, independent numbers from PCG32.

use crate::sampler::Sampler;

/// O'Neill's PCG32 (XSH-RR output on a 64-bit LCG), the generator Mitsuba and pbrt use.
#[derive(Clone, Debug)]
pub struct Pcg32 {
    state: u64,
    inc: u64,
}

const PCG32_MULT: u64 = 0x5851_f42d_4c95_7f2d;

impl Pcg32 {
    /// The generator for initial state `init_state` on stream `stream` (streams with
    /// different selectors are distinct sequences), seeded as in the PCG reference code.
    pub fn new(init_state: u64, stream: u64) -> Self {
        let mut rng = Self {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(init_state);
        rng.next_u32();
        rng
    }

    /// The next 32 uniform bits.
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old.wrapping_mul(PCG32_MULT).wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// A uniform float in `[0, 1)`: 23 random mantissa bits under exponent 0, minus one,
    /// so that every value is exactly representable and 1 is never returned.
    #[inline]
    pub fn next_f32(&mut self) -> f32 {
        f32::from_bits((self.next_u32() >> 9) | 0x3f80_0000) - 1.0
    }
}

/// SplitMix64's finaliser: a bijective 64-bit mix, used to derive stream seeds.
pub(crate) fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The `independent` sampler: every number is uniform and independent of the others.
///
/// Each camera sample has its own PCG32 stream, keyed by `(seed, pixel, sample index)`, so an
/// image depends only on the seed: not on the number of threads, the tile order, or how the
/// samples are split into progressive passes.
#[derive(Clone, Debug)]
pub struct IndependentSampler {
    rng: Pcg32,
}

impl IndependentSampler {
    /// The stream of sample `sample_index` of pixel `pixel_index` for render seed `seed`.
    pub fn for_sample(seed: u64, pixel_index: u64, sample_index: u64) -> Self {
        let init_state = mix64(seed ^ mix64(sample_index.wrapping_add(0x9e37_79b9_7f4a_7c15)));
        let stream = mix64(pixel_index ^ mix64(seed.rotate_left(32)));
        Self {
            rng: Pcg32::new(init_state, stream),
        }
    }
}

impl Sampler for IndependentSampler {
    #[inline]
    fn next_1d(&mut self) -> f32 {
        self.rng.next_f32()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference output of the PCG distribution's `pcg32-demo` for seed 42, stream 54.
    #[test]
    fn pcg32_matches_the_reference_implementation() {
        let mut rng = Pcg32::new(42, 54);
        let got: Vec<u32> = (0..6).map(|_| rng.next_u32()).collect();
        assert_eq!(
            got,
            [0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293, 0xbfa4784b, 0xcbed606e]
        );
    }

    /// Pearson's chi-square of `n` draws over `bins` equal bins of `[0, 1)`.
    fn chi_square(values: impl Iterator<Item = f32>, bins: usize) -> (f64, usize) {
        let mut counts = vec![0usize; bins];
        let mut n = 0;
        for v in values {
            assert!((0.0..1.0).contains(&v), "{v} outside [0, 1)");
            counts[(v * bins as f32) as usize] += 1;
            n += 1;
        }
        let expected = n as f64 / bins as f64;
        let chi2 = counts
            .iter()
            .map(|&c| (c as f64 - expected).powi(2) / expected)
            .sum();
        (chi2, bins - 1)
    }

    /// Chi-square with `dof` degrees of freedom: mean dof, variance 2·dof. Six standard
    /// deviations is a false-alarm rate below 1e-8 (seeded anyway).
    fn assert_uniform(chi2: f64, dof: usize) {
        let z = (chi2 - dof as f64) / (2.0 * dof as f64).sqrt();
        assert!(z.abs() < 6.0, "chi2 = {chi2} for {dof} dof (z = {z})");
    }

    #[test]
    fn one_stream_is_uniform() {
        let mut s = IndependentSampler::for_sample(7, 3, 0);
        let (chi2, dof) = chi_square((0..200_000).map(|_| s.next_1d()), 100);
        assert_uniform(chi2, dof);
    }

    /// The first number of many neighbouring streams (adjacent pixels and sample indices)
    /// must be uniform too: badly mixed stream seeds show up here as strong clustering.
    #[test]
    fn first_draws_across_streams_are_uniform() {
        let firsts = (0..400u64)
            .flat_map(|p| (0..250u64).map(move |i| (p, i)))
            .map(|(p, i)| IndependentSampler::for_sample(1, p, i).next_1d());
        let (chi2, dof) = chi_square(firsts, 100);
        assert_uniform(chi2, dof);
    }

    /// Pairs (first draw of pixel p, first draw of pixel p+1) fill the unit square uniformly.
    #[test]
    fn adjacent_pixels_are_independent() {
        let pairs = (0..100_000u64).map(|p| {
            let a = IndependentSampler::for_sample(0, p, 0).next_1d();
            let b = IndependentSampler::for_sample(0, p + 1, 0).next_1d();
            ((a * 10.0) as usize * 10 + (b * 10.0) as usize) as f32 / 100.0 + 1e-4
        });
        let (chi2, dof) = chi_square(pairs, 100);
        assert_uniform(chi2, dof);
    }

    #[test]
    fn streams_are_deterministic_and_distinct() {
        let draw = |seed, p, i| {
            let mut s = IndependentSampler::for_sample(seed, p, i);
            (0..8).map(|_| s.next_1d().to_bits()).collect::<Vec<_>>()
        };
        assert_eq!(draw(5, 10, 2), draw(5, 10, 2));
        assert_ne!(draw(5, 10, 2), draw(6, 10, 2));
        assert_ne!(draw(5, 10, 2), draw(5, 11, 2));
        assert_ne!(draw(5, 10, 2), draw(5, 10, 3));
    }
}
