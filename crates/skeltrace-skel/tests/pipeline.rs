//! Alg. 2 and the public pipeline: literal references for both variants, topology, shapes,
//! errors, determinism and progress reports.

mod common;

use common::*;
use skeltrace_skel::graph::SkeletonGraph;
use skeltrace_skel::shapes;
use skeltrace_skel::{
    betti, curvilinear_skeleton, curvilinear_skeleton_with_maps, CubicalComplex, Error, Face, Maps,
    Progress, SkeletonOptions, Variant, Volume,
};
use std::collections::HashMap;
use std::sync::Mutex;

/// (D^cc, DC^cc) of a face: the largest D1 and Ω1 − D1 over the voxels whose cube contains
/// it, by testing every voxel of the volume.
fn face_values(v: &Volume, d1: &[u16], omega: &[u16], x: &CubicalComplex, f: Face) -> (i64, i64) {
    let c = x.corner(f);
    let [sx, sy, sz] = v.shape();
    let mut best = (0, 0);
    for z in 0..sz {
        for y in 0..sy {
            for xx in 0..sx {
                let p = [xx as i64, y as i64, z as i64];
                // The cube of p contains f iff on every axis f's extent lies in [p, p + 1].
                let contains = (0..3).all(|t| {
                    let hi = c[t] + ((f.mask >> t) & 1) as i64;
                    c[t] >= p[t] && hi <= p[t] + 1
                });
                if contains && v.get(xx as isize, y as isize, z as isize) {
                    let i = v.index(xx, y, z);
                    let d = d1[i] as i64;
                    best = (best.0.max(d), best.1.max(omega[i] as i64 - d));
                }
            }
        }
    }
    best
}

/// Alg. 2 as printed, from the literal dates and the literal Alg. 1.
fn literal_paper(v: &Volume, d1: &[u16], omega: &[u16]) -> CubicalComplex {
    let x = CubicalComplex::from_volume(v);
    let dates = literal_dates(&x);
    let w = CubicalComplex::empty(v.shape());
    for e in x.faces().filter(|f| f.dim() == 1) {
        let (birth, death) = dates[&e];
        let keep = match death {
            None => true,
            Some(death) => {
                let birth = birth.unwrap() as i64;
                let (d, dc) = face_values(v, d1, omega, &x, e);
                death as i64 - birth > dc + birth - d
            }
        };
        if keep {
            w.insert_closure(e);
        }
    }
    naive_par_dir_collapse(&x, &w, None);
    x
}

/// The one-pass variant with the literal Alg. 1: births noted after each layer; a pair
/// whose edge passes (δ − 1) − Birth > DC + Birth − D puts the edge into W instead.
fn literal_one_pass(v: &Volume, d1: &[u16], omega: &[u16]) -> CubicalComplex {
    let x = CubicalComplex::from_volume(v);
    let w = CubicalComplex::empty(v.shape());
    let mut birth: HashMap<Face, i64> = HashMap::new();
    let note_births = |birth: &mut HashMap<Face, i64>, layer: i64| {
        for e in x.faces().filter(|f| f.dim() == 1 && x.is_facet(*f)) {
            birth.entry(e).or_insert(layer);
        }
    };
    note_births(&mut birth, 0);
    let mut layer = 0;
    loop {
        let free: Vec<(Face, Face)> = x
            .faces()
            .filter_map(|g| x.free_coface(g).map(|(f, _, _)| (f, g)))
            .collect();
        if free.iter().all(|&(_, g)| w.contains(g)) {
            return x;
        }
        layer += 1;
        let l = CubicalComplex::empty(v.shape());
        for &(f, _) in &free {
            l.insert_closure(f);
        }
        for t in 0..3 {
            for upper in [false, true] {
                for d in [3, 2, 1] {
                    let pairs: Vec<(Face, Face)> = x
                        .faces()
                        .filter(|g| !w.contains(*g))
                        .filter_map(|g| match x.free_coface(g) {
                            Some((f, dir, orient))
                                if dir == t && orient == upper && f.dim() == d && l.contains(f) =>
                            {
                                Some((f, g))
                            }
                            _ => None,
                        })
                        .collect();
                    for (f, g) in pairs {
                        let edge = [g, f].into_iter().find(|h| h.dim() == 1);
                        if let Some(e) = edge {
                            let b = *birth.get(&e).unwrap_or(&layer);
                            let (dd, dc) = face_values(v, d1, omega, &x, e);
                            if (layer - 1) - b > dc + b - dd {
                                w.insert_closure(e);
                                continue;
                            }
                        }
                        x.remove(f);
                        x.remove(g);
                    }
                }
            }
        }
        note_births(&mut birth, layer);
    }
}

fn options(variant: Variant) -> SkeletonOptions<'static> {
    SkeletonOptions {
        variant,
        ..Default::default()
    }
}

#[test]
fn both_variants_equal_their_literal_reference() {
    let mut rng = Rng::new(31);
    for i in 0..16 {
        let shape = [5 + rng.below(4), 5 + rng.below(4), 4 + rng.below(4)];
        let v = match i % 2 {
            0 => blobby_volume(shape, 1 + rng.below(2), &mut rng),
            _ => random_volume(shape, 0.5 + 0.4 * rng.uniform(), &mut rng),
        };
        let (d1, omega) = {
            let d1 = brute_distance(&v);
            let omega = brute_opening(&v, &d1);
            (d1, omega)
        };
        assert_eq!(skeltrace_skel::distance::distance_map(&v), d1);
        let maps = Maps {
            distance: &d1,
            opening: &omega,
        };
        for (variant, reference) in [
            (Variant::Paper, literal_paper(&v, &d1, &omega)),
            (Variant::OnePass, literal_one_pass(&v, &d1, &omega)),
        ] {
            let s = curvilinear_skeleton_with_maps(&v, maps, &options(variant)).unwrap();
            let (got, want) = (face_set(&s.complex), face_set(&reference));
            assert!(
                got == want,
                "{variant}, volume {i}: {} faces, reference {}",
                got.len(),
                want.len()
            );
        }
    }
}

#[test]
fn the_skeleton_has_the_topology_of_the_volume() {
    let mut rng = Rng::new(37);
    for i in 0..24 {
        let shape = [16 + rng.below(12), 16 + rng.below(12), 12 + rng.below(12)];
        let v = match i % 3 {
            0 => random_volume(shape, 0.15 + 0.8 * rng.uniform(), &mut rng),
            _ => blobby_volume(shape, 1 + rng.below(3), &mut rng),
        };
        let expected = betti(&CubicalComplex::from_volume(&v));
        for variant in Variant::ALL {
            let s = curvilinear_skeleton(&v, &options(variant)).unwrap();
            assert_eq!(betti(&s.complex), expected, "{variant}, volume {i}");
            assert_eq!(s.betti, expected);
            assert_eq!(s.variant, variant);
            // A subcomplex of the input.
            let x = CubicalComplex::from_volume(&v);
            assert!(s.complex.faces().all(|f| x.contains(f)));
            assert!(s.mean_decenterness >= 0.0);
        }
    }
}

#[test]
fn shapes_give_the_expected_graphs() {
    for variant in Variant::ALL {
        let graph = |v: &Volume| -> SkeletonGraph {
            let s = curvilinear_skeleton(v, &options(variant)).unwrap();
            assert_eq!(s.complex.face_counts()[2], 0, "{variant}: squares left");
            s.graph()
        };
        let t = graph(&shapes::tube(32));
        assert_eq!(t.components().len(), 1, "{variant}: tube");
        assert_eq!(t.independent_cycles(), 0);
        assert_eq!(t.endpoints().len(), 2, "{variant}: tube endpoints");
        assert_eq!(t.junctions().len(), 0, "{variant}: tube is one path");
        let torus = graph(&shapes::solid_torus(32));
        assert_eq!(torus.independent_cycles(), 1, "{variant}: torus");
        assert_eq!(torus.endpoints().len(), 0, "{variant}: torus endpoints");
        let h = graph(&shapes::hand(48));
        let ends = h.endpoints().len();
        assert!(
            (5..=7).contains(&ends),
            "{variant}: hand has {ends} endpoints"
        );
    }
}

#[test]
fn threads_do_not_change_the_result() {
    let v = blobby_volume([30, 26, 22], 2, &mut Rng::new(41));
    for variant in Variant::ALL {
        let run = |threads| {
            let o = SkeletonOptions {
                variant,
                threads: Some(threads),
                ..Default::default()
            };
            let s = curvilinear_skeleton(&v, &o).unwrap();
            (face_set(&s.complex), s.mean_decenterness.to_bits())
        };
        assert_eq!(run(1), run(4), "{variant}");
    }
}

#[test]
fn bad_inputs_are_errors() {
    let empty = Volume::empty([4, 5, 6]).unwrap();
    assert_eq!(
        curvilinear_skeleton(&empty, &SkeletonOptions::default()).unwrap_err(),
        Error::EmptyVolume
    );
    let v = shapes::tube(32);
    let needed = skeltrace_skel::peak_memory_estimate(v.shape());
    let limited = SkeletonOptions {
        memory_limit: Some(needed - 1),
        ..Default::default()
    };
    assert!(matches!(
        curvilinear_skeleton(&v, &limited),
        Err(Error::TooLarge { needed_bytes, .. }) if needed_bytes == needed
    ));
    let enough = SkeletonOptions {
        memory_limit: Some(needed),
        ..Default::default()
    };
    assert!(curvilinear_skeleton(&v, &enough).is_ok());
    let short = [0u16; 3];
    let maps = Maps {
        distance: &short,
        opening: &short,
    };
    assert!(matches!(
        curvilinear_skeleton_with_maps(&v, maps, &SkeletonOptions::default()),
        Err(Error::DataLength { got: 3, .. })
    ));
}

#[test]
fn variant_names_round_trip() {
    for variant in Variant::ALL {
        assert_eq!(variant.to_string().parse::<Variant>(), Ok(variant));
    }
    assert_eq!(Variant::default(), Variant::Pruned);
    assert_eq!(Variant::ALL[0], Variant::default());
    let err = "onepass".parse::<Variant>().unwrap_err();
    assert!(err.to_string().contains("\"onepass\""));
}

#[test]
fn progress_is_reported_in_order_and_sparingly() {
    let v = blobby_volume([28, 28, 28], 2, &mut Rng::new(43));
    let reports: Mutex<Vec<Progress>> = Mutex::new(Vec::new());
    let record = |p: Progress| reports.lock().unwrap().push(p);
    let o = SkeletonOptions {
        progress: Some(&record),
        ..Default::default()
    };
    let s = curvilinear_skeleton(&v, &o).unwrap();
    let reports = reports.into_inner().unwrap();
    assert!(reports.len() <= 400, "{} reports", reports.len());
    // Every stage reports, in the order of the timings, ending at 1.
    let mut stages: Vec<&str> = reports.iter().map(|p| p.stage).collect();
    stages.dedup();
    let timed: Vec<&str> = s.timings.iter().map(|t| t.0).collect();
    assert_eq!(stages, timed);
    assert!(reports.iter().all(|p| (0.0..=1.0).contains(&p.fraction)));
    for stage in &timed {
        let last = reports.iter().rev().find(|p| p.stage == *stage).unwrap();
        assert_eq!(last.fraction, 1.0);
    }
}

/// The spurs of a skeleton graph read literally (the module doc of `spurs`): its terminal
/// branches (an endpoint to a vertex of degree 3 or more) and its path components, with
/// no edge in a square, whose vertices all lie in the 1-balls of the voxels around their
/// root (for a path, its deepest vertex, the first from its lower end on ties). Returns the
/// vertices and edges that removing them leaves.
fn literal_pruned(v: &Volume, g: &SkeletonGraph) -> (Vec<[u32; 3]>, Vec<[[u32; 3]; 2]>) {
    let d1 = brute_distance(v);
    // The voxels of S whose cube has the corner p, with their D1.
    let balls = |p: [u32; 3]| -> Vec<([i64; 3], i64)> {
        (0..8)
            .map(|b: u32| std::array::from_fn(|t| p[t] as i64 - ((b >> t) & 1) as i64))
            .filter(|c: &[i64; 3]| v.get(c[0] as isize, c[1] as isize, c[2] as isize))
            .map(|c| {
                (
                    c,
                    d1[v.index(c[0] as usize, c[1] as usize, c[2] as usize)] as i64,
                )
            })
            .collect()
    };
    let depth = |p: [u32; 3]| balls(p).iter().map(|b| b.1).max().unwrap_or(0);
    let mut square_edges = std::collections::HashSet::new();
    for &(c, n) in &g.squares {
        let [u, w] = [0, 1, 2]
            .map(|t| t)
            .into_iter()
            .filter(|&t| t != n as usize)
            .collect::<Vec<_>>()[..]
        else {
            unreachable!()
        };
        let step =
            |p: [u32; 3], t: usize| -> [u32; 3] { std::array::from_fn(|a| p[a] + (a == t) as u32) };
        for (a, b) in [
            (c, step(c, u)),
            (c, step(c, w)),
            (step(c, u), step(step(c, u), w)),
            (step(c, w), step(step(c, w), u)),
        ] {
            square_edges.insert([a, b]);
        }
    }
    let degrees = g.degrees();
    let mut gone_vertices = std::collections::HashSet::new();
    let mut gone_edges = std::collections::HashSet::new();
    for branch in g.branches() {
        let ends = [branch.vertices[0], *branch.vertices.last().unwrap()];
        let (d0, d1_) = (degrees[ends[0] as usize], degrees[ends[1] as usize]);
        let path: Vec<[u32; 3]> = branch
            .vertices
            .iter()
            .map(|&i| g.vertices[i as usize])
            .collect();
        let edges: Vec<[[u32; 3]; 2]> = path
            .windows(2)
            .map(|w| {
                if w[0] < w[1] {
                    [w[0], w[1]]
                } else {
                    [w[1], w[0]]
                }
            })
            .collect();
        if branch.vertices.len() < 2 || edges.iter().any(|e| square_edges.contains(e)) {
            continue;
        }
        let root = match (d0, d1_) {
            (1, d) if d >= 3 => path[path.len() - 1],
            (d, 1) if d >= 3 => path[0],
            (1, 1) => {
                // From the lower end (vertices are numbered in anchor order).
                let mut ordered = path.clone();
                if ends[0] > ends[1] {
                    ordered.reverse();
                }
                let best = ordered.iter().map(|&p| depth(p)).max().unwrap();
                *ordered.iter().find(|&&p| depth(p) == best).unwrap()
            }
            _ => continue,
        };
        let around = balls(root);
        let inside = |p: [u32; 3]| {
            around.iter().any(|&(c, r)| {
                let gap: i64 = (0..3)
                    .map(|t| (p[t] as i64 - 1 - c[t]).max(c[t] - p[t] as i64).max(0))
                    .sum();
                gap < r
            })
        };
        if path.iter().all(|&p| p == root || inside(p)) {
            gone_vertices.extend(path.iter().copied().filter(|&p| p != root));
            gone_edges.extend(edges);
        }
    }
    let vertices = g
        .vertices
        .iter()
        .copied()
        .filter(|p| !gone_vertices.contains(p))
        .collect();
    let edges = g
        .edges
        .iter()
        .map(|&[a, b]| [g.vertices[a as usize], g.vertices[b as usize]])
        .filter(|e| !gone_edges.contains(e))
        .collect();
    (vertices, edges)
}

#[test]
fn pruned_is_one_pass_without_its_literal_spurs() {
    let mut rng = Rng::new(57);
    let mut removed = 0;
    for i in 0..12 {
        let shape = [12 + rng.below(10), 12 + rng.below(10), 10 + rng.below(8)];
        let v = blobby_volume(shape, 1 + i % 3, &mut rng);
        if v.count() == 0 {
            continue;
        }
        let one_pass = curvilinear_skeleton(&v, &options(Variant::OnePass))
            .unwrap()
            .graph();
        let pruned = curvilinear_skeleton(&v, &options(Variant::Pruned))
            .unwrap()
            .graph();
        let (vertices, edges) = literal_pruned(&v, &one_pass);
        let pruned_edges: Vec<[[u32; 3]; 2]> = pruned
            .edges
            .iter()
            .map(|&[a, b]| [pruned.vertices[a as usize], pruned.vertices[b as usize]])
            .collect();
        assert_eq!(pruned.vertices, vertices, "volume {i}");
        assert_eq!(pruned_edges, edges, "volume {i}");
        assert_eq!(pruned.squares, one_pass.squares, "volume {i}");
        removed += one_pass.vertices.len() - pruned.vertices.len();
    }
    // The volumes have spurs to remove, or the test would check nothing.
    assert!(removed > 0);
}

#[test]
fn pruning_keeps_every_true_branch_and_cycle() {
    let opts = options(Variant::Pruned);
    for size in [32, 48] {
        let graph = |v: Volume| curvilinear_skeleton(&v, &opts).unwrap().graph();
        for (name, v, ends, cycles) in [
            ("hand", shapes::hand(size), 5, 0),
            ("tube", shapes::tube(size), 2, 0),
            ("l_corridor", shapes::l_corridor(size), 2, 0),
            ("solid_torus", shapes::solid_torus(size), 0, 1),
            (
                "furnished_room_void",
                shapes::furnished_room_void(size),
                0,
                9,
            ),
        ] {
            let g = graph(v);
            assert_eq!(g.endpoints().len(), ends, "{name}:{size}");
            assert_eq!(g.independent_cycles(), cycles, "{name}:{size}");
        }
    }
}

#[test]
fn pruning_removes_endpoints_of_noise_and_keeps_its_topology() {
    for (fill, seed) in [(0.3, 1), (0.5, 2), (0.65, 3)] {
        let v = shapes::smooth_noise([36, 32, 28], seed, fill);
        let expected = betti(&CubicalComplex::from_volume(&v));
        let ends = |variant| {
            let s = curvilinear_skeleton(&v, &options(variant)).unwrap();
            assert_eq!(betti(&s.complex), expected, "{variant}, fill {fill}");
            s.graph().endpoints().len()
        };
        let (one_pass, pruned) = (ends(Variant::OnePass), ends(Variant::Pruned));
        assert!(
            pruned < one_pass,
            "fill {fill}: {pruned} against {one_pass}"
        );
    }
}
