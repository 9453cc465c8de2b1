//! End-to-end tests of `skeltrace render` and `skeltrace compare`: bad scenes fail cleanly,
//! outputs and sidecars are written as documented, and renders agree with Mitsuba 3.

use skeltrace_render::image_io::{read_rgb, RgbImage};
use skeltrace_testdata::agreement::{self, disagreements, Pixels};
use std::path::Path;
use std::process::{Command, Output};

mod common;
use common::{scratch, skeltrace};

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A minimal valid scene around `body` (a camera, a 4x4 film, one sample).
fn scene_xml(body: &str) -> String {
    format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        <sampler type="independent"><integer name="sample_count" value="1"/></sampler>
        <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/></film>
    </sensor>
{body}
</scene>
"#
    )
}

/// Renders `files[0]` (the other files are written beside it) and checks that it fails with
/// a message containing every one of `expected`, and leaves no image behind.
fn assert_fails(name: &str, files: &[(&str, &[u8])], expected: &[&str]) {
    let dir = scratch(name);
    for (file, content) in files {
        std::fs::write(dir.join(file), content).unwrap();
    }
    let out = skeltrace(&["render", files[0].0, "-o", "out.exr"], &dir);
    let msg = stderr(&out);
    assert!(!out.status.success(), "{name}: succeeded");
    for e in expected {
        assert!(msg.contains(e), "{name}: '{e}' not in: {msg}");
    }
    assert!(!msg.contains("panicked"), "{name}: {msg}");
    assert!(!dir.join("out.exr").exists() && !dir.join("out.json").exists());
}

#[test]
fn a_missing_scene_file_is_named() {
    let dir = scratch("missing");
    let out = skeltrace(&["render", "nowhere/scene.xml"], &dir);
    assert!(!out.status.success());
    let msg = stderr(&out);
    assert!(msg.contains("nowhere/scene.xml"), "{msg}");
    // The operating system's reason once, not repeated by the error chain.
    assert_eq!(msg.matches("os error").count(), 1, "{msg}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn broken_xml_is_located() {
    let xml = scene_xml("<bsdf type=\"diffuse\">\n<shape type=\"sphere\"/>");
    assert_fails(
        "broken-xml",
        &[("scene.xml", xml.as_bytes())],
        &["scene.xml:"],
    );
}

#[test]
fn an_unknown_id_is_named() {
    let xml = scene_xml("<shape type=\"sphere\"><ref id=\"no-such-bsdf\"/></shape>");
    assert_fails(
        "unknown-id",
        &[("scene.xml", xml.as_bytes())],
        &["scene.xml:", "no-such-bsdf"],
    );
}

#[test]
fn a_bad_number_is_located() {
    let xml = scene_xml("<shape type=\"sphere\"><float name=\"radius\" value=\"1.5x\"/></shape>");
    assert_fails(
        "bad-number",
        &[("scene.xml", xml.as_bytes())],
        &["scene.xml:", "1.5x"],
    );
}

fn obj_scene(file: &str, kind: &str) -> String {
    scene_xml(&format!(
        "<shape type=\"{kind}\"><string name=\"filename\" value=\"{file}\"/></shape>"
    ))
}

#[test]
fn a_missing_mesh_is_named() {
    let xml = obj_scene("absent.obj", "obj");
    assert_fails(
        "missing-mesh",
        &[("scene.xml", xml.as_bytes())],
        &["absent.obj"],
    );
}

#[test]
fn a_broken_obj_is_located() {
    let xml = obj_scene("bad.obj", "obj");
    let obj = b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n";
    assert_fails(
        "broken-obj",
        &[("scene.xml", xml.as_bytes()), ("bad.obj", obj)],
        &["bad.obj:4"],
    );
}

#[test]
fn a_broken_ply_is_named() {
    let xml = obj_scene("bad.ply", "ply");
    let ply = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nend_header\n0\n1\n";
    assert_fails(
        "broken-ply",
        &[("scene.xml", xml.as_bytes()), ("bad.ply", ply)],
        &["bad.ply"],
    );
}

#[test]
fn nan_vertices_are_rejected() {
    let xml = obj_scene("nan.obj", "obj");
    let obj = b"v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n";
    assert_fails(
        "nan-obj",
        &[("scene.xml", xml.as_bytes()), ("nan.obj", obj)],
        &["nan.obj"],
    );
}

#[test]
fn an_unused_define_is_an_error() {
    let dir = scratch("unused-define");
    let out = skeltrace(
        &["render", "cornell", "-D", "nonsense=3", "-o", "o.exr"],
        &dir,
    );
    assert!(!out.status.success());
    assert!(stderr(&out).contains("nonsense"), "{}", stderr(&out));
    assert!(!dir.join("o.exr").exists());
}

#[test]
fn an_image_too_large_for_memory_is_refused_before_allocating() {
    // 65536² pixels need about 300 GiB: refused with the figures, not an allocation abort.
    let dir = scratch("huge-film");
    let out = skeltrace(
        &[
            "render",
            "cornell",
            "-D",
            "resx=65536",
            "-D",
            "resy=65536",
            "-o",
            "o.exr",
        ],
        &dir,
    );
    let msg = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{msg}");
    for word in ["cornell", "65536×65536", "needs about", "GiB", "available"] {
        assert!(msg.contains(word), "'{word}' not in: {msg}");
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn a_missing_output_directory_is_refused_before_rendering() {
    let dir = scratch("no-out-dir");
    let out = skeltrace(&["render", "cornell", "-o", "nowhere/out.exr"], &dir);
    let msg = stderr(&out);
    assert!(!out.status.success());
    assert!(
        msg.contains("nowhere/out.exr") && msg.contains("does not exist"),
        "{msg}"
    );
    // Refused at once: no progress bar, no render time.
    assert!(!msg.contains("spp in"), "{msg}");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

#[test]
fn an_unknown_output_format_is_refused_before_rendering() {
    let dir = scratch("bad-ext");
    let out = skeltrace(&["render", "cornell", "-o", "out.tiff"], &dir);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("out.tiff"), "{}", stderr(&out));
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

const TINY: &[&str] = &["-D", "resx=16", "-D", "resy=12", "-D", "max_depth=4"];

fn render_tiny(dir: &Path, out: &str, extra: &[&str]) -> Output {
    let mut args = vec!["render", "cornell", "-o", out];
    args.extend_from_slice(TINY);
    args.extend_from_slice(extra);
    let o = skeltrace(&args, dir);
    assert!(o.status.success(), "{}", stderr(&o));
    o
}

#[test]
fn renders_write_the_image_and_a_sidecar() {
    let dir = scratch("sidecar");
    render_tiny(
        &dir,
        "c.exr",
        &["--spp", "3", "--seed", "9", "--threads", "2"],
    );
    let img = read_rgb(&dir.join("c.exr")).unwrap();
    assert_eq!((img.width, img.height), (16, 12));
    assert!(img.data.iter().flatten().any(|&v| v > 0.0));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("c.json")).unwrap()).unwrap();
    assert_eq!(meta["spp"], 3);
    assert_eq!(meta["seed"], 9);
    assert_eq!(meta["threads"], 2);
    assert_eq!(meta["resolution"], serde_json::json!([16, 12]));
    assert_eq!(meta["max_depth"], 4);
    assert_eq!(meta["integrator"], "path");
    assert_eq!(meta["skeltrace"], env!("CARGO_PKG_VERSION"));
    assert!(meta["time"].as_f64().unwrap() > 0.0);
    // PNG by extension.
    render_tiny(&dir, "c.png", &["--spp", "1"]);
    assert_eq!(read_rgb(&dir.join("c.png")).unwrap().width, 16);
}

#[test]
fn the_image_does_not_depend_on_the_thread_count() {
    let dir = scratch("threads");
    render_tiny(&dir, "one.exr", &["--spp", "2", "--threads", "1"]);
    render_tiny(&dir, "two.exr", &["--spp", "2", "--threads", "2"]);
    render_tiny(&dir, "other.exr", &["--spp", "2", "--seed", "1"]);
    let read = |f: &str| read_rgb(&dir.join(f)).unwrap();
    assert_eq!(read("one.exr"), read("two.exr"));
    assert_ne!(read("one.exr"), read("other.exr"));
}

#[test]
fn checkpoints_are_written_every_k_spp() {
    let dir = scratch("checkpoints");
    render_tiny(&dir, "c.exr", &["--spp", "4", "--checkpoint-every", "2"]);
    assert!(dir.join("c-2.exr").exists() && dir.join("c-4.exr").exists());
    assert!(!dir.join("c-1.exr").exists() && !dir.join("c-3.exr").exists());
    // The last checkpoint is the final image.
    assert_eq!(
        read_rgb(&dir.join("c-4.exr")).unwrap(),
        read_rgb(&dir.join("c.exr")).unwrap()
    );
}

/// `skeltrace compare a b | head -1`: when the reader has gone, the metrics cannot be
/// printed, and the process ends quietly with status 0 instead of panicking in `println!`.
#[test]
fn compare_into_a_closed_pipe_ends_quietly() {
    let dir = scratch("closed-pipe");
    render_tiny(&dir, "a.exr", &["--spp", "1"]);
    let (reader, writer) = std::io::pipe().unwrap();
    // The reader is closed before the process starts, so its first write fails.
    drop(reader);
    let out = Command::new(env!("CARGO_BIN_EXE_skeltrace"))
        .args(["compare", "a.exr", "a.exr"])
        .current_dir(&dir)
        .stdout(writer)
        .stderr(std::process::Stdio::piped())
        .output()
        .unwrap();
    assert!(out.status.success(), "{:?}: {}", out.status, stderr(&out));
    assert!(stderr(&out).is_empty(), "{}", stderr(&out));
}

#[test]
fn compare_prints_the_three_metrics_and_refuses_size_mismatches() {
    let dir = scratch("compare");
    render_tiny(&dir, "a.exr", &["--spp", "1"]);
    let out = skeltrace(&["compare", "a.exr", "a.exr"], &dir);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8(out.stdout).unwrap();
    let values: Vec<(&str, f64)> = text
        .lines()
        .map(|l| {
            let (k, v) = l.split_once(' ').unwrap();
            (k, v.parse().unwrap())
        })
        .collect();
    assert_eq!(values, [("mse", 0.0), ("relmse", 0.0), ("srgb8_mse", 0.0)]);
    let mut args = vec!["render", "cornell", "-o", "b.exr", "--spp", "1"];
    args.extend_from_slice(&["-D", "resx=8", "-D", "resy=8"]);
    assert!(skeltrace(&args, &dir).status.success());
    let out = skeltrace(&["compare", "a.exr", "b.exr"], &dir);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("16x12") && stderr(&out).contains("8x8"),
        "{}",
        stderr(&out)
    );
}

// ---------------------------------------------------------------------------------------
// Agreement with Mitsuba 3
// ---------------------------------------------------------------------------------------

fn pixels(img: &RgbImage) -> Pixels<'_> {
    Pixels {
        width: img.width,
        height: img.height,
        data: &img.data,
    }
}

/// A reference written by scripts/mitsuba-reference.py.
struct Reference {
    width: u32,
    height: u32,
    defines: Vec<String>,
    tiles: agreement::Reference,
}

fn reference(name: &str) -> Reference {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../tests/references/{name}.json"));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let triples = |key: &str| -> Vec<[f64; 3]> {
        json[key]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| [0, 1, 2].map(|c| t[c].as_f64().unwrap()))
            .collect()
    };
    let defines = json["defines"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(k, _)| k.as_str() != "spp" && k.as_str() != "integrator")
        .map(|(k, v)| format!("{k}={}", v.as_str().unwrap()))
        .collect();
    Reference {
        width: json["width"].as_u64().unwrap() as u32,
        height: json["height"].as_u64().unwrap() as u32,
        defines,
        tiles: agreement::Reference {
            tile: json["tile"].as_u64().unwrap() as u32,
            mean: triples("tile_mean"),
            stderr: triples("tile_stderr"),
            rounding: 0.0,
        },
    }
}

/// Renders `scene` twice (seeds 0 and 1, `spp` samples each) and checks it against Mitsuba's
/// reference.
///
/// Criterion: for each tile and channel, the skeltrace and Mitsuba means differ by at most 4
/// combined standard errors, `sqrt(se_skeltrace² + se_mitsuba²)` (skeltrace's from the two
/// renders' differences, see `skeltrace_testdata::agreement::tile_stats`, which corrects for
/// the correlation the tent filter puts between neighbours; Mitsuba's from its seeds), for
/// at least 99% of the tile-channels. A few may fail by chance with fat-tailed path-tracing
/// noise; a mirrored camera, a wrong filter, BSDF or light fails most of them. The test also
/// checks its own power: the same renders scaled by `detectable` must fail.
fn assert_agrees_with_mitsuba(name: &str, scene: &str, spp: u32, detectable: f64) {
    let r = reference(name);
    let dir = scratch(&format!("mitsuba-{name}"));
    let mut images = Vec::new();
    for seed in ["0", "1"] {
        let out = format!("{seed}.exr");
        let spp = spp.to_string();
        let mut args = vec!["render", scene, "-o", &out, "--spp", &spp, "--seed", seed];
        for d in &r.defines {
            args.extend_from_slice(&["-D", d]);
        }
        let o = skeltrace(&args, &dir);
        assert!(o.status.success(), "{}", stderr(&o));
        let img = read_rgb(&dir.join(&out)).unwrap();
        assert_eq!((img.width, img.height), (r.width, r.height));
        images.push(img);
    }
    let reference = &r.tiles;
    let stats = agreement::tile_stats(pixels(&images[0]), pixels(&images[1]), reference.tile);
    let failures = disagreements(reference, &stats, 1.0);
    let total = 3 * reference.mean.len();
    let allowed = total / 100;
    assert!(
        failures.len() <= allowed,
        "{name}: {} of {total} tile-channels disagree (allowed {allowed}):\n{}",
        failures.len(),
        failures.join("\n")
    );
    let means = agreement::image_mean_disagreements(reference, &stats);
    assert!(means.is_empty(), "{name}: {}", means.join("; "));
    // Power: an image `detectable` times too bright must fail the tile criterion.
    let scaled = disagreements(reference, &stats, detectable);
    assert!(
        scaled.len() > allowed,
        "{name}: the test cannot see a {detectable}x error ({} failures)",
        scaled.len()
    );
}

#[test]
fn cornell_box_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("cornell-box", "cornell", 64, 1.05);
}

/// Ctrl-C (SIGINT) stops a long render, which then writes what it has and exits with 130.
#[cfg(unix)]
#[test]
fn an_interrupted_render_writes_what_is_done() {
    let dir = scratch("interrupt");
    let mut child = Command::new(env!("CARGO_BIN_EXE_skeltrace"))
        .args(["render", "cornell", "-o", "i.exr", "--time", "60"])
        .args(["-D", "resx=32", "-D", "resy=32"])
        .current_dir(&dir)
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("i.json")).unwrap()).unwrap();
    assert_eq!(meta["interrupted"], true);
    assert!(meta["spp"].as_u64().unwrap() >= 1);
    assert!(meta["time"].as_f64().unwrap() < 30.0);
    assert_eq!(read_rgb(&dir.join("i.exr")).unwrap().width, 32);
}

/// Mitsuba's reference is a particle tracer (see scripts/mitsuba-reference.py); skeltrace's
/// path tracer must converge to the same image.
#[test]
fn corridor_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("corridor", "corridor", 128, 1.5);
}

/// Veach Ajar: meshes with vertex normals, textures, light mostly through a door ajar, and
/// heavy-tailed noise. At 2 × 32 spp the two-render standard error underestimates that
/// noise (18 of 432 tile-channels fail, all dark, with or without Mitsuba 0.6's strict
/// normals); 2 × 256 spp passes.
#[test]
fn veach_ajar_agrees_with_mitsuba() {
    let scene = skeltrace_testdata::require_shared!("scenes/veach-ajar/scene.xml");
    assert_agrees_with_mitsuba("veach-ajar", scene.to_str().unwrap(), 256, 1.1);
}

/// A 4 × 4 scene with `sampler` as its `<sampler>`, written to `dir/s.xml`.
fn sampler_scene(dir: &Path, sampler: &str) {
    let xml = format!(
        r#"<scene version="3.0.0">
    <sensor type="perspective">
        <float name="fov" value="40"/>
        {sampler}
        <film type="hdrfilm"><integer name="width" value="4"/><integer name="height" value="4"/>
            <rfilter type="mitchell"/></film>
    </sensor>
    <emitter type="constant"/>
</scene>
"#
    );
    std::fs::write(dir.join("s.xml"), xml).unwrap();
}

fn sidecar(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("out.json")).unwrap()).unwrap()
}

/// A stratified sampler renders Mitsuba's rounded count, says so, and records both counts;
/// under a time budget it falls back to independent samples with a warning.
#[test]
fn stratified_counts_are_rounded_and_timed_renders_fall_back() {
    let dir = scratch("stratified");
    sampler_scene(
        &dir,
        r#"<sampler type="stratified"><integer name="sample_count" value="5"/></sampler>"#,
    );
    let run = |args: &[&str]| {
        let out = skeltrace(
            &[&["render", "s.xml", "-o", "out.exr"], args].concat(),
            &dir,
        );
        assert!(out.status.success(), "{}", stderr(&out));
        (stderr(&out), sidecar(&dir))
    };
    let (msg, meta) = run(&[]);
    assert!(
        msg.contains("s.xml:4") && msg.contains("sample_count 5 rounded up to 9"),
        "{msg}"
    );
    assert_eq!(
        (meta["spp"].clone(), meta["sampler"].clone()),
        (9.into(), "stratified".into())
    );
    assert!(meta.get("requested_spp").is_none());
    let (msg, meta) = run(&["--spp", "10"]);
    assert!(
        msg.contains("rounds 10 samples per pixel up to 16"),
        "{msg}"
    );
    assert_eq!(
        (meta["spp"].clone(), meta["requested_spp"].clone()),
        (16.into(), 10.into())
    );
    let (msg, meta) = run(&["--time", "0.01"]);
    assert!(
        msg.contains("--time renders with independent samples"),
        "{msg}"
    );
    assert_eq!(meta["sampler"], "independent");
}

/// An unsupported sampler is a located error, or with `--lenient` a warning and independent.
#[test]
fn unsupported_samplers_fail_unless_lenient() {
    let dir = scratch("orthogonal");
    sampler_scene(&dir, r#"<sampler type="orthogonal"/>"#);
    let out = skeltrace(&["render", "s.xml", "-o", "out.exr"], &dir);
    let msg = stderr(&out);
    assert!(!out.status.success());
    assert!(
        msg.contains("s.xml:4") && msg.contains("unsupported sampler 'orthogonal'"),
        "{msg}"
    );
    assert!(!dir.join("out.exr").exists());
    let out = skeltrace(&["render", "s.xml", "-o", "out.exr", "--lenient"], &dir);
    let msg = stderr(&out);
    assert!(out.status.success(), "{msg}");
    assert!(
        msg.contains("warning") && msg.contains("using independent"),
        "{msg}"
    );
    assert_eq!(sidecar(&dir)["sampler"], "independent");
}
