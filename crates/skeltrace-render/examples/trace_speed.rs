//! Rays per second of closest-hit and occlusion queries on a scene's geometry (by default
//! Veach, Ajar from the shared data), on one thread and on all threads.
//!
//! Primary rays come from the scene's camera; secondary rays leave their hit points in
//! uniformly random directions (incoherent, like diffuse bounces); shadow rays join hit
//! points to uniformly sampled points of the emitters.
//!
//! ```text
//! cargo run --release -p skeltrace-render [--features embree] --example trace_speed \
//!     [--accel wide|obvhs|embree] [--stats] [--packet] [--order blocks|random] [SCENE.xml] [RAYS]
//! ```
//!
//! The backend defaults to `AccelBackend::default()` (wide). `--stats` also prints, for the
//! wide BVH, the nodes visited, boxes hit and triangle packs tested per ray and the tree's
//! SAH cost: figures free of the machine's noise, for comparing builds.
//!
//! `--packet` also traces the same rays in packets of `PACKET` (16) through the packet
//! queries and prints both rates side by side. The ray order is then by default `blocks`:
//! one primary ray per pixel, pixel by pixel in 4×4-pixel blocks (a packet is 16
//! neighbouring pixels, as the packet integrator forms them), pass after pass over the
//! film, and the secondary and shadow rays of those hits in the same order; `random` (the
//! default without `--packet`) takes film positions at random.

use rayon::prelude::*;
use skeltrace_render::accel::{AccelBackend, WideAccel, PACKET};
use skeltrace_render::interaction::SurfaceInteraction;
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

/// Millions of rays per second of `query` on `rays` one thread, and on all threads.
fn rate(rays: &[Ray], query: impl Fn(&[Ray]) -> usize + Sync, chunk: usize) -> (f64, f64, usize) {
    let t = Instant::now();
    let hits: usize = rays.chunks(chunk).map(&query).sum();
    let single = rays.len() as f64 / t.elapsed().as_secs_f64() / 1e6;
    let t = Instant::now();
    let par_hits: usize = rays.par_chunks(chunk).map(&query).sum();
    let parallel = rays.len() as f64 / t.elapsed().as_secs_f64() / 1e6;
    assert_eq!(hits, par_hits);
    (single, parallel, hits)
}

/// [`rate`] of the closest-hit (or, with `occlusion`, occlusion) queries of `scene`, ray
/// by ray or, with `packet`, in packets of [`PACKET`]; each query counts the rays that hit.
fn measure(scene: &Scene, rays: &[Ray], occlusion: bool, packet: bool) -> (f64, f64, usize) {
    match (occlusion, packet) {
        (false, false) => rate(rays, |r| usize::from(scene.intersect(&r[0]).is_some()), 1),
        (true, false) => rate(rays, |r| usize::from(scene.occluded(&r[0])), 1),
        (false, true) => rate(
            rays,
            |r| {
                let mut out: [Option<SurfaceInteraction>; PACKET] = [None; PACKET];
                scene.intersect_packet(r, &mut out[..r.len()]);
                out.iter().filter(|si| si.is_some()).count()
            },
            PACKET,
        ),
        (true, true) => rate(
            rays,
            |r| scene.occluded_packet(r).count_ones() as usize,
            PACKET,
        ),
    }
}

/// `n` film positions: at random, or (`blocks`) one per pixel in 4×4-pixel blocks, pass
/// after pass over the film, jittered within the pixel.
fn film_positions(camera: &Camera, n: usize, blocks: bool) -> Vec<Vec2> {
    let jitter = |i: u64| Vec2::new(hash01(i, 1), hash01(i, 2));
    if !blocks {
        return (0..n as u64).map(jitter).collect();
    }
    let (w, h) = (camera.film.width as usize, camera.film.height as usize);
    let (bw, bh) = (w.div_ceil(4), h.div_ceil(4));
    let block_pixels = (0..bw * bh).flat_map(|b| {
        let (x0, y0) = (4 * (b % bw), 4 * (b / bw));
        (0..16).map(move |k| (x0 + k % 4, y0 + k / 4))
    });
    let pixels: Vec<(usize, usize)> = block_pixels.filter(|&(x, y)| x < w && y < h).collect();
    let size = Vec2::new(w as f32, h as f32);
    (0..n)
        .map(|i| {
            let (x, y) = pixels[i % pixels.len()];
            (Vec2::new(x as f32, y as f32) + jitter(i as u64)) / size
        })
        .collect()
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
    let mut order = None;
    if let Some(i) = args.iter().position(|a| a == "--order") {
        match args.get(i + 1).map(String::as_str) {
            Some("blocks") => order = Some(true),
            Some("random") => order = Some(false),
            _ => return Err("--order needs blocks or random".into()),
        }
        args.drain(i..i + 2);
    }
    let stats = args.iter().any(|a| a == "--stats");
    let packet = args.iter().any(|a| a == "--packet");
    args.retain(|a| a != "--stats" && a != "--packet");
    let blocks = order.unwrap_or(packet);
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
    let primary: Vec<Ray> = film_positions(&camera, n, blocks)
        .into_iter()
        .map(|p| camera.sensor.sample_ray(p, Vec2::splat(0.5)))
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
    println!(
        "threads: {}, ray order: {}",
        rayon::current_num_threads(),
        if blocks { "4x4-pixel blocks" } else { "random" }
    );
    for (what, rays, occlusion) in [
        ("closest hit, primary", &primary, false),
        ("closest hit, secondary", &secondary, false),
        ("occlusion, shadow", &shadow, true),
    ] {
        let (single, parallel, hit) = measure(&scene, rays, occlusion, false);
        print!(
            "{what:24} {:>8} rays: {single:6.2} Mrays/s (1 thread), {parallel:6.2} Mrays/s (all), {:.1}% hit",
            rays.len(),
            100.0 * hit as f64 / rays.len() as f64
        );
        if packet {
            let (p_single, p_parallel, p_hit) = measure(&scene, rays, occlusion, true);
            assert_eq!(hit, p_hit, "packets and single rays disagree on {what}");
            print!(
                "; packets {p_single:6.2} (1 thread), {p_parallel:6.2} (all): {:.2}x",
                p_single / single
            );
        }
        println!();
    }
    Ok(())
}
