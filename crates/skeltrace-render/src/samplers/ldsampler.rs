//! Mitsuba 3's `ldsampler`: a scrambled (0, 2)-sequence in base 2 (van der Corput and
//! Sobol's second dimension), randomised per pixel and dimension by a hashed Owen scramble
//! (Mitsuba uses a digital shift; the nested scramble has the same strata and, at 16 spp on
//! `tests/data/samplers/mitchell.xml`, the same error as Mitsuba's ldsampler, where the
//! shift was 1.5 times worse).
//!
//! A pixel's `n = 2^m` samples (Mitsuba rounds to a power of four) are the first `n` points
//! of the sequence: a (0, m, 2)-net, so every elementary interval `[a/2^k, (a+1)/2^k) ×
//! [b/2^(m−k), (b+1)/2^(m−k))` of area `1/n` holds one point of each 2D dimension, and each
//! of the `n` strata of a 1D dimension one sample. The scramble keeps these properties and
//! makes every single sample uniform. Each
//! dimension visits the points in its own random order (Kollig and Keller's padding, as
//! Mitsuba): with one order for all, dimensions that differ only by their shift would be
//! functions of each other within a pixel.

use super::stratified::permute;

/// Bits `b` as a number in `[0, 1)`: their top 24 bits, exactly representable.
fn to_unit(b: u32) -> f32 {
    (b >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
}

/// The base-2 radical inverse of `index` as 32 fraction bits (the van der Corput sequence).
fn van_der_corput(index: u32) -> u32 {
    index.reverse_bits()
}

/// Sobol's second dimension as 32 fraction bits: the generator matrix of the Pascal
/// triangle mod 2, whose column `j` is the previous one xor-ed with itself shifted right.
fn sobol_2(mut index: u32) -> u32 {
    let mut v = 1u32 << 31;
    let mut out = 0;
    while index != 0 {
        if index & 1 == 1 {
            out ^= v;
        }
        index >>= 1;
        v ^= v >> 1;
    }
    out
}

/// An approximation of Owen's nested uniform scramble of 32 fraction bits (Burley,
/// "Practical Hash-based Owen Scrambling", 2020, after Laine and Karras): in bit-reversed
/// order, each step flips a bit by a function of the bits below it only, so each digit of
/// the fraction is permuted depending on the digits before it, which keeps a net a net.
fn owen_scramble(bits: u32, seed: u32) -> u32 {
    let mut x = bits.reverse_bits().wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x.reverse_bits()
}

/// Sample `index` of `n` of a 1D dimension whose order is `pattern`, scrambled by `scramble`.
pub(crate) fn sample_1d(index: u32, n: u32, pattern: u32, scramble: u32) -> f32 {
    to_unit(owen_scramble(
        van_der_corput(permute(index, n, pattern)),
        scramble,
    ))
}

/// Sample `index` of `n` of a 2D dimension whose order is `pattern`, scrambled by
/// `scramble`.
pub(crate) fn sample_2d(index: u32, n: u32, pattern: u32, scramble: [u32; 2]) -> [f32; 2] {
    let index = permute(index, n, pattern);
    [
        to_unit(owen_scramble(van_der_corput(index), scramble[0])),
        to_unit(owen_scramble(sobol_2(index), scramble[1])),
    ]
}

/// Mitsuba's sample count for `n` requested: the smallest power of four `≥ n`, at least 4.
pub(crate) fn round_count(n: u32) -> u32 {
    let mut c = 4u32;
    while c < n {
        c = c.saturating_mul(4);
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first points of Sobol's second dimension in natural (not Gray-code) order, from
    /// its published direction numbers `m = 1, 3, 5, 15` (`v_k = m_k / 2^k`).
    #[test]
    fn sobol_2_starts_as_the_published_sequence() {
        let got: Vec<f64> = (0..8)
            .map(|i| f64::from(sobol_2(i)) / 2f64.powi(32))
            .collect();
        assert_eq!(got, [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875]);
    }

    #[test]
    fn counts_round_as_mitsuba() {
        // mi.load_dict({'type': 'ldsampler', 'sample_count': n}).sample_count(), Mitsuba 3.9.
        let mitsuba = [(1, 4), (2, 4), (4, 4), (5, 16), (9, 16), (16, 16), (17, 64)];
        for (n, c) in mitsuba {
            assert_eq!(round_count(n), c, "{n}");
        }
    }
}
