//! End-to-end tests of `skeltrace render --guiding skeleton` and `skeltrace scene-skeleton`:
//! what the sidecar records, and scenes that cannot be guided, which render plain path
//! tracing after a warning instead of failing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("skeltrace-guiding-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Runs skeltrace in `cwd`, with the guide cache in `cwd/cache` (never the user's).
fn skeltrace(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skeltrace"))
        .args(args)
        .current_dir(cwd)
        .env("SKELTRACE_CACHE_DIR", cwd.join("cache"))
        .output()
        .expect("cannot run skeltrace")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn sidecar(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("out.json")).unwrap()).unwrap()
}

/// A scene with a camera at the origin looking down +z, a 4x4 film, and `body`.
fn scene_xml(body: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <transform name="to_world"><lookat origin="0, 0, 0" target="0, 0, 1" up="0, 1, 0"/></transform>
        <sampler type="independent"><integer name="sample_count" value="2"/></sampler>
        <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film>
    </sensor>
{body}
</scene>
"#
    )
}

const ROOM: &str = r#"<shape type="cube"><transform name="to_world"><scale value="2"/></transform>
        <boolean name="flip_normals" value="true"/><bsdf type="diffuse"/></shape>"#;
const LIGHT_OUTSIDE: &str = r#"<shape type="sphere"><point name="center" x="0" y="0" z="6"/>
        <float name="radius" value="0.5"/><emitter type="area"><rgb name="radiance" value="5"/></emitter></shape>"#;

/// Renders `xml` with skeleton guiding and checks it warns with `why`, falls back to plain
/// path tracing (recorded in the sidecar) and still writes its image.
fn assert_falls_back(name: &str, xml: &str, extra: &[&str], why: &str) {
    let dir = scratch(name);
    std::fs::write(dir.join("scene.xml"), xml).unwrap();
    let mut args = vec![
        "render",
        "scene.xml",
        "-o",
        "out.exr",
        "--guiding",
        "skeleton",
    ];
    args.extend_from_slice(extra);
    let out = skeltrace(&args, &dir);
    let msg = stderr(&out);
    assert!(out.status.success(), "{name}: {msg}");
    assert!(
        msg.contains("no skeleton guiding") && msg.contains(why),
        "{name}: {msg}"
    );
    assert!(!msg.contains("panicked"), "{name}: {msg}");
    let facts = &sidecar(&dir)["guiding"];
    assert_eq!(facts["method"], "none", "{name}");
    assert_eq!(facts["requested"], "skeleton", "{name}");
    assert!(dir.join("out.exr").exists());
}

#[test]
fn a_scene_without_a_light_renders_plain() {
    assert_falls_back("nolight", &scene_xml(ROOM), &[], "no emitter");
}

#[test]
fn a_camera_shut_in_a_box_away_from_the_light_renders_plain() {
    let xml = scene_xml(&format!("{ROOM}\n{LIGHT_OUTSIDE}"));
    assert_falls_back(
        "shut",
        &xml,
        &[],
        "no node of the void's skeleton sees an emitter",
    );
}

#[test]
fn a_grid_too_coarse_for_the_room_renders_plain() {
    let xml = scene_xml(&format!("{ROOM}\n{LIGHT_OUTSIDE}"));
    assert_falls_back("coarse", &xml, &["--voxels", "2"], "--voxels");
}

#[test]
fn an_empty_scene_renders_plain() {
    let xml = scene_xml(r#"<emitter type="constant"><rgb name="radiance" value="1"/></emitter>"#);
    assert_falls_back("empty", &xml, &[], "no shape");
}

/// A guided render of the corridor, 8 pixels wide, 2 spp, with a 40-voxel grid.
const GUIDED_RENDER: [&str; 12] = [
    "render",
    "corridor",
    "-D",
    "res=8",
    "--spp",
    "2",
    "-o",
    "out.exr",
    "--guiding",
    "skeleton",
    "--voxels",
    "40",
];

#[test]
fn guided_renders_record_the_preprocessing() {
    let dir = scratch("facts");
    let args = GUIDED_RENDER;
    let out = skeltrace(&args, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    let json = sidecar(&dir);
    let facts = &json["guiding"];
    assert_eq!(facts["method"], "skeleton");
    assert_eq!(facts["voxels"], 40);
    assert!(facts["nodes"].as_u64().unwrap() > 10);
    assert_eq!(facts["light_nodes"].as_array().unwrap().len(), 1);
    let pre = json["preprocessing_time"].as_f64().unwrap();
    assert!(pre > 0.0 && pre <= json["time"].as_f64().unwrap());
    assert!((facts["preprocessing_s"].as_f64().unwrap() - pre).abs() <= pre);
}

#[test]
fn bad_guiding_settings_are_refused_before_rendering() {
    let dir = scratch("bad");
    for (flag, value, msg) in [
        ("--guide-prob", "1", "[0, 1)"),
        ("--skeleton-strength", "-2", "exponent"),
        ("--voxels", "1", "--voxels"),
    ] {
        // `--flag=value`: clap reads a separate "-2" as an option.
        let setting = format!("{flag}={value}");
        let args = [
            "render",
            "corridor",
            "-o",
            "out.exr",
            "--guiding",
            "skeleton",
            &setting,
        ];
        let out = skeltrace(&args, &dir);
        assert!(!out.status.success(), "{flag} {value}");
        assert!(stderr(&out).contains(msg), "{flag}: {}", stderr(&out));
        assert!(!dir.join("out.exr").exists());
    }
}

#[test]
fn scene_skeleton_exports_the_graph_in_world_space() {
    let dir = scratch("export");
    let out = skeltrace(
        &[
            "scene-skeleton",
            "corridor",
            "--voxels",
            "40",
            "-o",
            "s.json",
        ],
        &dir,
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("s.json")).unwrap()).unwrap();
    let nodes = json["nodes"].as_array().unwrap();
    // The corridor spans x 0..10, y 0..2.5, z 0..10: every node is inside, in world units.
    for p in nodes {
        let p: Vec<f64> = p
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_f64().unwrap())
            .collect();
        assert!(
            (0.0..=10.0).contains(&p[0])
                && (0.0..=2.5).contains(&p[1])
                && (0.0..=10.0).contains(&p[2]),
            "{p:?}"
        );
    }
    let edges = json["edges"].as_array().unwrap();
    assert!(edges
        .iter()
        .all(|e| e[0].as_u64().unwrap() < nodes.len() as u64
            && e[1].as_u64().unwrap() < nodes.len() as u64));
    assert_eq!(json["importance"].as_array().unwrap().len(), nodes.len());
    for (format, marker) in [("s.obj", "o importance"), ("s.ply", "element edge")] {
        let out = skeltrace(
            &["scene-skeleton", "corridor", "--voxels", "40", "-o", format],
            &dir,
        );
        assert!(out.status.success(), "{}", stderr(&out));
        assert!(std::fs::read_to_string(dir.join(format))
            .unwrap()
            .contains(marker));
    }
    let out = skeltrace(&["scene-skeleton", "corridor", "-o", "s.txt"], &dir);
    assert!(!out.status.success() && stderr(&out).contains(".json, .obj or .ply"));
}

fn pixel_bits(path: &Path) -> Vec<u32> {
    let image = skeltrace_render::image_io::read_rgb(path).unwrap();
    image.data.iter().flatten().map(|c| c.to_bits()).collect()
}

fn cache_files(dir: &Path) -> Vec<PathBuf> {
    match std::fs::read_dir(dir.join("cache")) {
        Ok(entries) => entries.map(|e| e.unwrap().path()).collect(),
        Err(_) => Vec::new(),
    }
}

#[test]
fn a_second_render_loads_the_guide_and_renders_the_same_bits() {
    let dir = scratch("cached");
    let out = skeltrace(&GUIDED_RENDER, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    let first = sidecar(&dir)["guiding"].clone();
    assert_eq!(first["cache"], "miss");
    let file = PathBuf::from(first["cache_file"].as_str().unwrap());
    assert_eq!(cache_files(&dir), std::slice::from_ref(&file));
    let image = pixel_bits(&dir.join("out.exr"));
    std::fs::remove_file(dir.join("out.exr")).unwrap();

    let out = skeltrace(&GUIDED_RENDER, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    let second = sidecar(&dir)["guiding"].clone();
    assert_eq!(second["cache"], "hit");
    assert_eq!(second["cache_file"], first["cache_file"]);
    assert_eq!(pixel_bits(&dir.join("out.exr")), image);
    for fact in [
        "nodes",
        "edges",
        "guided_nodes",
        "light_nodes",
        "grid",
        "void_voxels",
    ] {
        assert_eq!(second[fact], first[fact], "{fact}");
    }
    let timings = second["timings_s"].as_object().unwrap();
    assert!(timings.contains_key("cache load") && !timings.contains_key("skeleton"));
    let load: f64 = timings.values().map(|v| v.as_f64().unwrap()).sum();
    assert!((second["preprocessing_s"].as_f64().unwrap() - load).abs() < 1e-9);

    // A damaged file: a warning, a rebuild, the same image.
    std::fs::write(&file, b"SKTGUIDE").unwrap();
    let out = skeltrace(&GUIDED_RENDER, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("guide cache") && stderr(&out).contains("damaged"));
    assert_eq!(sidecar(&dir)["guiding"]["cache"], "miss");
    assert_eq!(pixel_bits(&dir.join("out.exr")), image);
}

/// The corridor's skeleton on a 40-voxel grid, as OBJ.
const EXPORT: [&str; 6] = [
    "scene-skeleton",
    "corridor",
    "--voxels",
    "40",
    "-o",
    "s.obj",
];

#[test]
fn no_cache_neither_reads_nor_writes_the_cache() {
    let dir = scratch("nocache");
    let mut args = GUIDED_RENDER.to_vec();
    args.push("--no-cache");
    let out = skeltrace(&args, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(sidecar(&dir)["guiding"]["cache"], "off");
    assert!(sidecar(&dir)["guiding"]["cache_file"].is_null());
    assert!(!dir.join("cache").exists(), "--no-cache wrote the cache");
    // With a cached guide present, --no-cache still builds (it does not read it).
    let out = skeltrace(&GUIDED_RENDER, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    let file = cache_files(&dir).pop().unwrap();
    std::fs::write(&file, b"not a guide").unwrap();
    let out = skeltrace(&args, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(!stderr(&out).contains("guide cache"), "{}", stderr(&out));
    assert_eq!(sidecar(&dir)["guiding"]["cache"], "off");
    assert_eq!(std::fs::read(&file).unwrap(), b"not a guide");
    let out = skeltrace(&[&EXPORT[..], &["--no-cache"]].concat(), &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(cache_files(&dir), [file]);
}

#[test]
fn scene_skeleton_exports_the_same_graph_from_the_cache() {
    let dir = scratch("export-cached");
    let out = skeltrace(&EXPORT, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    let built = std::fs::read(dir.join("s.obj")).unwrap();
    assert_eq!(cache_files(&dir).len(), 1);
    let out = skeltrace(&EXPORT, &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(std::fs::read(dir.join("s.obj")).unwrap(), built);
}
