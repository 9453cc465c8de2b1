//! Times the stages of Alg. 2 on a seeded smooth-noise volume of N³ voxels (half filled,
//! [`shapes::smooth_noise`]) and prints them, with the peak resident memory.
//!
//! `cargo run --release -p skeltrace-skel --example pipeline_timing -- 256 [paper|one-pass] [threads]`

use skeltrace_skel::{curvilinear_skeleton, shapes, SkeletonOptions, Variant};
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = args.get(1).map_or(Ok(256), |a| a.parse()).expect("size N");
    let variant: Variant = args
        .get(2)
        .map_or(Ok(Variant::default()), |a| a.parse())
        .expect("variant");
    let threads = args.get(3).map(|a| a.parse().expect("thread count"));
    let start = Instant::now();
    let volume = shapes::smooth_noise([n, n, n], 1, 0.5);
    println!(
        "volume {n}³: {:.1}% filled, generated in {:.2} s",
        100.0 * volume.count() as f64 / volume.len() as f64,
        start.elapsed().as_secs_f64()
    );
    let options = SkeletonOptions {
        variant,
        threads,
        ..Default::default()
    };
    // Count the pipeline's peak from here (the volume stays resident).
    let _ = std::fs::write("/proc/self/clear_refs", "5");
    let start = Instant::now();
    let cpu_start = cpu_seconds();
    let skeleton = curvilinear_skeleton(&volume, &options).expect("skeleton");
    let total = start.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(cpu_start).map(|(end, begin)| end - begin);
    for (stage, seconds) in &skeleton.timings {
        println!("  {stage:<22} {seconds:8.3} s");
    }
    let [v, e, s, c] = skeleton.complex.face_counts();
    println!(
        "{variant}: total {total:.3} s (CPU {:.1} s); result {v} vertices, {e} edges, {s} squares, {c} cubes; \
         betti {:?}; mean decenterness {:.3}",
        cpu.unwrap_or(f64::NAN),
        skeleton.betti,
        skeleton.mean_decenterness
    );
    if let Some(kb) = peak_rss_kb() {
        println!(
            "pipeline peak RSS {:.1} MB = {:.1} B/voxel incl. the volume (estimate {:.1} B/voxel)",
            kb as f64 / 1024.0,
            kb as f64 * 1024.0 / volume.len() as f64,
            skeltrace_skel::peak_memory_estimate(volume.shape()) as f64 / volume.len() as f64
        );
    }
}

/// User + system CPU time of this process in seconds (Linux, 100 ticks per second).
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are the 12th and 13th.
    let fields: Vec<&str> = stat.rsplit_once(')')?.1.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Peak resident set size of this process in kB (Linux), if known.
fn peak_rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
