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
