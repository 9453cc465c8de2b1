//! Runs every variant of Alg. 2 on inputs that are not the shared volumes and prints what
//! decides between them (NOTES §5): the generated shapes at several sizes and smooth noise
//! at several fills and seeds, each in the six orders of its axes (the sub-steps'
//! directions run x, y, z over a transposed copy), with the topology of every result
//! checked against the input's.
//!
//! `cargo run --release -p skeltrace-skel --example compare_variants -- [size...]`
//!
//! Prints, per input and variant, the endpoints of the six copies (min, max, sum), their
//! mean decenterness, and whether every copy has the Betti numbers of the input.

use skeltrace_skel::{
    betti, curvilinear_skeleton, shapes, CubicalComplex, SkeletonOptions, Variant, Volume,
};

const ORDERS: [[usize; 3]; 6] = [
    [0, 1, 2],
    [0, 2, 1],
    [1, 0, 2],
    [1, 2, 0],
    [2, 0, 1],
    [2, 1, 0],
];

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("a size"))
        .collect();
    let sizes = if sizes.is_empty() {
        vec![40, 64, 96]
    } else {
        sizes
    };
    let mut inputs: Vec<(String, Volume)> = Vec::new();
    for &size in &sizes {
        for name in shapes::NAMES.iter().filter(|&&n| n != "noise") {
            inputs.push((
                format!("{name}:{size}"),
                shapes::by_name(name, size).unwrap(),
            ));
        }
    }
    for &size in &sizes {
        for fill in [0.2, 0.35, 0.5, 0.65] {
            for seed in [1, 2] {
                let volume = shapes::smooth_noise([size; 3], seed, fill);
                inputs.push((format!("noise:{size}:{fill}:{seed}"), volume));
            }
        }
    }
    println!(
        "{:<28} {:<9} {:>9} {:>9} {:>9} {:>8}  topology",
        "input", "variant", "ends min", "ends max", "ends sum", "mean DC"
    );
    let mut totals = [0usize; 3];
    for (name, volume) in &inputs {
        let expected = betti(&CubicalComplex::from_volume(volume));
        for (k, variant) in Variant::ALL.into_iter().enumerate() {
            let mut ends = Vec::new();
            let mut exact = true;
            let mut decenterness = 0.0;
            for axes in ORDERS {
                let copy = permuted(volume, axes);
                let options = SkeletonOptions {
                    variant,
                    ..Default::default()
                };
                let skeleton = curvilinear_skeleton(&copy, &options).expect("a skeleton");
                exact &= skeleton.betti == expected && betti(&skeleton.complex) == expected;
                ends.push(skeleton.graph().endpoints().len());
                decenterness += skeleton.mean_decenterness / ORDERS.len() as f64;
            }
            let sum: usize = ends.iter().sum();
            totals[k] += sum;
            println!(
                "{name:<28} {:<9} {:>9} {:>9} {sum:>9} {decenterness:>8.3}  {}",
                variant.name(),
                ends.iter().min().unwrap(),
                ends.iter().max().unwrap(),
                if exact { "exact" } else { "CHANGED" }
            );
        }
    }
    println!("\nendpoints over every input and order:");
    for (variant, total) in Variant::ALL.into_iter().zip(totals) {
        println!("  {:<9} {total}", variant.name());
    }
}

/// `volume` with its axes taken in the order `axes`: voxel p goes to (p[axes[0]], ...).
fn permuted(volume: &Volume, axes: [usize; 3]) -> Volume {
    let n = volume.shape();
    let mut out = Volume::empty(axes.map(|a| n[a])).unwrap();
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                let q = axes.map(|a| [x, y, z][a]);
                out.set(q[0], q[1], q[2], volume.data()[volume.index(x, y, z)]);
            }
        }
    }
    out
}
