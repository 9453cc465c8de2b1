//! Chi-square goodness-of-fit test of a direction sampler against its density (test only).
//!
//! In the style of Mitsuba 3's `mitsuba.chi2.ChiSquareTest` and pbrt's BSDF tests: the sphere
//! is binned in `(cos θ, φ)` — coordinates in which the solid-angle measure is uniform, so a
//! bin's probability is the plain integral of the pdf over its rectangle — the pdf is
//! integrated per bin with refined composite Simpson's rule, `samples` directions are drawn and
//! histogrammed, bins of low expected count are pooled, and Pearson's statistic is compared
//! with the chi-square distribution. Samples that the sampler rejects (`None`), or that it
//! draws from a delta lobe, go into one extra bin whose expectation is the pdf's missing mass
//! (or, for pdfs normalised only approximately, the shape alone is tested and the mass is
//! compared with the accepted fraction within a tolerance).
//! The null hypothesis is rejected at a Šidák-corrected significance, so that a suite running
//! `test_count` such tests keeps its overall false-failure rate at `significance`.

use crate::math::{Vec2, Vec3};
use crate::sampler::Sampler;
use std::f64::consts::PI;

/// A small, fast, seeded random number generator (PCG32, O'Neill 2014) for statistical tests.
#[derive(Clone, Debug)]
pub(crate) struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    /// A generator on stream `seed`.
    pub(crate) fn new(seed: u64) -> Self {
        let mut rng = Self {
            state: 0,
            inc: (seed << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(0x853c_49e6_748f_ea9b ^ seed);
        rng.next_u32();
        rng
    }

    fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }
}

impl Sampler for Pcg32 {
    fn next_1d(&mut self) -> f32 {
        // 24 random mantissa bits: uniform on [0, 1) without rounding up to 1.
        (self.next_u32() >> 8) as f32 * (1.0 / (1u32 << 24) as f32)
    }
}

/// Parameters of a chi-square test over the sphere of directions.
#[derive(Clone, Debug)]
pub(crate) struct Chi2Test {
    /// Number of bins in `cos θ ∈ [-1, 1]`.
    pub cos_bins: usize,
    /// Number of bins in `φ ∈ [-π, π]`.
    pub phi_bins: usize,
    /// Number of samples drawn.
    pub samples: usize,
    /// Initial Simpson subintervals per bin and dimension; doubled (up to 64) until the
    /// bin's integral changes by less than 1e-4 relative, so sharp lobes are resolved.
    pub ires: usize,
    /// Bins expecting fewer samples than this are pooled.
    pub min_expected: f64,
    /// Overall significance level of the suite.
    pub significance: f64,
    /// Number of tests in the suite, for the Šidák correction.
    pub test_count: usize,
    /// Random stream.
    pub seed: u64,
    /// `None`: the pdf must be the sampler's exact density, its missing mass matching the
    /// rejected samples. `Some(tol)`: test only the shape (expectations rescaled to the samples
    /// binned) and require the pdf's mass to match the accepted fraction within `tol`, for
    /// pdfs that are normalised only approximately (Beckmann's rational Smith function).
    pub mass_tolerance: Option<f64>,
}

impl Default for Chi2Test {
    fn default() -> Self {
        Self {
            cos_bins: 40,
            phi_bins: 80,
            samples: 200_000,
            ires: 6,
            min_expected: 5.0,
            significance: 0.01,
            test_count: 1,
            seed: 7,
            mass_tolerance: None,
        }
    }
}

/// The outcome of a [`Chi2Test`].
#[derive(Clone, Debug)]
pub(crate) struct Chi2Outcome {
    /// Pearson's statistic after pooling.
    pub statistic: f64,
    /// Degrees of freedom.
    pub dof: usize,
    /// Probability of a statistic at least this large under the null hypothesis.
    pub p_value: f64,
    /// Šidák-corrected rejection threshold for `p_value`.
    pub threshold: f64,
    /// Why the test failed before the statistic could be used, if it did.
    pub failure: Option<String>,
}

impl Chi2Outcome {
    /// Whether the sampler is consistent with the pdf.
    pub(crate) fn passed(&self) -> bool {
        self.failure.is_none() && self.p_value >= self.threshold
    }
}

impl std::fmt::Display for Chi2Outcome {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if let Some(why) = &self.failure {
            return write!(f, "chi-square test failed: {why}");
        }
        write!(
            f,
            "chi2 = {:.2}, dof = {}, p = {:.3e} (threshold {:.3e}): {}",
            self.statistic,
            self.dof,
            self.p_value,
            self.threshold,
            if self.passed() {
                "accepted"
            } else {
                "rejected"
            }
        )
    }
}

impl Chi2Test {
    /// Runs the test: `sample` draws one direction (unit vector) from the random stream, or
    /// `None` for a rejected or delta sample; `pdf` is the claimed solid-angle density.
    pub(crate) fn run(
        &self,
        mut sample: impl FnMut(&mut Pcg32) -> Option<Vec3>,
        pdf: impl Fn(Vec3) -> f64,
    ) -> Chi2Outcome {
        let threshold = 1.0 - (1.0 - self.significance).powf(1.0 / self.test_count as f64);
        let fail = |why: String| Chi2Outcome {
            statistic: f64::NAN,
            dof: 0,
            p_value: 0.0,
            threshold,
            failure: Some(why),
        };
        let mut observed = match self.histogram(&mut sample) {
            Ok(h) => h,
            Err(why) => return fail(why),
        };
        let mut expected = self.expected(&pdf);
        let mass: f64 = expected.iter().sum::<f64>() / self.samples as f64;
        if !mass.is_finite() || mass > 1.0 + 1e-2 {
            return fail(format!("the pdf integrates to {mass} over the sphere"));
        }
        let binned: f64 = observed.iter().sum();
        if let Some(tol) = self.mass_tolerance {
            let accepted = binned / self.samples as f64;
            if (mass - accepted).abs() > tol {
                return fail(format!(
                    "the pdf integrates to {mass} but {accepted} of the samples were accepted"
                ));
            }
            let scale = binned / (mass * self.samples as f64);
            expected.iter_mut().for_each(|e| *e *= scale);
        } else {
            // The extra bin: samples not returned as directions, against the missing mass.
            observed.push(self.samples as f64 - binned);
            expected.push((1.0 - mass).max(0.0) * self.samples as f64);
        }
        match pooled_statistic(&observed, &expected, self.min_expected) {
            Ok((statistic, dof)) => Chi2Outcome {
                statistic,
                dof,
                p_value: chi2_survival(statistic, dof),
                threshold,
                failure: None,
            },
            Err(why) => fail(why),
        }
    }

    fn bin_of(&self, w: Vec3) -> usize {
        let c = ((w.z as f64 + 1.0) * 0.5 * self.cos_bins as f64) as usize;
        let phi = (w.y as f64).atan2(w.x as f64);
        let p = ((phi + PI) / (2.0 * PI) * self.phi_bins as f64) as usize;
        c.min(self.cos_bins - 1) * self.phi_bins + p.min(self.phi_bins - 1)
    }

    fn histogram(
        &self,
        sample: &mut impl FnMut(&mut Pcg32) -> Option<Vec3>,
    ) -> Result<Vec<f64>, String> {
        let mut rng = Pcg32::new(self.seed);
        let mut counts = vec![0.0; self.cos_bins * self.phi_bins];
        for _ in 0..self.samples {
            let Some(w) = sample(&mut rng) else { continue };
            if !w.is_finite() || (w.length() - 1.0).abs() > 1e-3 {
                return Err(format!("the sampler returned a non-unit direction {w}"));
            }
            counts[self.bin_of(w)] += 1.0;
        }
        Ok(counts)
    }

    /// Expected sample count per bin: `samples` times the pdf's integral over the bin.
    fn expected(&self, pdf: &impl Fn(Vec3) -> f64) -> Vec<f64> {
        let dc = 2.0 / self.cos_bins as f64;
        let dp = 2.0 * PI / self.phi_bins as f64;
        let mut out = Vec::with_capacity(self.cos_bins * self.phi_bins);
        for i in 0..self.cos_bins {
            for j in 0..self.phi_bins {
                let c0 = -1.0 + i as f64 * dc;
                let p0 = -PI + j as f64 * dp;
                let density = |c: f64, phi: f64| {
                    let s = (1.0 - c * c).max(0.0).sqrt();
                    let w = Vec3::new((s * phi.cos()) as f32, (s * phi.sin()) as f32, c as f32);
                    pdf(w.normalize())
                };
                // Refine until doubling the resolution changes little: sharp lobes need it.
                let (xs, ys) = ([c0, c0 + dc], [p0, p0 + dp]);
                let mut n = self.ires.max(2);
                let mut integral = simpson_2d(density, xs, ys, n);
                while n < 64 {
                    let finer = simpson_2d(density, xs, ys, 2 * n);
                    let converged = (finer - integral).abs() <= 1e-4 * finer.abs() + 1e-8;
                    (integral, n) = (finer, 2 * n);
                    if converged {
                        break;
                    }
                }
                out.push(integral * self.samples as f64);
            }
        }
        out
    }
}

/// Composite Simpson's rule over a rectangle with `n` (even) subintervals per dimension.
fn simpson_2d(f: impl Fn(f64, f64) -> f64, x: [f64; 2], y: [f64; 2], n: usize) -> f64 {
    let n = n.max(2) + n % 2;
    let (hx, hy) = ((x[1] - x[0]) / n as f64, (y[1] - y[0]) / n as f64);
    let weight = |k: usize| match k {
        0 => 1.0,
        k if k == n => 1.0,
        k if k % 2 == 1 => 4.0,
        _ => 2.0,
    };
    let mut sum = 0.0;
    for i in 0..=n {
        for j in 0..=n {
            sum += weight(i) * weight(j) * f(x[0] + i as f64 * hx, y[0] + j as f64 * hy);
        }
    }
    sum * hx * hy / 9.0
}

/// Pearson's statistic and degrees of freedom, pooling the bins (taken in increasing order of
/// expectation) whose expectation is below `min_expected` until the pool reaches it.
fn pooled_statistic(
    observed: &[f64],
    expected: &[f64],
    min_expected: f64,
) -> Result<(f64, usize), String> {
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let (mut statistic, mut cells) = (0.0, 0usize);
    let (mut pool_obs, mut pool_exp) = (0.0, 0.0);
    for i in order {
        let (o, e) = (observed[i], expected[i]);
        if e == 0.0 && o > 0.0 {
            return Err(format!(
                "{o} samples fell in bin {i}, where the pdf is zero (the last bin counts \
                 rejected samples)"
            ));
        }
        if e < min_expected || (pool_exp > 0.0 && pool_exp < min_expected) {
            pool_obs += o;
            pool_exp += e;
        } else {
            statistic += (o - e) * (o - e) / e;
            cells += 1;
        }
    }
    if pool_exp > 0.0 {
        statistic += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
        cells += 1;
    }
    if cells < 2 {
        return Err("fewer than two bins after pooling: too few samples".into());
    }
    Ok((statistic, cells - 1))
}

/// `P(X ≥ x)` for a chi-square variable with `dof` degrees of freedom: `Q(dof/2, x/2)`.
fn chi2_survival(x: f64, dof: usize) -> f64 {
    gamma_q(dof as f64 / 2.0, x / 2.0)
}

/// Natural logarithm of Γ(x), x > 0 (Lanczos approximation, g = 7, 9 terms).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection formula keeps the approximation in its accurate range.
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let series = C[0]
        + C[1..]
            .iter()
            .enumerate()
            .map(|(i, c)| c / (x + i as f64 + 1.0))
            .sum::<f64>();
    0.5 * (2.0 * PI).ln() + (x + 0.5) * t.ln() - t + series.ln()
}

/// Regularised upper incomplete gamma function `Q(a, x) = Γ(a, x) / Γ(a)`.
fn gamma_q(a: f64, x: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    let log_prefactor = a * x.ln() - x - ln_gamma(a);
    if x < a + 1.0 {
        // Series for P(a, x), which converges quickly below the mean.
        let (mut term, mut sum, mut n) = (1.0 / a, 1.0 / a, a);
        while term.abs() > sum.abs() * 1e-15 {
            n += 1.0;
            term *= x / n;
            sum += term;
        }
        1.0 - sum * log_prefactor.exp()
    } else {
        // Continued fraction for Q(a, x) (modified Lentz).
        let tiny = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / tiny;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..10_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            d = if d.abs() < tiny { tiny } else { d };
            c = b + an / c;
            c = if c.abs() < tiny { tiny } else { c };
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-15 {
                break;
            }
        }
        h * log_prefactor.exp()
    }
}

/// Cosine-weighted direction on the upper hemisphere (Malley's method), for the self-tests
/// and for BSDF tests that need a reference.
pub(crate) fn square_to_cosine_hemisphere(u: Vec2) -> Vec3 {
    let r = u.x.sqrt();
    let phi = 2.0 * std::f32::consts::PI * u.y;
    Vec3::new(r * phi.cos(), r * phi.sin(), (1.0 - u.x).max(0.0).sqrt())
}

/// Runs `test` and panics with its outcome if it rejects, naming `what`.
pub(crate) fn assert_chi2(
    what: &str,
    test: &Chi2Test,
    sample: impl FnMut(&mut Pcg32) -> Option<Vec3>,
    pdf: impl Fn(Vec3) -> f64,
) {
    let outcome = test.run(sample, pdf);
    assert!(outcome.passed(), "{what}: {outcome}");
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cosine_pdf(w: Vec3) -> f64 {
        (w.z.max(0.0) as f64) / PI
    }

    fn small_test() -> Chi2Test {
        Chi2Test {
            cos_bins: 20,
            phi_bins: 40,
            samples: 100_000,
            ..Default::default()
        }
    }

    #[test]
    fn pcg32_is_uniform_and_in_range() {
        let mut rng = Pcg32::new(3);
        let mut buckets = [0usize; 10];
        for _ in 0..100_000 {
            let u = rng.next_1d();
            assert!((0.0..1.0).contains(&u));
            buckets[(u * 10.0) as usize] += 1;
        }
        let stat: f64 = buckets
            .iter()
            .map(|&b| (b as f64 - 10_000.0).powi(2) / 10_000.0)
            .sum();
        assert!(chi2_survival(stat, 9) > 1e-3, "{buckets:?}");
    }

    proptest! {
        #[test]
        fn gamma_q_matches_closed_forms(x in 0.0f64..60.0, k in 1usize..12) {
            // Integer a: Q(k, x) = e^{-x} Σ_{i<k} x^i / i!.
            let mut term = 1.0;
            let mut sum = 0.0;
            for i in 0..k {
                if i > 0 { term *= x / i as f64; }
                sum += term;
            }
            let want = (-x).exp() * sum;
            prop_assert!((gamma_q(k as f64, x) - want).abs() < 1e-10 * want.max(1e-300) + 1e-13);
        }

        #[test]
        fn ln_gamma_matches_factorials(n in 1usize..30) {
            let want: f64 = (1..n).map(|i| (i as f64).ln()).sum();
            prop_assert!((ln_gamma(n as f64) - want).abs() < 1e-9 * want.max(1.0));
        }
    }

    #[test]
    fn gamma_q_half_integer_matches_erfc() {
        // Q(1/2, x) = erfc(√x); erfc(1) and erfc(2) from tables.
        assert!((gamma_q(0.5, 1.0) - 0.157_299_207_050_285_1).abs() < 1e-12);
        assert!((gamma_q(0.5, 4.0) - 0.004_677_734_981_047_266).abs() < 1e-12);
    }

    #[test]
    fn simpson_integrates_cubics_exactly() {
        let f = |x: f64, y: f64| 1.0 + x * x * x - 2.0 * y * y + x * y;
        // ∫_0^2 ∫_1^3 f dy dx
        let exact = 4.0 + 4.0 * 2.0 - 2.0 * 2.0 * (27.0 - 1.0) / 3.0 + 2.0 * 4.0;
        assert!((simpson_2d(f, [0.0, 2.0], [1.0, 3.0], 2) - exact).abs() < 1e-12);
    }

    #[test]
    fn a_correct_sampler_passes() {
        for seed in 0..3 {
            let test = Chi2Test {
                seed,
                ..small_test()
            };
            assert_chi2(
                "cosine hemisphere",
                &test,
                |rng| Some(square_to_cosine_hemisphere(rng.next_2d())),
                cosine_pdf,
            );
        }
    }

    #[test]
    fn rejected_samples_are_accounted_for() {
        // Half the samples rejected, and a pdf that integrates to one half: consistent.
        let test = small_test();
        let sample = |rng: &mut Pcg32| {
            let keep = rng.next_1d() < 0.5;
            let w = square_to_cosine_hemisphere(rng.next_2d());
            keep.then_some(w)
        };
        assert_chi2("half rejected", &test, sample, |w| 0.5 * cosine_pdf(w));
        // The same sampler against the full pdf must fail: the pdf claims mass never drawn.
        assert!(!test.run(sample, cosine_pdf).passed());
    }

    #[test]
    fn a_wrong_pdf_fails() {
        let test = small_test();
        let sample = |rng: &mut Pcg32| Some(square_to_cosine_hemisphere(rng.next_2d()));
        // Uniform hemisphere instead of cosine.
        let uniform = |w: Vec3| if w.z > 0.0 { 0.5 / PI } else { 0.0 };
        let outcome = test.run(sample, uniform);
        assert!(!outcome.passed(), "{outcome}");
        // A subtle error: cos^1.1, normalised, instead of cos.
        let close = |w: Vec3| (w.z.max(0.0) as f64).powf(1.1) * 2.1 / (2.0 * PI);
        let outcome = test.run(sample, close);
        assert!(!outcome.passed(), "{outcome}");
        // Samples where the pdf is zero.
        let flipped = |w: Vec3| cosine_pdf(-w);
        let outcome = test.run(sample, flipped);
        assert!(outcome.failure.is_some(), "{outcome}");
        // A pdf with too much mass.
        let outcome = test.run(sample, |w| 1.5 * cosine_pdf(w));
        assert!(!outcome.passed(), "{outcome}");
    }

    #[test]
    fn approximately_normalised_pdfs_are_tested_for_shape() {
        let sample = |rng: &mut Pcg32| Some(square_to_cosine_hemisphere(rng.next_2d()));
        let scaled = |w: Vec3| 0.997 * cosine_pdf(w);
        // Strictly, 0.3 % of missing mass among 100k samples is detected...
        assert!(!small_test().run(sample, scaled).passed());
        // ...but it is within a 0.5 % tolerance, and the shape is right.
        let tolerant = Chi2Test {
            mass_tolerance: Some(0.005),
            ..small_test()
        };
        assert_chi2("scaled cosine", &tolerant, sample, scaled);
        // Beyond the tolerance, or with the wrong shape, it fails.
        assert!(!tolerant.run(sample, |w| 0.99 * cosine_pdf(w)).passed());
        let uniform = |w: Vec3| if w.z > 0.0 { 0.5 / PI } else { 0.0 };
        assert!(!tolerant.run(sample, uniform).passed());
    }

    #[test]
    fn sidak_threshold_shrinks_with_the_number_of_tests() {
        let sample = |rng: &mut Pcg32| Some(square_to_cosine_hemisphere(rng.next_2d()));
        let one = small_test().run(sample, cosine_pdf);
        let many = Chi2Test {
            test_count: 100,
            ..small_test()
        }
        .run(sample, cosine_pdf);
        assert!((one.threshold - 0.01).abs() < 1e-12);
        assert!((many.threshold - (1.0 - 0.99f64.powf(0.01))).abs() < 1e-12);
    }
}
