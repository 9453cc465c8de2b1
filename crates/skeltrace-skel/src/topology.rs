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

/// Number of connected components of the complement of the complex, unbounded one included.
fn complement_components(complex: &CubicalComplex) -> usize {
    // Cubes anchored at padded coordinates 0..dims-1; those on the rim are padding.
    let dims = [0, 1, 2].map(|t| {
        let next = if t < 2 {
            complex.stride(t + 1)
        } else {
            complex.grid_len()
        };
        next / complex.stride(t)
    });
    let n = complex.grid_len();
    let absent = |anchor: usize| complex.bits(anchor) & (1 << 7) == 0;
    let mut sets = DisjointSets::new(n);
    for anchor in 0..n {
        if !absent(anchor) {
            continue;
        }
        let coords = [
            anchor % dims[0],
            (anchor / dims[0]) % dims[1],
            anchor / (dims[0] * dims[1]),
        ];
        for t in 0..3 {
            if coords[t] + 2 >= dims[t] {
                continue;
            }
            let next = anchor + complex.stride(t);
            let shared = Face {
                anchor: next,
                mask: square_mask(t),
            };
            if absent(next) && !complex.contains(shared) {
                sets.union(anchor, next);
            }
        }
    }
    // Only absent cubes of the cube grid count as elements.
    (0..n)
        .filter(|&a| {
            let inside = (0..3).all(|t| {
                let c = (a / complex.stride(t)) % dims[t];
                c + 1 < dims[t]
            });
            inside && absent(a) && sets.find(a) == a
        })
        .count()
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
