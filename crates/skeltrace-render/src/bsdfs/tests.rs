//! Tests shared by every BSDF: chi-square of `sample` against `pdf`, `weight = eval / pdf`,
//! reciprocity, energy, and agreement with reference values computed by Mitsuba 3.

use super::*;
use crate::chi2::{assert_chi2, Chi2Test, Pcg32};
use crate::materials::tests::si_at;
use crate::sampler::Sampler;
use crate::textures::ConstantTexture;
use std::f32::consts::PI;
use std::sync::Arc;

pub(super) fn si() -> SurfaceInteraction {
    si_at(Vec2::new(0.3, 0.6))
}

pub(super) fn constant(v: f32) -> Arc<ConstantTexture> {
    Arc::new(ConstantTexture(Vec3::splat(v)))
}

/// A unit direction at polar angle `theta` (degrees) and azimuth `phi` (degrees).
pub(super) fn dir(theta: f32, phi: f32) -> Vec3 {
    let (t, p) = (theta.to_radians(), phi.to_radians());
    Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
}

/// Chi-square test of the non-delta samples of `bsdf` at `wo` against its pdf.
pub(super) fn chi2_bsdf(what: &str, bsdf: &dyn Bsdf, wo: Vec3, test_count: usize) {
    let si = si();
    let test = Chi2Test {
        test_count,
        ires: 8,
        ..Default::default()
    };
    assert_chi2(
        &format!("{what}, wo = {wo}"),
        &test,
        |rng| {
            let u1 = rng.next_1d();
            let s = bsdf.sample(&si, wo, u1, rng.next_2d())?;
            (!s.delta).then_some(s.wi)
        },
        |wi| bsdf.pdf(&si, wo, wi) as f64,
    );
}

/// Relative difference, tolerant near zero.
fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-6
}

/// Every non-delta sample's weight equals `eval / pdf` and its pdf equals `pdf()`.
pub(super) fn check_weights(what: &str, bsdf: &dyn Bsdf, wo: Vec3) {
    let si = si();
    let mut rng = Pcg32::new(11);
    for _ in 0..2000 {
        let u1 = rng.next_1d();
        let Some(s) = bsdf.sample(&si, wo, u1, rng.next_2d()) else {
            continue;
        };
        assert!(
            s.weight.is_finite() && s.weight.min_element() >= 0.0,
            "{what}: weight {}",
            s.weight
        );
        if s.delta {
            continue;
        }
        let pdf = bsdf.pdf(&si, wo, s.wi);
        assert!(close(s.pdf, pdf, 1e-3), "{what}: pdf {} vs {pdf}", s.pdf);
        let want = bsdf.eval(&si, wo, s.wi) / pdf;
        for c in 0..3 {
            assert!(
                close(s.weight[c], want[c], 2e-3),
                "{what}: wo {wo} wi {}: weight {} vs eval/pdf {want}",
                s.wi,
                s.weight
            );
        }
    }
}

/// `eval(wo, wi) / |cos wi| == eval(wi, wo) / |cos wo|` on random direction pairs.
pub(super) fn check_reciprocity(what: &str, bsdf: &dyn Bsdf) {
    let si = si();
    let mut rng = Pcg32::new(5);
    let sphere = |rng: &mut Pcg32| {
        let u = rng.next_2d();
        let z = 1.0 - 2.0 * u.x;
        let r = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(r * (2.0 * PI * u.y).cos(), r * (2.0 * PI * u.y).sin(), z)
    };
    for _ in 0..2000 {
        let (a, b) = (sphere(&mut rng), sphere(&mut rng));
        if a.z.abs() < 1e-2 || b.z.abs() < 1e-2 {
            continue;
        }
        let fab = bsdf.eval(&si, a, b) / b.z.abs();
        let fba = bsdf.eval(&si, b, a) / a.z.abs();
        for c in 0..3 {
            assert!(
                close(fab[c], fba[c], 2e-3),
                "{what}: f({a}, {b}) = {fab} but f({b}, {a}) = {fba}"
            );
        }
    }
}

/// Monte-Carlo albedo at `wo`: the mean of all samples' weights (delta ones included).
pub(super) fn albedo_mc(bsdf: &dyn Bsdf, wo: Vec3, n: usize) -> Vec3 {
    let si = si();
    let mut rng = Pcg32::new(23);
    let mut sum = Vec3::ZERO;
    for _ in 0..n {
        let u1 = rng.next_1d();
        if let Some(s) = bsdf.sample(&si, wo, u1, rng.next_2d()) {
            sum += s.weight;
        }
    }
    sum / n as f32
}

/// Deterministic albedo at `wo`: `∫ eval(wo, wi) dwi` over reflected directions, written as an
/// integral over half vectors `m` (`dwi = 4 |wo·m| dm`) with polar angles spaced as
/// `tan θm = alpha · tan τ`, `τ` uniform, so that a lobe of width `alpha` is well resolved.
pub(super) fn albedo_quadrature(bsdf: &dyn Bsdf, wo: Vec3, alpha: f32) -> Vec3 {
    let si = si();
    let (n_tau, n_phi) = (600, 240);
    let (alpha, half_pi) = (alpha as f64, std::f64::consts::FRAC_PI_2);
    let mut sum = glam::DVec3::ZERO;
    for i in 0..n_tau {
        let tau = (i as f64 + 0.5) / n_tau as f64 * half_pi;
        let theta = (alpha * tau.tan()).atan();
        let dtheta = alpha / (tau.cos().powi(2) * (1.0 + (alpha * tau.tan()).powi(2)));
        for j in 0..n_phi {
            let phi = (j as f64 + 0.5) / n_phi as f64 * 2.0 * std::f64::consts::PI;
            let m = Vec3::new(
                (theta.sin() * phi.cos()) as f32,
                (theta.sin() * phi.sin()) as f32,
                theta.cos() as f32,
            );
            let wo_m = wo.dot(m);
            if wo_m <= 0.0 {
                continue;
            }
            let wi = reflect_about(wo, m);
            let f = bsdf.eval(&si, wo, wi).as_dvec3();
            let jacobian = 4.0 * wo_m as f64 * theta.sin() * dtheta;
            sum += f * jacobian;
        }
    }
    let cell = (half_pi / n_tau as f64) * (2.0 * std::f64::consts::PI / n_phi as f64);
    (sum * cell).as_vec3()
}

// ------------------------------------------------------------------------------------------
// diffuse and twosided
// ------------------------------------------------------------------------------------------

#[test]
fn diffuse_samples_match_pdf_and_weights() {
    let bsdf = Diffuse::new(Arc::new(ConstantTexture(Vec3::new(0.2, 0.5, 0.9))));
    for theta in [0.0, 45.0, 85.0] {
        let wo = dir(theta, 30.0);
        chi2_bsdf("diffuse", &bsdf, wo, 3);
        check_weights("diffuse", &bsdf, wo);
    }
    check_reciprocity("diffuse", &bsdf);
}

#[test]
fn diffuse_is_one_sided_and_conserves_energy() {
    let bsdf = Diffuse::new(constant(1.0));
    let si = si();
    let (up, down) = (dir(30.0, 0.0), dir(150.0, 0.0));
    assert_eq!(bsdf.eval(&si, up, down), Vec3::ZERO);
    assert_eq!(bsdf.eval(&si, down, up), Vec3::ZERO);
    assert!(bsdf.sample(&si, down, 0.5, Vec2::splat(0.5)).is_none());
    for theta in [0.0, 60.0, 89.0] {
        let wo = dir(theta, 10.0);
        let a = albedo_quadrature(&bsdf, wo, 1.0);
        assert!((a - Vec3::ONE).abs().max_element() < 2e-3, "albedo {a}");
        let mc = albedo_mc(&bsdf, wo, 1000);
        assert!((mc - Vec3::ONE).abs().max_element() < 1e-6, "albedo {mc}");
    }
}

#[test]
fn cosine_hemisphere_warp_is_a_cosine_distribution() {
    let test = Chi2Test::default();
    assert_chi2(
        "square_to_cosine_hemisphere",
        &test,
        |rng| Some(square_to_cosine_hemisphere(rng.next_2d())),
        |w| square_to_cosine_hemisphere_pdf(w) as f64,
    );
}

#[test]
fn twosided_mirrors_the_lower_side() {
    let front = Arc::new(Diffuse::new(Arc::new(ConstantTexture(Vec3::new(
        0.2, 0.4, 0.6,
    )))));
    let back = Arc::new(Diffuse::new(constant(0.9)));
    let bsdf = TwoSided::new(front.clone(), back.clone());
    let si = si();
    let mirror = |w: Vec3| Vec3::new(w.x, w.y, -w.z);
    let mut rng = Pcg32::new(9);
    for _ in 0..200 {
        let wo = square_to_cosine_hemisphere(rng.next_2d());
        let wi = square_to_cosine_hemisphere(rng.next_2d());
        assert_eq!(bsdf.eval(&si, wo, wi), front.eval(&si, wo, wi));
        assert_eq!(
            bsdf.eval(&si, mirror(wo), mirror(wi)),
            back.eval(&si, wo, wi)
        );
        assert_eq!(bsdf.pdf(&si, mirror(wo), mirror(wi)), back.pdf(&si, wo, wi));
        // Opposite sides: no transmission through a reflecting surface.
        assert_eq!(bsdf.eval(&si, wo, mirror(wi)), Vec3::ZERO);
        let u = rng.next_2d();
        let s = bsdf.sample(&si, mirror(wo), 0.5, u).unwrap();
        let t = back.sample(&si, wo, 0.5, u).unwrap();
        assert_eq!(s.wi, mirror(t.wi));
        assert_eq!(s.weight, t.weight);
    }
    chi2_bsdf("twosided diffuse, back", &bsdf, dir(120.0, 40.0), 1);
    check_weights("twosided diffuse, back", &bsdf, dir(120.0, 40.0));
    check_reciprocity("twosided diffuse", &bsdf);
}
