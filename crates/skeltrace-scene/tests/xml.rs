//! The XML loader on the shared scenes, on malformed input and on random transforms.

use glam::Mat4;
use proptest::prelude::*;
use skeltrace_scene::{load_file, load_str, MemorySource, Object, ObjectKind, SceneError};
use std::path::{Path, PathBuf};
use std::sync::Arc;

fn shared_scene(name: &str) -> PathBuf {
    let scenes = skeltrace_testdata::shared_dir().expect("guarded by require_shared!");
    scenes.join("scenes").join(name).join("scene.xml")
}

fn load(name: &str, defines: &[(&str, &str)]) -> Result<Object, SceneError> {
    let defines: Vec<(String, String)> = defines
        .iter()
        .map(|(a, b)| (a.to_string(), b.to_string()))
        .collect();
    load_file(&shared_scene(name), &defines)
}

/// Occurrences of `<tag` at nesting depth one in the file, counted on the text (an
/// oracle independent of the parser: a tab- or 4-space-indented start tag).
fn top_level_count(name: &str, tag: &str) -> usize {
    let text = std::fs::read_to_string(shared_scene(name)).unwrap();
    text.lines()
        .filter(|l| {
            let t = l.trim_start();
            let indent = l.len() - t.len();
            t.starts_with(&format!("<{tag} "))
                && (l.starts_with('\t') && indent == 1 || l.starts_with(' ') && indent == 4)
        })
        .count()
}

fn assert_mat_eq(m: Mat4, rows: [[f64; 4]; 4], tol: f32) {
    for (r, row) in rows.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            let got = m.col(c)[r];
            assert!(
                (got - *v as f32).abs() <= tol,
                "entry ({r},{c}): got {got}, expected {v}\n{m}"
            );
        }
    }
}

#[test]
fn every_shared_scene_parses_with_the_expected_object_counts() {
    skeltrace_testdata::require_shared!("scenes");
    for name in ["cornell-box", "corridor", "veach-ajar"] {
        let scene = load(name, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        for (kind, tag) in [
            (ObjectKind::Shape, "shape"),
            (ObjectKind::Bsdf, "bsdf"),
            (ObjectKind::Sensor, "sensor"),
            (ObjectKind::Integrator, "integrator"),
        ] {
            let expected = top_level_count(name, tag);
            assert!(
                expected > 0 || tag != "shape",
                "{name}: oracle found no {tag}"
            );
            assert_eq!(scene.children_of(kind).count(), expected, "{name}: <{tag}>");
        }
    }
    // Hand counts, in case the text oracle and the parser were wrong the same way.
    let veach = load("veach-ajar", &[]).unwrap();
    assert_eq!(veach.children_of(ObjectKind::Shape).count(), 22);
    assert_eq!(veach.children_of(ObjectKind::Bsdf).count(), 13);
}

#[test]
fn referenced_objects_are_shared() {
    skeltrace_testdata::require_shared!("scenes");
    let scene = load("veach-ajar", &[]).unwrap();
    let bsdf_of = |id: &str| {
        let shape = scene
            .children_of(ObjectKind::Shape)
            .find(|s| s.id.as_deref() == Some(id))
            .unwrap();
        shape.children_of(ObjectKind::Bsdf).next().unwrap().clone()
    };
    let pot = scene
        .children_of(ObjectKind::Bsdf)
        .find(|b| b.id.as_deref() == Some("Pot2BSDF"))
        .unwrap();
    assert!(Arc::ptr_eq(&bsdf_of("Pot2_0001"), pot));
    assert!(Arc::ptr_eq(&bsdf_of("Pot2_0002"), pot));
    assert!(!Arc::ptr_eq(&bsdf_of("Pot3_0001"), pot));
    let inner = pot.children_of(ObjectKind::Bsdf).next().unwrap();
    assert_eq!(inner.plugin, "roughconductor");
    assert_eq!(inner.string("distribution").unwrap(), Some("ggx"));
    assert_eq!(
        inner.rgb("eta").unwrap(),
        Some([1.65746, 0.880369, 0.521229])
    );
}

#[test]
fn lookat_and_composed_transforms_match_hand_computed_matrices() {
    skeltrace_testdata::require_shared!("scenes");
    let scene = load("corridor", &[]).unwrap();
    let sensor = scene.children_of(ObjectKind::Sensor).next().unwrap();
    // origin (0.3, 1.3, 1), target (10, 1.1, 1), up +y: dir = (9.7, -0.2, 0) / |.|,
    // left = up x dir = (0, 0, -1), up' = dir x left = (-dy, dx, 0).
    let n = (9.7f64 * 9.7 + 0.2 * 0.2).sqrt();
    let (dx, dy) = (9.7 / n, -0.2 / n);
    let expected = [
        [0.0, -dy, dx, 0.3],
        [0.0, dx, dy, 1.3],
        [-1.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    assert_mat_eq(sensor.transform("to_world").unwrap(), expected, 1e-6);
    // scale 0.6 then translate: T * S.
    let light = scene.children_of(ObjectKind::Shape).nth(1).unwrap();
    let expected = [
        [0.6, 0.0, 0.0, 9.0],
        [0.0, 0.6, 0.0, 1.25],
        [0.0, 0.0, 0.6, 8.8],
        [0.0, 0.0, 0.0, 1.0],
    ];
    assert_mat_eq(light.transform("to_world").unwrap(), expected, 1e-6);
    let emitter = light.children_of(ObjectKind::Emitter).next().unwrap();
    assert_eq!(emitter.rgb("radiance").unwrap(), Some([200.0; 3]));

    let cornell = load("cornell-box", &[]).unwrap();
    let sensor = cornell.children_of(ObjectKind::Sensor).next().unwrap();
    let expected = [
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 1.0],
        [0.0, 0.0, -1.0, 6.8],
        [0.0, 0.0, 0.0, 1.0],
    ];
    assert_mat_eq(sensor.transform("to_world").unwrap(), expected, 0.0);
}

#[test]
fn rotate_matches_a_hand_computed_matrix() {
    let xml = r#"<scene version="3.0.0"><shape type="cube"><transform name="to_world">
        <rotate y="1" angle="30"/><translate x="1"/></transform></shape></scene>"#;
    let scene = load_str(xml, Path::new("r.xml"), &[], &MemorySource::new()).unwrap();
    let m = scene.children[0].transform("to_world").unwrap();
    let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
    // Translate(1,0,0) * RotateY(30°): RotateY = [[c,0,s],[0,1,0],[-s,0,c]].
    let expected = [
        [c, 0.0, s, 1.0],
        [0.0, 1.0, 0.0, 0.0],
        [-s, 0.0, c, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    assert_mat_eq(m, expected, 1e-6);
}

#[test]
fn defaults_and_command_line_overrides() {
    skeltrace_testdata::require_shared!("scenes");
    let sample_count = |scene: &Object| {
        let sensor = scene.children_of(ObjectKind::Sensor).next().unwrap();
        let sampler = sensor.children_of(ObjectKind::Sampler).next().unwrap();
        sampler.int_or("sample_count", -1).unwrap()
    };
    let film_width = |scene: &Object| {
        let sensor = scene.children_of(ObjectKind::Sensor).next().unwrap();
        let film = sensor.children_of(ObjectKind::Film).next().unwrap();
        film.int_or("width", -1).unwrap()
    };
    let scene = load("corridor", &[]).unwrap();
    assert_eq!(sample_count(&scene), 64);
    assert_eq!(film_width(&scene), 256);
    let scene = load("corridor", &[("spp", "8"), ("res", "32")]).unwrap();
    assert_eq!(sample_count(&scene), 8);
    assert_eq!(film_width(&scene), 32);
    let integrator = scene.children_of(ObjectKind::Integrator).next().unwrap();
    assert_eq!(integrator.plugin, "path");
    match load("corridor", &[("sp", "8")]) {
        Err(SceneError::UnusedDefine { name }) => assert_eq!(name, "sp"),
        other => panic!("expected UnusedDefine, got {other:?}"),
    }
}

fn parse(xml: &str, files: &[(&str, &str)]) -> Result<Object, SceneError> {
    let mut source = MemorySource::new();
    for (path, text) in files {
        source.insert(*path, text.as_bytes().to_vec());
    }
    load_str(xml, Path::new("dir/main.xml"), &[], &source)
}

fn parse_err(xml: &str) -> String {
    match parse(xml, &[]) {
        Ok(_) => panic!("expected an error for {xml}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn includes_are_relative_to_the_including_file_and_share_ids() {
    let main = r#"<scene version="3.0.0">
        <include filename="parts/bsdfs.xml"/>
        <shape type="obj"><string name="filename" value="m.obj"/><ref id="red"/></shape>
    </scene>"#;
    let bsdfs = r#"<scene version="3.0.0">
        <bsdf type="diffuse" id="red"><rgb name="reflectance" value="1 0 0"/></bsdf>
        <include filename="more.xml"/>
    </scene>"#;
    let more = r#"<shape type="sphere"><float name="radius" value="2"/></shape>"#;
    let scene = parse(
        main,
        &[("dir/parts/bsdfs.xml", bsdfs), ("dir/parts/more.xml", more)],
    )
    .unwrap();
    assert_eq!(scene.children_of(ObjectKind::Bsdf).count(), 1);
    let shapes: Vec<_> = scene.children_of(ObjectKind::Shape).collect();
    assert_eq!(shapes.len(), 2);
    assert_eq!(shapes[0].float("radius").unwrap(), Some(2.0));
    assert_eq!(shapes[0].loc.to_string(), "dir/parts/more.xml:1");
    let red = shapes[1].children_of(ObjectKind::Bsdf).next().unwrap();
    assert_eq!(red.rgb("reflectance").unwrap(), Some([1.0, 0.0, 0.0]));
    assert_eq!(red.loc.to_string(), "dir/parts/bsdfs.xml:2");

    let err = parse(main, &[]).unwrap_err().to_string();
    assert!(
        err.starts_with("dir/main.xml:2: cannot read included file dir/parts/bsdfs.xml"),
        "{err}"
    );
}

#[test]
fn values_of_every_kind() {
    let xml = r#"<scene version="3.0.0">
      <bsdf type="x" id="a">
        <float name="f" value="-1.5e2"/><integer name="i" value="-7"/>
        <boolean name="b" value="false"/><string name="s" value="a b"/>
        <rgb name="c1" value="0.1 0.2 0.3"/><rgb name="c2" value="0.5"/>
        <spectrum name="c3" value="0.25"/>
        <point name="p" x="1" z="3"/><vector name="v" value="4, 5, 6"/>
        <texture name="t" type="checkerboard"/>
        <ref name="r" id="a2"/>
      </bsdf>
    </scene>"#;
    let err = parse_err(xml);
    assert!(
        err.contains("dir/main.xml:9: <ref> to unknown id 'a2'"),
        "{err}"
    );
    let scene = parse(
        &xml.replace("a2", "a0").replace(r#"id="a""#, r#"id="a0""#),
        &[],
    );
    let err = scene.unwrap_err().to_string();
    assert!(
        err.contains("unknown id 'a0'"),
        "a ref to itself is unknown: {err}"
    );
    let ok = xml.replace(r#"<ref name="r" id="a2"/>"#, "");
    let scene = parse(&ok, &[]).unwrap();
    let b = &scene.children[0];
    assert_eq!(b.float("f").unwrap(), Some(-150.0));
    assert_eq!(b.int_or("i", 0).unwrap(), -7);
    assert!(!b.bool_or("b", true).unwrap());
    assert_eq!(b.string("s").unwrap(), Some("a b"));
    assert_eq!(b.rgb("c1").unwrap(), Some([0.1, 0.2, 0.3]));
    assert_eq!(b.rgb("c2").unwrap(), Some([0.5; 3]));
    assert_eq!(b.rgb("c3").unwrap(), Some([0.25; 3]));
    assert_eq!(b.vector("p").unwrap(), Some([1.0, 0.0, 3.0]));
    assert_eq!(b.vector("v").unwrap(), Some([4.0, 5.0, 6.0]));
    assert_eq!(b.object("t").unwrap().plugin, "checkerboard");
}

#[test]
fn old_files_get_snake_case_names() {
    let xml = r#"<scene version="0.5.0">
      <default name="maxDepth" value="4"/>
      <integrator type="path"><integer name="maxDepth" value="$maxDepth"/></integrator>
      <bsdf type="dielectric"><float name="intIOR" value="1.5"/></bsdf>
      <sensor type="perspective"><transform name="toWorld">
        <lookAt origin="0,0,0" target="0,0,1" up="0,1,0"/></transform></sensor>
    </scene>"#;
    let scene = parse(xml, &[]).unwrap();
    let integrator = scene.children_of(ObjectKind::Integrator).next().unwrap();
    assert_eq!(integrator.int_or("max_depth", 0).unwrap(), 4);
    let bsdf = scene.children_of(ObjectKind::Bsdf).next().unwrap();
    assert_eq!(bsdf.float("int_ior").unwrap(), Some(1.5));
    let sensor = scene.children_of(ObjectKind::Sensor).next().unwrap();
    assert_eq!(sensor.transform("to_world").unwrap(), Mat4::IDENTITY);
    // A current file keeps its names as written.
    let scene = parse(
        &xml.replace("0.5.0", "3.0.0").replace("lookAt", "lookat"),
        &[],
    )
    .unwrap();
    let bsdf = scene.children_of(ObjectKind::Bsdf).next().unwrap();
    assert_eq!(bsdf.float("intIOR").unwrap(), Some(1.5));
}

/// Each malformed input, the `file:line` its error must start with, and a fragment of it.
#[test]
fn malformed_input_gives_located_errors() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "<scene version=\"3.0.0\">\n<shape type=\"obj\">\n</scene>",
            "dir/main.xml:3",
            "malformed XML",
        ),
        (
            "<scene version=\"3.0.0\">\n<shap type=\"obj\"/>\n</scene>",
            "dir/main.xml:2",
            "unknown tag <shap>",
        ),
        (
            "<scene version=\"3.0.0\">\n<shape/>\n</scene>",
            "dir/main.xml:2",
            "<shape> is missing the required attribute 'type'",
        ),
        (
            "<scene version=\"3.0.0\">\n<bsdf type=\"d\">\n<float value=\"1\"/></bsdf>\n</scene>",
            "dir/main.xml:3",
            "<float> is missing the required attribute 'name'",
        ),
        (
            "<scene version=\"3.0.0\">\n<bsdf type=\"d\">\n\n<float name=\"alpha\" value=\"abc\"/></bsdf></scene>",
            "dir/main.xml:4",
            "d: property 'alpha': expected a float, found 'abc'",
        ),
        (
            "<scene version=\"3.0.0\">\n<integrator type=\"path\"><integer name=\"max_depth\" value=\"2.5\"/></integrator></scene>",
            "dir/main.xml:2",
            "property 'max_depth': expected an integer, found '2.5'",
        ),
        (
            "<scene version=\"3.0.0\">\n<shape type=\"obj\">\n<ref id=\"nope\"/></shape></scene>",
            "dir/main.xml:3",
            "unknown id 'nope'",
        ),
        (
            "<scene version=\"3.0.0\">\n<bsdf type=\"a\" id=\"x\"/>\n<bsdf type=\"b\" id=\"x\"/></scene>",
            "dir/main.xml:3",
            "duplicate id 'x' (first defined at dir/main.xml:2)",
        ),
        (
            "<scene version=\"3.0.0\">\n\n<include filename=\"gone.xml\"/></scene>",
            "dir/main.xml:3",
            "cannot read included file dir/gone.xml",
        ),
        (
            "<scene version=\"3.0.0\">\n<integer name=\"n\" value=\"$n\"/></scene>",
            "dir/main.xml:2",
            "undefined parameter $n",
        ),
        (
            "<scene version=\"3.0.0\">\n<bsdf type=\"d\"><spectrum name=\"r\" value=\"400:0.1, 700:0.2\"/></bsdf></scene>",
            "dir/main.xml:2",
            "RGB rendering only",
        ),
        (
            "<scene version=\"3.0.0\">\n<shape type=\"d\"><transform name=\"to_world\">\n<matrix value=\"1 2 3\"/></transform></shape></scene>",
            "dir/main.xml:2",
            "<matrix> at line 3: expected 16 (or 9) values, found 3",
        ),
        (
            "<scene version=\"3.0.0\">\n<shape type=\"d\"><transform name=\"to_world\">\n<rotate x=\"1\"/></transform></shape></scene>",
            "dir/main.xml:2",
            "<rotate> at line 3: missing attribute 'angle'",
        ),
        (
            "<scene version=\"3.0.0\">\n<shape type=\"d\"><transform name=\"m\">\n<skew x=\"1\"/></transform></shape></scene>",
            "dir/main.xml:3",
            "unexpected <skew> inside <transform>",
        ),
        (
            "<scene version=\"3.0.0\">\n<shape type=\"d\" colour=\"red\"/></scene>",
            "dir/main.xml:2",
            "unexpected attribute 'colour' in <shape>",
        ),
        (
            "<scene version=\"3.0.0\">\n<bsdf type=\"d\"><float name=\"a\" value=\"1\"/>\n<float name=\"a\" value=\"2\"/></bsdf></scene>",
            "dir/main.xml:3",
            "property 'a': specified twice (first at dir/main.xml:2)",
        ),
        (
            "<scene version=\"3.0.0\">\n<bsdf type=\"d\"><float name=\"a\" value=\"1\">\n<float name=\"b\" value=\"2\"/></float></bsdf></scene>",
            "dir/main.xml:3",
            "<float> cannot contain elements",
        ),
        (
            "<scene version=\"3.0.0\">\n<alias id=\"q\" as=\"r\"/></scene>",
            "dir/main.xml:2",
            "<alias> of unknown id 'q'",
        ),
        ("<scene>\n</scene>", "dir/main.xml:1", "missing the required attribute 'version'"),
        ("<shape type=\"obj\"/>", "dir/main.xml:1", "root element must be <scene>"),
    ];
    for (xml, loc, fragment) in cases {
        let err = parse_err(xml);
        assert!(
            err.starts_with(&format!("{loc}:")),
            "expected {loc} in: {err}"
        );
        assert!(err.contains(fragment), "expected '{fragment}' in: {err}");
    }
}

#[test]
fn an_alias_names_the_same_object() {
    let xml = r#"<scene version="3.0.0"><bsdf type="diffuse" id="a"/><alias id="a" as="b"/>
        <shape type="sphere"><ref id="b"/></shape><shape type="sphere"><ref id="a"/></shape></scene>"#;
    let scene = parse(xml, &[]).unwrap();
    let bsdfs: Vec<_> = scene
        .children_of(ObjectKind::Shape)
        .map(|s| s.children[0].clone())
        .collect();
    assert!(Arc::ptr_eq(&bsdfs[0], &bsdfs[1]));
    let dup = xml.replace(r#"as="b""#, r#"as="a""#);
    assert!(parse_err(&dup).contains("duplicate id 'a'"));
}

#[test]
fn an_include_cycle_is_an_error() {
    let main = r#"<scene version="3.0.0"><include filename="a.xml"/></scene>"#;
    let a = r#"<scene version="3.0.0"><include filename="main.xml"/></scene>"#;
    let err = parse(main, &[("dir/a.xml", a), ("dir/main.xml", main)])
        .unwrap_err()
        .to_string();
    assert!(err.contains("include cycle"), "{err}");
}

// ------------------------- random transform sequences -------------------------

type M = [[f64; 4]; 4];

fn mul(a: &M, b: &M) -> M {
    let mut r = [[0.0; 4]; 4];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    r
}

#[derive(Clone, Debug)]
enum Op {
    Translate([f64; 3]),
    Scale([f64; 3]),
    Rotate([f64; 3], f64),
    Matrix(M),
}

impl Op {
    fn xml(&self) -> String {
        let v = |a: &[f64; 3]| format!("{}, {}, {}", a[0], a[1], a[2]);
        match self {
            Op::Translate(t) => format!(r#"<translate value="{}"/>"#, v(t)),
            Op::Scale(s) => format!(r#"<scale x="{}" y="{}" z="{}"/>"#, s[0], s[1], s[2]),
            Op::Rotate(a, deg) => format!(r#"<rotate value="{}" angle="{deg}"/>"#, v(a)),
            Op::Matrix(m) => {
                let vals: Vec<String> = m.iter().flatten().map(|x| x.to_string()).collect();
                format!(r#"<matrix value="{}"/>"#, vals.join(" "))
            }
        }
    }

    /// The operation's matrix, written out independently of the loader (Rodrigues'
    /// formula for the rotation).
    fn matrix(&self) -> M {
        let mut m = [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ];
        match self {
            Op::Translate(t) => (0..3).for_each(|i| m[i][3] = t[i]),
            Op::Scale(s) => (0..3).for_each(|i| m[i][i] = s[i]),
            Op::Rotate(a, deg) => {
                let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                let (x, y, z) = (a[0] / n, a[1] / n, a[2] / n);
                let (s, c) = deg.to_radians().sin_cos();
                let t = 1.0 - c;
                m[0] = [t * x * x + c, t * x * y - s * z, t * x * z + s * y, 0.0];
                m[1] = [t * x * y + s * z, t * y * y + c, t * y * z - s * x, 0.0];
                m[2] = [t * x * z - s * y, t * y * z + s * x, t * z * z + c, 0.0];
            }
            Op::Matrix(g) => m = *g,
        }
        m
    }
}

fn op() -> impl Strategy<Value = Op> {
    let v = || prop::array::uniform3(-5.0f64..5.0);
    prop_oneof![
        v().prop_map(Op::Translate),
        prop::array::uniform3(0.2f64..3.0).prop_map(Op::Scale),
        (
            v().prop_filter("non-zero axis", |a| a.iter().map(|x| x * x).sum::<f64>()
                > 0.01),
            -360.0f64..360.0
        )
            .prop_map(|(a, d)| Op::Rotate(a, d)),
        prop::array::uniform4(prop::array::uniform4(-2.0f64..2.0)).prop_map(Op::Matrix),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn composed_transforms_equal_the_direct_product(ops in prop::collection::vec(op(), 1..6)) {
        let body: String = ops.iter().map(Op::xml).collect();
        let xml = format!(
            r#"<scene version="3.0.0"><shape type="cube"><transform name="to_world">{body}</transform></shape></scene>"#
        );
        let scene = load_str(&xml, Path::new("p.xml"), &[], &MemorySource::new()).unwrap();
        let got = scene.children[0].transform("to_world").unwrap();
        // File order: each new operation multiplies from the left.
        let expected = ops.iter().fold(Op::Translate([0.0; 3]).matrix(), |acc, op| mul(&op.matrix(), &acc));
        let scale = expected.iter().flatten().fold(1.0f64, |a, x| a.max(x.abs()));
        for (r, row) in expected.iter().enumerate() {
            for (c, want) in row.iter().enumerate() {
                let have = got.col(c)[r] as f64;
                prop_assert!((have - want).abs() <= 1e-5 * scale, "({r},{c}): {have} vs {want}");
            }
        }
    }
}

#[test]
fn a_missing_scene_file_is_named() {
    let err = load_file(Path::new("/nonexistent/dir/scene.xml"), &[]).unwrap_err();
    assert!(matches!(err, SceneError::Io { .. }), "{err:?}");
    assert!(
        err.to_string().starts_with("/nonexistent/dir/scene.xml: "),
        "{err}"
    );
}

/// A scene using most of the loader's features: defaults, substitution, ids and refs,
/// nested objects, every transform, every value type.
const RICH_SCENE: &str = r#"<scene version="3.0.0">
    <default name="spp" value="16"/>
    <default name="res" value="64"/>
    <integrator type="path"><integer name="max_depth" value="8"/></integrator>
    <sensor type="perspective">
        <float name="fov" value="39.3"/>
        <transform name="to_world">
            <lookat origin="0, 1, 6.8" target="0, 1, 0" up="0, 1, 0"/>
        </transform>
        <sampler type="independent"><integer name="sample_count" value="$spp"/></sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/><integer name="height" value="$res"/>
            <rfilter type="tent"/>
        </film>
    </sensor>
    <bsdf type="twosided" id="white">
        <bsdf type="diffuse"><rgb name="reflectance" value="0.885809, 0.698859, 0.666422"/></bsdf>
    </bsdf>
    <shape type="rectangle">
        <transform name="to_world">
            <matrix value="-1 0 0 0 0 1 0 0 0 0 -1 0 0 0 0 1"/>
            <scale x="2" y="0.5" z="1"/><rotate y="1" angle="30"/><translate x="0" y="2" z="0"/>
        </transform>
        <ref id="white"/>
        <boolean name="flip_normals" value="true"/>
        <emitter type="area"><rgb name="radiance" value="17, 12, 4"/></emitter>
        <spectrum name="unused" value="0.5"/>
    </shape>
    <shape type="sphere">
        <point name="center" x="0.5" y="0.3" z="-0.2"/><float name="radius" value="0.3"/>
        <bsdf type="conductor"><string name="material" value="Au"/></bsdf>
    </shape>
</scene>
"#;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// Any corruption of a valid scene is loaded or refused with a one-line error naming
    /// the file; never a panic.
    #[test]
    fn corrupted_scenes_give_an_error_naming_the_file_never_a_panic(
        m in skeltrace_testdata::corrupt::mutation()
    ) {
        let bad = m.apply(RICH_SCENE.as_bytes());
        let text = String::from_utf8_lossy(&bad);
        if let Err(e) = load_str(&text, Path::new("bad.xml"), &[], &MemorySource::new()) {
            let msg = e.to_string();
            prop_assert!(msg.contains("bad.xml"), "{msg:?} names the file");
            prop_assert!(!msg.contains('\n'), "{msg:?} is one line");
        }
    }
}

#[test]
fn the_rich_scene_loads() {
    // The corrupted-scene test starts from a valid scene.
    let scene = load_str(RICH_SCENE, Path::new("rich.xml"), &[], &MemorySource::new()).unwrap();
    assert_eq!(scene.children.len(), 5);
}

#[test]
fn a_syntax_error_at_a_line_break_stays_on_one_line() {
    // roxmltree reports "expected '>' not '<newline>'"; the message must escape it.
    let err = load_str(
        "<scene version=\"3.0.0\">\n<shape type=\"cube\"/\n>\n</scene>",
        Path::new("nl.xml"),
        &[],
        &MemorySource::new(),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.starts_with("nl.xml:2:") && !err.contains('\n'),
        "{err:?}"
    );
    assert!(err.contains("not '\\n'"), "{err:?}");
}
