//! End-to-end tests of `skeltrace render --guiding skeleton` and `skeltrace scene-skeleton`:
//! what the sidecar records, and scenes that cannot be guided, which render plain path
//! tracing after a warning instead of failing.

mod common;
use common::{scratch, skeltrace};
use std::path::{Path, PathBuf};
use std::process::Output;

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

const LIGHT_INSIDE: &str = r#"<shape type="sphere"><point name="center" x="0" y="1" z="0.5"/>
        <float name="radius" value="0.3"/><emitter type="area"><rgb name="radiance" value="5"/></emitter></shape>"#;

/// Renders `xml` with skeleton guiding and checks it warns with `why`, falls back to plain
/// path tracing (recorded in the sidecar) and still writes its image; returns the folder it
/// ran in and what it printed on stderr.
fn assert_falls_back(name: &str, xml: &str, extra: &[&str], why: &str) -> (PathBuf, String) {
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
    (dir, msg)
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
    assert_eq!(facts["sampling"], "mixture");
    assert_eq!(facts["voxels"], 40);
    assert!(facts["nodes"].as_u64().unwrap() > 10);
    assert_eq!(facts["light_nodes"].as_array().unwrap().len(), 1);
    let pre = json["preprocessing_time"].as_f64().unwrap();
    assert!(pre > 0.0 && pre <= json["time"].as_f64().unwrap());
    assert!((facts["preprocessing_s"].as_f64().unwrap() - pre).abs() <= pre);
}

#[test]
fn a_guide_without_importance_points_renders_the_plain_image() {
    // In a convex room every node of the void sees the light: no node is guided.
    let dir = scratch("unguided");
    std::fs::write(
        dir.join("scene.xml"),
        scene_xml(&format!("{ROOM}\n{LIGHT_INSIDE}")),
    )
    .unwrap();
    let render = |guiding: &str| {
        let args = [
            "render",
            "scene.xml",
            "-o",
            "out.exr",
            "--voxels",
            "24",
            "--no-cache",
        ];
        let out = skeltrace(&[&args[..], &["--guiding", guiding]].concat(), &dir);
        assert!(out.status.success(), "{}", stderr(&out));
        (
            pixel_bits(&dir.join("out.exr")),
            sidecar(&dir)["guiding"].clone(),
        )
    };
    let (plain, _) = render("none");
    let (guided, facts) = render("skeleton");
    assert_eq!(facts["method"], "skeleton");
    assert_eq!(facts["guided_nodes"], 0);
    assert_eq!(facts["sampling"], "bsdf");
    assert!(
        plain == guided,
        "the unguided skeleton method changed the image"
    );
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
    assert!(!out.status.success() && stderr(&out).contains(".json, .obj, .ply or .png"));
}

/// The colours `scene-skeleton -o OUT.png` and `render --overlay` draw with.
const LIGHT_NODE: [u8; 3] = [255, 170, 0];
const RING: [u8; 3] = [40, 40, 40];
const IMPORTANCE: [u8; 3] = [20, 90, 230];
const OVERLAY_EDGE: [u8; 3] = [255, 40, 30];
/// What `render --overlay` draws: edges, importance arrows, light nodes.
const MARKS: [[u8; 3]; 4] = [OVERLAY_EDGE, [0, 230, 255], LIGHT_NODE, RING];

fn rgb8(path: &Path) -> image::RgbImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8()
}

fn vec3(v: &serde_json::Value) -> [f64; 3] {
    [0, 1, 2].map(|i| v[i].as_f64().unwrap())
}

/// Distance from `p` to the segment `a`–`b` (pixels).
fn to_segment(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let d = (b.0 - a.0, b.1 - a.1);
    let len2 = d.0 * d.0 + d.1 * d.1;
    let t = if len2 > 0.0 {
        (((p.0 - a.0) * d.0 + (p.1 - a.1) * d.1) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - t * d.0).hypot(p.1 - a.1 - t * d.1)
}

/// The pixel of world point `p` in view `view` of the scene-skeleton PNG, computed from the
/// layout the PNG documents: three views of 256 pixels along the grid's longest axis in
/// margins of 12, looking down z (x right, y up), down x (z right, y up), down y (x right,
/// z up).
fn view_pixel(json: &serde_json::Value, view: usize, p: [f64; 3]) -> (f64, f64) {
    let (origin, voxel) = (
        vec3(&json["grid"]["origin"]),
        json["grid"]["voxel"].as_f64().unwrap(),
    );
    let dims = [0, 1, 2].map(|i| json["grid"]["dims"][i].as_u64().unwrap());
    let scale = 256.0 / *dims.iter().max().unwrap() as f64;
    let (h, v) = [(0, 1), (2, 1), (0, 2)][view];
    let at = |axis: usize| ((p[axis] - origin[axis]) / voxel * scale).round();
    (12.0 + view as f64 * 280.0 + at(h), 268.0 - at(v))
}

#[test]
fn scene_skeleton_png_shows_the_skeleton_its_light_node_and_the_void() {
    let dir = scratch("views");
    for out in ["s.json", "s.png"] {
        let args = ["scene-skeleton", "corridor", "--voxels", "40", "-o", out];
        let run = skeltrace(&args, &dir);
        assert!(run.status.success(), "{}", stderr(&run));
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("s.json")).unwrap()).unwrap();
    let png = rgb8(&dir.join("s.png"));
    assert_eq!(png.dimensions(), (840, 280));
    let at = |(x, y): (f64, f64)| png.get_pixel(x as u32, y as u32).0;
    let nodes: Vec<[f64; 3]> = json["nodes"].as_array().unwrap().iter().map(vec3).collect();
    let edges: Vec<[usize; 2]> = json["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| [0, 1].map(|i| e[i].as_u64().unwrap() as usize))
        .collect();
    let light = json["light_nodes"][0]["node"].as_u64().unwrap() as usize;
    let mut on_edge = 0;
    for view in 0..3 {
        assert_eq!(
            at(view_pixel(&json, view, nodes[light])),
            LIGHT_NODE,
            "view {view}"
        );
        // A node's pixel is drawn: an edge, an importance arrow, or a light node's marker.
        for &[a, b] in &edges {
            for n in [a, b] {
                let c = at(view_pixel(&json, view, nodes[n]));
                assert!(
                    [skeltrace_io::draw::EDGE, IMPORTANCE, LIGHT_NODE, RING].contains(&c),
                    "node {n}, view {view}: {c:?}"
                );
                on_edge += usize::from(c == skeltrace_io::draw::EDGE);
            }
        }
    }
    assert!(on_edge > 0, "no node pixel in the edge colour");
    let red = png
        .pixels()
        .filter(|p| p.0 == skeltrace_io::draw::EDGE)
        .count();
    assert!(red > 3 * edges.len(), "{red} pixels in the edge colour");
    // Looking down y: the corridor's legs are x ∈ [0, 10], z ∈ [0, 2] and x ∈ [8, 10],
    // z ∈ [2, 10]; where neither is, no void voxel lies along the axis (grey).
    for (x, z) in [(1.0, 3.0), (4.0, 6.0), (7.0, 9.5), (2.0, 8.0)] {
        let c = at(view_pixel(&json, 2, [x, 1.0, z]));
        assert_eq!(c, skeltrace_io::draw::OBJECT, "({x}, {z})");
    }
    // Inside leg A, away from everything drawn, the void shows the background.
    let drawn: Vec<((f64, f64), (f64, f64))> = edges
        .iter()
        .map(|&[a, b]| {
            (
                view_pixel(&json, 2, nodes[a]),
                view_pixel(&json, 2, nodes[b]),
            )
        })
        .collect();
    let mut clear = 0;
    for k in 0..40 {
        let p = view_pixel(&json, 2, [0.5 + 0.22 * k as f64, 1.0, 0.6]);
        if drawn.iter().all(|&(a, b)| to_segment(p, a, b) > 14.0) {
            assert_eq!(at(p), skeltrace_io::draw::BACKGROUND, "{p:?}");
            clear += 1;
        }
    }
    assert!(clear > 0, "no pixel of leg A is away from the skeleton");
}

/// Renders the corridor at 160×160 with skeleton guiding, its PNG and its overlay; returns the
/// two pictures.
fn corridor_overlay(dir: &Path) -> (image::RgbImage, image::RgbImage) {
    let args = [
        "render",
        "corridor",
        "-D",
        "res=160",
        "--spp",
        "1",
        "--guiding",
        "skeleton",
        "--voxels",
        "40",
        "-o",
        "plain.png",
        "--overlay",
        "over.png",
    ];
    let out = skeltrace(&args, dir);
    assert!(out.status.success(), "{}", stderr(&out));
    (rgb8(&dir.join("plain.png")), rgb8(&dir.join("over.png")))
}

#[test]
fn the_overlay_differs_from_the_render_only_along_the_projected_skeleton() {
    use skeltrace_render::math::Vec3;
    let dir = scratch("overlay");
    let (plain, over) = corridor_overlay(&dir);
    assert_eq!(plain.dimensions(), over.dimensions());
    let defines = [("res".to_string(), "160".to_string())];
    let loaded = skeltrace_render::job::load("corridor", &defines, Default::default()).unwrap();
    let options = skeltrace_guide::GuideOptions {
        voxels: Some(40),
        ..Default::default()
    };
    let guide =
        skeltrace_guide::SkeletonGuide::build(&loaded.scene, &loaded.camera.sensor, &options)
            .unwrap();
    // The skeleton in raster space: each edge, and each guided node's whole segment toward
    // its importance point, as a polyline through 65 points (the parts in front of the
    // camera); each light node.
    let camera = &loaded.camera;
    let raster = |p: Vec3| camera.project(p).map(|r| (f64::from(r.x), f64::from(r.y)));
    let mut segments = Vec::new();
    let mut polyline = |a: Vec3, b: Vec3| {
        let points: Vec<_> = (0..=64)
            .map(|k| raster(a.lerp(b, k as f32 / 64.0)))
            .collect();
        for w in points.windows(2) {
            if let [Some(p), Some(q)] = w {
                segments.push((*p, *q));
            }
        }
    };
    let positions = &guide.graph.positions;
    for [a, b] in guide.graph.edges() {
        polyline(positions[a as usize], positions[b as usize]);
    }
    for (&p, imp) in positions.iter().zip(&guide.importance) {
        if let Some(imp) = imp {
            polyline(p, *imp);
        }
    }
    for &(_, n) in &guide.report.light_nodes {
        if let Some(p) = raster(positions[n as usize]) {
            segments.push((p, p));
        }
    }
    let (mut differing, mut visible, mut hidden) = (0, 0, 0);
    for (x, y, o) in over.enumerate_pixels() {
        let p = plain.get_pixel(x, y).0;
        let centre = (f64::from(x) + 0.5, f64::from(y) + 0.5);
        let near = segments
            .iter()
            .map(|&(a, b)| to_segment(centre, a, b))
            .fold(f64::MAX, f64::min);
        if o.0 != p {
            assert!(
                near < 6.0,
                "({x}, {y}) changed {near:.1} px from the skeleton"
            );
            differing += 1;
            visible += usize::from(MARKS.contains(&o.0));
            // A hidden mark: its colour at 40 % over the render.
            let faint = |c: [u8; 3]| {
                [0, 1, 2].map(|i| (0.4 * f32::from(c[i]) + 0.6 * f32::from(p[i])).round() as u8)
            };
            hidden += usize::from(MARKS.iter().any(|&c| o.0 == faint(c)));
        }
    }
    assert!(differing > 150, "{differing} pixels drawn");
    assert!(
        visible > 20 && hidden > 20,
        "{visible} visible, {hidden} hidden pixels"
    );
}

#[test]
fn overlays_need_skeleton_guiding_and_a_png() {
    let dir = scratch("overlay-bad");
    let base = [
        "render", "corridor", "-D", "res=8", "--spp", "1", "-o", "out.exr",
    ];
    for (extra, message) in [
        (&["--overlay", "o.png"][..], "needs --guiding skeleton"),
        (
            &["--guiding", "skeleton", "--overlay", "o.jpg"][..],
            "o.jpg: --overlay must end in .png",
        ),
        (
            &["--guiding", "skeleton", "--overlay", "nowhere/o.png"][..],
            "does not exist",
        ),
    ] {
        let args: Vec<&str> = base.iter().chain(extra).copied().collect();
        let out = skeltrace(&args, &dir);
        let msg = stderr(&out);
        assert!(
            !out.status.success() && msg.contains(message),
            "{extra:?}: {msg}"
        );
        assert!(!msg.contains("panicked"), "{msg}");
        assert!(!dir.join("out.exr").exists(), "{extra:?} rendered");
    }
    // Guiding that falls back to plain path tracing: the render, a warning, no overlay.
    let overlay = ["--overlay", "o.png"];
    let (dir, msg) = assert_falls_back("overlay-plain", &scene_xml(ROOM), &overlay, "no emitter");
    assert!(msg.contains("no overlay written to o.png"), "{msg}");
    assert!(!dir.join("o.png").exists());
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
