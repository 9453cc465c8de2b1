//! Measures, one by one, the ways in which the paper authors' `cca_curvskel` (skeletor on
//! PINK) differs from this crate's pipeline in choosing the edges of W, by switching each in
//! this crate's code (`docs/skeleton-vs-authors.md` holds the list and the figures).
//!
//! `cargo run --release -p skeltrace-skel --example authors_differences -- [VOLUME[:T]...]`
//!
//! Each argument is a DGtal `.vol` file, optionally with a threshold (object = value > T),
//! `builtin:NAME:SIZE` (a shape of `shapes`) or `noise:SIZE:SEED:FILL` (`smooth_noise`);
//! without arguments, the five shared volumes (`../shared/volumes`, the lobster at 40).
//! For each volume and each setting: endpoints, junctions, branches, vertices/edges, mean
//! decenterness and Betti numbers of the skeleton.

use flate2::read::ZlibDecoder;
use skeltrace_skel::distance::{distance_map, opening_function};
use skeltrace_skel::{
    curvilinear_skeleton_experiment, shapes, Experiment, Maps, SkeletonOptions, Variant, Volume,
};
use std::io::Read;
use std::path::Path;

/// The shared volumes and their thresholds.
const SHARED: [(&str, u8); 5] = [
    ("cat10.vol", 0),
    ("bunny-64.vol", 0),
    ("bunny-128.vol", 0),
    ("Al.100.vol", 0),
    ("lobsterCroped.vol", 40),
];

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args = if args.is_empty() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/volumes");
        SHARED
            .iter()
            .map(|(f, t)| format!("{}:{t}", dir.join(f).display()))
            .collect()
    } else {
        args
    };
    println!(
        "{:<20} {:<38} {:>5} {:>5} {:>6} {:>11} {:>7} betti",
        "volume", "setting", "ends", "junct", "branch", "V/E", "mean DC"
    );
    let settings = settings();
    let mut totals = vec![0; settings.len()];
    for arg in &args {
        let (name, volume) = input(arg);
        for ((label, setting), total) in settings.iter().zip(&mut totals) {
            *total += report(&name, &volume, label, *setting);
        }
    }
    println!("\ntotal endpoints:");
    for ((label, _), total) in settings.iter().zip(totals) {
        println!("  {label:<38} {total:>5}");
    }
}

/// A setting of the switches: one line of the table per volume.
#[derive(Clone, Copy)]
struct Setting {
    name: &'static str,
    variant: Variant,
    /// Ω from the authors' `distance_dilat` instead of the exact Ω1.
    authors_opening: bool,
    /// D1 without the outside of the grid as background (PINK's `ldist`).
    inside_grid_distance: bool,
    /// The axes of the volume taken in this order: the sub-steps' directions run through
    /// the volume's axes `axes[0]`, `axes[1]`, `axes[2]` (`[2, 1, 0]`: the authors' order
    /// z, y, x).
    axes: [usize; 3],
    /// Both orientations swapped (the volume mirrored along every axis).
    mirrored: bool,
    experiment: Experiment,
}

const OURS: Setting = Setting {
    name: "ours (one-pass)",
    variant: Variant::OnePass,
    authors_opening: false,
    inside_grid_distance: false,
    axes: [0, 1, 2],
    mirrored: false,
    experiment: Experiment {
        background_values: false,
    },
};

const AUTHORS: Setting = Setting {
    name: "all the authors' choices",
    authors_opening: true,
    inside_grid_distance: true,
    axes: [2, 1, 0],
    experiment: Experiment {
        background_values: true,
    },
    ..OURS
};

const PRUNED: Setting = Setting {
    name: "pruned",
    variant: Variant::Pruned,
    ..OURS
};

/// The differences one by one, then all together.
const DIFFERENCES: [Setting; 8] = [
    OURS,
    Setting {
        name: "paper",
        variant: Variant::Paper,
        ..OURS
    },
    Setting {
        name: "authors' Ω (distance_dilat)",
        authors_opening: true,
        ..OURS
    },
    Setting {
        name: "authors' Ω + background voxels",
        authors_opening: true,
        experiment: Experiment {
            background_values: true,
        },
        ..OURS
    },
    Setting {
        name: "authors' Ω, D1 inside the grid",
        authors_opening: true,
        inside_grid_distance: true,
        ..OURS
    },
    Setting {
        name: "orientations swapped",
        mirrored: true,
        ..OURS
    },
    AUTHORS,
    Setting {
        name: "all the authors', orient. swapped",
        mirrored: true,
        ..AUTHORS
    },
];

/// The orders of directions other than x, y, z, with their names.
const ORDERS: [([usize; 3], &str); 5] = [
    ([0, 2, 1], "x, z, y"),
    ([1, 0, 2], "y, x, z"),
    ([1, 2, 0], "y, z, x"),
    ([2, 0, 1], "z, x, y"),
    ([2, 1, 0], "z, y, x"),
];

/// Every setting: the differences, then one-pass and pruned in every order of directions.
fn settings() -> Vec<(String, Setting)> {
    let mut all: Vec<(String, Setting)> = DIFFERENCES
        .iter()
        .map(|s| (s.name.to_owned(), *s))
        .collect();
    for base in [OURS, PRUNED] {
        if base.variant == Variant::Pruned {
            all.push((base.name.to_owned(), base));
        }
        for (axes, order) in ORDERS {
            all.push((
                format!("{}, directions {order}", base.name),
                Setting { axes, ..base },
            ));
        }
    }
    all
}

/// Runs one setting on `volume` and prints its line; returns the endpoints.
fn report(name: &str, volume: &Volume, label: &str, s: Setting) -> usize {
    let distance = if s.inside_grid_distance {
        distance_inside_grid(volume)
    } else {
        distance_map(volume)
    };
    let opening = if s.authors_opening {
        authors_opening(volume.shape(), &distance)
    } else {
        opening_function(volume, &distance)
    };
    let mut maps = [distance, opening];
    let mut volume = volume.clone();
    if s.axes != [0, 1, 2] {
        let shape = s.axes.map(|a| volume.shape()[a]);
        volume = transform(&volume, &mut maps, shape, |p, _| s.axes.map(|a| p[a]));
    }
    if s.mirrored {
        let shape = volume.shape();
        volume = transform(&volume, &mut maps, shape, |p, n| {
            std::array::from_fn(|a| n[a] - 1 - p[a])
        });
    }
    let maps_ref = Maps {
        distance: &maps[0],
        opening: &maps[1],
    };
    let options = SkeletonOptions {
        variant: s.variant,
        ..Default::default()
    };
    let skeleton = curvilinear_skeleton_experiment(&volume, maps_ref, &options, s.experiment)
        .expect("a skeleton");
    let graph = skeleton.graph();
    let b = skeleton.betti;
    let ends = graph.endpoints().len();
    println!(
        "{name:<20} {label:<38} {ends:>5} {:>5} {:>6} {:>11} {:>7.3} ({},{},{})",
        graph.junctions().len(),
        graph.branches().len(),
        format!("{}/{}", graph.vertices.len(), graph.edges.len()),
        skeleton.mean_decenterness,
        b.components,
        b.cycles,
        b.cavities
    );
    ends
}

/// `volume` and `maps` moved voxel by voxel to `to(p, shape)` (a permutation of axes or a
/// mirror) on a grid of `shape`.
fn transform(
    volume: &Volume,
    maps: &mut [Vec<u16>; 2],
    shape: [usize; 3],
    to: impl Fn([usize; 3], [usize; 3]) -> [usize; 3],
) -> Volume {
    let n = volume.shape();
    let mut out = Volume::empty(shape).unwrap();
    let mut moved = [vec![0u16; volume.len()], vec![0u16; volume.len()]];
    for z in 0..n[2] {
        for y in 0..n[1] {
            for x in 0..n[0] {
                let [a, b, c] = to([x, y, z], n);
                let (i, j) = (volume.index(x, y, z), out.index(a, b, c));
                out.set(a, b, c, volume.data()[i]);
                for (dst, src) in moved.iter_mut().zip(maps.iter()) {
                    dst[j] = src[i];
                }
            }
        }
    }
    *maps = moved;
    out
}

/// The authors' opening (`distance_dilat` of `cca_curvskel.cxx`), step for step: `max D`
/// rounds over the whole grid, background included, in x-fastest order; in round t every
/// point whose value is at least t keeps it and writes it over each 6-neighbour of smaller
/// value, into the buffer of two rounds before, which is never cleared. A value v thus
/// travels v + 1 steps instead of the v − 1 of a maximal 1-ball, and into the background.
fn authors_opening(shape: [usize; 3], d: &[u16]) -> Vec<u16> {
    let [rs, cs, depth] = shape;
    let ps = rs * cs;
    let max = d.iter().copied().max().unwrap_or(0);
    let mut t1 = d.to_vec();
    let mut t2 = vec![0u16; d.len()];
    for t in 0..max {
        let mut pix = 0;
        for k in 0..depth {
            for j in 0..cs {
                for i in 0..rs {
                    let v = t1[pix];
                    if v >= t {
                        if v > t2[pix] {
                            t2[pix] = v;
                        }
                        let neighbours = [
                            (i > 0, pix.wrapping_sub(1)),
                            (i + 1 < rs, pix + 1),
                            (j > 0, pix.wrapping_sub(rs)),
                            (j + 1 < cs, pix + rs),
                            (k > 0, pix.wrapping_sub(ps)),
                            (k + 1 < depth, pix + ps),
                        ];
                        for (inside, n) in neighbours {
                            if inside && t1[n] < v {
                                t2[n] = v;
                            }
                        }
                    }
                    pix += 1;
                }
            }
        }
        std::mem::swap(&mut t1, &mut t2);
    }
    t1
}

/// D1 with only the background voxels of the grid as complement (PINK's `ldist`, which
/// does not treat the outside of the grid as background), by a breadth-first search;
/// u16::MAX where the grid has no background voxel.
fn distance_inside_grid(volume: &Volume) -> Vec<u16> {
    let [sx, sy, sz] = volume.shape();
    let mut d = vec![u16::MAX; volume.len()];
    let mut frontier: Vec<usize> = (0..volume.len()).filter(|&i| !volume.data()[i]).collect();
    for &i in &frontier {
        d[i] = 0;
    }
    let mut level = 0;
    while !frontier.is_empty() {
        level += 1;
        let mut next = Vec::new();
        for &i in &frontier {
            let (x, y, z) = (i % sx, (i / sx) % sy, i / (sx * sy));
            let neighbours = [
                (x > 0, i.wrapping_sub(1)),
                (x + 1 < sx, i + 1),
                (y > 0, i.wrapping_sub(sx)),
                (y + 1 < sy, i + sx),
                (z > 0, i.wrapping_sub(sx * sy)),
                (z + 1 < sz, i + sx * sy),
            ];
            for (inside, n) in neighbours {
                if inside && d[n] == u16::MAX {
                    d[n] = level;
                    next.push(n);
                }
            }
        }
        frontier = next;
    }
    d
}

/// The volume an argument names, and a short name for it.
pub fn input(arg: &str) -> (String, Volume) {
    let parts: Vec<&str> = arg.split(':').collect();
    match parts[..] {
        ["builtin", name, size] => {
            let volume = shapes::by_name(name, size.parse().expect("a size")).expect("a shape");
            (format!("{name}:{size}"), volume)
        }
        ["noise", size, seed, fill] => {
            let n = size.parse().expect("a size");
            let volume = shapes::smooth_noise(
                [n; 3],
                seed.parse().expect("a seed"),
                fill.parse().expect("a fill"),
            );
            (format!("noise{n}:{seed}:{fill}"), volume)
        }
        [path, threshold] => (
            file_name(path),
            read_vol(Path::new(path), threshold.parse().expect("a threshold")),
        ),
        _ => (file_name(arg), read_vol(Path::new(arg), 0)),
    }
}

fn file_name(path: &str) -> String {
    Path::new(path)
        .file_name()
        .unwrap()
        .to_string_lossy()
        .into_owned()
}

/// A DGtal `.vol` file (Version 2 or 3) as a volume of the voxels above `threshold`.
fn read_vol(path: &Path, threshold: u8) -> Volume {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut pos = 0;
    let mut header = std::collections::HashMap::new();
    loop {
        let end = pos
            + bytes[pos..]
                .iter()
                .position(|&b| b == b'\n')
                .expect("a header");
        let line = String::from_utf8_lossy(&bytes[pos..end]).trim().to_owned();
        pos = end + 1;
        if line == "." {
            break;
        }
        if let Some((k, v)) = line.split_once(':') {
            header.insert(k.trim().to_owned(), v.trim().to_owned());
        }
    }
    let dim = |k: &str| header[k].parse::<usize>().expect("a dimension");
    let shape = [dim("X"), dim("Y"), dim("Z")];
    let mut body = bytes[pos..].to_vec();
    if header.get("Version").map(String::as_str) == Some("3") {
        let mut raw = Vec::new();
        ZlibDecoder::new(&body[..])
            .read_to_end(&mut raw)
            .expect("zlib data");
        body = raw;
    }
    let n = shape.iter().product();
    Volume::new(shape, body[..n].iter().map(|&v| v > threshold).collect()).unwrap()
}
