use super::*;
use crate::bsdfs::BsdfFlags;
use crate::chi2::{assert_chi2, Chi2Test, Pcg32};
use crate::integrators::BsdfSampling;
use crate::materials::tests::object;
use crate::materials::MaterialLoader;
use crate::test_util::{Lambert, Stats};
use skeltrace_scene::{ObjectKind, Value};
use std::f32::consts::PI;

/// A guide with one fixed importance point.
#[derive(Debug)]
struct FixedPoint(Vec3);

impl ImportanceGuide for FixedPoint {
    fn importance_point(&self, _si: &SurfaceInteraction) -> Option<Vec3> {
        Some(self.0)
    }
}

/// A test BSDF that scatters over the whole sphere (uniformly), so that every direction a
/// lobe draws is kept: the mixture's density is then tested on the full sphere.
#[derive(Debug)]
struct UniformSphere;

impl Bsdf for UniformSphere {
    fn sample(
        &self,
        _si: &SurfaceInteraction,
        _wo: Vec3,
        _u1: f32,
        u2: Vec2,
    ) -> Option<BsdfSample> {
        let z = 1.0 - 2.0 * u2.x;
        let r = (1.0 - z * z).max(0.0).sqrt();
        let (s, c) = sin_cos_turns(u2.y);
        let wi = Vec3::new(r * c, r * s, z);
        Some(BsdfSample::smooth(
            wi,
            Spectrum::splat(0.5),
            1.0 / (4.0 * PI),
        ))
    }

    fn eval(&self, _si: &SurfaceInteraction, _wo: Vec3, _wi: Vec3) -> Spectrum {
        Spectrum::splat(0.5 / (4.0 * PI))
    }

    fn pdf(&self, _si: &SurfaceInteraction, _wo: Vec3, _wi: Vec3) -> f32 {
        1.0 / (4.0 * PI)
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: false,
            smooth: true,
        }
    }
}

fn si() -> SurfaceInteraction {
    SurfaceInteraction::at_uv(Vec2::new(0.3, 0.6))
}

fn strategy(target: Vec3, guide_prob: f32, exponent: f32) -> GuidedSampling {
    let settings = GuidingSettings {
        guide_prob,
        exponent,
    };
    GuidedSampling::new(Arc::new(FixedPoint(target)), settings).unwrap()
}

/// Axes above, along and below the surface (the lobe is a density on the whole sphere).
fn axes() -> [Vec3; 4] {
    [
        Vec3::Z,
        Vec3::new(0.6, -0.3, 0.5).normalize(),
        Vec3::new(1.0, 0.2, 0.0).normalize(),
        Vec3::new(-0.2, 0.4, -0.9).normalize(),
    ]
}

#[test]
fn power_cosine_lobe_draws_its_density() {
    let test = Chi2Test {
        test_count: 12,
        ..Default::default()
    };
    for axis in axes() {
        // Whole exponents take `powi`, the others `powf`.
        for s in [0.0, 2.0, 2.5, 30.0] {
            let lobe = PowerCosineLobe::new(axis, s);
            assert_chi2(
                &format!("lobe axis {axis} s {s}"),
                &test,
                |rng| Some(lobe.sample(rng.next_2d())),
                |w| lobe.pdf(w) as f64,
            );
        }
    }
}

#[test]
fn folded_lobe_draws_its_density() {
    let test = Chi2Test {
        test_count: 8,
        ..Default::default()
    };
    for axis in axes() {
        for side in [1.0, -1.0] {
            let lobe = PowerCosineLobe::new(axis, 3.0);
            assert_chi2(
                &format!("folded lobe axis {axis} side {side}"),
                &test,
                |rng| Some(lobe.sample_folded(rng.next_2d(), side)),
                |w| lobe.pdf_folded(w, side) as f64,
            );
        }
    }
}

#[test]
fn mixture_draws_the_density_its_pdf_reports() {
    let test = Chi2Test {
        test_count: 8,
        ..Default::default()
    };
    let si = si();
    let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
    for axis in axes() {
        for (c, s) in [(0.5, 2.0), (0.8, 10.0)] {
            let strategy = strategy(si.p + axis * 3.0, c, s);
            let at = strategy.at_vertex(&si, &UniformSphere);
            assert!(at.is_some(), "the mixture is on at a smooth BSDF");
            assert_chi2(
                &format!("mixture axis {axis} c {c} s {s}"),
                &test,
                |rng| {
                    let bs = strategy.sample(&at, &si, &UniformSphere, wo, rng)?;
                    Some(bs.wi)
                },
                |wi| strategy.pdf(&at, &si, &UniformSphere, wo, wi) as f64,
            );
        }
    }
}

/// With real BSDFs (whose support is a hemisphere), each sample's weight is
/// `eval / pdf` with the pdf that [`DirectionStrategy::pdf`] reports, and the pdf includes
/// the lobe; the folded lobe leaves no sample below the surface.
#[test]
fn samples_weigh_eval_over_the_mixture_pdf() {
    let si = si();
    let wo = Vec3::new(-0.2, 0.3, 0.8).normalize();
    let mut loader = MaterialLoader::new(".", false);
    let bsdfs: Vec<Arc<dyn Bsdf>> = [
        object(ObjectKind::Bsdf, "diffuse", vec![]),
        object(
            ObjectKind::Bsdf,
            "roughconductor",
            vec![("alpha", Value::Float(0.3))],
        ),
    ]
    .into_iter()
    .map(|o| loader.bsdf(&Arc::new(o)).unwrap())
    .collect();
    for bsdf in &bsdfs {
        let strategy = strategy(si.p + Vec3::new(1.0, 0.0, 0.2), 0.6, 4.0);
        let mut rng = Pcg32::new(11);
        let at = strategy.at_vertex(&si, bsdf.as_ref());
        for _ in 0..2000 {
            let Some(bs) = strategy.sample(&at, &si, bsdf.as_ref(), wo, &mut rng) else {
                continue;
            };
            assert!(bs.wi.z > 0.0, "{}", bs.wi);
            let pdf = strategy.pdf(&at, &si, bsdf.as_ref(), wo, bs.wi);
            assert!((bs.pdf - pdf).abs() <= 1e-5 * pdf, "{} vs {pdf}", bs.pdf);
            assert!(pdf > bsdf.pdf(&si, wo, bs.wi) * 0.4 - 1e-6);
            let expected = bsdf.eval(&si, wo, bs.wi) / pdf;
            assert!((bs.weight - expected).abs().max_element() <= 1e-4 * expected.max_element());
        }
    }
}

/// The mixture is an unbiased estimator of the reflected fraction `∫ f cos dω` for any
/// importance point, one toward the horizon or behind the surface included.
#[test]
fn mixture_estimates_the_albedo_for_any_importance_point() {
    let si = si();
    let wo = Vec3::new(0.1, 0.2, 0.95).normalize();
    let albedo = 0.6;
    let lambert = Lambert(Spectrum::splat(albedo));
    for axis in axes() {
        let strategy = strategy(si.p + axis, 0.5, 8.0);
        let mut rng = Pcg32::new(5);
        let mut stats = Stats::default();
        let at = strategy.at_vertex(&si, &lambert);
        for _ in 0..200_000 {
            let w = strategy
                .sample(&at, &si, &lambert, wo, &mut rng)
                .map_or(0.0, |bs| bs.weight.x);
            stats.add(w as f64);
        }
        assert!(
            stats.agrees(albedo as f64, 4.0, 1e-4),
            "axis {axis}: mean {} ± {} vs {albedo}",
            stats.mean(),
            stats.std_error()
        );
    }
}

#[test]
fn settings_outside_their_range_are_refused() {
    for (c, s) in [
        (1.0, 2.0),
        (-0.1, 2.0),
        (f32::NAN, 2.0),
        (0.5, -1.0),
        (0.5, f32::INFINITY),
    ] {
        let settings = GuidingSettings {
            guide_prob: c,
            exponent: s,
        };
        assert!(settings.validate().is_err(), "c {c} s {s}");
    }
    assert!(GuidingSettings::default().validate().is_ok());
}

/// At a delta BSDF the vertex has no mixture, and the strategy is the BSDF's own sampling:
/// same draws, same sample.
#[test]
fn delta_bsdfs_are_sampled_as_the_bsdf_samples() {
    let mut loader = MaterialLoader::new(".", false);
    let mirror = loader
        .bsdf(&Arc::new(object(ObjectKind::Bsdf, "conductor", vec![])))
        .unwrap();
    let si = si();
    let wo = Vec3::new(0.3, 0.1, 0.9).normalize();
    let strategy = strategy(si.p + Vec3::Z, 0.6, 4.0);
    let at = strategy.at_vertex(&si, mirror.as_ref());
    assert!(at.is_none());
    let (mut a, mut b) = (Pcg32::new(3), Pcg32::new(3));
    let guided = strategy
        .sample(&at, &si, mirror.as_ref(), wo, &mut a)
        .unwrap();
    let plain = BsdfSampling
        .sample(&(), &si, mirror.as_ref(), wo, &mut b)
        .unwrap();
    assert_eq!(
        (guided.wi, guided.weight, guided.delta),
        (plain.wi, plain.weight, plain.delta)
    );
    assert!(guided.delta);
}
