//! Scene assembly tests: the built-in scenes load and render plausibly, bad scenes give
//! located errors.

use super::*;
use crate::builtin;
use crate::chi2::Pcg32;
use crate::integrators::{Integrator, PathIntegrator};
use crate::math::Mat4;
use crate::sampler::Sampler;
use crate::test_util::Stats;
use skeltrace_scene::{load_str, MemorySource, SceneError};
use std::path::Path;

fn load(xml: &str, source: &MemorySource) -> Result<Scene, SceneError> {
    let root = load_str(xml, Path::new(builtin::PATH), &[], source)?;
    Scene::from_object(&root, Path::new(""), source, SceneOptions::default())
}

fn builtin_scene(name: &str) -> Scene {
    let (xml, source) = builtin::scene(name).unwrap();
    load(xml, &source).unwrap()
}

#[test]
fn cornell_box_loads_with_its_light_and_camera() {
    let scene = builtin_scene("cornell");
    assert_eq!(scene.shapes().len(), 8);
    assert_eq!(scene.emitters().len(), 1);
    let (lo, hi) = scene.bounds();
    assert!(
        (lo - Vec3::new(-1.0, 0.0, -1.0)).abs().max_element() < 1e-3,
        "{lo:?}"
    );
    assert!(
        (hi - Vec3::new(1.0, 2.0, 1.0)).abs().max_element() < 1e-3,
        "{hi:?}"
    );
    assert_eq!(scene.sensor.as_ref().unwrap().plugin, "perspective");
    assert_eq!(
        scene
            .integrator
            .as_ref()
            .unwrap()
            .int_or("max_depth", 0)
            .unwrap(),
        30
    );
    assert!(crate::integrators::from_scene(&scene).is_ok());
    // The ceiling light faces down: seen from below it shows its radiance at depth 1 …
    let direct = PathIntegrator {
        max_depth: 1,
        ..PathIntegrator::default()
    };
    let up = Ray::new(Vec3::new(0.0, 1.0, 0.0), Vec3::Y);
    let mut rng = Pcg32::new(1);
    assert_eq!(direct.li(&scene, up, &mut rng), Vec3::new(17.0, 12.0, 4.0));
    // … and nothing from above (one-sided), where the ceiling hides it anyway.
    let down = Ray::new(Vec3::new(0.0, 1.99, 0.0), -Vec3::Y);
    assert_eq!(direct.li(&scene, down, &mut rng), Vec3::ZERO);
}

/// Mean green radiance of `n` paths from the Cornell camera through a window of the view.
fn cornell_mean(scene: &Scene, integrator: &dyn Integrator, n: usize, seed: u64) -> Stats {
    let mut rng = Pcg32::new(seed);
    let mut st = Stats::default();
    let o = Vec3::new(0.0, 1.0, 6.8);
    for _ in 0..n {
        let target = Vec3::new(rng.next_1d() * 1.6 - 0.8, rng.next_1d() * 1.6 + 0.2, 0.0);
        let li = integrator.li(scene, Ray::new(o, (target - o).normalize()), &mut rng);
        st.add(li.y as f64);
    }
    st
}

#[test]
fn cornell_box_next_event_estimation_agrees_with_bsdf_sampling() {
    let scene = builtin_scene("cornell");
    let with = |nee| PathIntegrator {
        max_depth: 5,
        nee,
        ..PathIntegrator::default()
    };
    let on = cornell_mean(&scene, &with(true), 20_000, 5);
    let off = cornell_mean(&scene, &with(false), 60_000, 6);
    let se = (on.std_error().powi(2) + off.std_error().powi(2)).sqrt();
    assert!(
        (on.mean() - off.mean()).abs() < 4.0 * se,
        "NEE {} ± {}, BSDF {} ± {}",
        on.mean(),
        on.std_error(),
        off.mean(),
        off.std_error()
    );
}

#[test]
fn corridor_loads_its_mesh_from_memory() {
    let scene = builtin_scene("corridor");
    assert_eq!(scene.shapes().len(), 2);
    let (lo, hi) = scene.bounds();
    assert!(
        (lo - Vec3::ZERO).abs().max_element() < 1e-4
            && (hi - Vec3::new(10.0, 2.5, 10.0)).abs().max_element() < 1e-4
    );
}

const SHAPE_XML: &str = r#"<scene version="3.0.0">
    <shape type="obj">
        <string name="filename" value="mesh.obj"/>
    </shape>
</scene>"#;

fn error_of(xml: &str, source: &MemorySource) -> String {
    load(xml, source).unwrap_err().to_string()
}

#[test]
fn a_missing_mesh_is_named_with_the_shape_location() {
    let err = error_of(SHAPE_XML, &MemorySource::new());
    assert!(
        err.contains("builtin.xml:2") && err.contains("mesh.obj"),
        "{err}"
    );
}

#[test]
fn nan_and_degenerate_meshes_are_located_errors() {
    let nan = MemorySource::new().with("mesh.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n");
    let err = error_of(SHAPE_XML, &nan);
    assert!(
        err.contains("builtin.xml:2") && err.contains("mesh.obj:3"),
        "{err}"
    );
    let flat = MemorySource::new().with("mesh.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n");
    let err = error_of(SHAPE_XML, &flat);
    assert!(
        err.contains("builtin.xml:2") && err.contains("mesh.obj"),
        "{err}"
    );
}

#[test]
fn unknown_plugins_list_what_is_supported() {
    let xml = r#"<scene version="3.0.0">
    <shape type="bezier"/>
</scene>"#;
    let err = error_of(xml, &MemorySource::new());
    assert!(
        err.contains("builtin.xml:2") && err.contains("bezier") && err.contains("rectangle, cube"),
        "{err}"
    );
    let xml = r#"<scene version="3.0.0">
    <emitter type="projector"/>
</scene>"#;
    let err = error_of(xml, &MemorySource::new());
    assert!(
        err.contains("builtin.xml:2") && err.contains("projector") && err.contains("envmap"),
        "{err}"
    );
    // Lenient loading skips them with a warning.
    let scene = load_lenient(xml);
    assert!(
        scene.warnings.iter().any(|w| w.contains("projector")),
        "{:?}",
        scene.warnings
    );
}

/// The scene of `xml` loaded with `--lenient`.
fn load_lenient(xml: &str) -> Scene {
    let root = load_str(xml, Path::new(builtin::PATH), &[], &MemorySource::new()).unwrap();
    let lenient = SceneOptions {
        lenient: true,
        ..Default::default()
    };
    Scene::from_object(&root, Path::new(""), &MemorySource::new(), lenient).unwrap()
}

/// A textured area-light radiance (Mitsuba's) is the texture at each point's uv: seen by a
/// ray and in every emitter sample, whose weight times its density is the texture there.
#[test]
fn textured_area_radiance_follows_its_texture() {
    let xml = r#"<scene version="3.0.0">
    <shape type="rectangle">
        <emitter type="area">
            <texture type="checkerboard" name="radiance">
                <rgb name="color0" value="1, 2, 3"/>
                <rgb name="color1" value="3, 4, 9"/>
            </texture>
        </emitter>
    </shape>
</scene>"#;
    let root = load_str(xml, Path::new(builtin::PATH), &[], &MemorySource::new()).unwrap();
    let scene = Scene::from_object(
        &root,
        Path::new(""),
        &MemorySource::new(),
        SceneOptions::default(),
    )
    .unwrap();
    let [light] = scene.emitters() else {
        panic!("expected one emitter, found {}", scene.emitters().len());
    };
    // Mitsuba's checkerboard: color0 where the uv cells' parities agree, color1 elsewhere.
    let checker = |uv: Vec2| {
        let odd = |x: f32| (x * 2.0).floor() as i32 & 1;
        if odd(uv.x) == odd(uv.y) {
            Vec3::new(1.0, 2.0, 3.0)
        } else {
            Vec3::new(3.0, 4.0, 9.0)
        }
    };
    for uv in [Vec2::new(0.25, 0.25), Vec2::new(0.75, 0.25)] {
        assert_eq!(light.eval(Vec3::Z, uv, Vec3::Z), checker(uv), "at {uv}");
    }
    let mut rng = Pcg32::new(7);
    let mut colours = std::collections::HashSet::new();
    for _ in 0..64 {
        let ref_p = Vec3::new(0.1, -0.2, 2.0);
        let (ds, weight) = light.sample_direction(ref_p, rng.next_2d()).unwrap();
        // The rectangle's uv of a point: (x, y) mapped from [-1, 1]² to [0, 1]².
        let uv = Vec2::new(0.5 * (ds.p.x + 1.0), 0.5 * (ds.p.y + 1.0));
        let radiance = weight * ds.pdf;
        assert!(
            (radiance - checker(uv)).length() < 1e-4,
            "{radiance} at {uv}"
        );
        colours.insert(radiance.x.round() as i32);
    }
    assert_eq!(colours.len(), 2, "both colours are sampled");
}

#[test]
fn misspelt_properties_are_errors() {
    let xml = r#"<scene version="3.0.0">
    <shape type="sphere">
        <float name="radios" value="2"/>
    </shape>
</scene>"#;
    let err = error_of(xml, &MemorySource::new());
    assert!(
        err.contains("builtin.xml:3") && err.contains("radios"),
        "{err}"
    );
}

#[test]
fn a_bare_obj_becomes_a_lit_scene_with_a_camera() {
    let dir = skeltrace_testdata::require_shared!("scenes/corridor-mtl");
    let read = |f: &str| std::fs::read(dir.join(f)).unwrap();
    let source = MemorySource::new()
        .with("c/corridor.obj", read("corridor.obj"))
        .with("c/corridor.mtl", read("corridor.mtl"));
    let scene = Scene::from_obj_file(
        Path::new("c/corridor.obj"),
        &source,
        SceneOptions::default(),
    )
    .unwrap();
    assert_eq!(scene.shapes().len(), 4);
    assert_eq!(
        scene.emitters().len(),
        1,
        "the Ke material is the only light"
    );
    let sensor = scene.sensor.as_ref().unwrap();
    let camera = crate::sensors::Camera::from_object(sensor).unwrap();
    assert_eq!((camera.film.width, camera.film.height), (512, 512));
    let m = sensor.transform("to_world").unwrap();
    let (lo, hi) = scene.bounds();
    let centre = (lo + hi) * 0.5;
    // The camera looks (local +z) at the centre of the bounds from outside them.
    let origin = m.transform_point3a(Vec3::ZERO);
    let dir = m.transform_vector3a(Vec3::Z).normalize();
    assert!((centre - origin).normalize().dot(dir) > 0.9999);
    assert!(origin.cmplt(lo).any() || origin.cmpgt(hi).any());
}

#[test]
fn mtl_specular_materials_become_two_sided_rough_conductors() {
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl metal\nf 1 2 3\n";
    let mtl = "newmtl metal\nKs 0.9 0.8 0.7\nNs 30\n";
    let source = MemorySource::new().with("m.obj", obj).with("m.mtl", mtl);
    let scene = Scene::from_obj_file(Path::new("m.obj"), &source, SceneOptions::default()).unwrap();
    let bsdf = scene.shapes()[0].bsdf.clone();
    assert!(!bsdf.flags().delta && bsdf.flags().smooth);
    // Seen from either side, the mirror direction reflects more than a diffuse would.
    for side in [1.0f32, -1.0] {
        let o = Vec3::new(0.2, 0.2, side);
        let ray = Ray::new(o, (Vec3::new(0.3, 0.3, 0.0) - o).normalize());
        let si = scene.intersect(&ray).unwrap();
        let mirror = Vec3::new(-si.wi.x, -si.wi.y, si.wi.z);
        let f = bsdf.eval(&si, si.wi, mirror);
        assert!(f.x > 0.5 && f.x > f.z, "side {side}: {f:?}");
    }
}

#[test]
fn obj_texture_coordinates_follow_flip_tex_coords() {
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0.25\nvt 1 0.25\nvt 0 1\nf 1/1 2/2 3/3\n";
    let source = MemorySource::new().with("mesh.obj", obj);
    let uv_at_first_vertex = |flip: &str| {
        let xml = format!(
            r#"<scene version="3.0.0"><shape type="obj"><string name="filename" value="mesh.obj"/>{flip}</shape></scene>"#
        );
        let scene = load(&xml, &source).unwrap();
        let ray = Ray::new(Vec3::new(1e-3, 1e-3, 1.0), -Vec3::Z);
        scene.intersect(&ray).unwrap().uv
    };
    assert!(
        (uv_at_first_vertex("").y - 0.75).abs() < 1e-2,
        "Mitsuba flips v by default"
    );
    let kept = uv_at_first_vertex(r#"<boolean name="flip_tex_coords" value="false"/>"#);
    assert!((kept.y - 0.25).abs() < 1e-2, "{kept:?}");
}

#[test]
fn envmaps_load_from_image_files_with_scale_and_rotation() {
    let dir = std::env::temp_dir().join(format!("skeltrace-envmap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut img = crate::image_io::RgbImage::new(8, 4);
    img.data[8 + 2] = [4.0, 2.0, 1.0];
    crate::image_io::write_exr(&dir.join("sky.exr"), &img).unwrap();
    let xml = r#"<scene version="3.0.0">
        <emitter type="envmap">
            <string name="filename" value="sky.exr"/>
            <float name="scale" value="0.5"/>
            <transform name="to_world"><rotate y="1" angle="90"/></transform>
        </emitter>
    </scene>"#;
    let source = skeltrace_scene::FsSource;
    let root = load_str(xml, &dir.join("scene.xml"), &[], &source).unwrap();
    let scene = Scene::from_object(&root, &dir, &source, SceneOptions::default()).unwrap();
    let env = scene.environment().unwrap();
    // Texel (2, 1): u = 2.5/8, v = 1/3 (Mitsuba's rows span the poles); Mitsuba's local
    // direction, then the rotation.
    let (theta, phi) = (
        1.0 / 3.0 * std::f32::consts::PI,
        2.5 / 8.0 * std::f32::consts::TAU,
    );
    let local = Vec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    );
    let d = Mat4::from_rotation_y(std::f32::consts::FRAC_PI_2).transform_vector3a(local);
    assert!((env.eval(Vec3::ZERO, Vec2::ZERO, -d) - Vec3::new(2.0, 1.0, 0.5)).length() < 1e-3);
    std::fs::remove_dir_all(&dir).unwrap();
    let missing = r#"<scene version="3.0.0"><emitter type="envmap"><string name="filename" value="none.exr"/></emitter></scene>"#;
    let root = load_str(missing, Path::new("s.xml"), &[], &MemorySource::new()).unwrap();
    let err = Scene::from_object(
        &root,
        Path::new(""),
        &MemorySource::new(),
        SceneOptions::default(),
    );
    let err = err.unwrap_err().to_string();
    assert!(err.contains("s.xml:1") && err.contains("none.exr"), "{err}");
}

/// Loads `xml` as a whole render would (scene, camera, integrator) and traces a few camera
/// paths; any step may refuse the scene, none may panic.
fn load_and_trace(xml: &str, source: &MemorySource) -> Result<(), SceneError> {
    let root = load_str(xml, Path::new("bad.xml"), &[], source)?;
    let scene = Scene::from_object(&root, Path::new(""), source, SceneOptions::default())?;
    let sensor = scene
        .sensor
        .as_ref()
        .expect("the built-in scenes have a sensor");
    let camera = crate::sensors::Camera::from_object(sensor)?;
    let integrator = match &scene.integrator {
        Some(obj) => crate::integrators::from_object(obj)?,
        None => Box::new(PathIntegrator::default()),
    };
    let mut sampler = Pcg32::new(7);
    for _ in 0..16 {
        let ray = camera
            .sensor
            .sample_ray(sampler.next_2d(), sampler.next_2d());
        integrator.li(&scene, ray, &mut sampler);
    }
    Ok(())
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]

    /// Any corruption of a built-in scene file is rendered or refused with a one-line
    /// error naming the file; never a panic, in loading or in tracing.
    #[test]
    fn corrupted_scenes_load_or_fail_cleanly(
        which in 0usize..2,
        m in skeltrace_testdata::corrupt::mutation(),
    ) {
        let (xml, source) = builtin::scene(builtin::NAMES[which]).unwrap();
        let bad = m.apply(xml.as_bytes());
        if let Err(e) = load_and_trace(&String::from_utf8_lossy(&bad), &source) {
            let msg = e.to_string();
            proptest::prop_assert!(msg.contains("bad.xml") || msg.contains(".obj"), "{msg:?} names the file");
            proptest::prop_assert!(!msg.contains('\n'), "{msg:?} is one line");
        }
    }
}

#[test]
fn shapes_beyond_the_coordinate_limit_are_refused_with_their_location() {
    // A sphere of radius 1e18: its bounding-box area overflows f32 in the BVH builder.
    let xml = r#"<scene version="3.0.0">
<shape type="sphere"><float name="radius" value="1e18"/></shape>
</scene>"#;
    let err = load(xml, &MemorySource::new()).unwrap_err().to_string();
    assert!(
        err.contains(":2:") && err.contains("1e18") && err.contains("to_world"),
        "{err}"
    );
    // At the limit it loads.
    let ok = xml.replace("1e18", "1e17");
    assert!(load(&ok, &MemorySource::new()).is_ok());
}

#[test]
fn serialized_shapes_load_by_index_with_located_errors() {
    let bytes = include_bytes!("../../../skeltrace-scene/tests/data/two-meshes.serialized");
    let source = MemorySource::new().with("m.serialized", bytes.to_vec());
    let xml = |index: &str| {
        format!(
            r#"<scene version="3.0.0">
<shape type="serialized"><string name="filename" value="m.serialized"/><integer name="shape_index" value="{index}"/></shape>
</scene>"#
        )
    };
    // Mesh 1 is the tetrahedron: 4 triangles, bounds [0, 1] × [0, 1] × [0, 1.125].
    let scene = load(&xml("1"), &source).unwrap();
    let (lo, hi) = scene.bounds();
    assert_eq!((lo, hi), (Vec3::ZERO, Vec3::new(1.0, 1.0, 1.125)));
    for (index, words) in [
        ("2", "the file has 2 meshes"),
        ("-1", "shape_index must be >= 0"),
    ] {
        let err = load(&xml(index), &source).unwrap_err().to_string();
        assert!(err.contains(":2:") && err.contains(words), "{err}");
    }
}

#[test]
fn an_area_light_without_a_bsdf_reflects_nothing_as_in_mitsuba() {
    // Mitsuba 3 gives a shape without a BSDF a diffuse of reflectance 0.5, or 0 when the
    // shape carries an area light (checked with Mitsuba 3.9's Python API).
    let xml = r#"<scene version="3.0.0">
<shape type="rectangle"><emitter type="area"><rgb name="radiance" value="1"/></emitter></shape>
<shape type="rectangle"><transform name="to_world"><translate z="-1"/></transform></shape>
</scene>"#;
    let scene = load(xml, &MemorySource::new()).unwrap();
    let reflected = |z: f32| {
        let ray = Ray::new(Vec3::new(0.1, 0.2, z), -Vec3::Z);
        let si = scene.intersect(&ray).unwrap();
        let wi = si.to_local(Vec3::new(0.3, 0.0, 1.0).normalize());
        scene.shape(&si).bsdf.eval(&si, si.wi, wi)
    };
    assert_eq!(reflected(1.0), Vec3::ZERO);
    // The plain rectangle behind it (reached from between the two) has Mitsuba's 0.5 (eval
    // includes the cosine, here 1 / √1.09).
    let plain = reflected(-0.5);
    let want = 0.5 * std::f32::consts::FRAC_1_PI / 1.09f32.sqrt();
    assert!(
        (plain - Vec3::splat(want)).abs().max_element() < 1e-6,
        "{plain:?}"
    );
}

#[test]
fn a_scene_without_shapes_gets_a_default_camera() {
    let scene = load(r#"<scene version="3.0.0"></scene>"#, &MemorySource::new()).unwrap();
    let (lo, hi) = scene.bounds();
    assert!(
        !lo.cmple(hi).all() || !lo.is_finite(),
        "empty bounds: {lo} {hi}"
    );
    let sensor = default_sensor(scene.bounds(), Path::new("empty.xml"));
    let camera = crate::sensors::Camera::from_object(&sensor).unwrap();
    let ray = camera
        .sensor
        .sample_ray(glam::Vec2::splat(0.5), glam::Vec2::ZERO);
    assert!(ray.o.is_finite() && ray.d.is_finite(), "{ray:?}");
}
