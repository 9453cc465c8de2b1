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
    (sum * cell).as_vec3().into()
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

/// The concentric map with polynomial sine and cosine lands within 3·10⁻⁷ of the exact map
/// (angle `(π/4)(y/x)` or `π/2 − (π/4)(x/y)`, evaluated in `f64`) over a 1025² grid of the
/// square that includes its edges, diagonals and centre.
#[test]
fn concentric_disk_map_matches_the_trigonometric_formula() {
    let n = 1024;
    for i in 0..=n {
        for j in 0..=n {
            let u = Vec2::new(i as f32 / n as f32, j as f32 / n as f32);
            let (x, y) = (2.0 * u.x as f64 - 1.0, 2.0 * u.y as f64 - 1.0);
            let (r, phi) = if x == 0.0 && y == 0.0 {
                (0.0, 0.0)
            } else if x.abs() > y.abs() {
                (x, std::f64::consts::FRAC_PI_4 * (y / x))
            } else {
                (
                    y,
                    std::f64::consts::FRAC_PI_2 - std::f64::consts::FRAC_PI_4 * (x / y),
                )
            };
            let p = square_to_uniform_disk_concentric(u);
            let err = (p.x as f64 - r * phi.cos()).hypot(p.y as f64 - r * phi.sin());
            assert!(err < 3e-7, "u = {u}: {p} is {err} from the exact point");
        }
    }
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

/// Named nested BSDFs (`name="material"`, as exporters write them) are a `twosided`'s faces
/// in file order, as in Mitsuba, which loads this very snippet: the first a diffuse front,
/// the second the back.
#[test]
fn twosided_takes_named_nested_bsdfs() {
    let xml = r#"<scene version="3.0.0">
        <bsdf type="twosided">
            <bsdf type="diffuse" name="material">
                <rgb name="reflectance" value="0.2, 0.4, 0.6"/>
            </bsdf>
            <bsdf type="diffuse" name="other"><rgb name="reflectance" value="0.9"/></bsdf>
        </bsdf>
    </scene>"#;
    let path = std::path::Path::new("/nowhere/twosided.xml");
    let scene = skeltrace_scene::load_str(xml, path, &[], &skeltrace_scene::FsSource).unwrap();
    let obj = scene.children_of(ObjectKind::Bsdf).next().unwrap().clone();
    let bsdf = MaterialLoader::new("/nowhere", false).bsdf(&obj).unwrap();
    let (wo, wi) = (Vec3::new(0.0, 0.6, 0.8), Vec3::new(0.6, 0.0, 0.8));
    let cos_over_pi = 0.8 / std::f32::consts::PI;
    let front = bsdf.eval(&si(), wo, wi);
    assert!(
        (front - Vec3::new(0.2, 0.4, 0.6) * cos_over_pi).length() < 1e-6,
        "{front}"
    );
    let back = bsdf.eval(&si(), -wo, -wi);
    assert!(
        (back - Vec3::splat(0.9) * cos_over_pi).length() < 1e-6,
        "{back}"
    );
}

// ------------------------------------------------------------------------------------------
// Building BSDFs from scene objects
// ------------------------------------------------------------------------------------------

use crate::materials::tests::object;
use crate::materials::MaterialLoader;
use skeltrace_scene::{Object, ObjectKind, Value};

pub(super) fn testdata() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("src/bsdfs/testdata")
}

/// The `to_uv` of the reference script: translate(0.3, −0.2) · rotate_z(30°) · scale(2, 3).
fn reference_to_uv() -> glam::Mat4 {
    glam::Mat4::from_translation(glam::Vec3::new(0.3, -0.2, 0.0))
        * glam::Mat4::from_rotation_z(30f32.to_radians())
        * glam::Mat4::from_scale(glam::Vec3::new(2.0, 3.0, 1.0))
}

/// A scene object from the reference file's description of a Mitsuba plugin: nested
/// textures become named properties, nested BSDFs unnamed children.
pub(super) fn object_from_json(kind: ObjectKind, desc: &serde_json::Value) -> Arc<Object> {
    let map = desc.as_object().expect("an object");
    let plugin = map["type"].as_str().expect("a plugin name");
    let mut props = Vec::new();
    let mut children = Vec::new();
    for (name, v) in map {
        let value = match v {
            _ if name == "type" => continue,
            serde_json::Value::Object(o)
                if crate::materials::SUPPORTED_TEXTURES.contains(&o["type"].as_str().unwrap()) =>
            {
                Value::Object(object_from_json(ObjectKind::Texture, v))
            }
            serde_json::Value::Object(_) => {
                children.push(object_from_json(ObjectKind::Bsdf, v));
                continue;
            }
            serde_json::Value::String(t) if name == "to_uv" && t == "trs" => {
                Value::Transform(reference_to_uv())
            }
            serde_json::Value::String(t) => Value::String(t.clone()),
            serde_json::Value::Bool(b) => Value::Bool(*b),
            serde_json::Value::Number(x) => Value::Float(x.as_f64().unwrap()),
            serde_json::Value::Array(a) => {
                let c: Vec<f32> = a.iter().map(|x| x.as_f64().unwrap() as f32).collect();
                Value::Rgb([c[0], c[1], c[2]])
            }
            serde_json::Value::Null => panic!("null property {name}"),
        };
        props.push((name.as_str(), value));
    }
    let mut obj = object(kind, plugin, props);
    obj.children = children;
    Arc::new(obj)
}

pub(super) fn vec3(v: &serde_json::Value) -> Vec3 {
    let a: Vec<f32> = v
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect();
    Vec3::new(a[0], a[1], a[2])
}

pub(super) fn reference() -> serde_json::Value {
    serde_json::from_str(include_str!("testdata/mitsuba_reference.json")).unwrap()
}

/// `a ≈ b` within relative `rel` per channel, plus `abs` absolute slack.
pub(super) fn close3(a: Vec3, b: Vec3, rel: f32, abs: f32) -> bool {
    (a - b).abs().cmple(rel * a.abs().max(b.abs()) + abs).all()
}

/// The texture coordinates of a reference point: its own, or those of [`si`].
fn si_of(point: &serde_json::Value) -> SurfaceInteraction {
    match point.get("uv") {
        Some(uv) => si_at(Vec2::new(
            uv[0].as_f64().unwrap() as f32,
            uv[1].as_f64().unwrap() as f32,
        )),
        None => si(),
    }
}

/// The reference cases of the given sections.
fn reference_cases(sections: &[&str]) -> Vec<serde_json::Value> {
    let reference = reference();
    sections
        .iter()
        .flat_map(|k| reference[*k].as_array().unwrap().clone())
        .collect()
}

#[test]
fn smooth_bsdfs_match_mitsuba() {
    for case in reference_cases(&["smooth", "smooth_ext"]) {
        let obj = object_from_json(ObjectKind::Bsdf, &case["bsdf"]);
        let bsdf = MaterialLoader::new(testdata(), false)
            .bsdf(&obj)
            .unwrap_or_else(|e| panic!("{e}"));
        for p in case["points"].as_array().unwrap() {
            let si = si_of(p);
            let (wo, wi) = (vec3(&p["wo"]), vec3(&p["wi"]));
            let want_f = vec3(&p["eval"]);
            let want_pdf = p["pdf"].as_f64().unwrap() as f32;
            let f = bsdf.eval(&si, wo, wi);
            let pdf = bsdf.pdf(&si, wo, wi);
            assert!(
                close3(f, want_f, 3e-3, 1e-5),
                "{}: wo {wo} wi {wi}: eval {f}, Mitsuba {want_f}",
                case["bsdf"]
            );
            assert!(
                (pdf - want_pdf).abs() <= 3e-3 * pdf.max(want_pdf) + 1e-5,
                "{}: wo {wo} wi {wi}: pdf {pdf}, Mitsuba {want_pdf}",
                case["bsdf"]
            );
        }
    }
}

#[test]
fn delta_samples_match_mitsuba() {
    let si = si();
    for case in reference_cases(&["delta", "delta_ext"]) {
        let obj = object_from_json(ObjectKind::Bsdf, &case["bsdf"]);
        let bsdf = MaterialLoader::new(testdata(), false)
            .bsdf(&obj)
            .unwrap_or_else(|e| panic!("{e}"));
        let samples = case["samples"].as_array().unwrap();
        assert!(!samples.is_empty());
        for p in samples {
            let wo = vec3(&p["wo"]);
            let u1 = p["u1"].as_f64().unwrap() as f32;
            let u2 = vec3(&serde_json::json!([p["u2"][0], p["u2"][1], 0.0])).truncate();
            let s = bsdf
                .sample(&si, wo, u1, u2)
                .unwrap_or_else(|| panic!("{}: no sample at wo {wo}", case["bsdf"]));
            let what = format!("{}: wo {wo}, u1 {u1}", case["bsdf"]);
            assert!(s.delta, "{what}");
            assert!(
                (s.wi - vec3(&p["wi"])).length() < 1e-4,
                "{what}: wi {}",
                s.wi
            );
            assert!(
                close3(s.weight, vec3(&p["weight"]), 1e-3, 1e-6),
                "{what}: weight {} vs {}",
                s.weight,
                p["weight"]
            );
            let (pdf, eta) = (
                p["pdf"].as_f64().unwrap() as f32,
                p["eta"].as_f64().unwrap(),
            );
            assert!(
                (s.pdf - pdf).abs() < 1e-3 * pdf.max(1.0),
                "{what}: pdf {}",
                s.pdf
            );
            assert!((s.eta as f64 - eta).abs() < 1e-4, "{what}: eta {}", s.eta);
        }
    }
}

#[test]
fn textures_match_mitsuba() {
    for case in reference()["textures"].as_array().unwrap() {
        let tex = object_from_json(ObjectKind::Texture, &case["texture"]);
        let owner = object(
            ObjectKind::Bsdf,
            "diffuse",
            vec![("reflectance", Value::Object(tex))],
        );
        let mut loader = MaterialLoader::new(testdata(), false);
        let t = loader
            .texture(&owner, "reflectance", Vec3::ZERO)
            .unwrap_or_else(|e| panic!("{e}"));
        for p in case["values"].as_array().unwrap() {
            let uv = vec3(&serde_json::json!([p["uv"][0], p["uv"][1], 0.0])).truncate();
            let got = t.eval(&si_at(uv));
            let want = vec3(&p["value"]);
            assert!(
                close3(got, want, 1e-3, 1e-4),
                "{}: uv {uv}: {got} vs Mitsuba {want}",
                case["texture"]
            );
        }
    }
}

// ------------------------------------------------------------------------------------------
// Rough conductors, plastics, smooth conductors and dielectrics
// ------------------------------------------------------------------------------------------

/// A BSDF built by the loader from a plugin name and properties.
pub(super) fn build(plugin: &str, props: Vec<(&str, Value)>) -> Arc<dyn Bsdf> {
    let obj = Arc::new(object(ObjectKind::Bsdf, plugin, props));
    MaterialLoader::new(testdata(), false)
        .bsdf(&obj)
        .unwrap_or_else(|e| panic!("{e}"))
}

pub(super) fn string(v: &str) -> Value {
    Value::String(v.into())
}

const AL_ETA: Value = Value::Rgb([1.65746, 0.880369, 0.521229]);
const AL_K: Value = Value::Rgb([9.22387, 6.26952, 4.837]);

/// Rough configurations: (description, plugin, properties, Beckmann).
fn rough_bsdfs() -> Vec<(String, Arc<dyn Bsdf>, bool)> {
    let mut out = Vec::new();
    let conductors: [(&str, Vec<(&str, Value)>); 5] = [
        (
            "ggx 0.2",
            vec![
                ("distribution", string("ggx")),
                ("alpha", Value::Float(0.2)),
            ],
        ),
        (
            "ggx 0.05 x 0.3",
            vec![
                ("distribution", string("ggx")),
                ("alpha_u", Value::Float(0.05)),
                ("alpha_v", Value::Float(0.3)),
            ],
        ),
        ("beckmann 0.25", vec![("alpha", Value::Float(0.25))]),
        (
            "beckmann 0.4 x 0.1, all normals",
            vec![
                ("alpha_u", Value::Float(0.4)),
                ("alpha_v", Value::Float(0.1)),
                ("sample_visible", Value::Bool(false)),
            ],
        ),
        (
            "ggx 0.6, all normals",
            vec![
                ("distribution", string("ggx")),
                ("alpha", Value::Float(0.6)),
                ("sample_visible", Value::Bool(false)),
            ],
        ),
    ];
    for (what, mut props) in conductors {
        let beckmann = !what.starts_with("ggx");
        props.extend([("eta", AL_ETA), ("k", AL_K)]);
        let what = format!("roughconductor {what}");
        out.push((what, build("roughconductor", props), beckmann));
    }
    let plastics: [(&str, Vec<(&str, Value)>); 2] = [
        (
            "ggx 0.3",
            vec![
                ("distribution", string("ggx")),
                ("alpha", Value::Float(0.3)),
            ],
        ),
        (
            "beckmann 0.1, nonlinear",
            vec![
                ("nonlinear", Value::Bool(true)),
                ("int_ior", Value::Float(1.9)),
            ],
        ),
    ];
    for (what, mut props) in plastics {
        let beckmann = what.starts_with("beckmann");
        props.push(("diffuse_reflectance", Value::Rgb([0.7, 0.4, 0.2])));
        let what = format!("roughplastic {what}");
        out.push((what, build("roughplastic", props), beckmann));
    }
    out
}

/// Chi-square and weight checks at three viewing angles, for every rough BSDF, for smooth
/// plastic's diffuse lobe (its delta samples are the rejected ones) and for a two-sided rough
/// conductor seen from below.
#[test]
fn rough_and_coated_samples_match_pdf_and_weights() {
    let mut cases = rough_bsdfs();
    cases.push((
        "plastic".into(),
        build(
            "plastic",
            vec![("diffuse_reflectance", Value::Rgb([0.2, 0.5, 0.1]))],
        ),
        false,
    ));
    let wos = [dir(15.0, 20.0), dir(60.0, 200.0), dir(85.0, 110.0)];
    let count = cases.len() * wos.len() + 1;
    for (what, bsdf, beckmann) in &cases {
        for &wo in &wos {
            let test = Chi2Test {
                test_count: count,
                samples: 100_000,
                ires: 8,
                mass_tolerance: beckmann.then_some(0.005),
                ..Default::default()
            };
            chi2_with(what, &**bsdf, wo, &test);
            check_weights(what, &**bsdf, wo);
        }
        check_reciprocity(what, &**bsdf);
    }
    let inner = build(
        "roughconductor",
        vec![
            ("distribution", string("ggx")),
            ("alpha", Value::Float(0.3)),
        ],
    );
    let twosided = TwoSided::new(inner.clone(), inner);
    let below = dir(130.0, 45.0);
    chi2_bsdf("twosided roughconductor", &twosided, below, count);
    check_weights("twosided roughconductor", &twosided, below);
}

/// Chi-square test with explicit parameters.
pub(super) fn chi2_with(what: &str, bsdf: &dyn Bsdf, wo: Vec3, test: &Chi2Test) {
    let si = si();
    assert_chi2(
        &format!("{what}, wo = {wo}"),
        test,
        |rng| {
            let u1 = rng.next_1d();
            let s = bsdf.sample(&si, wo, u1, rng.next_2d())?;
            (!s.delta).then_some(s.wi)
        },
        |wi| bsdf.pdf(&si, wo, wi) as f64,
    );
}

/// With `F = 1` the rough conductor loses only what single scattering misses: its
/// Monte-Carlo albedo (mean of `G1(wi)` weights) equals the quadrature of `eval`, approaches 1
/// when smooth, and drops with roughness at grazing angles.
#[test]
fn rough_mirror_loses_only_the_multiple_scattering_energy() {
    let mut grazing = Vec::new();
    for (alpha, kind) in [(0.05, "ggx"), (0.3, "ggx"), (0.8, "ggx"), (0.3, "beckmann")] {
        let bsdf = build(
            "roughconductor",
            vec![
                ("distribution", string(kind)),
                ("alpha", Value::Float(alpha)),
            ],
        );
        for theta in [0.0, 60.0, 80.0] {
            let wo = dir(theta, 30.0);
            let mc = albedo_mc(&*bsdf, wo, 40_000).x;
            let quad = albedo_quadrature(&*bsdf, wo, alpha as f32).x;
            assert!(
                (mc - quad).abs() < 0.01,
                "{kind} {alpha} at {theta}°: MC {mc}, quadrature {quad}"
            );
            assert!(quad <= 1.0 + 2e-3, "{kind} {alpha} at {theta}°: {quad}");
            if alpha < 0.1 && theta < 70.0 {
                assert!(quad > 0.99, "{kind} {alpha} at {theta}°: {quad}");
            }
            if theta == 80.0 && kind == "ggx" {
                grazing.push(quad);
            }
        }
    }
    assert!(grazing.windows(2).all(|w| w[1] < w[0]), "{grazing:?}");
}

#[test]
fn smooth_conductor_reflects_with_conductor_fresnel() {
    let si = si();
    let mirror = build("conductor", vec![]);
    let gold = build("conductor", vec![("material", string("Au"))]);
    let (eta, k) = (
        Vec3::new(0.143036, 0.375307, 1.44205),
        Vec3::new(3.983, 2.38556, 1.60336),
    );
    for theta in [0.0, 30.0, 70.0, 89.0] {
        let wo = dir(theta, 75.0);
        let s = mirror.sample(&si, wo, 0.3, Vec2::splat(0.5)).unwrap();
        assert!(s.delta && (s.wi - reflect(wo)).length() < 1e-6);
        assert!(
            (s.weight - Vec3::ONE).abs().max_element() < 1e-6,
            "{}",
            s.weight
        );
        let g = gold.sample(&si, wo, 0.3, Vec2::splat(0.5)).unwrap();
        let want = fresnel::fresnel_conductor_rgb(wo.z, eta, k);
        assert!((g.weight - want).abs().max_element() < 1e-6);
        assert_eq!(gold.eval(&si, wo, s.wi), Vec3::ZERO);
        assert_eq!(gold.pdf(&si, wo, s.wi), 0.0);
    }
    assert!(gold.sample(&si, dir(100.0, 0.0), 0.3, Vec2::ZERO).is_none());
}

/// Reflection and refraction are chosen with probabilities `F` and `1 − F` (checked against
/// the angle form of the Fresnel equations), refraction obeys Snell's law, and refracted
/// radiance is scaled by `1/η²`.
#[test]
fn dielectric_splits_by_fresnel() {
    let si = si();
    let bsdf = build(
        "dielectric",
        vec![
            ("int_ior", Value::Float(1.5)),
            ("ext_ior", string("vacuum")),
        ],
    );
    for theta in [0.0f32, 20.0, 50.0, 80.0, 120.0, 150.0, 175.0] {
        let wo = dir(theta, 40.0);
        let inside = wo.z < 0.0;
        let (eta_i, eta_t) = if inside { (1.5f64, 1.0) } else { (1.0, 1.5) };
        let ti = (wo.z.abs() as f64).acos();
        let st = eta_i / eta_t * ti.sin();
        let fresnel = if st >= 1.0 {
            1.0
        } else {
            let tt = st.asin();
            let rs = ((ti - tt).sin() / (ti + tt).sin()).powi(2);
            let rp = ((ti - tt).tan() / (ti + tt).tan()).powi(2);
            if ti == 0.0 {
                ((eta_i - eta_t) / (eta_i + eta_t)).powi(2)
            } else {
                0.5 * (rs + rp)
            }
        };
        let n = 10_000;
        let (mut reflected, mut prob_sum) = (0usize, 0.0f64);
        for i in 0..n {
            let u1 = (i as f32 + 0.5) / n as f32;
            let s = bsdf.sample(&si, wo, u1, Vec2::ZERO).unwrap();
            assert!(s.delta);
            if s.wi.z * wo.z > 0.0 {
                reflected += 1;
                assert!((s.wi - reflect(wo)).length() < 1e-5);
                assert!((s.weight - Vec3::ONE).abs().max_element() < 1e-5);
                assert!((s.pdf as f64 - fresnel).abs() < 1e-4);
            } else {
                assert!((s.pdf as f64 - (1.0 - fresnel)).abs() < 1e-4);
                let sin_t = s.wi.truncate().length() as f64;
                let sin_i = wo.truncate().length() as f64;
                assert!((eta_i * sin_i - eta_t * sin_t).abs() < 1e-4);
                let scale = (eta_i / eta_t).powi(2) as f32;
                assert!((s.weight - Vec3::splat(scale)).abs().max_element() < 1e-5);
                assert!((s.eta as f64 - eta_t / eta_i).abs() < 1e-5);
            }
            prob_sum += s.pdf as f64 / n as f64;
        }
        let frac = reflected as f64 / n as f64;
        assert!(
            (frac - fresnel).abs() < 2e-4,
            "θ {theta}: {frac} vs F {fresnel}"
        );
        // E[pdf] = F² + (1 − F)²: the two lobe probabilities are F and 1 − F.
        let want = fresnel * fresnel + (1.0 - fresnel).powi(2);
        assert!((prob_sum - want).abs() < 1e-3, "θ {theta}");
    }
}

#[test]
fn inconsistent_parameters_are_rejected() {
    let loader_err = |plugin: &str, props: Vec<(&str, Value)>| {
        let obj = Arc::new(object(ObjectKind::Bsdf, plugin, props));
        MaterialLoader::new(testdata(), false)
            .bsdf(&obj)
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let e = loader_err(
        "conductor",
        vec![("material", string("Au")), ("eta", AL_ETA)],
    );
    assert!(e.contains("not both"), "{e}");
    let e = loader_err("conductor", vec![("material", string("unobtainium"))]);
    assert!(e.contains("'unobtainium'") && e.contains("Cu"), "{e}");
    let e = loader_err(
        "roughplastic",
        vec![
            ("alpha_u", Value::Float(0.1)),
            ("alpha_v", Value::Float(0.2)),
        ],
    );
    assert!(e.contains("'alpha_u'") && e.contains("alpha,"), "{e}");
    let e = loader_err(
        "roughconductor",
        vec![("alpha", Value::Float(0.1)), ("alpha_v", Value::Float(0.2))],
    );
    assert!(e.contains("not both"), "{e}");
    let e = loader_err("roughconductor", vec![("alpha_u", Value::Float(0.1))]);
    assert!(e.contains("together"), "{e}");
    let e = loader_err("roughconductor", vec![("distribution", string("phong"))]);
    assert!(e.contains("'phong'") && e.contains("ggx"), "{e}");
    let e = loader_err(
        "roughplastic",
        vec![
            ("int_ior", Value::Float(1.2)),
            ("ext_ior", Value::Float(1.2)),
        ],
    );
    assert!(e.contains("differ"), "{e}");
    let mut wrapper = object(ObjectKind::Bsdf, "twosided", vec![]);
    wrapper.children = vec![Arc::new(object(ObjectKind::Bsdf, "dielectric", vec![]))];
    let e = MaterialLoader::new(testdata(), false)
        .bsdf(&Arc::new(wrapper))
        .map(|_| ())
        .unwrap_err()
        .to_string();
    assert!(e.contains("transmission"), "{e}");
    let e = loader_err("dielectric", vec![("int_ior", string("unobtainium"))]);
    assert!(e.contains("bk7"), "{e}");
}

/// A white plastic conserves energy: light the coating does not reflect reaches the base,
/// and with `ρ = 1` all of it comes back out, since `1 − F_dr,ext = η² (1 − F_dr,int)`. The
/// rough coating loses much more (Mitsuba's model darkens it), and its Monte-Carlo albedo
/// agrees with the quadrature of `eval` and with Mitsuba's.
#[test]
fn white_plastics_conserve_energy() {
    let white = |plugin: &str, extra: Vec<(&str, Value)>| {
        let mut props = vec![("diffuse_reflectance", Value::Float(1.0))];
        props.extend(extra);
        build(plugin, props)
    };
    let smooth = [
        white("plastic", vec![]),
        white(
            "plastic",
            vec![
                ("nonlinear", Value::Bool(true)),
                ("int_ior", Value::Float(1.7)),
            ],
        ),
    ];
    for theta in [0.0, 45.0, 80.0] {
        let wo = dir(theta, 0.0);
        for bsdf in &smooth {
            let a = albedo_mc(&**bsdf, wo, 50_000);
            assert!((a - Vec3::ONE).abs().max_element() < 0.02, "θ {theta}: {a}");
        }
        let rough = white(
            "roughplastic",
            vec![
                ("distribution", string("ggx")),
                ("alpha", Value::Float(0.3)),
            ],
        );
        let mc = albedo_mc(&*rough, wo, 50_000).x;
        let quad = albedo_quadrature(&*rough, wo, 0.3).x;
        assert!(
            (mc - quad).abs() < 0.01,
            "θ {theta}: MC {mc}, quadrature {quad}"
        );
        assert!(quad < 1.0, "θ {theta}: {quad}");
        if theta == 0.0 {
            // Mitsuba 3.9 (scalar_rgb), 20 000 samples of the same material: 0.695 ± 0.003.
            assert!((quad - 0.695).abs() < 0.01, "{quad}");
        }
    }
}

/// No NaN, infinity or negative value from any BSDF of the reference set, including at
/// grazing and normal incidence and for opposite directions (a degenerate half vector).
#[test]
fn every_bsdf_is_finite_and_non_negative() {
    let si = si();
    let cases = reference_cases(&["smooth", "delta", "smooth_ext", "delta_ext"]);
    let mut rng = Pcg32::new(77);
    for desc in cases.iter().map(|c| &c["bsdf"]) {
        let obj = object_from_json(ObjectKind::Bsdf, desc);
        let bsdf = MaterialLoader::new(testdata(), false).bsdf(&obj).unwrap();
        let mut dirs = vec![Vec3::Z, -Vec3::Z, Vec3::new(1.0, 0.0, 1e-7).normalize()];
        dirs.extend((0..40).map(|_| {
            let u = rng.next_2d();
            let z = 1.0 - 2.0 * u.x;
            let r = (1.0 - z * z).max(0.0).sqrt();
            Vec3::new(r * (2.0 * PI * u.y).cos(), r * (2.0 * PI * u.y).sin(), z)
        }));
        for &wo in &dirs {
            for &wi in dirs.iter().chain([-wo, reflect(wo)].iter()) {
                let f = bsdf.eval(&si, wo, wi);
                let pdf = bsdf.pdf(&si, wo, wi);
                assert!(
                    f.is_finite() && f.min_element() >= 0.0,
                    "{desc}: {wo} {wi}: {f}"
                );
                assert!(
                    pdf.is_finite() && pdf >= 0.0,
                    "{desc}: {wo} {wi}: pdf {pdf}"
                );
            }
            for _ in 0..20 {
                let u1 = rng.next_1d();
                if let Some(s) = bsdf.sample(&si, wo, u1, rng.next_2d()) {
                    assert!(
                        s.weight.is_finite() && s.weight.min_element() >= 0.0,
                        "{desc}"
                    );
                    assert!(s.pdf.is_finite() && s.pdf > 0.0, "{desc}: pdf {}", s.pdf);
                    assert!((s.wi.length() - 1.0).abs() < 1e-4, "{desc}: wi {}", s.wi);
                }
            }
        }
    }
}
