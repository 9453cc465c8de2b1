//! The guide on the shared scenes: what the preprocessing finds (graph checks), that guided
//! renders agree with plain ones (unbiasedness), and bad scenes.

use skeltrace_guide::importance::{distance_to_light, sees};
use skeltrace_guide::{GuideError, GuideOptions, SkeletonGuide};
use skeltrace_render::integrators::{
    GuidedSampling, GuidingSettings, ImportanceGuide, Integrator, PathIntegrator,
};
use skeltrace_render::interaction::SurfaceInteraction;
use skeltrace_render::math::Vec3;
use skeltrace_render::render::{render, RenderBudget, RenderSettings, SceneRadiance};
use skeltrace_render::scene::{Scene, SceneOptions};
use skeltrace_render::sensors::Camera;
use skeltrace_scene::{base_dir, load_file, FsSource};
use skeltrace_testdata::agreement::{
    disagreements, image_mean_disagreements, tile_stats, Pixels, Reference,
};
use std::ops::ControlFlow;

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// A shared scene with `defines`, or `None` (and a note) without the shared folder.
fn load(scene: &str, defines: &[(&str, &str)]) -> Option<(Scene, Camera)> {
    let Some(path) = skeltrace_testdata::shared_path(&format!("scenes/{scene}/scene.xml")) else {
        eprintln!("skipped: shared test data scenes/{scene} not found");
        return None;
    };
    let defines: Vec<(String, String)> = defines
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let root = load_file(&path, &defines).unwrap();
    let scene =
        Scene::from_object(&root, base_dir(&path), &FsSource, SceneOptions::default()).unwrap();
    let camera = Camera::from_object(scene.sensor.as_ref().unwrap()).unwrap();
    Some((scene, camera))
}

fn guide(scene: &Scene, camera: &Camera) -> SkeletonGuide {
    SkeletonGuide::build(scene, &camera.sensor, &GuideOptions::default()).unwrap()
}

fn in_void(g: &SkeletonGuide, p: Vec3) -> bool {
    g.grid
        .voxel_of(p)
        .is_some_and(|v| g.nearest[g.grid.index(v)] != skeltrace_guide::nearest::NO_NODE)
}

/// Graph checks shared by every scene: each light node sees its light, every importance
/// point lies in the camera's void and is seen from its node, and exactly the nodes that
/// see no light are guided.
fn check_graph(scene: &Scene, g: &SkeletonGuide) {
    assert!(!g.report.light_nodes.is_empty());
    for &(e, n) in &g.report.light_nodes {
        let p = g.graph.positions[n as usize];
        assert!(distance_to_light(scene, scene.emitters()[e].as_ref(), p).is_some());
    }
    for (n, imp) in g.importance.iter().enumerate() {
        let p = g.graph.positions[n];
        let lit = scene
            .emitters()
            .iter()
            .any(|e| distance_to_light(scene, e.as_ref(), p).is_some());
        let Some(imp) = *imp else {
            assert!(
                lit,
                "node {n} at {p} sees no light but has no importance point"
            );
            continue;
        };
        assert!(!lit, "node {n} at {p} sees a light but is guided");
        assert!(
            in_void(g, imp),
            "node {n}: importance point {imp} outside the void"
        );
        assert!(sees(scene, p, imp), "node {n} does not see {imp}");
    }
    assert_eq!(g.report.components, 1, "the camera's void is one component");
}

#[test]
fn corridor_importance_points_lead_toward_the_lit_leg() {
    let Some((scene, camera)) = load("corridor", &[]) else {
        return;
    };
    let g = guide(&scene, &camera);
    check_graph(&scene, &g);
    // Leg A runs along +x (z < 2), the bend at x = 8..10, the light in leg B (+z).
    let (mut toward, mut leg_a) = (0, 0);
    for (n, p) in g.graph.positions.iter().enumerate() {
        if p.z < 2.0 && p.x < 7.0 {
            leg_a += 1;
            toward += usize::from(g.importance[n].unwrap().x > p.x + 0.1);
        }
    }
    assert!(leg_a > 20, "{leg_a} nodes in leg A");
    assert!(
        toward * 10 >= leg_a * 9,
        "{toward} of {leg_a} leg-A nodes point down the leg"
    );
}

/// Veach Ajar is lit only through its door's gap: the void must stay open through it at the
/// default resolution, so that a node sees the light, and the guide must reach it.
#[test]
fn veach_ajar_door_gap_stays_open() {
    let Some((scene, camera)) = load("veach-ajar", &[("resx", "64"), ("resy", "36")]) else {
        return;
    };
    let g = guide(&scene, &camera);
    check_graph(&scene, &g);
    let light = g.report.light_nodes[0].1 as usize;
    let camera_ray = camera.sensor.sample_ray(
        skeltrace_render::math::Vec2::splat(0.5),
        skeltrace_render::math::Vec2::splat(0.5),
    );
    // The light node is in the next room: the camera's room does not see it.
    assert!(!sees(&scene, camera_ray.o, g.graph.positions[light]));
}

/// Renders with `integrator` at `spp`, seed `seed`.
fn render_image(
    scene: &Scene,
    camera: &Camera,
    integrator: &dyn Integrator,
    spp: u32,
    seed: u64,
) -> Vec<[f32; 3]> {
    let radiance = SceneRadiance { scene, integrator };
    let mut settings = RenderSettings::new(RenderBudget::Spp(spp));
    settings.seed = seed;
    let cancel = AtomicBool::new(false);
    render(camera, &radiance, &settings, &cancel, &mut |_| {
        ControlFlow::Continue(())
    })
    .film
    .develop()
    .data
}

/// A guide that sends every path away from where the skeleton says the light is.
#[derive(Debug)]
struct AwayFromLight(Arc<SkeletonGuide>);

impl ImportanceGuide for AwayFromLight {
    fn importance_point(&self, si: &SurfaceInteraction) -> Option<Vec3> {
        self.0.importance_point(si).map(|imp| si.p * 2.0 - imp)
    }
}

/// Guided renders agree with plain ones tile by tile (the Mitsuba agreement criterion, the
/// plain renders standing as the reference), and the comparison sees an error of `scale`:
/// the corridor's light arrives after two bounces off a small lamp, so at test budgets its
/// image mean is known to 5 % (guided toward the light) or 9 % (away from it) only, and the
/// check resolves 40 % and 80 %; on the other scenes 5-10 %. The
/// strategy's own tests (chi-square, the albedo for any importance point) are the sharp ones.
fn assert_unbiased(name: &str, defines: &[(&str, &str)], spp: u32, scale: f64, reverse: bool) {
    let Some((scene, camera)) = load(name, defines) else {
        return;
    };
    let g = Arc::new(guide(&scene, &camera));
    let base = PathIntegrator::from_object(scene.integrator.as_ref().unwrap()).unwrap();
    let source: Arc<dyn ImportanceGuide> = if reverse {
        Arc::new(AwayFromLight(g))
    } else {
        g
    };
    let strategy = GuidedSampling::new(source, GuidingSettings::default()).unwrap();
    let guided = base.clone().with_strategy(strategy);
    let (w, h) = (camera.film.crop.width, camera.film.crop.height);
    let pixels = |data: &[[f32; 3]]| -> Vec<[f32; 3]> { data.to_vec() };
    let plain: Vec<_> = [1, 2]
        .map(|s| pixels(&render_image(&scene, &camera, &base, spp, s)))
        .into();
    let tile = 8;
    fn as_pixels(d: &[[f32; 3]], (width, height): (u32, u32)) -> Pixels<'_> {
        Pixels {
            width,
            height,
            data: d,
        }
    }
    let reference_stats = tile_stats(
        as_pixels(&plain[0], (w, h)),
        as_pixels(&plain[1], (w, h)),
        tile,
    );
    let reference = Reference {
        tile,
        mean: reference_stats.iter().map(|t| t.map(|c| c.0)).collect(),
        stderr: reference_stats
            .iter()
            .map(|t| t.map(|c| c.1.sqrt()))
            .collect(),
        rounding: 1e-5,
    };
    let guided: Vec<_> = [3, 4]
        .map(|s| pixels(&render_image(&scene, &camera, &guided, spp, s)))
        .into();
    let stats = tile_stats(
        as_pixels(&guided[0], (w, h)),
        as_pixels(&guided[1], (w, h)),
        tile,
    );
    let allowed = 3 * reference.mean.len() / 100;
    let failures = disagreements(&reference, &stats, 1.0);
    let means = image_mean_disagreements(&reference, &stats);
    assert!(
        failures.len() <= allowed && means.is_empty(),
        "{name}: {} of {} tile-channels disagree (allowed {allowed}); {means:?}\n{}",
        failures.len(),
        3 * reference.mean.len(),
        failures.join("\n")
    );
    let scaled: Vec<_> = stats
        .iter()
        .map(|t| t.map(|c| (c.0 * scale, c.1 * scale * scale)))
        .collect();
    let seen = disagreements(&reference, &stats, scale).len() > allowed
        || !image_mean_disagreements(&reference, &scaled).is_empty();
    let k = reference.mean.len() as f64;
    let mean: f64 = reference.mean.iter().map(|t| t[1]).sum::<f64>() / k;
    let se = (reference.stderr.iter().map(|t| t[1] * t[1]).sum::<f64>()
        + stats.iter().map(|t| t[1].1).sum::<f64>())
    .sqrt()
        / k;
    assert!(seen, "{name}: the comparison cannot see an error of {scale}x (image mean {mean} ± {se}, relative {})", se / mean);
}

#[test]
fn guided_corridor_agrees_with_plain_path_tracing() {
    assert_unbiased("corridor", &[("res", "24")], 512, 1.4, false);
}

#[test]
fn corridor_guided_away_from_the_light_still_agrees() {
    assert_unbiased("corridor", &[("res", "24")], 512, 1.8, true);
}

#[test]
fn guided_cornell_box_agrees_with_plain_path_tracing() {
    assert_unbiased(
        "cornell-box",
        &[("resx", "48"), ("resy", "48")],
        64,
        1.05,
        false,
    );
}

#[test]
fn guided_veach_ajar_agrees_with_plain_path_tracing() {
    assert_unbiased(
        "veach-ajar",
        &[("resx", "64"), ("resy", "36")],
        64,
        1.1,
        false,
    );
}

#[test]
fn scenes_that_cannot_be_guided_say_why() {
    let Some((scene, camera)) = load("corridor", &[("res", "16")]) else {
        return;
    };
    // A grid of 2 voxels along the corridor's 10 units cannot hold its 2-unit-wide void.
    let coarse = GuideOptions {
        voxels: Some(2),
        ..Default::default()
    };
    let err = SkeletonGuide::build(&scene, &camera.sensor, &coarse).unwrap_err();
    assert!(matches!(err, GuideError::NoVoidAtCamera(_)), "{err}");
    assert!(err.to_string().contains("--voxels"));
}
