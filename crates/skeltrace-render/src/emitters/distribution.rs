//! Piecewise-constant distributions for importance sampling tabulated functions.

/// A discrete distribution over `n` cells proportional to non-negative weights.
#[derive(Clone, Debug)]
pub struct Distribution1D {
    /// Cumulative weights; `cdf[i]` is the sum of the first `i + 1` weights.
    cdf: Vec<f64>,
}

impl Distribution1D {
    /// The distribution of `weights`; all-zero weights give a uniform distribution.
    pub fn new(weights: &[f32]) -> Self {
        let mut sum = 0.0f64;
        let mut cdf: Vec<f64> = weights
            .iter()
            .map(|&w| {
                sum += w.max(0.0) as f64;
                sum
            })
            .collect();
        if sum == 0.0 {
            cdf = (1..=weights.len()).map(|i| i as f64).collect();
        }
        Self { cdf }
    }

    /// The sum of the weights (after the all-zero fallback).
    pub fn total(&self) -> f64 {
        *self.cdf.last().unwrap_or(&0.0)
    }

    /// Probability of cell `i`.
    pub fn pmf(&self, i: usize) -> f32 {
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        ((self.cdf[i] - lo) / self.total()) as f32
    }

    /// The cell of `u` in `[0, 1)` and `u` rescaled to `[0, 1)` within that cell, so that the
    /// sample can be reused.
    pub fn sample_reuse(&self, u: f32) -> (usize, f32) {
        let target = u as f64 * self.total();
        let i = self
            .cdf
            .partition_point(|&c| c <= target)
            .min(self.cdf.len() - 1);
        let lo = if i == 0 { 0.0 } else { self.cdf[i - 1] };
        let w = self.cdf[i] - lo;
        let r = if w > 0.0 { (target - lo) / w } else { 0.5 };
        (i, (r as f32).clamp(0.0, 1.0 - f32::EPSILON))
    }
}

/// Walker's alias table (Vose's construction) over `n` cells proportional to non-negative
/// weights: a cell in constant time, with one comparison instead of a binary search, for
/// sampling that runs at every emitter sample (triangles of a mesh light by area).
#[derive(Clone, Debug)]
pub struct AliasTable {
    cells: Vec<AliasCell>,
    total: f64,
}

/// One cell of an [`AliasTable`]: below `threshold` the sample stays in the cell, above it
/// goes to `alias`; the reciprocals rescale the rest of the sample to `[0, 1)` either way.
#[derive(Clone, Copy, Debug)]
struct AliasCell {
    threshold: f32,
    alias: u32,
    inv_threshold: f32,
    inv_rest: f32,
}

impl AliasTable {
    /// The table of `weights` (not empty); all-zero weights give a uniform distribution.
    pub fn new(weights: &[f32]) -> Self {
        assert!(!weights.is_empty(), "an alias table needs a cell");
        let n = weights.len();
        let mut total: f64 = weights.iter().map(|&w| f64::from(w.max(0.0))).sum();
        let uniform = total == 0.0;
        if uniform {
            total = n as f64;
        }
        // Each cell's probability times n: a cell below 1 lends its rest to one above 1.
        let mut scaled: Vec<f64> = weights
            .iter()
            .map(|&w| if uniform { 1.0 } else { f64::from(w.max(0.0)) } * n as f64 / total)
            .collect();
        let mut alias: Vec<u32> = (0..n as u32).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) =
            (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            alias[s] = l as u32;
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // What is left is 1 up to rounding.
        for i in small.into_iter().chain(large) {
            scaled[i] = 1.0;
        }
        let cells = scaled
            .iter()
            .zip(alias)
            .map(|(&q, alias)| AliasCell {
                threshold: q as f32,
                alias,
                inv_threshold: (1.0 / q) as f32,
                inv_rest: (1.0 / (1.0 - q)) as f32,
            })
            .collect();
        Self { cells, total }
    }

    /// The sum of the weights (after the all-zero fallback).
    pub fn total(&self) -> f64 {
        self.total
    }

    /// The cell of `u` in `[0, 1)` and a number in `[0, 1)`, uniform and independent of the
    /// cell, made from the rest of `u` so that the sample can be reused (as
    /// [`Distribution1D::sample_reuse`], with another assignment of `u` to cells).
    #[inline]
    pub fn sample_reuse(&self, u: f32) -> (usize, f32) {
        let n = self.cells.len();
        let scaled = u * n as f32;
        let i = (scaled as usize).min(n - 1);
        let frac = scaled - i as f32;
        let c = self.cells[i];
        let (cell, r) = if frac < c.threshold {
            (i, frac * c.inv_threshold)
        } else {
            (c.alias as usize, (frac - c.threshold) * c.inv_rest)
        };
        (cell, r.clamp(0.0, 1.0 - f32::EPSILON))
    }
}

/// A piecewise-constant density on `[0, 1)²` over a `width × height` grid of cells (row-major
/// weights, row 0 at `v = 0`): a marginal distribution over rows and one conditional per row.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    width: usize,
    height: usize,
    marginal: Distribution1D,
    conditional: Vec<Distribution1D>,
    total: f64,
}

impl Distribution2D {
    /// The density proportional to `weights` (`width * height` entries).
    pub fn new(weights: &[f32], width: usize, height: usize) -> Self {
        assert_eq!(weights.len(), width * height, "weights must cover the grid");
        let conditional: Vec<Distribution1D> =
            weights.chunks(width).map(Distribution1D::new).collect();
        let row_sums: Vec<f32> = weights
            .chunks(width)
            .map(|r| r.iter().map(|&w| w.max(0.0) as f64).sum::<f64>() as f32)
            .collect();
        let marginal = Distribution1D::new(&row_sums);
        Self {
            width,
            height,
            total: marginal.total(),
            marginal,
            conditional,
        }
    }

    /// A point in `[0, 1)²` and its density.
    pub fn sample(&self, u: [f32; 2]) -> ([f32; 2], f32) {
        let (row, v) = self.marginal.sample_reuse(u[1]);
        let (col, uu) = self.conditional[row].sample_reuse(u[0]);
        let p = [
            (col as f32 + uu) / self.width as f32,
            (row as f32 + v) / self.height as f32,
        ];
        (p, self.pdf_cell(col, row))
    }

    /// Density at a point of `[0, 1)²`.
    pub fn pdf(&self, p: [f32; 2]) -> f32 {
        let col = ((p[0] * self.width as f32) as usize).min(self.width - 1);
        let row = ((p[1] * self.height as f32) as usize).min(self.height - 1);
        self.pdf_cell(col, row)
    }

    fn pdf_cell(&self, col: usize, row: usize) -> f32 {
        if self.total == 0.0 {
            return 0.0;
        }
        let p = self.marginal.pmf(row) * self.conditional[row].pmf(col);
        p * (self.width * self.height) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stratified samples land in each cell in proportion to its weight (within the
    /// stratification error), and the reused number is uniform within every cell.
    #[test]
    fn alias_table_frequencies_follow_the_weights_and_reuse_is_uniform() {
        for w in [
            vec![1.0, 0.0, 3.0, 4.0, 2.0, 6.0],
            vec![0.3],
            vec![0.0, 0.0, 0.0],
            vec![1e-6, 1.0, 5.0, 1e-6, 0.2, 0.2, 0.2, 9.0, 0.0, 3.3],
        ] {
            let table = AliasTable::new(&w);
            let uniform = w.iter().all(|&x| x == 0.0);
            let sum: f32 = if uniform {
                w.len() as f32
            } else {
                w.iter().sum()
            };
            let (n, bins) = (200_000, 10);
            let mut counts = vec![0usize; w.len()];
            let mut reuse = vec![vec![0usize; bins]; w.len()];
            for k in 0..n {
                let (i, r) = table.sample_reuse((k as f32 + 0.5) / n as f32);
                assert!((0.0..1.0).contains(&r), "{r}");
                counts[i] += 1;
                reuse[i][(r * bins as f32) as usize] += 1;
            }
            for (i, &c) in counts.iter().enumerate() {
                let p = if uniform { 1.0 } else { w[i] } / sum;
                assert!((c as f32 / n as f32 - p).abs() < 1e-3, "{w:?}: {counts:?}");
                if c > 1000 {
                    for &b in &reuse[i] {
                        let expected = c as f32 / bins as f32;
                        assert!((b as f32 - expected).abs() < 0.02 * c as f32, "{reuse:?}");
                    }
                }
            }
            assert!((table.total() - f64::from(sum)).abs() < 1e-5);
        }
    }

    #[test]
    fn sample_frequencies_follow_the_weights() {
        let w = [1.0, 0.0, 3.0, 4.0, 2.0, 6.0];
        let d = Distribution2D::new(&w, 3, 2);
        let mut counts = [0usize; 6];
        let n = 120;
        for i in 0..n {
            for j in 0..n {
                let u = [(i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32];
                let (p, pdf) = d.sample(u);
                assert!((pdf - d.pdf(p)).abs() < 1e-5);
                let cell = (p[1] * 2.0) as usize * 3 + (p[0] * 3.0) as usize;
                counts[cell] += 1;
            }
        }
        let sum: f32 = w.iter().sum();
        for (c, wi) in counts.iter().zip(w) {
            let expected = wi / sum * (n * n) as f32;
            assert!(
                (*c as f32 - expected).abs() <= 0.02 * (n * n) as f32,
                "{counts:?}"
            );
        }
        // The density integrates to one over the unit square.
        let integral: f32 = (0..6)
            .map(|c| d.pdf([((c % 3) as f32 + 0.5) / 3.0, ((c / 3) as f32 + 0.5) / 2.0]) / 6.0)
            .sum();
        assert!((integral - 1.0).abs() < 1e-5);
    }
}
