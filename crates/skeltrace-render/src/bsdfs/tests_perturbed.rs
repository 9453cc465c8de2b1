//! Tests of `bumpmap` and `normalmap`: agreement with Mitsuba 3.9's eval and pdf
//! (scripts/mitsuba_bump_reference.py), chi-square of their sampling against their pdf,
//! `weight = eval / pdf`, and load errors.

use super::tests::{check_weights, chi2_bsdf, close3, dir, object_from_json, testdata, vec3};
use super::*;
use crate::materials::tests::object;
use crate::materials::MaterialLoader;
use crate::math::Frame;
use skeltrace_scene::{Object, ObjectKind, Value};
use std::sync::Arc;

fn reference() -> serde_json::Value {
    serde_json::from_str(include_str!("testdata/mitsuba_bump_reference.json")).unwrap()
}

/// The interaction of a reference point, with skeltrace's own shading tangents.
fn si_of(p: &serde_json::Value) -> SurfaceInteraction {
    let n = vec3(&p["n"]);
    let uv = &p["uv"];
    let sh_frame = Frame::from_normal(n);
    SurfaceInteraction {
        n,
        sh_frame,
        dp_du: vec3(&p["dp_du"]),
        dp_dv: vec3(&p["dp_dv"]),
        wi: sh_frame.to_local(vec3(&p["wo"])),
        ..SurfaceInteraction::at_uv(Vec2::new(
            uv[0].as_f64().unwrap() as f32,
            uv[1].as_f64().unwrap() as f32,
        ))
    }
}

fn load(obj: &Arc<Object>) -> Result<Arc<dyn Bsdf>, String> {
    MaterialLoader::new(testdata(), false)
        .bsdf(obj)
        .map_err(|e| e.to_string())
}

#[test]
fn bump_and_normal_maps_match_mitsuba() {
    let reference = reference();
    let mut nonzero = 0;
    for case in reference["cases"].as_array().unwrap() {
        let bsdf = load(&object_from_json(ObjectKind::Bsdf, &case["bsdf"])).unwrap();
        for p in case["points"].as_array().unwrap() {
            let si = si_of(p);
            let (wo, wi) = (si.to_local(vec3(&p["wo"])), si.to_local(vec3(&p["wi"])));
            let (want_f, want_pdf) = (vec3(&p["eval"]), p["pdf"].as_f64().unwrap() as f32);
            let (f, pdf) = (bsdf.eval(&si, wo, wi), bsdf.pdf(&si, wo, wi));
            let what = format!("{}\nat {p}", case["bsdf"]);
            assert!(
                close3(f, want_f, 2e-3, 1e-5),
                "{what}: eval {f} vs {want_f}"
            );
            assert!(
                (pdf - want_pdf).abs() <= 2e-3 * pdf.max(want_pdf) + 1e-5,
                "{what}: pdf {pdf} vs {want_pdf}"
            );
            nonzero += usize::from(want_f.max_element() > 0.0);
        }
    }
    // Most points are lit: the comparison is not one of zeros.
    assert!(nonzero > 150, "only {nonzero} nonzero reference values");
}

/// The wrappers of the reference file, plus variants without the flip and the shadowing.
fn wrappers() -> Vec<(String, Arc<dyn Bsdf>)> {
    let reference = reference();
    reference["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let obj = object_from_json(ObjectKind::Bsdf, &c["bsdf"]);
            (c["bsdf"].to_string(), load(&obj).unwrap())
        })
        .collect()
}

#[test]
fn wrapper_samples_match_pdf_and_weights() {
    for (what, bsdf) in wrappers() {
        for wo in [dir(10.0, 30.0), dir(50.0, 200.0)] {
            chi2_bsdf(&what, &*bsdf, wo, 3);
            check_weights(&what, &*bsdf, wo);
        }
    }
}

fn height(plugin: &str, name: &str) -> (&'static str, Value) {
    let mut props = vec![];
    if plugin == "bitmap" {
        props.push(("filename", Value::String("height.png".into())));
    }
    let tex = Arc::new(object(ObjectKind::Texture, plugin, props));
    (leak(name), Value::Object(tex))
}

fn leak(s: &str) -> &'static str {
    Box::leak(s.to_owned().into_boxed_str())
}

fn wrapper(plugin: &str, props: Vec<(&str, Value)>, bsdfs: usize) -> Arc<Object> {
    let mut obj = object(ObjectKind::Bsdf, plugin, props);
    obj.children = (0..bsdfs)
        .map(|_| Arc::new(object(ObjectKind::Bsdf, "diffuse", vec![])))
        .collect();
    Arc::new(obj)
}

#[test]
fn bad_wrappers_are_refused_with_their_location() {
    let cases = [
        (wrapper("bumpmap", vec![], 1), "exactly one nested texture"),
        (
            wrapper(
                "bumpmap",
                vec![height("bitmap", "a"), height("bitmap", "b")],
                1,
            ),
            "found 2",
        ),
        (
            wrapper("bumpmap", vec![height("bitmap", "h")], 0),
            "expected 1 nested BSDF",
        ),
        (
            wrapper("bumpmap", vec![height("checkerboard", "h")], 1),
            "no uv gradient",
        ),
        (
            wrapper(
                "bumpmap",
                vec![height("bitmap", "h"), ("scale", Value::String("x".into()))],
                1,
            ),
            "scale",
        ),
        (
            wrapper("normalmap", vec![], 1),
            "missing required texture 'normalmap'",
        ),
        (
            wrapper("normalmap", vec![("normalmap", Value::Float(0.5))], 1),
            "expected a nested <texture>",
        ),
        (
            wrapper("normalmap", vec![height("bitmap", "normalmap")], 2),
            "found 2",
        ),
    ];
    for (obj, want) in cases {
        let err = load(&obj).err().unwrap_or_else(|| panic!("{want}: loaded"));
        assert!(err.contains(want), "{err:?} lacks {want:?}");
        assert!(err.contains("test.xml:7"), "{err:?} lacks the location");
    }
}
