//! Agreement with Mitsuba 3 of the sensors and the crop window: a cropped perspective camera
//! (`crop.xml`), a thin lens with `sample_border` (`thinlens.xml`) and a scaled orthographic
//! camera (`orthographic.xml`), against the references of
//! `scripts/mitsuba_sensor_reference.py` in `tests/data/sensors`.
//!
//! Criterion (that of the CLI's Mitsuba agreement tests): skeltrace renders each scene twice
//! (seeds 0 and 1); for each 8 × 8 tile and channel, the skeltrace and Mitsuba tile means
//! differ by at most 4 combined standard errors, `sqrt(se_skeltrace² + se_mitsuba²)`
//! (skeltrace's from the two renders' pixel differences, corrected for the correlation the
//! filter puts between neighbouring pixels, see [`tile_stats`]; Mitsuba's from its 16
//! independent seeds), for at least 99% of the tile-channels, and the image means agree
//! within 4 standard errors (with a 1e-5 relative floor for float rounding, see [`ROUNDING`]: the sky is
//! noiseless). The test checks its power on each scene: a render with the camera subtly wrong (the
//! window 2 pixels off, a pinhole instead of the lens, a 4% larger extent) must fail.

use skeltrace_render::image_io::{read_rgb, RgbImage};
use skeltrace_render::integrators;
use skeltrace_render::render::{render, RenderBudget, RenderSettings};
use skeltrace_render::sampler::Sampler;
use skeltrace_render::scene::{Scene, SceneOptions};
use skeltrace_render::sensors::Camera;
use skeltrace_render::Ray;
use skeltrace_scene::{base_dir, load_file, FsSource};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Samples per pixel of each of skeltrace's two renders.
const SPP: u32 = 64;

/// Relative float32 rounding allowed on top of the standard errors: tiles that see only the
/// constant sky have no noise at all, in either renderer, so that their standard errors are
/// zero and only rounding (of the filter's normalisation, of the EXR) separates them.
const ROUNDING: f64 = 1e-5;

fn data(file: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/sensors")
        .join(file)
}

/// A reference: per tile (row-major) and channel, Mitsuba's mean (from the mean image) and
/// its standard error (from the JSON).
struct Reference {
    tile: u32,
    mean: Vec<[f64; 3]>,
    stderr: Vec<[f64; 3]>,
    size: (u32, u32),
}

fn reference(name: &str) -> Reference {
    let text = std::fs::read_to_string(data(&format!("{name}.json"))).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let tile = json["tile"].as_u64().unwrap() as u32;
    let stderr = json["tile_stderr"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| [0, 1, 2].map(|c| t[c].as_f64().unwrap()))
        .collect();
    let image = read_rgb(&data(&format!("{name}.exr"))).unwrap();
    let mean = tiles(&image, tile)
        .map(|pixels| {
            let n = pixels.len() as f64;
            [0, 1, 2].map(|c| pixels.iter().map(|p| f64::from(p[c])).sum::<f64>() / n)
        })
        .collect();
    Reference {
        tile,
        mean,
        stderr,
        size: (image.width, image.height),
    }
}

/// The pixel coordinates of each `tile × tile` block of `img` (partial blocks at the edges
/// included), row-major, as the reference script.
fn tile_coords(width: u32, height: u32, tile: u32) -> impl Iterator<Item = Vec<(u32, u32)>> {
    (0..height).step_by(tile as usize).flat_map(move |y0| {
        (0..width).step_by(tile as usize).map(move |x0| {
            (y0..(y0 + tile).min(height))
                .flat_map(|y| (x0..(x0 + tile).min(width)).map(move |x| (x, y)))
                .collect()
        })
    })
}

fn tiles(img: &RgbImage, tile: u32) -> impl Iterator<Item = Vec<[f32; 3]>> + '_ {
    tile_coords(img.width, img.height, tile)
        .map(|coords| coords.iter().map(|&(x, y)| img.pixel(x, y)).collect())
}

/// Renders scene `name` with `defines` at [`SPP`] for `seed`.
fn render_scene(name: &str, defines: &[(&str, &str)], seed: u64) -> RgbImage {
    let path = data(&format!("{name}.xml"));
    let defines: Vec<(String, String)> = defines
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let root = load_file(&path, &defines).unwrap();
    let scene =
        Scene::from_object(&root, base_dir(&path), &FsSource, SceneOptions::default()).unwrap();
    let camera = Camera::from_object(scene.sensor.as_ref().unwrap()).unwrap();
    let integrator = integrators::from_scene(&scene).unwrap();
    let radiance = |ray: &Ray, sampler: &mut dyn Sampler| integrator.li(&scene, *ray, sampler);
    let mut settings = RenderSettings::new(RenderBudget::Spp(SPP));
    settings.seed = seed;
    let cancel = AtomicBool::new(false);
    render(&camera, &radiance, &settings, &cancel, &mut |_| {
        ControlFlow::Continue(())
    })
    .film
    .develop()
}

/// Per tile and channel: the mean of the two renders' tile averages, and its squared
/// standard error estimated from the differences `D = A − B`.
///
/// For independent pixels, `Var(tile mean of A) = Σ Var(pixel) / n²` and
/// `E[D²] = 2·Var(pixel)`, so `Σ D² / (2n²)` estimates it with `n` degrees of freedom (the
/// CLI's criterion). But a filter wider than a pixel (tent, gaussian) splats each sample
/// into several pixels, which correlates neighbours and makes the tile mean noisier than
/// that. The correction is measured on the renders themselves: over all tiles,
/// `κ = Σ (tile mean of D)² / Σ (Σ D² / n²)` (κ = 1 for independent pixels), and the tile
/// variances are scaled by it. The mean of the two renders has half the variance of one.
fn tile_stats(a: &RgbImage, b: &RgbImage, tile: u32) -> Vec<[(f64, f64); 3]> {
    // Per tile and channel: (Σ (A + B) / 2n, (Σ D / n)², Σ D² / n²).
    let sums: Vec<[(f64, f64, f64); 3]> = tile_coords(a.width, a.height, tile)
        .map(|coords| {
            let n = coords.len() as f64;
            [0, 1, 2].map(|c| {
                let (mut sum, mut d, mut d2) = (0.0, 0.0, 0.0);
                for &(x, y) in &coords {
                    let (pa, pb) = (f64::from(a.pixel(x, y)[c]), f64::from(b.pixel(x, y)[c]));
                    sum += pa + pb;
                    d += pa - pb;
                    d2 += (pa - pb).powi(2);
                }
                (sum / (2.0 * n), (d / n).powi(2), d2 / (n * n))
            })
        })
        .collect();
    let kappa = [0, 1, 2].map(|c| {
        let (tile_d, pixel_d) = sums
            .iter()
            .fold((0.0, 0.0), |(t, p), s| (t + s[c].1, p + s[c].2));
        if pixel_d > 0.0 {
            (tile_d / pixel_d).max(1.0)
        } else {
            1.0
        }
    });
    sums.iter()
        .map(|s| [0, 1, 2].map(|c| (s[c].0, kappa[c] * s[c].2 / 2.0 / 2.0)))
        .collect()
}

/// How the renders `(a, b)` compare with the reference: the tile-channels more than 4
/// combined standard errors away, and whether the image means agree.
fn compare(r: &Reference, a: &RgbImage, b: &RgbImage) -> (Vec<String>, bool) {
    assert_eq!((a.width, a.height), r.size);
    let stats = tile_stats(a, b, r.tile);
    let mut failures = Vec::new();
    for (t, ((m_ref, se_ref), ours)) in r.mean.iter().zip(&r.stderr).zip(&stats).enumerate() {
        for c in 0..3 {
            let rounding = ROUNDING * m_ref[c];
            let se = (ours[c].1 + se_ref[c].powi(2) + rounding * rounding).sqrt();
            if (ours[c].0 - m_ref[c]).abs() > 4.0 * se {
                failures.push(format!(
                    "tile {t} ch {c}: {:.5} vs {:.5} ± {se:.5}",
                    ours[c].0, m_ref[c]
                ));
            }
        }
    }
    // The image means (averages of independent tile means) see a small global error.
    let k = r.mean.len() as f64;
    let means_agree = (0..3).all(|c| {
        let mean = stats.iter().map(|t| t[c].0).sum::<f64>() / k;
        let m_ref = r.mean.iter().map(|t| t[c]).sum::<f64>() / k;
        let var: f64 = stats.iter().map(|t| t[c].1).sum::<f64>()
            + r.stderr.iter().map(|t| t[c].powi(2)).sum::<f64>();
        (mean - m_ref).abs() <= 4.0 * var.sqrt() / k
    });
    (failures, means_agree)
}

/// Scene `name` agrees with Mitsuba's reference, and the same scene with `wrong` defines
/// does not.
fn assert_agrees_with_mitsuba(name: &str, wrong: &[(&str, &str)]) {
    let r = reference(name);
    let allowed = 3 * r.mean.len() / 100;
    let renders = |defines: &[(&str, &str)]| {
        let [a, b] = [0, 1].map(|seed| render_scene(name, defines, seed));
        compare(&r, &a, &b)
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

#[test]
fn cropped_perspective_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("crop", &[("crop_offset_x", "16")]);
}

#[test]
fn thin_lens_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("thinlens", &[("aperture_radius", "0")]);
}

#[test]
fn orthographic_agrees_with_mitsuba() {
    assert_agrees_with_mitsuba("orthographic", &[("extent", "2.6")]);
}
