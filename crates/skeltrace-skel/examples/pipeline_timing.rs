//! Times the stages of Alg. 2 on a seeded smooth-noise volume of N³ voxels (about half
//! filled) and prints them, with the peak resident memory.
//!
//! `cargo run --release -p skeltrace-skel --example pipeline_timing -- 256 [paper|one-pass] [threads]`

use skeltrace_skel::{curvilinear_skeleton, SkeletonOptions, Variant, Volume};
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
    let volume = noise([n, n, n], 1);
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
    let start = Instant::now();
    let skeleton = curvilinear_skeleton(&volume, &options).expect("skeleton");
    let total = start.elapsed().as_secs_f64();
    for (stage, seconds) in &skeleton.timings {
        println!("  {stage:<22} {seconds:8.3} s");
    }
    let [v, e, s, c] = skeleton.complex.face_counts();
    println!(
        "{variant}: total {total:.3} s; result {v} vertices, {e} edges, {s} squares, {c} cubes; \
         betti {:?}; mean decenterness {:.3}",
        skeleton.betti, skeleton.mean_decenterness
    );
    if let Some(kb) = peak_rss_kb() {
        println!(
            "peak RSS {:.1} MB = {:.1} B/voxel (estimate {:.1} B/voxel)",
            kb as f64 / 1024.0,
            kb as f64 * 1024.0 / volume.len() as f64,
            skeltrace_skel::peak_memory_estimate(volume.shape()) as f64 / volume.len() as f64
        );
    }
}

/// Value noise: seeded random values on a lattice of spacing 8, trilinearly interpolated,
/// thresholded at 0.5 (about half the voxels).
fn noise(shape: [usize; 3], seed: u64) -> Volume {
    const CELL: usize = 8;
    let lattice = shape.map(|n| n / CELL + 2);
    let value = |i: usize, j: usize, k: usize| {
        let mut z = seed
            ^ ((i + lattice[0] * (j + lattice[1] * k)) as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    };
    Volume::from_fn(shape, |x, y, z| {
        let p = [x, y, z].map(|a| a as f64 / CELL as f64);
        let c = p.map(|a| a.floor() as usize);
        let f = [0, 1, 2].map(|t| p[t] - c[t] as f64);
        let mut sum = 0.0;
        for corner in 0..8 {
            let b = [corner & 1, (corner >> 1) & 1, corner >> 2];
            let w: f64 = (0..3)
                .map(|t| if b[t] == 1 { f[t] } else { 1.0 - f[t] })
                .product();
            sum += w * value(c[0] + b[0], c[1] + b[1], c[2] + b[2]);
        }
        sum > 0.5
    })
    .expect("valid shape")
}

/// Peak resident set size of this process in kB (Linux), if known.
fn peak_rss_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}
