//! ParDirCollapse (Alg. 1) and its dates (Def. 7-8) against literal references.

mod common;

use common::*;
use skeltrace_skel::{
    betti, par_dir_collapse, CollapseOptions, CubicalComplex, DateSelection, Dates, Volume,
};

fn collapse(x: &mut CubicalComplex, w: &mut CubicalComplex, layers: Option<u32>) -> u32 {
    let options = CollapseOptions {
        layers,
        ..Default::default()
    };
    par_dir_collapse(x, w, &options).layers
}

/// Random small inputs of several kinds and densities, some touching the grid's border.
fn small_volumes(count: usize, seed: u64) -> Vec<Volume> {
    let mut rng = Rng::new(seed);
    (0..count)
        .map(|i| {
            let shape = [4 + rng.below(5), 4 + rng.below(5), 4 + rng.below(4)];
            match i % 3 {
                0 => random_volume(shape, 0.3 + 0.6 * rng.uniform(), &mut rng),
                1 => blobby_volume(shape, 1 + rng.below(3), &mut rng),
                _ => voxel_tree(shape, 10 + rng.below(30), &mut rng),
            }
        })
        .collect()
}

#[test]
fn fast_collapse_equals_the_literal_algorithm() {
    let mut rng = Rng::new(7);
    for (i, v) in small_volumes(36, 1).iter().enumerate() {
        let x0 = CubicalComplex::from_volume(v);
        let w = if i % 2 == 0 {
            CubicalComplex::empty(v.shape())
        } else {
            random_inhibitors(&x0, 0.05, &mut rng)
        };
        for layers in [Some(1), Some(2), Some(3), None] {
            let (mut fast, mut wf) = (x0.clone(), w.clone());
            let naive = x0.clone();
            let ran_fast = collapse(&mut fast, &mut wf, layers);
            let ran_naive = naive_par_dir_collapse(&naive, &w, layers);
            assert_eq!(
                face_set(&fast),
                face_set(&naive),
                "volume {i}, ℓ = {layers:?}"
            );
            assert_eq!(
                ran_fast, ran_naive,
                "layer count, volume {i}, ℓ = {layers:?}"
            );
        }
    }
}

/// Larger grids, over many of the chunks in which the collapse clears the marks of L
/// between layers, and thick enough for many layers: after the first layers only some
/// chunks hold marks, and a mark left over from an earlier layer would enlarge L.
#[test]
fn fast_collapse_equals_the_literal_algorithm_on_larger_grids() {
    let mut rng = Rng::new(19);
    for i in 0..3 {
        let v = blobby_volume([40 + 4 * i, 14, 12], 3, &mut rng);
        let x0 = CubicalComplex::from_volume(&v);
        let w = random_inhibitors(&x0, 0.002, &mut rng);
        let (mut fast, mut wf, naive) = (x0.clone(), w.clone(), x0.clone());
        let ran_fast = collapse(&mut fast, &mut wf, None);
        let ran_naive = naive_par_dir_collapse(&naive, &w, None);
        assert_eq!(face_set(&fast), face_set(&naive), "volume {i}");
        assert_eq!(ran_fast, ran_naive, "layer count, volume {i}");
        assert!(ran_fast >= 3, "volume {i} is too thin: {ran_fast} layers");
    }
}

#[test]
fn recorded_dates_equal_the_literal_definitions() {
    for (i, v) in small_volumes(24, 2).iter().enumerate() {
        let x0 = CubicalComplex::from_volume(v);
        let expected = literal_dates(&x0);
        let dates = Dates::new(&x0, DateSelection::ALL);
        let (mut x, mut w) = (x0.clone(), CubicalComplex::empty(v.shape()));
        let options = CollapseOptions {
            dates: Some(&dates),
            ..Default::default()
        };
        par_dir_collapse(&mut x, &mut w, &options);
        for (face, (birth, death)) in expected {
            assert_eq!(dates.birth(face), birth, "birth of {face:?}, volume {i}");
            assert_eq!(dates.death(face), death, "death of {face:?}, volume {i}");
            let lifespan = death.map(|d| d - birth.unwrap());
            assert_eq!(dates.lifespan(face), lifespan, "lifespan of {face:?}");
        }
    }
}

#[test]
fn edge_dates_alone_equal_all_dates() {
    let v = blobby_volume([14, 12, 10], 2, &mut Rng::new(3));
    let x0 = CubicalComplex::from_volume(&v);
    let run = |selection| {
        let dates = Dates::new(&x0, selection);
        let (mut x, mut w) = (x0.clone(), CubicalComplex::empty(v.shape()));
        let options = CollapseOptions {
            dates: Some(&dates),
            ..Default::default()
        };
        par_dir_collapse(&mut x, &mut w, &options);
        dates
    };
    let (all, edges) = (run(DateSelection::ALL), run(DateSelection::EDGES));
    assert!(edges.heap_bytes() * 8 == all.heap_bytes() * 3);
    for e in x0.faces().filter(|f| f.dim() == 1) {
        assert_eq!(
            (all.birth(e), all.death(e)),
            (edges.birth(e), edges.death(e))
        );
    }
}

#[test]
fn no_free_face_outside_w_remains() {
    let mut rng = Rng::new(11);
    for v in small_volumes(30, 4) {
        let mut x = CubicalComplex::from_volume(&v);
        let mut w = random_inhibitors(&x, 0.1 * rng.uniform(), &mut rng);
        let w_before = face_set(&w);
        collapse(&mut x, &mut w, None);
        for g in x.faces() {
            assert!(
                w.contains(g) || x.free_coface(g).is_none(),
                "{g:?} is still free"
            );
        }
        // Faces of W are never removed.
        assert!(w_before.iter().all(|&f| x.contains(f)));
    }
}

#[test]
fn collapse_preserves_betti_numbers() {
    let mut rng = Rng::new(5);
    for (i, density) in (0..24).map(|i| (i, 0.2 + 0.03 * i as f64)) {
        let shape = [10 + rng.below(10), 10 + rng.below(10), 8 + rng.below(8)];
        let v = if i % 2 == 0 {
            random_volume(shape, density, &mut rng)
        } else {
            blobby_volume(shape, 2, &mut rng)
        };
        let mut x = CubicalComplex::from_volume(&v);
        let before = betti(&x);
        let mut w = if i % 3 == 0 {
            random_inhibitors(&x, 0.02, &mut rng)
        } else {
            CubicalComplex::empty(shape)
        };
        collapse(&mut x, &mut w, None);
        assert_eq!(betti(&x), before, "volume {i}");
        assert_eq!(
            x.euler_characteristic(),
            before.components as i64 - before.cycles as i64 + before.cavities as i64
        );
    }
}

#[test]
fn contractible_shapes_collapse_to_one_vertex() {
    let mut rng = Rng::new(9);
    let mut shapes: Vec<Volume> = (0..12)
        .map(|_| voxel_tree([12, 12, 12], 20 + rng.below(120), &mut rng))
        .collect();
    shapes.push(Volume::from_fn([9, 7, 5], |_, _, _| true).unwrap());
    shapes.push(Volume::from_fn([6, 9, 7], |x, y, z| x > 0 && y > 1 && z < 6).unwrap());
    let r = 6.0f64;
    shapes.push(
        Volume::from_fn([13, 13, 13], |x, y, z| {
            let d = |a: usize| (a as f64 - 6.0).powi(2);
            d(x) + d(y) + d(z) <= r * r
        })
        .unwrap(),
    );
    for (i, v) in shapes.iter().enumerate() {
        let mut x = CubicalComplex::from_volume(v);
        collapse(&mut x, &mut CubicalComplex::empty(v.shape()), None);
        assert_eq!(x.face_counts(), [1, 0, 0, 0], "shape {i}: {x:?}");
    }
}

#[test]
fn result_and_dates_do_not_depend_on_thread_count() {
    let mut rng = Rng::new(13);
    let volumes = [
        blobby_volume([32, 28, 24], 2, &mut rng),
        random_volume([24, 24, 24], 0.6, &mut rng),
    ];
    for v in &volumes {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut x = CubicalComplex::from_volume(v);
                let dates = Dates::new(&x, DateSelection::ALL);
                let mut w = CubicalComplex::empty(v.shape());
                let options = CollapseOptions {
                    dates: Some(&dates),
                    ..Default::default()
                };
                let stats = par_dir_collapse(&mut x, &mut w, &options);
                let x0 = CubicalComplex::from_volume(v);
                let d: Vec<_> = x0
                    .faces()
                    .map(|f| (dates.birth(f), dates.death(f)))
                    .collect();
                (face_set(&x), d, stats)
            })
        };
        assert_eq!(run(1), run(4));
    }
}

/// Death(Ψ(x)) = D1(x) for every voxel (the paper's remark, NOTES §3): it holds exactly on
/// all these inputs (dense and sparse noise, blobs, trees, boxes; ~30 000 voxels).
#[test]
fn cube_death_equals_distance() {
    let mut rng = Rng::new(17);
    for i in 0..40 {
        let shape = [6 + rng.below(10), 6 + rng.below(10), 6 + rng.below(8)];
        let v = match i % 4 {
            0 => random_volume(shape, 0.1 + 0.85 * rng.uniform(), &mut rng),
            1 => blobby_volume(shape, 1 + rng.below(3), &mut rng),
            2 => voxel_tree(shape, 40, &mut rng),
            _ => Volume::from_fn(shape, |x, _, z| x >= i % 3 && z + i % 2 < shape[2]).unwrap(),
        };
        let d1 = brute_distance(&v);
        let mut x = CubicalComplex::from_volume(&v);
        let dates = Dates::new(&x, DateSelection::ALL);
        let options = CollapseOptions {
            dates: Some(&dates),
            ..Default::default()
        };
        par_dir_collapse(&mut x, &mut CubicalComplex::empty(shape), &options);
        for z in 0..shape[2] {
            for y in 0..shape[1] {
                for xx in 0..shape[0] {
                    if v.get(xx as isize, y as isize, z as isize) {
                        let cube = x.face_at([xx as i64, y as i64, z as i64], 7);
                        let d = d1[v.index(xx, y, z)];
                        assert_eq!(
                            dates.death(cube),
                            Some(d),
                            "voxel {:?}, volume {i}",
                            (xx, y, z)
                        );
                    }
                }
            }
        }
    }
}
