//! Mitsuba 3's `stratified` sampler: jittered strata, shuffled per pixel and dimension.
//!
//! A pixel's `n = r²` samples visit each of the `n` strata of every 1D dimension once, and
//! each cell of the `r × r` grid of every 2D dimension once: sample `i` of a dimension takes
//! stratum `π(i)`, where `π` is a permutation of `0..n` chosen by the pixel and the dimension
//! (Kensler's hashed permutation), and a uniform jitter inside it (or its centre without
//! `jitter`).

/// Kensler's hashed permutation of `0..len` ("Correlated Multi-Jittered Sampling", 2013,
/// §3): the image of `index` under the permutation selected by `pattern`.
///
/// Each step of the hash is a bijection of the integers modulo the next power of two `2^k`
/// above `len − 1` (xors with constants, products with odd numbers, xor-shifts of the low
/// `k` bits); values that land outside `0..len` are hashed again (cycle walking), which keeps
/// a bijection of `0..len`. A final rotation by `pattern` mixes in more of its bits.
pub(crate) fn permute(index: u32, len: u32, pattern: u32) -> u32 {
    debug_assert!(index < len);
    let p = pattern;
    let mut w = len - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    let mut i = index;
    loop {
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | p >> 27);
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < len {
            break;
        }
    }
    ((u64::from(i) + u64::from(p)) % u64::from(len)) as u32
}

/// The point at `offset ∈ [0, 1)` inside stratum `cell` of `0..n` strata of `[0, 1)`, as the
/// nearest `f32` that stays in that stratum (rounding must not move it to a neighbour).
pub(crate) fn stratum_point(cell: u32, offset: f32, n: u32) -> f32 {
    let n64 = f64::from(n);
    let mut u = ((f64::from(cell) + f64::from(offset)) / n64) as f32;
    // `f32 × u32` is exact in f64, so these comparisons are exact.
    while f64::from(u) * n64 >= f64::from(cell) + 1.0 {
        u = u.next_down();
    }
    while f64::from(u) * n64 < f64::from(cell) {
        u = u.next_up();
    }
    u
}

/// The smallest `r` with `r² ≥ n`: the side of Mitsuba's stratification grid.
pub(crate) fn grid_side(n: u32) -> u32 {
    let mut r = f64::from(n).sqrt() as u32;
    while u64::from(r) * u64::from(r) < u64::from(n) {
        r += 1;
    }
    r.max(1)
}

/// Sample `index` of `n` in stratified 1D dimension `pattern`, with jitter `offset`.
pub(crate) fn sample_1d(index: u32, n: u32, pattern: u32, offset: f32) -> f32 {
    stratum_point(permute(index, n, pattern), offset, n)
}

/// Sample `index` of `side²` in stratified 2D dimension `pattern`, with jitter `offset`: a
/// cell of the `side × side` grid, each cell taken by one sample.
pub(crate) fn sample_2d(index: u32, side: u32, pattern: u32, offset: [f32; 2]) -> [f32; 2] {
    let cell = permute(index, side * side, pattern);
    let (x, y) = (cell % side, cell / side);
    [
        stratum_point(x, offset[0], side),
        stratum_point(y, offset[1], side),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Every pattern permutes `0..len` (brute force over the whole range).
        #[test]
        fn permute_is_a_bijection(len in 1u32..300, pattern in any::<u32>()) {
            let mut seen = vec![false; len as usize];
            for i in 0..len {
                let j = permute(i, len, pattern);
                prop_assert!(j < len);
                prop_assert!(!seen[j as usize], "{} taken twice", j);
                seen[j as usize] = true;
            }
        }

        #[test]
        fn stratum_points_stay_in_their_stratum(n in 1u32..1 << 24, cell in any::<u32>(), offset in 0.0f32..1.0) {
            let cell = cell % n;
            let u = stratum_point(cell, offset, n);
            prop_assert!((0.0..1.0).contains(&u));
            prop_assert_eq!((f64::from(u) * f64::from(n)).floor() as u32, cell);
        }
    }

    /// Different patterns give different permutations (else the dimensions of a pixel, or
    /// neighbouring pixels, would be correlated): over 200 patterns of 16 elements, the
    /// position of 0 is spread over all 16 places.
    #[test]
    fn patterns_select_different_permutations() {
        let mut counts = [0u32; 16];
        for p in 0..1600u32 {
            counts[permute(0, 16, p.wrapping_mul(0x9e37_79b9)) as usize] += 1;
        }
        // Multinomial(1600, 1/16): mean 100, sd ≈ 9.7.
        assert!(counts.iter().all(|&c| (50..150).contains(&c)), "{counts:?}");
    }

    #[test]
    fn grid_sides_are_ceiling_square_roots() {
        for n in 1..5000u32 {
            let r = grid_side(n);
            assert!(r * r >= n && (r - 1) * (r - 1) < n, "{n}: {r}");
        }
        assert_eq!(grid_side(1 << 24), 1 << 12);
    }
}
