//! Agreement with Mitsuba 3.9 of the `mitchell`, `catmullrom` and `lanczos` filters and of
//! the `stratified` sampler, against the references of `scripts/mitsuba_sampler_reference.py`
//! in `tests/data/samplers`:
//! - every filter's value on a grid of offsets past its radius, its radius and border size,
//!   against Mitsuba's own `eval` (`filters.json`), each filter read from an `<rfilter>`;
//! - a 48 × 48 render through a mitchell filter with the stratified sampler (`mitchell.xml`)
//!   under the criterion of `common/mod.rs`; the same scene with a box filter must fail.

mod common;

use common::assert_agrees_with_mitsuba;
use skeltrace_render::film::FilmDesc;
use skeltrace_scene::{load_str, MemorySource, ObjectKind};
use std::path::Path;

/// The `<rfilter>` of a film, as XML, for Mitsuba's plugin description in `filters.json`.
fn rfilter_xml(desc: &serde_json::Map<String, serde_json::Value>) -> String {
    let mut xml = format!("<rfilter type=\"{}\">", desc["type"].as_str().unwrap());
    for (name, value) in desc.iter().filter(|(k, _)| *k != "type") {
        let tag = if value.is_i64() { "integer" } else { "float" };
        xml += &format!("<{tag} name=\"{name}\" value=\"{value}\"/>");
    }
    xml + "</rfilter>"
}

#[test]
fn filters_match_mitsubas_evaluations() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/samplers/filters.json"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let filters = json["filters"].as_array().unwrap();
    assert_eq!(filters.len(), 7);
    for f in filters {
        let rfilter = rfilter_xml(f["filter"].as_object().unwrap());
        let xml =
            format!("<scene version=\"3.0.0\"><film type=\"hdrfilm\">{rfilter}</film></scene>");
        let root = load_str(&xml, Path::new("f.xml"), &[], &MemorySource::new()).unwrap();
        let film = root.children_of(ObjectKind::Film).next().unwrap();
        let filter = FilmDesc::from_object(film).unwrap().filter;
        assert_eq!(
            f64::from(filter.radius()),
            f["radius"].as_f64().unwrap(),
            "{rfilter}"
        );
        assert_eq!(
            u64::from(filter.border_size()),
            f["border_size"].as_u64().unwrap()
        );
        let xs = f["x"].as_array().unwrap();
        let values = f["value"].as_array().unwrap();
        assert!(xs.len() > 40);
        for (x, v) in xs.iter().zip(values) {
            let (x, v) = (x.as_f64().unwrap() as f32, v.as_f64().unwrap() as f32);
            let got = filter.eval(x);
            assert!(
                (got - v).abs() <= 2e-6,
                "{rfilter} at {x}: {got} vs Mitsuba's {v}"
            );
        }
    }
}

#[test]
fn mitchell_with_stratified_samples_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("samplers", "mitchell", &[("filter", "box")]);
}
