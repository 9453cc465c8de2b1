//! What the Mitsuba agreement tests of this crate share (`sensors_mitsuba.rs`,
//! `plugins_mitsuba.rs`): reading a committed reference, rendering its scene with skeltrace,
//! and the criterion of `skeltrace_testdata::agreement` with its power check.
//!
//! Criterion: skeltrace renders each scene twice (seeds 0 and 1) at [`SPP`]; for each 8 × 8
//! tile and channel, the skeltrace and Mitsuba tile means differ by at most 4 combined
//! standard errors, `sqrt(se_skeltrace² + se_mitsuba²)` (skeltrace's from the two renders'
//! pixel differences, corrected for the correlation the filter puts between neighbouring
//! pixels; Mitsuba's from its 16 independent seeds), for at least 99% of the tile-channels,
//! and the image means agree within 4 standard errors (with a 1e-5 relative floor for float
//! rounding, see [`ROUNDING`]). The same scene with subtly wrong defines must fail.

use skeltrace_render::image_io::{read_rgb, RgbImage};
use skeltrace_render::integrators;
use skeltrace_render::render::{render, RenderBudget, RenderSettings, SceneRadiance};
use skeltrace_render::scene::{Scene, SceneOptions};
use skeltrace_render::sensors::Camera;
use skeltrace_scene::{base_dir, load_file, FsSource};
use skeltrace_testdata::agreement::{
    disagreements, image_mean_disagreements, tile_stats, tiles, Pixels, Reference,
};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Samples per pixel of each of skeltrace's two renders.
const SPP: u32 = 64;

/// Relative float32 rounding allowed on top of the standard errors: tiles that see only the
/// constant sky have no noise at all, in either renderer, so that their standard errors are
/// zero and only rounding (of the filter's normalisation, of the EXR) separates them.
const ROUNDING: f64 = 1e-5;

/// File `file` of the test data folder `folder` (under `tests/data`).
fn data(folder: &str, file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(folder)
        .join(file)
}

/// A reference: Mitsuba's mean per tile (from the mean image) and its standard error (from
/// the JSON), and the image size.
fn reference(folder: &str, name: &str) -> (Reference, (u32, u32)) {
    let text = std::fs::read_to_string(data(folder, &format!("{name}.json"))).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let tile = json["tile"].as_u64().unwrap() as u32;
    let stderr = json["tile_stderr"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| [0, 1, 2].map(|c| t[c].as_f64().unwrap()))
        .collect();
    let image = read_rgb(&data(folder, &format!("{name}.exr"))).unwrap();
    let mean = tiles(image.width, image.height, tile)
        .iter()
        .map(|pixels| {
            let n = pixels.len() as f64;
            [0, 1, 2].map(|c| {
                pixels
                    .iter()
                    .map(|&i| f64::from(image.data[i][c]))
                    .sum::<f64>()
                    / n
            })
        })
        .collect();
    let r = Reference {
        tile,
        mean,
        stderr,
        rounding: ROUNDING,
    };
    (r, (image.width, image.height))
}

fn pixels(img: &RgbImage) -> Pixels<'_> {
    Pixels {
        width: img.width,
        height: img.height,
        data: &img.data,
    }
}

/// Renders scene `name` of `folder` with `defines` at [`SPP`] for `seed`.
fn render_scene(folder: &str, name: &str, defines: &[(&str, &str)], seed: u64) -> RgbImage {
    let path = data(folder, &format!("{name}.xml"));
    let defines: Vec<(String, String)> = defines
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let root = load_file(&path, &defines).unwrap();
    let scene =
        Scene::from_object(&root, base_dir(&path), &FsSource, SceneOptions::default()).unwrap();
    let camera = Camera::from_object(scene.sensor.as_ref().unwrap()).unwrap();
    let integrator = integrators::from_scene(&scene).unwrap();
    let radiance = SceneRadiance {
        scene: &scene,
        integrator: integrator.as_ref(),
    };
    let mut settings = RenderSettings::new(RenderBudget::Spp(SPP));
    settings.seed = seed;
    let cancel = AtomicBool::new(false);
    render(&camera, &radiance, &settings, &cancel, &mut |_| {
        ControlFlow::Continue(())
    })
    .film
    .develop()
}

/// How the renders `(a, b)` compare with the reference: the tile-channels more than 4
/// combined standard errors away, and whether the image means agree.
fn compare(r: &Reference, size: (u32, u32), a: &RgbImage, b: &RgbImage) -> (Vec<String>, bool) {
    assert_eq!((a.width, a.height), size);
    let stats = tile_stats(pixels(a), pixels(b), r.tile);
    let means_agree = image_mean_disagreements(r, &stats).is_empty();
    (disagreements(r, &stats, 1.0), means_agree)
}

/// Scene `name` of `folder` (under `tests/data`) agrees with Mitsuba's reference, and the
/// same scene with `wrong` defines does not.
pub fn assert_agrees_with_mitsuba(folder: &str, name: &str, wrong: &[(&str, &str)]) {
    let (r, size) = reference(folder, name);
    let allowed = 3 * r.mean.len() / 100;
    let renders = |defines: &[(&str, &str)]| {
        let [a, b] = [0, 1].map(|seed| render_scene(folder, name, defines, seed));
        compare(&r, size, &a, &b)
    };
    let (failures, means_agree) = renders(&[]);
    assert!(
        failures.len() <= allowed && means_agree,
        "{name}: {} of {} tile-channels disagree (allowed {allowed}), image means agree: \
         {means_agree}\n{}",
        failures.len(),
        3 * r.mean.len(),
        failures.join("\n")
    );
    let (failures, _) = renders(wrong);
    assert!(
        failures.len() > allowed,
        "{name}: the test cannot see {wrong:?} ({} failures)",
        failures.len()
    );
}
