//! The statistical criterion of the agreement tests with Mitsuba 3: two independent
//! skeltrace renders against a Mitsuba reference, tile by tile.
//!
//! For each `tile × tile` block (row-major, partial blocks at the edges included, as
//! `scripts/mitsuba-reference.py` cuts them) and channel, skeltrace's mean and Mitsuba's must
//! differ by at most 4 combined standard errors, `sqrt(se_skeltrace² + se_mitsuba²)`, for
//! nearly all tile-channels, and the image means must agree within 4 standard errors.
//! Mitsuba's errors come from its independent seeds; skeltrace's from [`tile_stats`].

/// An image as the tests hold it: row-major linear RGB.
#[derive(Clone, Copy, Debug)]
pub struct Pixels<'a> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width × height` pixels, row by row from the top.
    pub data: &'a [[f32; 3]],
}

/// A reference: per tile and channel, Mitsuba's mean and its standard error.
#[derive(Clone, Debug)]
pub struct Reference {
    /// Side of the tiles in pixels.
    pub tile: u32,
    /// Mean per tile (row-major) and channel.
    pub mean: Vec<[f64; 3]>,
    /// Standard error of `mean`.
    pub stderr: Vec<[f64; 3]>,
    /// Relative float rounding allowed on top of the errors (tiles that see only a constant
    /// sky have no noise in either renderer); 0 for none.
    pub rounding: f64,
}

/// The pixel indices of each tile of a `width × height` image, row-major.
pub fn tiles(width: u32, height: u32, tile: u32) -> Vec<Vec<usize>> {
    let (w, h, t) = (width as usize, height as usize, tile.max(1) as usize);
    let mut out = Vec::new();
    for y0 in (0..h).step_by(t) {
        for x0 in (0..w).step_by(t) {
            let rows = y0..(y0 + t).min(h);
            out.push(
                rows.flat_map(|y| (x0..(x0 + t).min(w)).map(move |x| y * w + x))
                    .collect(),
            );
        }
    }
    out
}

/// Per tile and channel: the mean of two independent renders' tile averages and its
/// variance, estimated from the differences `D = A − B`.
///
/// For independent pixels, `Var(tile mean of A) = Σ Var(pixel) / n²` and
/// `E[D²] = 2·Var(pixel)`, so `Σ D² / (2n²)` estimates it with `n` degrees of freedom. But a
/// filter wider than a pixel (tent, gaussian) splats each sample into several pixels, which
/// correlates neighbours and makes tile means noisier than that (2-3× in variance for a
/// tent). The correction is measured on the renders themselves: over all tiles,
/// `κ = Σ (tile mean of D)² / Σ (Σ D² / n²)` (1 for independent pixels), by which the tile
/// variances are scaled (never below 1). The mean of the two renders has half the variance
/// of one.
pub fn tile_stats(a: Pixels, b: Pixels, tile: u32) -> Vec<[(f64, f64); 3]> {
    assert_eq!(
        (a.width, a.height),
        (b.width, b.height),
        "renders of one size"
    );
    // Per tile and channel: (Σ (A + B) / 2n, (Σ D / n)², Σ D² / n²).
    let sums: Vec<[(f64, f64, f64); 3]> = tiles(a.width, a.height, tile)
        .iter()
        .map(|pixels| {
            let n = pixels.len() as f64;
            [0, 1, 2].map(|c| {
                let (mut sum, mut d, mut d2) = (0.0, 0.0, 0.0);
                for &i in pixels {
                    let (pa, pb) = (f64::from(a.data[i][c]), f64::from(b.data[i][c]));
                    sum += pa + pb;
                    d += pa - pb;
                    d2 += (pa - pb).powi(2);
                }
                (sum / (2.0 * n), (d / n).powi(2), d2 / (n * n))
            })
        })
        .collect();
    let kappa = [0, 1, 2].map(|c| {
        let (tile_d, pixel_d) = sums
            .iter()
            .fold((0.0, 0.0), |(t, p), s| (t + s[c].1, p + s[c].2));
        if pixel_d > 0.0 {
            (tile_d / pixel_d).max(1.0)
        } else {
            1.0
        }
    });
    sums.iter()
        .map(|s| [0, 1, 2].map(|c| (s[c].0, kappa[c] * s[c].2 / 2.0 / 2.0)))
        .collect()
}

/// The tile-channels whose skeltrace mean, times `scale` (1, or a deliberate error that a
/// test must detect), is more than 4 combined standard errors from the reference's.
pub fn disagreements(r: &Reference, stats: &[[(f64, f64); 3]], scale: f64) -> Vec<String> {
    assert_eq!(
        stats.len(),
        r.mean.len(),
        "one statistic per reference tile"
    );
    let mut failures = Vec::new();
    for (t, ((m_ref, se_ref), ours)) in r.mean.iter().zip(&r.stderr).zip(stats).enumerate() {
        for c in 0..3 {
            let (mean, var) = (ours[c].0 * scale, ours[c].1 * scale * scale);
            let rounding = r.rounding * m_ref[c];
            let se = (var + se_ref[c].powi(2) + rounding * rounding).sqrt();
            if (mean - m_ref[c]).abs() > 4.0 * se {
                failures.push(format!(
                    "tile {t} ch {c}: {mean:.5} vs {:.5} ± {se:.5}",
                    m_ref[c]
                ));
            }
        }
    }
    failures
}

/// The channels whose image mean (the average of the tile means, which are independent)
/// is more than 4 standard errors from the reference's: a small global error in brightness,
/// invisible in any one tile, shows up here.
pub fn image_mean_disagreements(r: &Reference, stats: &[[(f64, f64); 3]]) -> Vec<String> {
    let k = r.mean.len() as f64;
    (0..3)
        .filter_map(|c| {
            let mean = stats.iter().map(|t| t[c].0).sum::<f64>() / k;
            let m_ref = r.mean.iter().map(|t| t[c]).sum::<f64>() / k;
            let var: f64 = stats.iter().map(|t| t[c].1).sum::<f64>()
                + r.stderr.iter().map(|t| t[c].powi(2)).sum::<f64>();
            let se = var.sqrt() / k + r.rounding * m_ref.abs();
            ((mean - m_ref).abs() > 4.0 * se)
                .then(|| format!("channel {c}: image mean {mean:.5} vs {m_ref:.5} ± {se:.5}"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pseudo-random image: each sample lands on a pixel and, with `spread`, half of it on
    /// the right neighbour too (as a filter wider than a pixel would).
    fn noisy(width: u32, height: u32, seed: u64, spread: bool) -> Vec<[f32; 3]> {
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let n = (width * height) as usize;
        let mut out = vec![[0.5f32; 3]; n];
        for i in 0..n {
            let v = next() - 0.5;
            out[i][1] += v;
            if spread && (i + 1) % width as usize != 0 {
                out[i + 1][1] += v;
            }
        }
        out
    }

    /// Over many pairs of renders, the tile-mean difference divided by its estimated error
    /// has unit variance, with or without correlated neighbours.
    fn normalised_spread(spread: bool) -> f64 {
        let (w, h, tile) = (64, 64, 8);
        let (mut sum, mut count) = (0.0, 0.0);
        for pair in 0..40 {
            let a = noisy(w, h, 2 * pair + 1, spread);
            let b = noisy(w, h, 2 * pair + 2, spread);
            let c = noisy(w, h, 1000 + pair, spread);
            let pa = Pixels {
                width: w,
                height: h,
                data: &a,
            };
            let pb = Pixels {
                width: w,
                height: h,
                data: &b,
            };
            let stats = tile_stats(pa, pb, tile);
            // A third independent render's tile means against the pair's.
            for (t, pixels) in tiles(w, h, tile).iter().enumerate() {
                let m =
                    pixels.iter().map(|&i| f64::from(c[i][1])).sum::<f64>() / pixels.len() as f64;
                let (mean, var) = stats[t][1];
                // Var(pair mean − third) = var + 2·var (one render has twice the pair's).
                sum += (mean - m).powi(2) / (3.0 * var);
                count += 1.0;
            }
        }
        sum / count
    }

    #[test]
    fn the_error_estimate_is_calibrated_for_independent_and_correlated_pixels() {
        for spread in [false, true] {
            let v = normalised_spread(spread);
            assert!(
                (v - 1.0).abs() < 0.15,
                "spread {spread}: normalised variance {v}"
            );
        }
    }

    #[test]
    fn a_scaled_image_disagrees_and_an_equal_one_does_not() {
        let (w, h) = (32, 32);
        let (a, b) = (noisy(w, h, 1, true), noisy(w, h, 2, true));
        let stats = tile_stats(
            Pixels {
                width: w,
                height: h,
                data: &a,
            },
            Pixels {
                width: w,
                height: h,
                data: &b,
            },
            8,
        );
        let r = Reference {
            tile: 8,
            mean: stats.iter().map(|t| t.map(|(m, _)| m)).collect(),
            stderr: stats.iter().map(|t| t.map(|(_, v)| v.sqrt())).collect(),
            rounding: 0.0,
        };
        assert!(disagreements(&r, &stats, 1.0).is_empty());
        assert!(image_mean_disagreements(&r, &stats).is_empty());
        assert_eq!(disagreements(&r, &stats, 3.0).len(), 3 * 16);
    }
}
