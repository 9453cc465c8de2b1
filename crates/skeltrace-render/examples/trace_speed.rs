//! Rays per second of closest-hit and occlusion queries on a scene's geometry (by default
//! Veach, Ajar from the shared data), on one thread and on all threads.
//!
//! Primary rays come from the scene's camera; secondary rays leave their hit points in
//! uniformly random directions (incoherent, like diffuse bounces); shadow rays join hit
//! points to uniformly sampled points of the emitters. Each set is timed twice: one query
//! per ray, and (`x16`) through the packet queries the renderer uses
//! (`Scene::intersect_packet`, `Scene::occluded_packet`), 16 consecutive rays at a time.
//!
//! ```text
//! cargo run --release -p skeltrace-render [--features embree] --example trace_speed \
//!     [--accel wide|obvhs|embree] [--stats] [SCENE.xml] [RAYS]
//! ```
//!
//! The backend defaults to `AccelBackend::default()` (wide). `--stats` also prints, for the
//! wide BVH, the nodes visited, boxes hit and triangle packs tested per ray and the tree's
//! SAH cost: figures free of the machine's noise, for comparing builds.

use rayon::prelude::*;
use skeltrace_render::accel::{AccelBackend, WideAccel, PACKET};
use skeltrace_render::math::{Ray, Vec2, Vec3};
use skeltrace_render::scene::{Scene, SceneOptions};
use skeltrace_render::sensors::Camera;
use skeltrace_scene::{base_dir, load_file, FsSource};
use std::path::PathBuf;
use std::time::Instant;

/// SplitMix64 hashing of an index into a uniform number in [0, 1).
fn hash01(i: u64, salt: u64) -> f32 {
    let mut z = i.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ salt.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
}

fn uniform_sphere(u: Vec2) -> Vec3 {
    let z = 1.0 - 2.0 * u.x;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (std::f32::consts::TAU * u.y).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// Millions of rays per second of `query` over `rays`, single-threaded and parallel, and
/// the hits: `query` takes `chunk` consecutive rays at a time (one for the single-ray
/// queries; [`PACKET`] for the packet queries, as the renderer sends a pixel block's
/// samples) and returns how many it hit.
fn measure(
    rays: &[Ray],
    chunk: usize,
    query: impl Fn(&[Ray]) -> usize + Sync,
) -> (f64, f64, usize) {
    let t = Instant::now();
    let hits: usize = rays.chunks(chunk).map(&query).sum();
    let single = rays.len() as f64 / t.elapsed().as_secs_f64() / 1e6;
    let t = Instant::now();
    let par_hits: usize = rays.par_chunks(chunk).map(&query).sum();
    let parallel = rays.len() as f64 / t.elapsed().as_secs_f64() / 1e6;
    assert_eq!(hits, par_hits);
    (single, parallel, hits)
}

/// The wide BVH's traversal work per ray on the three sets of rays.
fn print_stats(scene: &Scene, rays: [&[Ray]; 3]) -> Result<(), Box<dyn std::error::Error>> {
    let shapes: Vec<_> = scene.shapes().iter().map(|s| s.geometry.clone()).collect();
    let t = Instant::now();
    let wide = WideAccel::new(&shapes)?;
    println!("wide BVH built in {:.2} s", t.elapsed().as_secs_f64());
    for (what, rays, occlusion) in [
        ("primary", rays[0], false),
        ("secondary", rays[1], false),
        ("shadow", rays[2], true),
    ] {
        let s = wide.stats(rays, occlusion);
        let per_ray = |x: u64| x as f64 / s.rays.max(1) as f64;
        println!(
            "stats {what:9}: {:6.2} nodes, {:6.2} boxes hit, {:6.2} packs per ray; SAH cost {:.2}",
            per_ray(s.nodes),
            per_ray(s.boxes_hit),
            per_ray(s.packs),
            s.sah_cost
        );
    }
    Ok(())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut accel = None;
    if let Some(i) = args.iter().position(|a| a == "--accel") {
        let name = args
            .get(i + 1)
            .ok_or("--accel needs wide, obvhs or embree")?;
        accel = Some(name.parse::<AccelBackend>()?);
        args.drain(i..i + 2);
    }
    let stats = args.iter().any(|a| a == "--stats");
    args.retain(|a| a != "--stats");
    let mut args = args.into_iter();
    let path = match args.next() {
        Some(p) => PathBuf::from(p),
        None => skeltrace_testdata::shared_path("scenes/veach-ajar/scene.xml")
            .ok_or("no scene given and the shared data is absent (set SKELTRACE_SHARED)")?,
    };
    let n: usize = args.next().map_or(Ok(1 << 20), |s| s.parse())?;
    let root = load_file(&path, &[])?;
    let t = Instant::now();
    let options = SceneOptions {
        lenient: true,
        accel,
    };
    let scene = Scene::from_object(&root, base_dir(&path), &FsSource, options)?;
    println!(
        "scene: {} ({:.2} s to load and build with {})",
        path.display(),
        t.elapsed().as_secs_f64(),
        scene.accel_backend().name()
    );
    let camera = Camera::from_object(scene.sensor.as_ref().ok_or("the scene has no sensor")?)?;
    let primary: Vec<Ray> = (0..n as u64)
        .map(|i| {
            camera
                .sensor
                .sample_ray(Vec2::new(hash01(i, 1), hash01(i, 2)), Vec2::splat(0.5))
        })
        .collect();
    let hits: Vec<_> = primary.iter().filter_map(|r| scene.intersect(r)).collect();
    let secondary: Vec<Ray> = hits
        .iter()
        .enumerate()
        .map(|(i, si)| {
            si.spawn_ray(uniform_sphere(Vec2::new(
                hash01(i as u64, 3),
                hash01(i as u64, 4),
            )))
        })
        .collect();
    let emitter = scene.emitters().first().ok_or("the scene has no emitter")?;
    let shadow: Vec<Ray> = hits
        .iter()
        .enumerate()
        .filter_map(|(i, si)| {
            let u = Vec2::new(hash01(i as u64, 5), hash01(i as u64, 6));
            let (ds, _) = emitter.sample_direction(si.p, u)?;
            Some(si.spawn_ray_to(ds.p))
        })
        .collect();
    if stats {
        print_stats(&scene, [&primary, &secondary, &shadow])?;
    }
    println!("threads: {}", rayon::current_num_threads());
    for (what, rays, occlusion, packets) in [
        ("closest hit, primary", &primary, false, false),
        ("closest hit, secondary", &secondary, false, false),
        ("occlusion, shadow", &shadow, true, false),
        ("closest hit, primary x16", &primary, false, true),
        ("closest hit, secondary x16", &secondary, false, true),
        ("occlusion, shadow x16", &shadow, true, true),
    ] {
        let (single, parallel, hit) = match (occlusion, packets) {
            (true, false) => measure(rays, 1, |r| usize::from(scene.occluded(&r[0]))),
            (false, false) => measure(rays, 1, |r| usize::from(scene.intersect(&r[0]).is_some())),
            (true, true) => measure(rays, PACKET, |p| {
                scene.occluded_packet(p).count_ones() as usize
            }),
            (false, true) => measure(rays, PACKET, |p| {
                let mut out = [const { None }; PACKET];
                scene.intersect_packet(p, &mut out[..p.len()]);
                out.iter().filter(|h| h.is_some()).count()
            }),
        };
        println!(
            "{what:27} {:>8} rays: {single:6.2} Mrays/s (1 thread), {parallel:6.2} Mrays/s (all), {:.1}% hit",
            rays.len(),
            100.0 * hit as f64 / rays.len() as f64
        );
    }
    Ok(())
}
