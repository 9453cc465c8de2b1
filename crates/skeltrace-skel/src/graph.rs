//! The skeleton read as a graph (paper, Sec. 5.2; NOTES §6): nodes are the 0-faces and edges
//! the 1-faces of the complex, in voxel-corner coordinates, plus the squares and cubes left.
//!
//! Vertex `(i, j, k)` is the corner shared by voxels `(i−1..i, j−1..j, k−1..k)`, i.e. the
//! lowest corner of voxel `(i, j, k)`: coordinate `t` ranges over `0..=shape[t]` and indexes
//! the volume's axis `t` directly.

use crate::complex::{mask_axis, CubicalComplex};

/// A skeleton as a graph: the 0- and 1-faces of a cubical complex, with the 2- and 3-faces
/// that remain listed or counted (a curvilinear skeleton has none).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkeletonGraph {
    /// Shape `[X, Y, Z]` of the volume the skeleton was computed on.
    pub shape: [usize; 3],
    /// The 0-faces in voxel-corner coordinates, sorted z-slowest then y then x (the order of
    /// the complex's anchors).
    pub vertices: Vec<[u32; 3]>,
    /// The 1-faces as pairs of vertex indices `[a, b]` with `a < b`, each edge once, sorted.
    pub edges: Vec<[u32; 2]>,
    /// The 2-faces left: anchor (lowest) corner and the axis normal to the square (0, 1, 2),
    /// in anchor order.
    pub squares: Vec<([u32; 3], u8)>,
    /// Number of 3-faces (cubes) left.
    pub cubes: usize,
}

/// A branch of the skeleton: a polyline of vertex indices between two nodes (endpoints or
/// junctions, [`SkeletonGraph::branches`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Branch {
    /// Consecutive vertices, joined by edges of the graph. A closed loop without node starts
    /// and ends at the same vertex; an isolated vertex is a branch of one vertex.
    pub vertices: Vec<u32>,
}

impl SkeletonGraph {
    /// Reads the faces of a complex as a graph. Deterministic: vertices come in the order of
    /// the complex's anchors, edges and squares sorted.
    pub fn from_complex(complex: &CubicalComplex) -> Self {
        let mut anchors = Vec::new();
        let mut vertices = Vec::new();
        let mut squares = Vec::new();
        let mut cubes = 0;
        let mut edge_faces = Vec::new();
        for face in complex.faces() {
            let corner = complex.corner(face).map(|c| c as u32);
            match face.dim() {
                0 => {
                    anchors.push(face.anchor);
                    vertices.push(corner);
                }
                1 => edge_faces.push(face),
                2 => squares.push((corner, mask_axis(face.mask) as u8)),
                _ => cubes += 1,
            }
        }
        // The vertices of a complex are sorted by anchor: find them by binary search.
        let vertex = |anchor: usize| {
            anchors
                .binary_search(&anchor)
                .expect("a complex contains the vertices of its edges") as u32
        };
        let mut edges: Vec<[u32; 2]> = edge_faces
            .iter()
            .map(|e| {
                let far = e.anchor + complex.stride(mask_axis(e.mask));
                [vertex(e.anchor), vertex(far)]
            })
            .collect();
        edges.sort_unstable();
        Self {
            shape: complex.shape(),
            vertices,
            edges,
            squares,
            cubes,
        }
    }

    /// Degree of each vertex: the number of edges that contain it.
    pub fn degrees(&self) -> Vec<u32> {
        let mut degree = vec![0u32; self.vertices.len()];
        for &[a, b] in &self.edges {
            degree[a as usize] += 1;
            degree[b as usize] += 1;
        }
        degree
    }

    /// Indices of the endpoints: vertices of degree 1.
    pub fn endpoints(&self) -> Vec<u32> {
        self.vertices_where(|d| d == 1)
    }

    /// Indices of the junctions: vertices of degree 3 or more.
    pub fn junctions(&self) -> Vec<u32> {
        self.vertices_where(|d| d >= 3)
    }

    fn vertices_where(&self, keep: impl Fn(u32) -> bool) -> Vec<u32> {
        self.degrees()
            .into_iter()
            .enumerate()
            .filter(|&(_, d)| keep(d))
            .map(|(v, _)| v as u32)
            .collect()
    }

    /// The branches: the polylines that join nodes (vertices of degree ≠ 2) through vertices
    /// of degree 2. Every edge lies in exactly one branch. A cycle of degree-2 vertices is one
    /// branch that starts and ends at its smallest vertex; an isolated vertex is a branch of
    /// one vertex. Branches come in a deterministic order: by starting node, then by the
    /// order of the edges at that node.
    pub fn branches(&self) -> Vec<Branch> {
        let adjacency = Adjacency::new(self.vertices.len(), &self.edges);
        let mut used = vec![false; self.edges.len()];
        let mut branches = Vec::new();
        let is_node = |v: usize| adjacency.degree(v) != 2;
        for v in (0..self.vertices.len()).filter(|&v| is_node(v)) {
            if adjacency.degree(v) == 0 {
                branches.push(Branch {
                    vertices: vec![v as u32],
                });
            }
            for &(w, e) in adjacency.neighbours(v) {
                if !used[e as usize] {
                    branches.push(adjacency.walk(v, w, e, &mut used, &is_node));
                }
            }
        }
        // What is left are cycles made only of degree-2 vertices.
        for v in 0..self.vertices.len() {
            if let Some(&(w, e)) = adjacency.neighbours(v).first() {
                if !used[e as usize] {
                    branches.push(adjacency.walk(v, w, e, &mut used, &|u| u == v));
                }
            }
        }
        branches
    }

    /// The connected components, each as its sorted vertex indices; components are ordered
    /// by their smallest vertex.
    pub fn components(&self) -> Vec<Vec<u32>> {
        let n = self.vertices.len();
        let mut parent: Vec<u32> = (0..n as u32).collect();
        fn root(parent: &mut [u32], mut v: u32) -> u32 {
            while parent[v as usize] != v {
                // Path halving keeps the trees shallow.
                parent[v as usize] = parent[parent[v as usize] as usize];
                v = parent[v as usize];
            }
            v
        }
        for &[a, b] in &self.edges {
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            // Keep the smaller index as the root, so roots are the components' minima.
            parent[ra.max(rb) as usize] = ra.min(rb);
        }
        let mut index = vec![u32::MAX; n];
        let mut components: Vec<Vec<u32>> = Vec::new();
        for v in 0..n as u32 {
            let r = root(&mut parent, v) as usize;
            if index[r] == u32::MAX {
                index[r] = components.len() as u32;
                components.push(Vec::new());
            }
            components[index[r] as usize].push(v);
        }
        components
    }

    /// Number of independent cycles of the graph (its cycle rank E − V + C). Squares are not
    /// taken into account: a square's boundary counts as a cycle.
    pub fn independent_cycles(&self) -> usize {
        self.edges.len() + self.components().len() - self.vertices.len()
    }
}

/// Compressed adjacency lists: for each vertex, its `(neighbour, edge index)` pairs in edge
/// order.
struct Adjacency {
    offsets: Vec<usize>,
    pairs: Vec<(u32, u32)>,
}

impl Adjacency {
    fn new(vertices: usize, edges: &[[u32; 2]]) -> Self {
        let mut offsets = vec![0usize; vertices + 1];
        for &[a, b] in edges {
            offsets[a as usize + 1] += 1;
            offsets[b as usize + 1] += 1;
        }
        for v in 0..vertices {
            offsets[v + 1] += offsets[v];
        }
        let mut fill = offsets.clone();
        let mut pairs = vec![(0, 0); 2 * edges.len()];
        for (e, &[a, b]) in edges.iter().enumerate() {
            for (from, to) in [(a, b), (b, a)] {
                pairs[fill[from as usize]] = (to, e as u32);
                fill[from as usize] += 1;
            }
        }
        Self { offsets, pairs }
    }

    fn degree(&self, v: usize) -> usize {
        self.offsets[v + 1] - self.offsets[v]
    }

    fn neighbours(&self, v: usize) -> &[(u32, u32)] {
        &self.pairs[self.offsets[v]..self.offsets[v + 1]]
    }

    /// Follows the path that leaves `start` through edge `first` (to `next`), marking edges
    /// used, until it reaches a vertex where `stop` holds.
    fn walk(
        &self,
        start: usize,
        mut next: u32,
        first: u32,
        used: &mut [bool],
        stop: &dyn Fn(usize) -> bool,
    ) -> Branch {
        used[first as usize] = true;
        let mut vertices = vec![start as u32, next];
        while !stop(next as usize) {
            // `next` has degree 2: leave it by its other, unused edge.
            let &(w, e) = self
                .neighbours(next as usize)
                .iter()
                .find(|&&(_, e)| !used[e as usize])
                .expect("a degree-2 vertex inside a branch has one unused edge");
            used[e as usize] = true;
            vertices.push(w);
            next = w;
        }
        Branch { vertices }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Volume;
    use proptest::prelude::*;
    use std::collections::{BTreeSet, HashSet};

    /// A complex made of random edges (with their vertices), a few random squares, and
    /// sometimes isolated vertices, on a small grid.
    fn complexes() -> impl Strategy<Value = CubicalComplex> {
        let shape = [4usize, 4, 3];
        let face = (0i64..=4, 0i64..=4, 0i64..=3, 0u8..8);
        proptest::collection::vec(face, 0..60).prop_map(move |faces| {
            let c = CubicalComplex::empty(shape);
            for (x, y, z, kind) in faces {
                // Mostly edges (kinds 0-5), some vertices (6) and squares (7).
                let mask = match kind {
                    0 | 1 => 1,
                    2 | 3 => 2,
                    4 | 5 => 4,
                    6 => 0,
                    _ => 3,
                };
                let spans = |t: u8| i64::from(mask >> t & 1);
                if x + spans(0) <= 4 && y + spans(1) <= 4 && z + spans(2) <= 3 {
                    c.insert_closure(c.face_at([x, y, z], mask));
                }
            }
            c
        })
    }

    /// Components by flood fill over the complex itself, independent of the graph.
    fn complex_components(c: &CubicalComplex) -> usize {
        let vertices: Vec<_> = c.faces().filter(|f| f.dim() == 0).collect();
        let mut seen = HashSet::new();
        let mut count = 0;
        for &v in &vertices {
            if !seen.insert(v) {
                continue;
            }
            count += 1;
            let mut stack = vec![v];
            while let Some(u) = stack.pop() {
                for (edge, t, upper) in c.cofaces_of(u) {
                    if !c.contains(edge) {
                        continue;
                    }
                    let mut w = edge;
                    w.mask = 0;
                    if !upper {
                        w.anchor += c.stride(t);
                    }
                    if seen.insert(w) {
                        stack.push(w);
                    }
                }
            }
        }
        count
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]

        #[test]
        fn graph_describes_the_complex(c in complexes()) {
            let g = SkeletonGraph::from_complex(&c);
            let [v, e, s, cubes] = c.face_counts();
            prop_assert_eq!((g.vertices.len(), g.edges.len(), g.squares.len(), g.cubes), (v, e, s, cubes));
            // Edges join vertices at L1 distance 1, and are sorted and distinct.
            for &[a, b] in &g.edges {
                prop_assert!(a < b);
                let (p, q) = (g.vertices[a as usize], g.vertices[b as usize]);
                let d: u32 = (0..3).map(|t| p[t].abs_diff(q[t])).sum();
                prop_assert_eq!(d, 1);
            }
            prop_assert!(g.edges.windows(2).all(|w| w[0] < w[1]));
            // Handshake lemma.
            let degrees = g.degrees();
            prop_assert_eq!(degrees.iter().sum::<u32>() as usize, 2 * g.edges.len());
            // Components agree with a flood fill of the complex.
            prop_assert_eq!(g.components().len(), complex_components(&c));
            // Without squares, the complex is a graph: χ = V − E = C − cycles.
            if s == 0 {
                prop_assert_eq!(
                    c.euler_characteristic(),
                    g.components().len() as i64 - g.independent_cycles() as i64
                );
            }
        }

        #[test]
        fn branches_partition_the_edges(c in complexes()) {
            let g = SkeletonGraph::from_complex(&c);
            let degrees = g.degrees();
            let edge_set: HashSet<[u32; 2]> = g.edges.iter().copied().collect();
            let mut covered = Vec::new();
            let mut in_branch = BTreeSet::new();
            for b in g.branches() {
                let vs = &b.vertices;
                prop_assert!(!vs.is_empty());
                in_branch.extend(vs.iter().copied());
                for w in vs.windows(2) {
                    let e = [w[0].min(w[1]), w[0].max(w[1])];
                    prop_assert!(edge_set.contains(&e));
                    covered.push(e);
                }
                // Inner vertices have degree 2.
                for &v in vs.iter().skip(1).take(vs.len().saturating_sub(2)) {
                    prop_assert_eq!(degrees[v as usize], 2);
                }
                let (first, last) = (vs[0] as usize, vs[vs.len() - 1] as usize);
                if vs.len() == 1 {
                    prop_assert_eq!(degrees[first], 0);
                } else if first == last && degrees[first] == 2 {
                    // A loop without node: every vertex has degree 2.
                    prop_assert!(vs.iter().all(|&v| degrees[v as usize] == 2));
                } else {
                    prop_assert!(degrees[first] != 2 && degrees[last] != 2);
                }
            }
            covered.sort_unstable();
            prop_assert_eq!(covered, g.edges.clone());
            prop_assert_eq!(in_branch.len(), g.vertices.len());
        }

        #[test]
        fn endpoints_and_junctions_are_read_from_degrees(c in complexes()) {
            let g = SkeletonGraph::from_complex(&c);
            let degrees = g.degrees();
            for v in g.endpoints() {
                prop_assert_eq!(degrees[v as usize], 1);
            }
            for v in g.junctions() {
                prop_assert!(degrees[v as usize] >= 3);
            }
            let others = degrees.iter().filter(|&&d| d == 0 || d == 2).count();
            prop_assert_eq!(g.endpoints().len() + g.junctions().len() + others, g.vertices.len());
        }
    }

    /// The boundary of a 2×2 square, and the same with a tail: a loop without node is one
    /// closed branch; with a junction it is a branch from the junction to itself.
    #[test]
    fn loops_are_closed_branches() {
        let c = CubicalComplex::empty([3, 3, 1]);
        for (corner, mask) in [
            ([0, 0, 0], 1),
            ([1, 0, 0], 1),
            ([0, 2, 0], 1),
            ([1, 2, 0], 1),
            ([0, 0, 0], 2),
            ([0, 1, 0], 2),
            ([2, 0, 0], 2),
            ([2, 1, 0], 2),
        ] {
            c.insert_closure(c.face_at(corner, mask));
        }
        let g = SkeletonGraph::from_complex(&c);
        let loops = g.branches();
        assert_eq!(loops.len(), 1);
        let vs = &loops[0].vertices;
        assert_eq!((vs.len(), vs[0], vs[8]), (9, 0, 0));
        assert_eq!(g.independent_cycles(), 1);

        c.insert_closure(c.face_at([2, 1, 0], 1));
        let g = SkeletonGraph::from_complex(&c);
        let junction = g.junctions();
        assert_eq!(junction.len(), 1);
        let mut lengths: Vec<_> = g
            .branches()
            .iter()
            .map(|b| {
                let vs = &b.vertices;
                assert!(vs[0] == junction[0] || vs[vs.len() - 1] == junction[0]);
                vs.len()
            })
            .collect();
        lengths.sort_unstable();
        assert_eq!(lengths, [2, 9]);
    }

    #[test]
    fn vertices_are_voxel_corners() {
        let v = Volume::from_fn([3, 2, 2], |x, y, z| (x, y, z) == (2, 1, 1)).unwrap();
        let g = SkeletonGraph::from_complex(&CubicalComplex::from_volume(&v));
        assert_eq!(g.vertices.len(), 8);
        for p in &g.vertices {
            assert!((2..=3).contains(&p[0]) && (1..=2).contains(&p[1]) && (1..=2).contains(&p[2]));
        }
        assert_eq!(g.cubes, 1);
        assert_eq!(g.squares.len(), 6);
        assert_eq!(g.independent_cycles(), 12 + 1 - 8);
    }
}
