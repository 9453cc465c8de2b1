//! Loader tests for instancing and the plugins of issue 3: an instance is exactly its group's
//! shapes transformed by hand, and bad parameters are errors located at their element.

use crate::chi2::Pcg32;
use crate::math::{Ray, Vec3};
use crate::sampler::Sampler;
use crate::scene::{Scene, SceneOptions};
use proptest::prelude::*;
use skeltrace_scene::{load_str, MemorySource, SceneError};
use std::path::Path;

/// A tetrahedron, as an OBJ file.
const TETRA: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

fn load(xml: &str) -> Result<Scene, SceneError> {
    let source = MemorySource::new().with("tetra.obj", TETRA);
    let root = load_str(xml, Path::new(crate::builtin::PATH), &[], &source)?;
    Scene::from_object(&root, Path::new(""), &source, SceneOptions::default())
}

/// One shape of every kind, each with its own `to_world`; `extra` is appended to each
/// `to_world` (the instance's transform, spelled out by hand).
fn shapes(extra: &str) -> String {
    format!(
        r#"<shape type="obj"><string name="filename" value="tetra.obj"/>
            <transform name="to_world"><rotate x="1" angle="20"/>{extra}</transform></shape>
        <shape type="rectangle">
            <transform name="to_world"><translate z="-1"/>{extra}</transform></shape>
        <shape type="cube">
            <transform name="to_world"><scale value="0.3"/><translate x="1.5"/>{extra}</transform>
        </shape>
        <shape type="sphere"><point name="center" x="0" y="1" z="0"/>
            <float name="radius" value="0.4"/>
            <transform name="to_world"><translate y="0.2"/>{extra}</transform></shape>
        <shape type="disk">
            <transform name="to_world"><scale x="0.5" y="0.8"/><translate x="-1.5"/>{extra}</transform>
        </shape>
        <shape type="cylinder"><point name="p0" x="0" y="-1" z="0"/>
            <point name="p1" x="0.3" y="-1" z="1"/><float name="radius" value="0.2"/>
            <transform name="to_world"><scale value="1.2"/>{extra}</transform></shape>"#
    )
}

/// What a ray hit: the shape, the distance, the normal and the uv.
type HitRecord = (u32, f32, Vec3, [f32; 2]);

/// The closest hits of `n` seeded rays from all around aimed at points of `bounds`.
fn hits(scene: &Scene, bounds: (Vec3, Vec3), n: usize) -> Vec<Option<HitRecord>> {
    let mut rng = Pcg32::new(17);
    let (lo, hi) = bounds;
    (0..n)
        .map(|_| {
            let o = (lo + hi) * 0.5 + crate::emitters::uniform_sphere(rng.next_2d()) * 8.0;
            let target = lo + (hi - lo) * Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d());
            let si = scene.intersect(&Ray::new(o, (target - o).normalize()))?;
            Some((si.shape, si.t, si.n, si.uv.to_array()))
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// An instance of a group of every shape kind is the same scene as those shapes with the
    /// instance's transform appended to theirs: same count, bounds, and ray hits (shape, t,
    /// normal, uv).
    #[test]
    fn an_instance_is_its_group_transformed_by_hand(
        angle in -180.0f32..180.0, scale in 0.5f32..2.0,
        (x, y, z) in (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0),
    ) {
        let m = format!(
            r#"<rotate x="0.3" y="1" z="0.2" angle="{angle}"/><scale value="{scale}"/>
               <translate x="{x}" y="{y}" z="{z}"/>"#
        );
        let instanced = format!(
            r#"<scene version="3.0.0"><shape type="shapegroup" id="g">{}</shape>
               <shape type="instance"><ref id="g"/><transform name="to_world">{m}</transform>
               </shape></scene>"#,
            shapes("")
        );
        let by_hand = format!(r#"<scene version="3.0.0">{}</scene>"#, shapes(&m));
        let (a, b) = (load(&instanced).unwrap(), load(&by_hand).unwrap());
        prop_assert_eq!(a.shapes().len(), 6);
        prop_assert_eq!(b.shapes().len(), 6);
        let (ab, bb) = (a.bounds(), b.bounds());
        prop_assert!((ab.0 - bb.0).abs().max_element() < 1e-4);
        prop_assert!((ab.1 - bb.1).abs().max_element() < 1e-4);
        let (ha, hb) = (hits(&a, bb, 400), hits(&b, bb, 400));
        prop_assert!(ha.iter().filter(|h| h.is_some()).count() > 100);
        for (ga, gb) in ha.iter().zip(&hb) {
            match (ga, gb) {
                (Some(p), Some(q)) => {
                    prop_assert_eq!(p.0, q.0);
                    prop_assert!((p.1 - q.1).abs() < 1e-4 * (1.0 + q.1), "{:?} {:?}", p, q);
                    prop_assert!((p.2 - q.2).length() < 1e-4, "{:?} {:?}", p, q);
                    let du = (p.3[0] - q.3[0]).abs();
                    prop_assert!(du.min(1.0 - du) < 1e-3 && (p.3[1] - q.3[1]).abs() < 1e-3);
                }
                (None, None) => {}
                other => prop_assert!(false, "{:?}", other),
            }
        }
    }
}

#[test]
fn groups_alone_render_nothing_and_each_instance_adds_the_group() {
    let group = format!(r#"<shape type="shapegroup" id="g">{}</shape>"#, shapes(""));
    let alone = load(&format!(r#"<scene version="3.0.0">{group}</scene>"#)).unwrap();
    assert_eq!(alone.shapes().len(), 0);
    let instance = |dx: f32| {
        format!(
            r#"<shape type="instance"><ref id="g"/>
               <transform name="to_world"><translate x="{dx}"/></transform></shape>"#
        )
    };
    let three = format!(
        r#"<scene version="3.0.0">{group}{}{}{}</scene>"#,
        instance(0.0),
        instance(5.0),
        instance(-5.0)
    );
    let scene = load(&three).unwrap();
    assert_eq!(scene.shapes().len(), 18);
    let (lo, hi) = scene.bounds();
    assert!(lo.x < -6.0 && hi.x > 6.0, "{lo} {hi}");
    // The instances of a shape share its BSDF, built once.
    let shared = load(
        r#"<scene version="3.0.0"><shape type="shapegroup" id="g">
           <shape type="sphere"><bsdf type="diffuse"/></shape></shape>
           <shape type="instance"><ref id="g"/></shape>
           <shape type="instance"><ref id="g"/></shape></scene>"#,
    )
    .unwrap();
    let [a, b] = [0, 1].map(|i| shared.shapes()[i].bsdf.clone());
    assert!(std::sync::Arc::ptr_eq(&a, &b));
}

/// The error of loading `body` inside a `<scene>` on line 1; it must name `line` of the
/// scene file and contain every one of `words`.
fn assert_located(body: &str, line: u32, words: &[&str]) {
    let xml = format!("<scene version=\"3.0.0\">\n{body}\n</scene>");
    let err = match load(&xml) {
        Ok(_) => panic!("loaded:\n{xml}"),
        Err(e) => e.to_string(),
    };
    let at = format!("builtin.xml:{line}");
    assert!(err.contains(&at), "{err} (expected {at})");
    for w in words {
        assert!(err.contains(w), "{err} (expected '{w}')");
    }
}

#[test]
fn bad_spot_and_directional_parameters_are_located() {
    let spot = |props: &str| format!("<emitter type=\"spot\">\n{props}\n</emitter>");
    let cutoff = |v: &str| spot(&format!("<float name=\"cutoff_angle\" value=\"{v}\"/>"));
    assert_located(&cutoff("0"), 2, &["cutoff_angle", "(0, 180]"]);
    assert_located(&cutoff("-10"), 2, &["cutoff_angle"]);
    assert_located(
        &spot(r#"<string name="cutoff_angle" value="wide"/>"#),
        3,
        &["cutoff_angle", "float"],
    );
    assert_located(
        &spot(r#"<float name="cutoff_angle" value="20"/><float name="beam_width" value="25"/>"#),
        2,
        &["beam_width"],
    );
    assert_located(
        &spot(r#"<texture type="checkerboard" name="texture"/>"#),
        3,
        &["texture", "not supported"],
    );
    assert_located(
        &spot(r#"<texture type="checkerboard" name="intensity"/>"#),
        3,
        &["intensity", "rgb"],
    );
    let directional = |props: &str| format!("<emitter type=\"directional\">\n{props}\n</emitter>");
    assert_located(
        &directional(
            r#"<vector name="direction" value="0, -1, 0"/>
               <transform name="to_world"><rotate x="1" angle="30"/></transform>"#,
        ),
        2,
        &["direction", "to_world"],
    );
    assert_located(
        &directional(r#"<vector name="direction" value="0, 0, 0"/>"#),
        2,
        &["direction", "non-zero"],
    );
    assert_located(
        &directional(r#"<float name="direction" value="1"/>"#),
        3,
        &["direction", "vector"],
    );
}

#[test]
fn bad_cylinders_and_null_bsdfs_are_located() {
    let cyl = |props: &str| format!("<shape type=\"cylinder\">\n{props}\n</shape>");
    assert_located(
        &cyl(r#"<float name="radius" value="-1"/>"#),
        2,
        &["cylinder", "radius", "positive"],
    );
    assert_located(
        &cyl(r#"<point name="p0" value="1, 2, 3"/><point name="p1" value="1, 2, 3"/>"#),
        2,
        &["p0", "p1", "distinct"],
    );
    assert_located(
        &cyl(r#"<string name="radius" value="big"/>"#),
        3,
        &["radius", "float"],
    );
    assert_located(
        &cyl(r#"<transform name="to_world"><scale x="1" y="2"/></transform>"#),
        2,
        &["uniform"],
    );
    assert_located(
        "<shape type=\"sphere\">\n<bsdf type=\"null\">\n<float name=\"opacity\" value=\"0\"/>\n</bsdf></shape>",
        4,
        &["opacity", "no properties"],
    );
}

#[test]
fn bad_instancing_is_located() {
    let group = "<shape type=\"shapegroup\" id=\"g\">\n<shape type=\"sphere\"/>\n</shape>";
    assert_located(
        &format!("{group}\n<shape type=\"instance\">\n<ref id=\"h\"/>\n</shape>"),
        6,
        &["unknown id 'h'"],
    );
    assert_located(
        "<shape type=\"instance\">\n</shape>",
        2,
        &["instance", "exactly one shapegroup"],
    );
    assert_located(
        "<bsdf type=\"diffuse\" id=\"b\"/>\n<shape type=\"instance\">\n<ref id=\"b\"/>\n</shape>",
        3,
        &["must reference a shapegroup", "diffuse"],
    );
    assert_located(
        &format!(
            "{group}\n<shape type=\"shapegroup\" id=\"outer\">\n<shape type=\"instance\">\n\
             <ref id=\"g\"/>\n</shape>\n</shape>"
        ),
        6,
        &["nested instancing"],
    );
    assert_located(
        "<shape type=\"shapegroup\" id=\"g\">\n<shape type=\"sphere\">\n\
         <emitter type=\"area\"><rgb name=\"radiance\" value=\"1\"/></emitter>\n</shape>\n</shape>",
        4,
        &["emitter", "shapegroup"],
    );
    assert_located(
        "<shape type=\"shapegroup\" id=\"g\">\n<bsdf type=\"diffuse\"/>\n</shape>",
        3,
        &["only shapes", "<bsdf>"],
    );
}
