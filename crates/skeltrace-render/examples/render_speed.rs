//! Samples per second of a full render: loads a scene at 256×256 with the given samples per
//! pixel, renders it with the scene's integrator through the library's render loop
//! ([`skeltrace_render::render::render`]) and prints the throughput, to compare with Mitsuba 3
//! (`scripts/mitsuba_speed.py`, which renders the same scene the same way). The image's mean
//! and a hash of its bits tell whether an optimisation changed the result.
//!
//! ```text
//! cargo run --release -p skeltrace-render --example render_speed -- SCENE.xml SPP [RES]
//! ```

use skeltrace_render::integrators;
use skeltrace_render::render::{render, RenderBudget, RenderSettings, SceneRadiance};
use skeltrace_render::scene::{Scene, SceneOptions};
use skeltrace_render::sensors::Camera;
use skeltrace_scene::{base_dir, load_file, FsSource};
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .ok_or("usage: render_speed SCENE.xml SPP [RES]")?,
    );
    let spp: u32 = args.next().ok_or("missing SPP")?.parse()?;
    let res: u32 = args.next().map_or(Ok(256), |s| s.parse())?;
    let defines: Vec<(String, String)> = [("resx", res), ("resy", res), ("spp", spp)]
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let root = load_file(&path, &defines)?;
    let t = Instant::now();
    let options = SceneOptions {
        lenient: true,
        ..Default::default()
    };
    let scene = Scene::from_object(&root, base_dir(&path), &FsSource, options)?;
    let load = t.elapsed().as_secs_f64();
    let camera = Camera::from_object(scene.sensor.as_ref().ok_or("the scene has no sensor")?)?;
    let integrator = integrators::from_scene(&scene)?;
    let radiance = SceneRadiance {
        scene: &scene,
        integrator: integrator.as_ref(),
    };
    let settings = RenderSettings::new(RenderBudget::Spp(spp));
    let cancel = AtomicBool::new(false);
    let rendered = render(&camera, &radiance, &settings, &cancel, &mut |_| {
        ControlFlow::Continue(())
    });
    let secs = rendered.elapsed.as_secs_f64();
    let (width, height) = camera.film.image_size();
    let samples = f64::from(width * height) * f64::from(rendered.spp);
    let image = rendered.film.develop();
    let mean: f64 = image
        .data
        .iter()
        .map(|p| f64::from(p[0] + p[1] + p[2]) / 3.0)
        .sum::<f64>()
        / image.data.len() as f64;
    // FNV-1a over the pixels' bits: equal hashes mean the same image, bit for bit.
    let hash = image
        .data
        .iter()
        .flatten()
        .fold(0xcbf2_9ce4_8422_2325u64, |h, v| {
            (h ^ u64::from(v.to_bits())).wrapping_mul(0x0100_0000_01b3)
        });
    println!(
        "{}: {}x{} at {} spp, {} threads, load {load:.2} s, render {secs:.3} s, \
         {:.3} Msamples/s, mean {mean:.5}, hash {hash:016x}",
        path.display(),
        width,
        height,
        rendered.spp,
        rayon::current_num_threads(),
        samples / secs / 1e6
    );
    Ok(())
}
