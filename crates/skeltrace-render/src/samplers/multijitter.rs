//! Mitsuba 3's `multijitter` sampler: Kensler's correlated multi-jittered sampling
//! ("Correlated Multi-Jittered Sampling", Pixar technical memo 13-01, 2013).
//!
//! A pixel's `n = nx · ny` samples take, in every 2D dimension, one cell each of the
//! `nx × ny` grid, and within its cell a sub-cell placed so that both 1D projections are
//! stratified too: each of the `n` strata of x, and each of y, holds one sample (the
//! N-rooks property of multi-jittering). The sub-cell shifts are the same along a column
//! (row) of cells, the "correlated" variant. 1D dimensions are stratified into `n` strata.

use super::stratified::{permute, stratum_point};

/// Mitsuba's grid for `n` samples: `ny = ⌊√n⌋` rows of `nx = ⌈n / ny⌉` columns (so that
/// `nx · ny ≥ n` is the sample count Mitsuba rounds `n` up to).
pub(crate) fn grid(n: u32) -> (u32, u32) {
    let mut ny = (f64::from(n).sqrt() as u32).max(1);
    while u64::from(ny) * u64::from(ny) > u64::from(n) {
        ny -= 1;
    }
    (n.div_ceil(ny), ny)
}

/// Sample `index` of the `nx × ny` samples of 2D dimension `pattern`, with jitter `offset`.
pub(crate) fn sample_2d(
    index: u32,
    (nx, ny): (u32, u32),
    pattern: u32,
    offset: [f32; 2],
) -> [f32; 2] {
    let n = nx * ny;
    let cell = permute(index, n, pattern);
    let (x, y) = (cell % nx, cell / nx);
    // The sub-cell of a cell: its row among ny in x, its column among nx in y, each a
    // permutation shared by the whole column (row) of cells.
    let sy = permute(y, ny, pattern.wrapping_mul(0x68bc_21eb));
    let sx = permute(x, nx, pattern.wrapping_mul(0x02e5_be93));
    [
        stratum_point(x * ny + sy, offset[0], n),
        stratum_point(y * nx + sx, offset[1], n),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Mitsuba 3.9's rounding, read from `mi.load_dict({'type': 'multijitter',
    /// 'sample_count': n}).sample_count()`.
    #[test]
    fn grids_round_as_mitsuba() {
        let mitsuba = [
            (1, 1),
            (2, 2),
            (3, 3),
            (4, 4),
            (5, 6),
            (8, 8),
            (9, 9),
            (10, 12),
            (17, 20),
        ];
        for (n, rounded) in mitsuba {
            let (nx, ny) = grid(n);
            assert_eq!(nx * ny, rounded, "{n}");
        }
        for n in 1..3000u32 {
            let (nx, ny) = grid(n);
            assert!(nx * ny >= n && nx >= ny && nx <= ny + 2, "{n}: {nx} × {ny}");
        }
    }
}
