//! Betti numbers: known shapes, and the ranks of boundary matrices over GF(2) on random
//! small complexes (not only closures of voxels).

mod common;

use common::*;
use skeltrace_skel::{betti, Betti, CubicalComplex, Face, Volume};
use std::collections::HashMap;

fn betti_of(shape: [usize; 3], inside: impl FnMut(usize, usize, usize) -> bool) -> Betti {
    betti(&CubicalComplex::from_volume(
        &Volume::from_fn(shape, inside).unwrap(),
    ))
}

fn b(components: usize, cycles: usize, cavities: usize) -> Betti {
    Betti {
        components,
        cycles,
        cavities,
    }
}

#[test]
fn known_shapes() {
    assert_eq!(betti_of([1, 1, 1], |_, _, _| true), b(1, 0, 0));
    // Two voxels far apart, and two touching by a vertex only (one component).
    assert_eq!(betti_of([3, 1, 1], |x, _, _| x != 1), b(2, 0, 0));
    assert_eq!(betti_of([2, 2, 2], |x, y, z| x == y && y == z), b(1, 0, 0));
    // A ring of 8 voxels: one tunnel.
    assert_eq!(betti_of([3, 3, 1], |x, y, _| (x, y) != (1, 1)), b(1, 1, 0));
    // A hollow 3×3×3 box: one cavity.
    assert_eq!(
        betti_of([3, 3, 3], |x, y, z| (x, y, z) != (1, 1, 1)),
        b(1, 0, 1)
    );
    // A ring touching the grid's border on every side, and a box of rings (two tunnels).
    assert_eq!(
        betti_of([5, 3, 1], |x, y, _| (x, y) != (1, 1) && (x, y) != (3, 1)),
        b(1, 2, 0)
    );
    // A solid torus-like frame plus a separate hollow box: b = (2, 1, 1).
    assert_eq!(
        betti_of([7, 3, 3], |x, y, z| {
            (x < 3 && z == 0 && (x, y) != (1, 1)) || (x >= 4 && (x, y, z) != (5, 1, 1))
        }),
        b(2, 1, 1)
    );
    assert_eq!(betti(&CubicalComplex::empty([2, 2, 2])), b(0, 0, 0));
}

#[test]
fn hand_built_lower_dimensional_complexes() {
    let c = CubicalComplex::empty([3, 3, 3]);
    // The boundary of one square: four edges, a cycle.
    let square = c.face_at([1, 1, 1], 3);
    c.insert_closure(square);
    c.remove(square);
    assert_eq!(betti(&c), b(1, 1, 0));
    // The six squares of a cube without the cube: a sphere.
    let c = CubicalComplex::empty([3, 3, 3]);
    let cube = c.face_at([1, 1, 1], 7);
    c.insert_closure(cube);
    c.remove(cube);
    assert_eq!(betti(&c), b(1, 0, 1));
    // An isolated vertex and an isolated edge.
    let c = CubicalComplex::empty([3, 3, 3]);
    c.insert(c.face_at([0, 0, 0], 0));
    c.insert_closure(c.face_at([2, 2, 2], 4));
    assert_eq!(betti(&c), b(2, 0, 0));
}

/// Betti numbers over GF(2) from the ranks of the boundary matrices:
/// b_k = n_k − rank ∂_k − rank ∂_{k+1}.
fn betti_by_ranks(c: &CubicalComplex) -> Betti {
    let faces: Vec<Face> = c.faces().collect();
    let mut by_dim: [Vec<Face>; 4] = Default::default();
    for &f in &faces {
        by_dim[f.dim() as usize].push(f);
    }
    let index: Vec<HashMap<Face, usize>> = by_dim
        .iter()
        .map(|fs| fs.iter().enumerate().map(|(i, &f)| (f, i)).collect())
        .collect();
    // rank[k] = rank of ∂_k : C_k → C_{k−1}, k = 1..3.
    let mut rank = [0usize; 5];
    for k in 1..4 {
        let rows: Vec<Vec<u64>> = by_dim[k]
            .iter()
            .map(|&f| {
                let mut row = vec![0u64; by_dim[k - 1].len().div_ceil(64)];
                for (g, _, _) in c.facets_of(f) {
                    let j = index[k - 1][&g];
                    row[j / 64] ^= 1 << (j % 64);
                }
                row
            })
            .collect();
        rank[k] = gf2_rank(rows);
    }
    let n = |k: usize| by_dim[k].len();
    Betti {
        components: n(0) - rank[1],
        cycles: n(1) - rank[1] - rank[2],
        cavities: n(2) - rank[2] - rank[3],
    }
}

fn gf2_rank(mut rows: Vec<Vec<u64>>) -> usize {
    let mut rank = 0;
    let width = rows.first().map_or(0, |r| r.len() * 64);
    for col in 0..width {
        let Some(p) = (rank..rows.len()).find(|&r| rows[r][col / 64] >> (col % 64) & 1 == 1) else {
            continue;
        };
        rows.swap(rank, p);
        let pivot = rows[rank].clone();
        for (r, row) in rows.iter_mut().enumerate() {
            if r != rank && row[col / 64] >> (col % 64) & 1 == 1 {
                row.iter_mut().zip(&pivot).for_each(|(a, b)| *a ^= b);
            }
        }
        rank += 1;
    }
    rank
}

#[test]
fn betti_equals_boundary_ranks_on_random_complexes() {
    let mut rng = Rng::new(21);
    for i in 0..60 {
        let shape = [2 + rng.below(3), 2 + rng.below(3), 1 + rng.below(3)];
        let c = CubicalComplex::empty(shape);
        // Closure of random faces of every dimension, so squares and edges appear without
        // their cubes; anchors from 0 to shape keep faces inside the grid's closure.
        let density = 0.05 + 0.5 * rng.uniform();
        for z in 0..=shape[2] as i64 {
            for y in 0..=shape[1] as i64 {
                for x in 0..=shape[0] as i64 {
                    for mask in 0..8u8 {
                        let fits =
                            (0..3).all(|t| mask & (1 << t) == 0 || [x, y, z][t] < shape[t] as i64);
                        if fits && rng.uniform() < density / (1 + mask.count_ones()) as f64 {
                            c.insert_closure(c.face_at([x, y, z], mask));
                        }
                    }
                }
            }
        }
        assert_eq!(betti(&c), betti_by_ranks(&c), "complex {i}: {c:?}");
    }
}

#[test]
fn betti_equals_boundary_ranks_on_random_volumes() {
    let mut rng = Rng::new(22);
    for i in 0..30 {
        let shape = [2 + rng.below(4), 2 + rng.below(4), 1 + rng.below(4)];
        let v = random_volume(shape, 0.3 + 0.5 * rng.uniform(), &mut rng);
        let c = CubicalComplex::from_volume(&v);
        assert_eq!(betti(&c), betti_by_ranks(&c), "volume {i}");
    }
}
