//! The samplers' promises: one sample per stratum on every pixel, unbiased estimates,
//! lower variance than `independent` on smooth integrands, Mitsuba's sample counts, and the
//! `<sampler>` parameters with located errors.

use super::*;
use skeltrace_scene::{load_str, MemorySource, ObjectKind};
use std::collections::HashSet;
use std::path::Path;

/// The stratified kinds, jittered or not.
const STRATIFIED: [SamplerKind; 5] = [
    SamplerKind::Stratified { jitter: true },
    SamplerKind::Stratified { jitter: false },
    SamplerKind::MultiJitter { jitter: true },
    SamplerKind::MultiJitter { jitter: false },
    SamplerKind::LowDiscrepancy,
];

/// The draws of one camera sample: 2D, 1D, 2D, 1D, 2D (the order a path tracer mixes them).
const DRAWS: [bool; 5] = [true, false, true, false, true];

/// The points of every dimension of [`DRAWS`] over the `n` samples of pixel `pixel`
/// (1D draws have `y = 0`): `points[dimension][sample]`.
fn pixel_points(sampling: PixelSampling, seed: u64, pixel: u64) -> Vec<Vec<[f32; 2]>> {
    let mut points = vec![Vec::new(); DRAWS.len()];
    for i in 0..sampling.count() {
        let mut s = sampling.for_sample(seed, pixel, i);
        for (d, &two) in DRAWS.iter().enumerate() {
            let p = if two {
                let v = s.next_2d();
                [v.x, v.y]
            } else {
                [s.next_1d(), 0.0]
            };
            assert!(p.iter().all(|c| (0.0..1.0).contains(c)), "{p:?}");
            points[d].push(p);
        }
    }
    points
}

/// Whether each cell of the `cx × cy` grid holds exactly one of the points (`cx · cy` of
/// them), with exact cell indices (`f32 × u32` is exact in `f64`).
fn one_per_cell(points: &[[f32; 2]], cx: u32, cy: u32) -> bool {
    let cell = |u: f32, c: u32| (f64::from(u) * f64::from(c)).floor() as u32;
    let cells: HashSet<_> = points
        .iter()
        .map(|p| (cell(p[0], cx), cell(p[1], cy)))
        .collect();
    points.len() == (cx * cy) as usize && cells.len() == points.len()
}

/// The strata that `kind`'s design promises one sample each in, for a 2D dimension of `n`
/// samples: grids `(cx, cy)`.
fn promised_grids(kind: SamplerKind, n: u32) -> Vec<(u32, u32)> {
    match kind {
        SamplerKind::Independent => vec![],
        SamplerKind::Stratified { .. } => {
            let r = stratified::grid_side(n);
            vec![(r, r)]
        }
        SamplerKind::MultiJitter { .. } => vec![multijitter::grid(n), (n, 1), (1, n)],
        // Every elementary interval of a (0, m, 2)-net.
        SamplerKind::LowDiscrepancy => {
            let m = n.trailing_zeros();
            (0..=m).map(|k| (1 << k, 1 << (m - k))).collect()
        }
    }
}

/// Whether pixel `pixel`'s samples keep every promise of `sampling`'s kind in every
/// dimension: the 1D strata of every 1D dimension, the promised grids of every 2D one.
fn stratified_pixel(sampling: PixelSampling, seed: u64, pixel: u64) -> bool {
    let n = sampling.count();
    pixel_points(sampling, seed, pixel)
        .iter()
        .zip(DRAWS)
        .all(|(points, two)| {
            if two {
                promised_grids(sampling.kind(), n)
                    .into_iter()
                    .all(|(cx, cy)| one_per_cell(points, cx, cy))
            } else {
                one_per_cell(points, n, 1)
            }
        })
}

#[test]
fn every_pixel_has_one_sample_per_stratum() {
    for kind in STRATIFIED {
        for n in [1, 2, 4, 5, 9, 16, 20, 64, 256] {
            let sampling = PixelSampling::new(kind, n);
            for pixel in 0..60 {
                assert!(
                    stratified_pixel(sampling, 3, pixel),
                    "{kind:?}, {} samples: pixel {pixel}",
                    sampling.count()
                );
            }
        }
    }
}

/// The check above can fail: independent samples are not stratified, and neither are the
/// samples of two different pixels taken together.
#[test]
fn the_stratification_check_sees_unstratified_samples() {
    let independent = PixelSampling::independent();
    for kind in [
        SamplerKind::Stratified { jitter: true },
        SamplerKind::LowDiscrepancy,
    ] {
        let n = 16;
        let s = PixelSampling::new(kind, n);
        let mixed: Vec<[f32; 2]> = (0..n)
            .map(|i| {
                let mut sampler = s.for_sample(0, u64::from(i % 2), i);
                [sampler.next_1d(), 0.0]
            })
            .collect();
        assert!(
            !one_per_cell(&mixed, n, 1),
            "{kind:?}: pixels 0 and 1 mixed"
        );
        let ind: Vec<[f32; 2]> = (0..n)
            .map(|i| [independent.for_sample(0, 0, i).next_1d(), 0.0])
            .collect();
        assert!(!one_per_cell(&ind, n, 1));
    }
}

/// With `independent`, a pixel sampler is [`IndependentSampler::for_sample`]'s stream, so
/// that images rendered before the stratified samplers existed keep their bits.
#[test]
fn independent_pixel_samplers_are_the_independent_streams() {
    let sampling = PixelSampling::independent();
    for (pixel, index) in [(0, 0), (17, 3), (1 << 40, 99)] {
        let mut a = sampling.for_sample(5, pixel, index);
        let mut b = IndependentSampler::for_sample(5, pixel, index.into());
        for _ in 0..10 {
            assert_eq!(a.next_1d().to_bits(), b.next_1d().to_bits());
            assert_eq!(a.next_2d(), b.next_2d());
        }
    }
}

/// A random smooth integrand on `[0, 1]²` with its exact integral: `exp(a·x + b·y) +
/// c·sin(ω·x + φ)`.
struct Integrand {
    a: f64,
    b: f64,
    c: f64,
    omega: f64,
    phi: f64,
}

impl Integrand {
    fn random(rng: &mut Pcg32) -> Self {
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * f64::from(rng.next_f32());
        Self {
            a: u(-2.0, 2.0),
            b: u(-2.0, 2.0),
            c: u(-1.0, 1.0),
            omega: u(1.0, 9.0),
            phi: u(0.0, 6.0),
        }
    }

    fn eval(&self, x: f32, y: f32) -> f64 {
        let (x, y) = (f64::from(x), f64::from(y));
        (self.a * x + self.b * y).exp() + self.c * (self.omega * x + self.phi).sin()
    }

    fn exact(&self) -> f64 {
        let e = |k: f64| if k.abs() < 1e-12 { 1.0 } else { k.exp_m1() / k };
        e(self.a) * e(self.b)
            + self.c * (self.phi.cos() - (self.omega + self.phi).cos()) / self.omega
    }
}

/// Each pixel's estimate of `f` from its `n` samples, on 2D dimension 2 of [`DRAWS`] (the
/// third draw, so that the pattern of a later dimension is checked), for `pixels` pixels;
/// the 1D dimension 3 estimates `f(x, ½)`.
fn estimates(sampling: PixelSampling, f: &Integrand, pixels: u64, two_d: bool) -> Vec<f64> {
    (0..pixels)
        .map(|pixel| {
            let points = pixel_points(sampling, 11, pixel);
            let dim = if two_d { &points[2] } else { &points[3] };
            let sum: f64 = dim
                .iter()
                .map(|p| {
                    let y = if two_d { p[1] } else { 0.5 };
                    f.eval(p[0], y)
                })
                .sum();
            sum / dim.len() as f64
        })
        .collect()
}

fn mean_and_variance(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var)
}

/// The 1D integrand's exact value, `∫ f(x, ½) dx`, by composite Simpson (smooth: exact to
/// far below the standard errors).
fn exact_1d(f: &Integrand) -> f64 {
    let m = 20_000;
    let h = 1.0 / m as f64;
    let g = |x: f64| f.eval(x as f32, 0.5);
    let inner: f64 = (1..m)
        .map(|i| g(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 })
        .sum();
    (g(0.0) + g(1.0) + inner) * h / 3.0
}

/// The mean of many pixels' estimates is within 4 standard errors (plus `f32` rounding of
/// the points) of the exact integral, for random integrands, in 1D and 2D dimensions.
#[test]
fn pixel_estimates_are_unbiased() {
    let mut rng = Pcg32::new(2013, 7);
    let kinds = [
        SamplerKind::Independent,
        SamplerKind::Stratified { jitter: true },
        SamplerKind::MultiJitter { jitter: true },
        SamplerKind::LowDiscrepancy,
    ];
    for kind in kinds {
        for n in [4, 6, 16] {
            let sampling = PixelSampling::new(kind, n);
            for _ in 0..3 {
                let f = Integrand::random(&mut rng);
                for two_d in [true, false] {
                    let exact = if two_d { f.exact() } else { exact_1d(&f) };
                    let (mean, var) = mean_and_variance(&estimates(sampling, &f, 4000, two_d));
                    let se = (var / 4000.0).sqrt();
                    assert!(
                        (mean - exact).abs() < 4.0 * se + 1e-6 * exact.abs(),
                        "{kind:?} n {n} 2D {two_d}: {mean} vs {exact} (se {se})"
                    );
                }
            }
        }
    }
}

/// On a smooth integrand, each stratified kind's per-pixel estimates vary much less than
/// `independent`'s: stratification's variance falls as `n^-2` (1D) or `n^-1.5` (2D) against
/// `n^-1`, so at 16 samples a quarter of independent's variance is a loose bound.
#[test]
fn stratified_variance_is_below_independent() {
    let f = Integrand {
        a: 1.0,
        b: 0.5,
        c: 0.3,
        omega: 4.0,
        phi: 1.0,
    };
    for two_d in [true, false] {
        let var =
            |kind| mean_and_variance(&estimates(PixelSampling::new(kind, 16), &f, 1500, two_d)).1;
        let independent = var(SamplerKind::Independent);
        for kind in STRATIFIED.into_iter().filter(|k| {
            *k != SamplerKind::Stratified { jitter: false }
                && *k != SamplerKind::MultiJitter { jitter: false }
        }) {
            let v = var(kind);
            assert!(
                v < 0.25 * independent,
                "{kind:?} 2D {two_d}: {v} vs {independent}"
            );
        }
    }
}

/// Mitsuba 3.9's sample counts, read with `mi.load_dict({'type': t, 'sample_count':
/// n}).sample_count()`; rounding a rounded count changes nothing.
#[test]
fn sample_counts_round_as_mitsuba() {
    let ns = [1, 2, 3, 4, 5, 8, 9, 10, 17];
    let mitsuba = [
        (SamplerKind::Independent, [1, 2, 3, 4, 5, 8, 9, 10, 17]),
        (
            SamplerKind::Stratified { jitter: true },
            [1, 4, 4, 4, 9, 9, 9, 16, 25],
        ),
        (
            SamplerKind::MultiJitter { jitter: true },
            [1, 2, 3, 4, 6, 8, 9, 12, 20],
        ),
        (
            SamplerKind::LowDiscrepancy,
            [4, 4, 4, 4, 16, 16, 16, 16, 64],
        ),
    ];
    for (kind, counts) in mitsuba {
        for (n, c) in ns.iter().zip(counts) {
            assert_eq!(kind.round_sample_count(*n), c, "{kind:?} {n}");
        }
        for n in (1..2000).chain([MAX_STRATIFIED_COUNT - 1, MAX_STRATIFIED_COUNT]) {
            let c = kind.round_sample_count(n);
            assert!(
                c >= n && c <= MAX_STRATIFIED_COUNT.max(n),
                "{kind:?} {n}: {c}"
            );
            assert_eq!(kind.round_sample_count(c), c, "{kind:?} {n}");
        }
    }
}

/// The `<sampler>` of a one-sensor scene.
fn sampler_xml(xml: &str) -> Result<(SamplerDesc, Vec<String>), String> {
    sampler_read(xml, false)
}

fn sampler_read(xml: &str, lenient: bool) -> Result<(SamplerDesc, Vec<String>), String> {
    let scene = format!(
        "<scene version=\"3.0.0\">\n<sensor type=\"perspective\">\n{xml}\n</sensor>\n</scene>"
    );
    let root = load_str(&scene, Path::new("s.xml"), &[], &MemorySource::new()).unwrap();
    let sensor = root.children_of(ObjectKind::Sensor).next().unwrap();
    let sampler = sensor.children_of(ObjectKind::Sampler).next().unwrap();
    SamplerDesc::read(sampler, lenient).map_err(|e| e.to_string())
}

#[test]
fn samplers_read_mitsubas_parameters() {
    let (d, w) = sampler_xml(
        r#"<sampler type="stratified"><integer name="sample_count" value="10"/>
           <integer name="seed" value="7"/><boolean name="jitter" value="false"/></sampler>"#,
    )
    .unwrap();
    assert_eq!(
        d,
        SamplerDesc {
            kind: SamplerKind::Stratified { jitter: false },
            sample_count: 16,
            seed: 7
        }
    );
    assert!(
        w.len() == 1 && w[0].contains("s.xml:3") && w[0].contains("10 rounded up to 16"),
        "{w:?}"
    );
    let (d, w) = sampler_xml(r#"<sampler type="multijitter"/>"#).unwrap();
    assert_eq!(d.kind, SamplerKind::MultiJitter { jitter: true });
    assert_eq!((d.sample_count, w.len()), (4, 0));
    let (d, _) = sampler_xml(
        r#"<sampler type="ldsampler"><integer name="sample_count" value="64"/></sampler>"#,
    )
    .unwrap();
    assert_eq!((d.kind, d.sample_count), (SamplerKind::LowDiscrepancy, 64));
}

/// Bad parameters are errors naming the file, the line, the property and what was expected.
#[test]
fn bad_sampler_parameters_are_located_errors() {
    let cases = [
        (r#"<sampler type="stratified"><integer name="sample_count" value="0"/></sampler>"#, "s.xml:3", "sample_count"),
        (r#"<sampler type="ldsampler">
            <integer name="sample_count" value="-4"/></sampler>"#, "s.xml:4", "expected an integer in 1..=16777216"),
        (r#"<sampler type="multijitter"><integer name="sample_count" value="16777217"/></sampler>"#, "s.xml:3", "sample_count"),
        (r#"<sampler type="stratified"><float name="sample_count" value="4.5"/></sampler>"#, "s.xml:3", "expected an integer"),
        (r#"<sampler type="multijitter"><integer name="jitter" value="1"/></sampler>"#, "s.xml:3", "expected a boolean"),
        (r#"<sampler type="stratified"><integer name="seed" value="-1"/></sampler>"#, "s.xml:3", "seed"),
        (r#"<sampler type="orthogonal"/>"#, "s.xml:3", "unsupported sampler 'orthogonal' (supported: independent, stratified, multijitter, ldsampler)"),
    ];
    for (xml, loc, what) in cases {
        let e = sampler_xml(xml).unwrap_err();
        assert!(e.contains(loc) && e.contains(what), "{xml}: {e}");
    }
}

/// Lenient reading replaces an unsupported sampler by `independent`, keeping its count and
/// seed, with a located warning; its bad parameters are still errors.
#[test]
fn lenient_reading_replaces_unsupported_samplers() {
    let xml = r#"<sampler type="orthogonal"><integer name="sample_count" value="9"/><integer name="seed" value="3"/></sampler>"#;
    let (d, w) = sampler_read(xml, true).unwrap();
    assert_eq!(
        d,
        SamplerDesc {
            kind: SamplerKind::Independent,
            sample_count: 9,
            seed: 3
        }
    );
    assert!(
        w.len() == 1 && w[0].contains("s.xml:3") && w[0].contains("using independent"),
        "{w:?}"
    );
    let bad = r#"<sampler type="orthogonal"><integer name="sample_count" value="0"/></sampler>"#;
    assert!(sampler_read(bad, true)
        .unwrap_err()
        .contains("sample_count"));
}

/// Different dimensions of a sample are independent: a path's successive bounces must not
/// reuse one pattern. The correlation of every pair of dimensions' first coordinates, over
/// 4000 samples, is within 5 standard errors (`1/√4000`) of zero.
#[test]
fn dimensions_are_uncorrelated() {
    for kind in STRATIFIED {
        let sampling = PixelSampling::new(kind, 16);
        let points: Vec<_> = (0..250).map(|p| pixel_points(sampling, 1, p)).collect();
        for a in 0..DRAWS.len() {
            for b in a + 1..DRAWS.len() {
                let pairs: Vec<(f64, f64)> = points
                    .iter()
                    .flat_map(|px| px[a].iter().zip(&px[b]))
                    .map(|(u, v)| (f64::from(u[0]) - 0.5, f64::from(v[0]) - 0.5))
                    .collect();
                let n = pairs.len() as f64;
                // Uniform coordinates have variance 1/12.
                let r = pairs.iter().map(|(u, v)| u * v).sum::<f64>() / n * 12.0;
                assert!(
                    r.abs() < 5.0 / n.sqrt(),
                    "{kind:?}: dimensions {a}, {b}: r = {r}"
                );
            }
        }
    }
}
