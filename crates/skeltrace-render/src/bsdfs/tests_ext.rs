//! Tests of the transmissive and wrapper BSDFs (`roughdielectric`, `thindielectric`,
//! `blendbsdf`, `mask`) and of textured roughness: chi-square of `sample` against `pdf`,
//! weights, reciprocity, energy against independent quadratures, and the loader's errors.
//! Their agreement with Mitsuba 3 is tested with the other BSDFs' in `tests.rs`.

use super::fresnel::fresnel_dielectric;
use super::microfacet::{
    eval_reflectance, eval_transmittance, MicrofacetDistribution, MicrofacetType,
};
use super::tests::{
    albedo_mc, build, check_weights, chi2_bsdf, chi2_with, dir, si, string, testdata,
};
use super::*;
use crate::chi2::{Chi2Test, Pcg32};
use crate::materials::tests::{object, si_at};
use crate::materials::MaterialLoader;
use crate::sampler::Sampler;
use skeltrace_scene::{Object, ObjectKind, Value};
use std::f32::consts::PI;
use std::sync::Arc;

/// A BSDF with nested BSDF objects, built by the loader.
fn wrapper(plugin: &str, props: Vec<(&str, Value)>, nested: Vec<Object>) -> Arc<dyn Bsdf> {
    let mut obj = object(ObjectKind::Bsdf, plugin, props);
    obj.children = nested.into_iter().map(Arc::new).collect();
    MaterialLoader::new(testdata(), false)
        .bsdf(&Arc::new(obj))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn bsdf_object(plugin: &str, props: Vec<(&str, Value)>) -> Object {
    object(ObjectKind::Bsdf, plugin, props)
}

/// A checkerboard texture of two grey levels: `a` around uv (0.25, 0.25), `b` around
/// (0.75, 0.25).
fn checker(a: f64, b: f64) -> Value {
    Value::Object(Arc::new(object(
        ObjectKind::Texture,
        "checkerboard",
        vec![("color0", Value::Float(a)), ("color1", Value::Float(b))],
    )))
}

const IN_COLOR0: Vec2 = Vec2::new(0.25, 0.25);
const IN_COLOR1: Vec2 = Vec2::new(0.75, 0.25);

/// A uniformly distributed unit vector.
fn sphere(rng: &mut Pcg32) -> Vec3 {
    let u = rng.next_2d();
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * (2.0 * PI * u.y).cos(), r * (2.0 * PI * u.y).sin(), z)
}

/// `a ≈ b` per channel within relative `rel` (plus a small absolute slack).
fn close3(a: Vec3, b: Vec3, rel: f32) -> bool {
    (a - b).abs().cmple(rel * a.abs().max(b.abs()) + 1e-6).all()
}

fn close(a: f32, b: f32, rel: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-6
}

/// A rough dielectric under test.
struct RoughCase {
    what: String,
    bsdf: Arc<dyn Bsdf>,
    int_ior: f32,
    ext_ior: f32,
    /// Beckmann with visible normals, whose pdf uses Smith's approximate G1.
    approximate: bool,
}

impl RoughCase {
    fn new(
        kind: &str,
        what: &str,
        mut props: Vec<(&str, Value)>,
        int_ior: f32,
        ext_ior: f32,
    ) -> Self {
        props.extend([
            ("distribution", string(kind)),
            ("int_ior", Value::Float(int_ior as f64)),
            ("ext_ior", Value::Float(ext_ior as f64)),
        ]);
        Self {
            what: format!("roughdielectric {what}"),
            bsdf: build("roughdielectric", props),
            int_ior,
            ext_ior,
            approximate: kind == "beckmann" && !what.contains("all normals"),
        }
    }
}

fn rough_dielectrics() -> Vec<RoughCase> {
    let alpha = |a: f64| vec![("alpha", Value::Float(a))];
    let all_normals = |a: f64| {
        vec![
            ("alpha", Value::Float(a)),
            ("sample_visible", Value::Bool(false)),
        ]
    };
    let anisotropic = vec![
        ("alpha_u", Value::Float(0.05)),
        ("alpha_v", Value::Float(0.3)),
    ];
    vec![
        RoughCase::new("ggx", "ggx 0.1", alpha(0.1), 1.5, 1.0),
        RoughCase::new("ggx", "ggx 0.4", alpha(0.4), 1.5, 1.0),
        RoughCase::new("ggx", "ggx 0.05 x 0.3", anisotropic, 1.33, 1.0),
        RoughCase::new("beckmann", "beckmann 0.2", alpha(0.2), 1.5, 1.0),
        RoughCase::new(
            "beckmann",
            "beckmann 0.3, all normals",
            all_normals(0.3),
            1.5,
            1.0,
        ),
        RoughCase::new(
            "ggx",
            "ggx 0.3, all normals, denser outside",
            all_normals(0.3),
            1.0,
            1.6,
        ),
    ]
}

/// With radiance scaling, `f(a, b) / η_a² = f(b, a) / η_b²`, `η` the IOR of a direction's
/// side: Walter's BTDF satisfies `f(a, b) / η_b² = f(b, a) / η_a²` and radiance transport
/// multiplies it by `(η_a / η_b)²`. Reflection (same side) is plainly symmetric.
fn check_adjusted_reciprocity(what: &str, bsdf: &dyn Bsdf, int_ior: f32, ext_ior: f32) {
    let si = si();
    let ior = |w: Vec3| if w.z > 0.0 { ext_ior } else { int_ior };
    let mut rng = Pcg32::new(5);
    let mut transmitting = 0;
    for _ in 0..3000 {
        let (a, b) = (sphere(&mut rng), sphere(&mut rng));
        if a.z.abs() < 1e-2 || b.z.abs() < 1e-2 {
            continue;
        }
        let fab = bsdf.eval(&si, a, b) / (b.z.abs() * ior(a).powi(2));
        let fba = bsdf.eval(&si, b, a) / (a.z.abs() * ior(b).powi(2));
        // Near total internal reflection `1 − F` loses relative precision in f32.
        let tolerance = 2e-3 * fab.abs().max(fba.abs()) + 1e-4;
        assert!(
            (fab - fba).abs().cmple(tolerance).all(),
            "{what}: f({a}, {b}) = {fab} but f({b}, {a}) = {fba}"
        );
        transmitting += (a.z * b.z < 0.0 && fab.x > 0.0) as usize;
    }
    assert!(
        transmitting > 100,
        "{what}: {transmitting} transmitting pairs"
    );
}

#[test]
fn rough_dielectric_samples_match_pdf_weights_and_reciprocity() {
    let cases = rough_dielectrics();
    // Outside at two angles, inside near the normal and beyond the critical angle.
    let wos = [dir(25.0, 30.0), dir(70.0, 200.0), dir(160.0, 300.0)];
    let count = cases.len() * wos.len();
    for case in &cases {
        for &wo in &wos {
            let test = Chi2Test {
                test_count: count,
                samples: 100_000,
                ires: 8,
                mass_tolerance: case.approximate.then_some(0.005),
                ..Default::default()
            };
            chi2_with(&case.what, &*case.bsdf, wo, &test);
            check_weights(&case.what, &*case.bsdf, wo);
        }
        check_adjusted_reciprocity(&case.what, &*case.bsdf, case.int_ior, case.ext_ior);
    }
}

/// Mean sample weights of reflection and of transmission at `wo`, the latter multiplied by
/// the sample's `η²` to undo the radiance scaling (so that they are energy fractions).
fn energy_split(bsdf: &dyn Bsdf, wo: Vec3, n: usize) -> (f32, f32) {
    let si = si();
    let mut rng = Pcg32::new(31);
    let (mut r, mut t) = (0.0f64, 0.0f64);
    for _ in 0..n {
        let u1 = rng.next_1d();
        let Some(s) = bsdf.sample(&si, wo, u1, rng.next_2d()) else {
            continue;
        };
        if s.wi.z * wo.z > 0.0 {
            r += s.weight.x as f64;
        } else {
            t += (s.weight.x * s.eta * s.eta) as f64;
        }
    }
    ((r / n as f64) as f32, (t / n as f64) as f32)
}

/// A white rough dielectric keeps all the energy of one scattering event: its Monte-Carlo
/// reflected and transmitted energies equal the quadratures of `∫ F G1 D_wo` and
/// `∫ (1 − F) G1 D_wo` over visible normals (Mitsuba's `eval_reflectance`/
/// `eval_transmittance`), from both sides, whichever normals are sampled (with all normals
/// this tests the ratio of distributions in the weights: without it, as in Mitsuba 3, the
/// transmitted energy at 80° is 0.815 instead of 0.757). What is missing from 1 is the
/// multiple scattering the model ignores: nothing when nearly smooth, more when rough.
#[test]
fn white_rough_dielectric_loses_only_multiple_scattering() {
    let eta = 1.5;
    for (kind, alpha, visible) in [
        (MicrofacetType::Ggx, 0.02, true),
        (MicrofacetType::Ggx, 0.3, true),
        (MicrofacetType::Ggx, 0.7, true),
        (MicrofacetType::Beckmann, 0.3, true),
        (MicrofacetType::Ggx, 0.3, false),
        (MicrofacetType::Beckmann, 0.3, false),
    ] {
        let name = if kind == MicrofacetType::Ggx {
            "ggx"
        } else {
            "beckmann"
        };
        let bsdf = build(
            "roughdielectric",
            vec![
                ("distribution", string(name)),
                ("alpha", Value::Float(alpha as f64)),
                ("sample_visible", Value::Bool(visible)),
                ("int_ior", Value::Float(eta as f64)),
                ("ext_ior", Value::Float(1.0)),
            ],
        );
        let distr = MicrofacetDistribution::new(kind, alpha, alpha, true);
        for theta in [0.0f32, 50.0, 80.0, 150.0] {
            let wo = dir(theta, 10.0);
            // From inside, the mirrored problem with the inverse IOR.
            let (w, e) = if wo.z > 0.0 {
                (wo, eta)
            } else {
                (-wo, 1.0 / eta)
            };
            let (want_r, want_t) = (
                eval_reflectance(&distr, w, e),
                eval_transmittance(&distr, w, e),
            );
            let (r, t) = energy_split(&*bsdf, wo, 60_000);
            let what = format!("{name} {alpha} visible {visible} at {theta}°");
            assert!((r - want_r).abs() < 0.01, "{what}: R {r} vs {want_r}");
            assert!((t - want_t).abs() < 0.01, "{what}: T {t} vs {want_t}");
            assert!(want_r + want_t <= 1.0 + 2e-3, "{what}: {want_r} + {want_t}");
            if alpha < 0.05 && theta < 60.0 {
                assert!(r + t > 0.99, "{what}: R {r} + T {t}");
            }
        }
    }
}

/// Transmitted radiance is scaled by `(η_wo / η_wi)²`: a sample entering glass carries
/// `1/η²` of what a reflection carries per unit of energy, and one leaving it `η²`.
#[test]
fn rough_dielectric_scales_transmitted_radiance() {
    let si = si();
    let bsdf = build(
        "roughdielectric",
        vec![
            ("distribution", string("ggx")),
            ("alpha", Value::Float(0.2)),
            ("int_ior", Value::Float(1.5)),
            ("ext_ior", Value::Float(1.0)),
        ],
    );
    let mut rng = Pcg32::new(3);
    let mut seen = [false; 2];
    for wo in [dir(30.0, 0.0), dir(170.0, 0.0)] {
        for _ in 0..500 {
            let u1 = rng.next_1d();
            let Some(s) = bsdf.sample(&si, wo, u1, rng.next_2d()) else {
                continue;
            };
            if s.wi.z * wo.z > 0.0 {
                assert_eq!(s.eta, 1.0);
                continue;
            }
            let entering = wo.z > 0.0;
            let want_eta = if entering { 1.5 } else { 1.0 / 1.5 };
            assert!((s.eta - want_eta).abs() < 1e-6, "eta {}", s.eta);
            // With visible normals the weight is G1(wi) / η², and G1 ≤ 1.
            let g1 = s.weight.x * s.eta * s.eta;
            assert!(g1 > 0.0 && g1 <= 1.0 + 1e-5, "{}", s.weight);
            seen[entering as usize] = true;
        }
    }
    assert_eq!(seen, [true, true]);
}

/// The slab reflects `r + t² r (1 + r² + r⁴ + …)` (summed here bounce by bounce) and
/// transmits the rest straight through, `R + T = 1`, the same from both sides.
#[test]
fn thin_dielectric_sums_internal_reflections() {
    let si = si();
    let white = build(
        "thindielectric",
        vec![
            ("int_ior", Value::Float(1.5)),
            ("ext_ior", string("vacuum")),
        ],
    );
    let coloured = build(
        "thindielectric",
        vec![
            ("int_ior", Value::Float(1.5)),
            ("ext_ior", string("vacuum")),
            ("specular_reflectance", Value::Rgb([0.2, 0.4, 0.6])),
            ("specular_transmittance", Value::Rgb([0.9, 0.5, 0.1])),
        ],
    );
    assert!(white.flags().delta && !white.flags().smooth);
    for theta in [0.0f32, 30.0, 60.0, 85.0, 120.0, 175.0] {
        let wo = dir(theta, 40.0);
        let r = fresnel_dielectric(wo.z.abs(), 1.5).r as f64;
        let t = 1.0 - r;
        // Light leaving by the front face after 2k + 1 internal passes.
        let (mut reflectance, mut path) = (r, t * t * r);
        for _ in 0..100 {
            reflectance += path;
            path *= r * r;
        }
        let n = 10_000;
        let (mut reflected, mut mean_weight) = (0usize, 0.0f64);
        for i in 0..n {
            let u1 = (i as f32 + 0.5) / n as f32;
            let s = white.sample(&si, wo, u1, Vec2::ZERO).unwrap();
            assert!(s.delta && s.eta == 1.0);
            if s.wi.z * wo.z > 0.0 {
                reflected += 1;
                assert!((s.wi - reflect(wo)).length() < 1e-6);
                assert!((s.pdf as f64 - reflectance).abs() < 1e-5);
            } else {
                assert_eq!(s.wi, -wo);
                assert!((s.pdf as f64 - (1.0 - reflectance)).abs() < 1e-5);
            }
            mean_weight += s.weight.x as f64 / n as f64;
            let c = coloured.sample(&si, wo, u1, Vec2::ZERO).unwrap();
            let want = if c.wi == -wo {
                Vec3::new(0.9, 0.5, 0.1)
            } else {
                Vec3::new(0.2, 0.4, 0.6)
            };
            assert_eq!(c.weight, want);
        }
        let frac = reflected as f64 / n as f64;
        assert!(
            (frac - reflectance).abs() < 2e-4,
            "θ {theta}: {frac} vs {reflectance}"
        );
        assert!(
            (mean_weight - 1.0).abs() < 1e-6,
            "θ {theta}: R + T = {mean_weight}"
        );
        let null = coloured.null_transmission(&si, wo);
        let want = Vec3::new(0.9, 0.5, 0.1) * (1.0 - reflectance) as f32;
        assert!(close3(null, want, 1e-5), "θ {theta}: {null} vs {want}");
        let back = Vec3::new(wo.x, wo.y, -wo.z);
        assert_eq!(
            white.null_transmission(&si, back),
            white.null_transmission(&si, wo)
        );
        assert_eq!(white.eval(&si, wo, -wo), Vec3::ZERO);
        assert_eq!(white.pdf(&si, wo, reflect(wo)), 0.0);
    }
}

fn diffuse_object(rgb: [f32; 3]) -> Object {
    bsdf_object("diffuse", vec![("reflectance", Value::Rgb(rgb))])
}

fn rough_conductor_object(kind: &str, alpha: f64) -> Object {
    bsdf_object(
        "roughconductor",
        vec![
            ("distribution", string(kind)),
            ("alpha", Value::Float(alpha)),
            ("material", string("Cu")),
        ],
    )
}

fn rough_dielectric_object(alpha: f64) -> Object {
    bsdf_object(
        "roughdielectric",
        vec![
            ("distribution", string("ggx")),
            ("alpha", Value::Float(alpha)),
        ],
    )
}

fn build_object(obj: Object) -> Arc<dyn Bsdf> {
    MaterialLoader::new(testdata(), false)
        .bsdf(&Arc::new(obj))
        .unwrap_or_else(|e| panic!("{e}"))
}

/// `eval` and `pdf` of `bsdf` equal `Σ wᵢ evalᵢ` and `Σ wᵢ pdfᵢ` on random pairs.
fn check_mixture(what: &str, bsdf: &dyn Bsdf, parts: &[(f32, &dyn Bsdf)], si: &SurfaceInteraction) {
    let mut rng = Pcg32::new(13);
    for _ in 0..500 {
        let (wo, wi) = (sphere(&mut rng), sphere(&mut rng));
        let want_f = parts
            .iter()
            .map(|(w, b)| b.eval(si, wo, wi) * *w)
            .sum::<Vec3>();
        let want_pdf: f32 = parts.iter().map(|(w, b)| b.pdf(si, wo, wi) * w).sum();
        assert!(
            close3(bsdf.eval(si, wo, wi), want_f, 1e-5),
            "{what}: {wo} {wi}"
        );
        assert!(
            close(bsdf.pdf(si, wo, wi), want_pdf, 1e-5),
            "{what}: {wo} {wi}"
        );
    }
}

#[test]
fn blend_is_the_weighted_mixture_and_samples_it() {
    let si = si();
    let pairs = [
        (
            "diffuse + roughconductor",
            diffuse_object([0.2, 0.6, 0.4]),
            rough_conductor_object("ggx", 0.2),
        ),
        (
            "roughdielectric + roughconductor",
            rough_dielectric_object(0.3),
            rough_conductor_object("ggx", 0.1),
        ),
    ];
    let wos = [dir(20.0, 10.0), dir(65.0, 250.0), dir(140.0, 80.0)];
    for (what, a, b) in pairs {
        // One-sided BSDFs scatter nothing seen from below.
        let wos = if a.plugin == "diffuse" {
            &wos[..2]
        } else {
            &wos[..]
        };
        let blend = wrapper(
            "blendbsdf",
            vec![("weight", Value::Float(0.3))],
            vec![a.clone(), b.clone()],
        );
        let (a, b) = (build_object(a), build_object(b));
        check_mixture(what, &*blend, &[(0.7, &*a), (0.3, &*b)], &si);
        for &wo in wos {
            chi2_bsdf(what, &*blend, wo, 6);
            check_weights(what, &*blend, wo);
        }
    }
    // A delta lobe keeps its weight; its probability is scaled by the choice's.
    let blend = wrapper(
        "blendbsdf",
        vec![("weight", Value::Float(0.75))],
        vec![bsdf_object("conductor", vec![]), diffuse_object([0.5; 3])],
    );
    let wo = dir(40.0, 0.0);
    let n = 4000;
    let mut delta = 0;
    for i in 0..n {
        let u1 = (i as f32 + 0.5) / n as f32;
        let s = blend.sample(&si, wo, u1, Vec2::splat(0.3)).unwrap();
        if s.delta {
            delta += 1;
            assert_eq!(s.weight, Vec3::ONE);
            assert!((s.pdf - 0.25).abs() < 1e-6);
        }
    }
    assert_eq!(delta, n / 4);
    chi2_bsdf("blend conductor + diffuse", &*blend, wo, 6);
}

#[test]
fn blend_and_mask_read_textured_parameters_per_point() {
    let (a, b) = (
        diffuse_object([0.9, 0.1, 0.1]),
        rough_conductor_object("ggx", 0.3),
    );
    let blend = wrapper(
        "blendbsdf",
        vec![("weight", checker(0.0, 1.0))],
        vec![a.clone(), b.clone()],
    );
    let mask = wrapper(
        "mask",
        vec![("opacity", checker(1.0, 0.0))],
        vec![b.clone()],
    );
    let (a, b) = (build_object(a), build_object(b));
    let (s0, s1) = (si_at(IN_COLOR0), si_at(IN_COLOR1));
    check_mixture("blend, weight 0", &*blend, &[(1.0, &*a)], &s0);
    check_mixture("blend, weight 1", &*blend, &[(1.0, &*b)], &s1);
    check_mixture("mask, opacity 1", &*mask, &[(1.0, &*b)], &s0);
    check_mixture("mask, opacity 0", &*mask, &[], &s1);
    let mut rng = Pcg32::new(8);
    for _ in 0..200 {
        let wo = square_to_cosine_hemisphere(rng.next_2d());
        let (u1, u2) = (rng.next_1d(), rng.next_2d());
        // Opaque: the nested BSDF's own sample; transparent: straight through.
        let (s, t) = (mask.sample(&s0, wo, u1, u2), b.sample(&s0, wo, u1, u2));
        assert_eq!(
            s.map(|s| (s.wi, s.weight, s.pdf)),
            t.map(|t| (t.wi, t.weight, t.pdf))
        );
        let s = mask.sample(&s1, wo, u1, u2).unwrap();
        assert!(s.delta && s.wi == -wo && s.weight == Vec3::ONE && s.pdf == 1.0);
        assert_eq!(mask.null_transmission(&s0, wo), Vec3::ZERO);
        assert_eq!(mask.null_transmission(&s1, wo), Vec3::ONE);
    }
}

#[test]
fn mask_passes_light_through_with_probability_one_minus_opacity() {
    let si = si();
    let nested = rough_conductor_object("ggx", 0.3);
    let mask = wrapper(
        "mask",
        vec![("opacity", Value::Float(0.35))],
        vec![nested.clone()],
    );
    let nested = build_object(nested);
    check_mixture("mask 0.35", &*mask, &[(0.35, &*nested)], &si);
    assert!(mask.flags().delta && mask.flags().smooth);
    let wos = [dir(10.0, 0.0), dir(70.0, 120.0)];
    for &wo in &wos {
        // The pass-through samples are the missing mass of the chi-square test.
        chi2_bsdf("mask", &*mask, wo, wos.len());
        check_weights("mask", &*mask, wo);
        let n = 2000;
        let mut through = 0;
        for i in 0..n {
            let u1 = (i as f32 + 0.5) / n as f32;
            let Some(s) = mask.sample(&si, wo, u1, Vec2::splat(0.4)) else {
                continue;
            };
            if s.delta {
                through += 1;
                assert!(s.wi == -wo && s.weight == Vec3::ONE && s.eta == 1.0);
                assert!((s.pdf - 0.65).abs() < 1e-6);
            }
        }
        assert_eq!(through, 1300);
        assert!(close3(
            mask.null_transmission(&si, wo),
            Vec3::splat(0.65),
            1e-6
        ));
    }
    // A mask over a slab lets through its holes and what the slab transmits.
    let thin = bsdf_object("thindielectric", vec![]);
    let masked_thin = wrapper(
        "mask",
        vec![("opacity", Value::Float(0.4))],
        vec![thin.clone()],
    );
    let thin = build_object(thin);
    let wo = dir(35.0, 0.0);
    let want = Vec3::ONE - (Vec3::ONE - thin.null_transmission(&si, wo)) * 0.4;
    assert!(close3(masked_thin.null_transmission(&si, wo), want, 1e-6));
    // Everything else is opaque.
    for plugin in ["diffuse", "roughdielectric", "dielectric", "roughconductor"] {
        let b = build(plugin, vec![]);
        assert_eq!(b.null_transmission(&si, wo), Vec3::ZERO, "{plugin}");
    }
}

/// A roughness texture gives, at each point, exactly the BSDF of the constant roughness it
/// takes there (isotropic and anisotropic).
#[test]
fn textured_roughness_is_read_per_point() {
    let mut rng = Pcg32::new(21);
    for plugin in ["roughconductor", "roughdielectric"] {
        for anisotropic in [false, true] {
            let props = |u: Value, v: Option<Value>| {
                let mut p = vec![("distribution", string("ggx"))];
                match v {
                    Some(v) => p.extend([("alpha_u", u), ("alpha_v", v)]),
                    None => p.push(("alpha", u)),
                }
                p
            };
            let v = anisotropic.then_some(Value::Float(0.2));
            let textured = build(plugin, props(checker(0.05, 0.4), v.clone()));
            for (uv, alpha) in [(IN_COLOR0, 0.05), (IN_COLOR1, 0.4)] {
                let constant = build(plugin, props(Value::Float(alpha), v.clone()));
                let si = si_at(uv);
                for _ in 0..300 {
                    let (wo, wi) = (sphere(&mut rng), sphere(&mut rng));
                    let what = format!("{plugin} α {alpha} anisotropic {anisotropic}");
                    assert_eq!(
                        textured.eval(&si, wo, wi),
                        constant.eval(&si, wo, wi),
                        "{what}"
                    );
                    assert_eq!(
                        textured.pdf(&si, wo, wi),
                        constant.pdf(&si, wo, wi),
                        "{what}"
                    );
                    let (u1, u2) = (rng.next_1d(), rng.next_2d());
                    let s = textured.sample(&si, wo, u1, u2).map(|s| (s.wi, s.weight));
                    let t = constant.sample(&si, wo, u1, u2).map(|s| (s.wi, s.weight));
                    assert_eq!(s, t, "{what}");
                }
            }
        }
    }
}

/// XML as a scene file writes it: accepted forms, and bad values reported at their line.
#[test]
fn new_plugins_load_from_xml_and_locate_bad_values() {
    let load = |body: &str| {
        let xml = format!("<scene version=\"3.0.0\">\n{body}\n</scene>");
        let path = std::path::Path::new("bad.xml");
        let source = skeltrace_scene::MemorySource::new();
        let scene = skeltrace_scene::load_str(&xml, path, &[], &source)
            .unwrap_or_else(|e| panic!("{e}\n{xml}"));
        let obj = scene.children_of(ObjectKind::Bsdf).next().unwrap().clone();
        MaterialLoader::new(testdata(), false)
            .bsdf(&obj)
            .map(|_| ())
    };
    let good = [
        r#"<bsdf type="roughdielectric">
            <texture type="checkerboard" name="alpha_u"/>
            <float name="alpha_v" value="0.3"/>
            <string name="int_ior" value="water"/>
            <rgb name="specular_transmittance" value="0.9, 0.9, 1"/>
        </bsdf>"#,
        r#"<bsdf type="blendbsdf">
            <texture type="bitmap" name="weight"><string name="filename" value="texels.png"/></texture>
            <bsdf type="diffuse" name="first"/>
            <bsdf type="thindielectric"/>
        </bsdf>"#,
        r#"<bsdf type="mask">
            <float name="opacity" value="0.2"/>
            <bsdf type="twosided"><bsdf type="diffuse"/></bsdf>
        </bsdf>"#,
    ];
    for body in good {
        load(body).unwrap_or_else(|e| panic!("{e}\n{body}"));
    }
    // (XML, line of the error, words the message must contain)
    let bad: [(&str, u32, &[&str]); 10] = [
        (
            "<bsdf type=\"roughdielectric\">\n<float name=\"int_ior\" value=\"1.3\"/>\n<float name=\"ext_ior\" value=\"1.3\"/></bsdf>",
            2,
            &["differ"],
        ),
        (
            "<bsdf type=\"roughdielectric\">\n<float name=\"alpha\" value=\"-0.1\"/></bsdf>",
            3,
            &["'alpha'", "non-negative"],
        ),
        (
            "<bsdf type=\"roughconductor\">\n\n<string name=\"alpha_u\" value=\"rough\"/>\n<float name=\"alpha_v\" value=\"0.1\"/></bsdf>",
            4,
            &["'alpha_u'", "float"],
        ),
        (
            "<bsdf type=\"thindielectric\">\n<float name=\"alpha\" value=\"0.1\"/></bsdf>",
            3,
            &["'alpha'", "int_ior"],
        ),
        (
            "<bsdf type=\"blendbsdf\">\n<bsdf type=\"diffuse\"/>\n<bsdf type=\"diffuse\"/></bsdf>",
            2,
            &["'weight'"],
        ),
        (
            "<bsdf type=\"blendbsdf\"><float name=\"weight\" value=\"0.5\"/>\n<bsdf type=\"diffuse\"/></bsdf>",
            2,
            &["expected 2 nested BSDFs, found 1"],
        ),
        (
            "<bsdf type=\"mask\">\n<bsdf type=\"diffuse\"/><bsdf type=\"diffuse\"/></bsdf>",
            2,
            &["expected 1 nested BSDF, found 2"],
        ),
        (
            "<bsdf type=\"mask\">\n<boolean name=\"opacity\" value=\"true\"/><bsdf type=\"diffuse\"/></bsdf>",
            3,
            &["'opacity'", "<boolean>"],
        ),
        (
            "<bsdf type=\"twosided\">\n<bsdf type=\"mask\"><bsdf type=\"diffuse\"/></bsdf></bsdf>",
            2,
            &["cannot wrap 'mask'"],
        ),
        (
            "<bsdf type=\"twosided\"><bsdf type=\"blendbsdf\"><float name=\"weight\" value=\"0.5\"/>\n<bsdf type=\"diffuse\"/><bsdf type=\"dielectric\"/></bsdf></bsdf>",
            2,
            &["cannot wrap 'blendbsdf'"],
        ),
    ];
    for (body, line, words) in bad {
        let e = load(body).map(|_| ()).unwrap_err().to_string();
        assert!(e.contains(&format!("bad.xml:{line}:")), "{e}\n{body}");
        for w in words {
            assert!(e.contains(w), "{e}: no '{w}'\n{body}");
        }
    }
}

/// Nested BSDFs are taken in file order whether named or not.
#[test]
fn nested_bsdfs_keep_file_order() {
    let si = si();
    let body = r#"<scene version="3.0.0">
        <bsdf type="blendbsdf">
            <float name="weight" value="0"/>
            <bsdf type="diffuse" name="zzz"><rgb name="reflectance" value="0.1, 0.2, 0.3"/></bsdf>
            <bsdf type="diffuse"/>
        </bsdf>
    </scene>"#;
    let source = skeltrace_scene::MemorySource::new();
    let scene =
        skeltrace_scene::load_str(body, std::path::Path::new("a.xml"), &[], &source).unwrap();
    let obj = scene.children_of(ObjectKind::Bsdf).next().unwrap().clone();
    let blend = MaterialLoader::new(".", false).bsdf(&obj).unwrap();
    let (wo, wi) = (Vec3::Z, dir(30.0, 0.0));
    let want = Vec3::new(0.1, 0.2, 0.3) * wi.z / PI;
    assert!(close3(blend.eval(&si, wo, wi), want, 1e-5));
}

/// The albedo of a blend (a white rough dielectric and a white diffuse) is the mixture of
/// its parts' albedos: mixing loses or adds nothing.
#[test]
fn blend_albedo_is_the_mixture_of_albedos() {
    let (a, b) = (rough_dielectric_object(0.2), diffuse_object([1.0; 3]));
    let blend = wrapper(
        "blendbsdf",
        vec![("weight", Value::Float(0.4))],
        vec![a.clone(), b.clone()],
    );
    let (a, b) = (build_object(a), build_object(b));
    for theta in [0.0, 60.0] {
        let wo = dir(theta, 0.0);
        let want = albedo_mc(&*a, wo, 40_000) * 0.6 + albedo_mc(&*b, wo, 40_000) * 0.4;
        let got = albedo_mc(&*blend, wo, 40_000);
        assert!(
            (got - want).abs().max_element() < 0.02,
            "θ {theta}: {got} vs {want}"
        );
    }
}

/// What the path integrator makes of a mask: a shell of opacity 0 around a diffuse sphere in
/// a uniform environment changes nothing. Rays pass through it as delta events, so emission
/// behind it keeps its full weight; the shadow rays it blocks lose nothing on average, since
/// the light they miss is found by BSDF sampling through the shell (with more noise).
#[test]
fn path_integrator_sees_through_a_transparent_mask() {
    use crate::emitters::ConstantEmitter;
    use crate::geometry::{Geometry, Sphere};
    use crate::integrators::{Integrator, PathIntegrator};
    use crate::math::{Mat4, Ray};
    use crate::scene::SceneBuilder;
    use crate::test_util::Stats;
    let scene = |inner: bool, opacity: f32| {
        let mut b = SceneBuilder::new();
        let sphere =
            |r| Geometry::Sphere(Sphere::new(Vec3::ZERO, r, &Mat4::IDENTITY, false).unwrap());
        if inner {
            b.add_shape(
                sphere(1.0),
                Arc::new(Diffuse::new(super::tests::constant(0.5))),
                None,
            );
        }
        let shell = Mask::new(
            super::tests::constant(opacity),
            Arc::new(Diffuse::new(super::tests::constant(0.8))),
        );
        b.add_shape(sphere(2.0), Arc::new(shell), None);
        b.add_emitter(Arc::new(ConstantEmitter::new(Vec3::ONE)))
            .unwrap();
        b.build()
    };
    let path = PathIntegrator::default();
    let ray = Ray::new(Vec3::new(0.3, 0.1, -5.0), Vec3::Z);
    let mut rng = Pcg32::new(2);
    // Nothing inside: the environment, exactly, through both walls.
    let empty = scene(false, 0.0);
    for _ in 0..100 {
        assert_eq!(path.li(&empty, ray, &mut rng), Vec3::ONE);
    }
    // A convex diffuse sphere of albedo ρ in a uniform environment returns ρ L.
    for (opacity, want) in [(0.0, 0.5), (1.0, 0.8)] {
        let s = scene(true, opacity);
        let mut st = Stats::default();
        for _ in 0..20_000 {
            st.add(path.li(&s, ray, &mut rng).y as f64);
        }
        assert!(
            st.agrees(want, 4.0, 1e-4),
            "opacity {opacity}: {} ± {} vs {want}",
            st.mean(),
            st.std_error()
        );
    }
}

/// A blend's sample keeps the relative IOR of the lobe it came from: a refraction through
/// its rough dielectric has the dielectric's, a diffuse bounce 1.
#[test]
fn blend_samples_keep_the_chosen_lobes_relative_ior() {
    let blend = wrapper(
        "blendbsdf",
        vec![("weight", Value::Float(0.3))],
        vec![
            rough_dielectric_object(0.2),
            diffuse_object([0.5, 0.5, 0.5]),
        ],
    );
    let rd = build_object(rough_dielectric_object(0.2));
    let (si, wo) = (si(), Vec3::new(0.6, 0.0, 0.8));
    let mut rng = Pcg32::new(5);
    let mut refracted = 0;
    for _ in 0..2000 {
        let (u1, u2) = (rng.next_1d(), rng.next_2d());
        let Some(s) = blend.sample(&si, wo, u1, u2) else {
            continue;
        };
        if s.wi.z < 0.0 {
            // u1 ≥ 0.3 chose the dielectric, with u1 rescaled to [0, 1).
            let alone = rd.sample(&si, wo, (u1 - 0.3) / 0.7, u2).unwrap();
            assert!(
                (s.eta - alone.eta).abs() < 1e-6 && alone.eta > 1.4,
                "{} vs {}",
                s.eta,
                alone.eta
            );
            refracted += 1;
        } else {
            assert!(
                s.eta == 1.0 || (s.eta - 1.0).abs() < 1e-6,
                "reflection with eta {}",
                s.eta
            );
        }
    }
    assert!(refracted > 500, "{refracted} refractions");
}
