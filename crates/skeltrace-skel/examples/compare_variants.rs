//! Runs both variants of Alg. 2 on every generated shape and prints what decides between
//! them (NOTES §5): Betti numbers, squares left, endpoints, junctions, mean decenterness.
//!
//! `cargo run --release -p skeltrace-skel --example compare_variants -- [size...]`

use skeltrace_skel::{curvilinear_skeleton, shapes, SkeletonOptions, Variant};

fn main() {
    let sizes: Vec<usize> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("a size"))
        .collect();
    let sizes = if sizes.is_empty() {
        vec![48, 96]
    } else {
        sizes
    };
    println!("shape                size variant   vertices edges squares ends junctions betti      mean DC");
    for name in shapes::NAMES {
        for &size in &sizes {
            let volume = shapes::by_name(name, size).expect("a generated shape");
            for variant in Variant::ALL {
                let options = SkeletonOptions {
                    variant,
                    ..Default::default()
                };
                let skeleton = curvilinear_skeleton(&volume, &options).expect("a skeleton");
                let graph = skeleton.graph();
                let [v, e, s, _] = skeleton.complex.face_counts();
                let b = skeleton.betti;
                println!(
                    "{name:<20} {size:>4} {variant:<9} {v:>8} {e:>5} {s:>7} {:>4} {:>9} ({},{},{}) {:>9.3}",
                    graph.endpoints().len(),
                    graph.junctions().len(),
                    b.components,
                    b.cycles,
                    b.cavities,
                    skeleton.mean_decenterness
                );
            }
        }
    }
}
