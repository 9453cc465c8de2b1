//! Betti numbers of a cubical complex, computed without the thinning code.
//!
//! Collapses preserve homotopy type (Def. 3), so the skeleton must have the Betti numbers of
//! Ψ̂(S). They are computed here from three independent counts:
//! - b0: connected components of the complex; every face contains a vertex and the
//!   vertices of a face are joined by its edges, so these are the components of the graph
//!   of vertices and edges;
//! - b2: by Alexander duality in R³, the components of the complement minus one. The
//!   complement is made of the absent cubes of the padded grid (the padding is the unbounded
//!   component), two of them connected when the square they share is absent: an absent
//!   face has only absent cofaces, so lower-dimensional contacts add no connection;
//! - b1 from the Euler characteristic χ = V − E + F − C = b0 − b1 + b2.

use crate::complex::{square_mask, CubicalComplex, Face};

/// The Betti numbers (b0, b1, b2) of a complex of R³.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Betti {
    /// b0: number of connected components.
    pub components: usize,
    /// b1: number of independent cycles (tunnels, handles).
    pub cycles: usize,
    /// b2: number of cavities (bounded components of the complement).
    pub cavities: usize,
}

/// Betti numbers of `complex` (see the module documentation for the method).
pub fn betti(complex: &CubicalComplex) -> Betti {
    let components = components(complex);
    let [v, e, s, c] = complex.face_counts();
    // A complex with no square has no 2-cycle: skip the complement scan.
    let cavities = if s == 0 {
        0
    } else {
        complement_components(complex) - 1
    };
    let chi = v as i64 - e as i64 + s as i64 - c as i64;
    let cycles = components as i64 + cavities as i64 - chi;
    debug_assert!(cycles >= 0, "Euler characteristic inconsistent with b0, b2");
    Betti {
        components,
        cycles: cycles as usize,
        cavities,
    }
}

/// Number of connected components of the complex (b0).
pub fn components(complex: &CubicalComplex) -> usize {
    let vertices: Vec<usize> = (0..complex.grid_len())
        .filter(|&a| complex.bits(a) & 1 != 0)
        .collect();
    let mut sets = DisjointSets::new(vertices.len());
    let index = |anchor: usize| vertices.binary_search(&anchor).expect("closed complex");
    for (i, &anchor) in vertices.iter().enumerate() {
        for t in 0..3 {
            if complex.contains(Face {
                anchor,
                mask: 1 << t,
            }) {
                sets.union(i, index(anchor + complex.stride(t)));
            }
        }
    }
    sets.count()
}

/// A run `[start, end)` of absent cubes along x in one row of the cube grid.
type Run = (u32, u32);

/// Number of connected components of the complement of the complex, unbounded one included.
///
/// The complement is the graph of absent cubes joined through absent squares. Its maximal
/// runs along x (absent cubes not separated by a present square) are connected, so they are
/// contracted first, one z plane per task; the union-find then runs on the runs, joining
/// two runs of neighbouring rows when some cube of their overlap sees the other through an
/// absent square. That is a few elements per row instead of one per cube.
fn complement_components(complex: &CubicalComplex) -> usize {
    use rayon::prelude::*;
    let strides = [0, 1, 2].map(|t| complex.stride(t));
    // Cubes anchored at padded coordinates 0..dims-1; those on the rim are padding.
    let dims = [
        strides[1],
        strides[2] / strides[1],
        complex.grid_len() / strides[2],
    ];
    let cubes = dims.map(|d| d - 1);
    let row_anchor = |y: usize, z: usize| y * strides[1] + z * strides[2];
    // Runs [start, end) of each row (y, z), rows in z-major order, and where each row begins.
    let planes: Vec<(Vec<Run>, Vec<u32>)> = (0..cubes[2])
        .into_par_iter()
        .map(|z| {
            let mut runs = Vec::new();
            let mut ends = Vec::with_capacity(cubes[1]);
            for y in 0..cubes[1] {
                absent_runs(complex, row_anchor(y, z), cubes[0], &mut runs);
                ends.push(runs.len() as u32);
            }
            (runs, ends)
        })
        .collect();
    let mut runs = Vec::new();
    let mut row_start = vec![0u32];
    for (plane_runs, ends) in planes {
        let base = runs.len() as u32;
        row_start.extend(ends.iter().map(|&e| base + e));
        runs.extend(plane_runs);
    }
    let mut sets = DisjointSets::new(runs.len());
    let row_runs = |row: usize| row_start[row] as usize..row_start[row + 1] as usize;
    for z in 0..cubes[2] {
        for y in 0..cubes[1] {
            let row = z * cubes[1] + y;
            // The next row along y (t = 1) and along z (t = 2), if inside the cube grid.
            let next = [
                (1, y + 1 < cubes[1], row + 1),
                (2, z + 1 < cubes[2], row + cubes[1]),
            ];
            for (t, inside, other) in next {
                if !inside {
                    continue;
                }
                let anchor = row_anchor(y, z) + strides[t];
                let (mut i, mut j) = (row_runs(row), row_runs(other));
                let (mut a, mut b) = (i.next(), j.next());
                while let (Some(ra), Some(rb)) = (a, b) {
                    let ((sa, ea), (sb, eb)) = (runs[ra], runs[rb]);
                    let (lo, hi) = (sa.max(sb), ea.min(eb));
                    let open = (lo..hi).any(|x| {
                        !complex.contains(Face {
                            anchor: anchor + x as usize,
                            mask: square_mask(t),
                        })
                    });
                    if open {
                        sets.union(ra, rb);
                    }
                    if ea <= eb {
                        a = i.next();
                    }
                    if eb <= ea {
                        b = j.next();
                    }
                }
            }
        }
    }
    sets.count()
}

/// Appends to `runs` the maximal runs `[start, end)` of absent cubes of the row of `len`
/// cubes starting at `anchor`, split where a cube is present or a square normal to x
/// separates two absent cubes.
fn absent_runs(complex: &CubicalComplex, anchor: usize, len: usize, runs: &mut Vec<Run>) {
    let mut start = None;
    for x in 0..len {
        let bits = complex.bits(anchor + x);
        let cube_absent = bits & (1 << 7) == 0;
        let wall = bits & (1 << square_mask(0)) != 0;
        if let Some(s) = start {
            if !cube_absent || wall {
                runs.push((s, x as u32));
                start = None;
            }
        }
        if cube_absent && start.is_none() {
            start = Some(x as u32);
        }
    }
    if let Some(s) = start {
        runs.push((s, len as u32));
    }
}

/// Union-find with path halving; the smaller index becomes the root (deterministic).
struct DisjointSets {
    parent: Vec<u32>,
}

impl DisjointSets {
    fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
        }
    }

    fn find(&mut self, mut i: usize) -> usize {
        while self.parent[i] as usize != i {
            let grand = self.parent[self.parent[i] as usize];
            self.parent[i] = grand;
            i = grand as usize;
        }
        i
    }

    fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        let (lo, hi) = (ra.min(rb), ra.max(rb));
        self.parent[hi] = lo as u32;
    }

    fn count(&mut self) -> usize {
        (0..self.parent.len())
            .filter(|&i| self.find(i) == i)
            .count()
    }
}
