//! Spurs: terminal branches of a skeleton that end inside the object's thickness at their
//! root, and their removal ([`Variant::Pruned`](crate::Variant::Pruned)).
//!
//! A terminal branch is a path of edges from an endpoint (a vertex in one edge) through
//! vertices in two edges to its root, the first vertex in three edges or more, with no
//! square containing any of its edges. The 1-ball of a voxel c of S is the set of voxels y
//! with d1(y, c) < D1(c) (Sec. 4.2); it lies inside S, D1 being the distance to the
//! complement, and its complex is the closure of their cubes. A terminal branch is a spur
//! when all its vertices lie in the union of the balls of the voxels whose cube contains
//! its root: the branch then describes no part of the shape that its root does not already
//! reach, and its end lies inside the object's thickness. A true branch leaves those
//! balls: a finger of a hand reaches far beyond the palm's radius, a corridor's leg far
//! beyond the corner's. Cycles have no endpoint, so the loops of tunnels are never touched.
//!
//! A component that is a single path (two endpoints, no root) is treated the same way with
//! its deepest vertex as root (the largest D^cc, the first from its lower end on ties): when
//! the whole path lies in that vertex's balls, the component is a blob and its skeleton a
//! point. A corridor or a tube, longer than wide, keeps its path.
//!
//! Removing a spur removes its edges and its vertices but the root: a sequence of
//! collapses of free pairs (the tip with its edge, then the next vertex, now a tip, with
//! the next edge), so the topology is kept exactly. All branches are judged on the skeleton
//! before any is removed, so the result does not depend on their order, and the removal is
//! not repeated: a root that becomes an endpoint is the end of a branch that was kept.

use crate::complex::{CubicalComplex, Face};
use rayon::prelude::*;

/// Removes every spur of `x` (see the module's doc), `depth(a)` being D1 of the voxel whose
/// cube is anchored at grid point `a` (0 outside S). Returns the number of spurs removed.
pub(crate) fn remove_spurs(x: &CubicalComplex, depth: impl Fn(usize) -> i64 + Sync) -> usize {
    // The endpoints first: a few per thousand grid points, and rayon's collection of
    // results costs more per split than the test of a point.
    let tips: Vec<Face> = (0..x.grid_len())
        .into_par_iter()
        .with_min_len(1 << 12)
        .map(|anchor| Face { anchor, mask: 0 })
        .filter(|&v| x.contains(v) && only_edge(x, v).is_some())
        .collect();
    let spurs: Vec<Vec<Face>> = tips
        .par_iter()
        .filter_map(|&tip| spur_from(x, tip, &depth))
        .collect();
    for face in spurs.iter().flatten() {
        x.remove(*face);
    }
    spurs.len()
}

/// The faces to remove of the terminal branch that ends at `tip`, if `tip` is an endpoint
/// and the branch is a spur: its edges and vertices, its root excepted.
fn spur_from(x: &CubicalComplex, tip: Face, depth: &impl Fn(usize) -> i64) -> Option<Vec<Face>> {
    let (mut edge, mut vertex) = only_edge(x, tip)?;
    let mut branch = vec![tip, edge];
    let rooted = loop {
        if x.cofaces_of(edge).any(|(square, _, _)| x.contains(square)) {
            return None;
        }
        let mut others = edges_at(x, vertex).filter(|&(e, _)| e != edge);
        match (others.next(), others.next()) {
            // The root: three edges or more.
            (Some(_), Some(_)) => break true,
            // The other end is an endpoint: a path component, judged from its lower end.
            (None, _) if vertex.anchor < tip.anchor => return None,
            (None, _) => break false,
            (Some(next), None) => {
                branch.push(vertex);
                branch.push(next.0);
                (edge, vertex) = next;
            }
        }
    };
    let root = if rooted {
        vertex
    } else {
        branch.push(vertex);
        let vertices = branch.iter().filter(|f| f.mask == 0);
        // The deepest vertex, the first one on ties (max_by_key keeps the last).
        *vertices
            .rev()
            .max_by_key(|v| vertex_depth(x, **v, depth))
            .expect("a path has vertices")
    };
    let balls = root_balls(x, root, depth);
    let inside = |v: &Face| {
        let p = x.corner(*v);
        balls.iter().any(|&(c, r)| {
            // d1 from the voxel c to the nearest voxel whose cube has p as a corner.
            let gap: i64 = (0..3)
                .map(|t| (p[t] - 1 - c[t]).max(c[t] - p[t]).max(0))
                .sum();
            gap < r
        })
    };
    branch.retain(|f| *f != root);
    branch
        .iter()
        .filter(|f| f.mask == 0)
        .all(inside)
        .then_some(branch)
}

/// The voxels of S whose cube contains the vertex `v`: their corners and D1.
fn root_balls(x: &CubicalComplex, v: Face, depth: &impl Fn(usize) -> i64) -> Vec<([i64; 3], i64)> {
    let corner = x.corner(v);
    (0..8usize)
        .filter_map(|below| {
            let offset: usize = (0..3)
                .filter(|t| below & (1 << t) != 0)
                .map(|t| x.stride(t))
                .sum();
            let r = depth(v.anchor - offset);
            let c = std::array::from_fn(|t| corner[t] - ((below >> t) & 1) as i64);
            (r > 0).then_some((c, r))
        })
        .collect()
}

/// D^cc of the vertex `v`: the largest D1 of the voxels whose cube contains it.
fn vertex_depth(x: &CubicalComplex, v: Face, depth: &impl Fn(usize) -> i64) -> i64 {
    root_balls(x, v, depth)
        .iter()
        .map(|&(_, r)| r)
        .max()
        .unwrap_or(0)
}

/// The edges of `x` containing the vertex `v`, each with its other vertex.
fn edges_at(x: &CubicalComplex, v: Face) -> impl Iterator<Item = (Face, Face)> + '_ {
    x.cofaces_of(v)
        .filter(|&(edge, _, _)| x.contains(edge))
        .map(move |(edge, t, upper)| {
            // `v` is the upper end of the edge when `upper`, so the other end is below.
            let anchor = if upper {
                v.anchor - x.stride(t)
            } else {
                v.anchor + x.stride(t)
            };
            (edge, Face { anchor, mask: 0 })
        })
}

/// The edge containing `v` and its other vertex, if `v` lies in exactly one edge.
fn only_edge(x: &CubicalComplex, v: Face) -> Option<(Face, Face)> {
    let mut edges = edges_at(x, v);
    match (edges.next(), edges.next()) {
        (Some(only), None) => Some(only),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A complex made of the closures of the edges given as (corner, axis).
    fn curve(shape: [usize; 3], edges: &[([i64; 3], usize)]) -> CubicalComplex {
        let x = CubicalComplex::empty(shape);
        for &(corner, axis) in edges {
            x.insert_closure(x.face_at(corner, 1 << axis));
        }
        x
    }

    /// A star: a long branch along x and two short ones along y from the root (10, 5, 5).
    fn star() -> Vec<([i64; 3], usize)> {
        let mut edges: Vec<_> = (0..10).map(|i| ([i, 5, 5], 0)).collect();
        edges.extend((5..8).map(|j| ([10, j, 5], 1)));
        edges.extend((2..5).map(|j| ([10, j, 5], 1)));
        edges
    }

    /// D1 = `r` for the voxel anchored at `corner`, the only voxel of S.
    fn one_voxel(x: &CubicalComplex, corner: [i64; 3], r: i64) -> impl Fn(usize) -> i64 + Sync {
        let anchor = x.face_at(corner, 7).anchor;
        move |a| if a == anchor { r } else { 0 }
    }

    #[test]
    fn branches_inside_the_root_ball_are_removed_and_others_kept() {
        let x = curve([20, 12, 12], &star());
        // The ball of radius 4 of voxel (10, 5, 5) holds the voxels 3 steps from it, whose
        // cubes reach the short branches' tips (10, 8, 5) and (10, 2, 5); the long branch's
        // tip (0, 5, 5) lies 10 steps away.
        let removed = remove_spurs(&x, one_voxel(&x, [10, 5, 5], 4));
        assert_eq!(removed, 2);
        assert_eq!(x.face_counts(), [11, 10, 0, 0]);
        assert!(x.contains(x.face_at([0, 5, 5], 0)) && x.contains(x.face_at([10, 5, 5], 0)));
    }

    #[test]
    fn a_branch_reaching_out_of_the_ball_is_kept() {
        let x = curve([20, 12, 12], &star());
        // Radius 3: the voxel's cube spans y 5..6, so the upper tip (10, 8, 5) is a corner
        // of voxel (10, 7, 5), 2 steps away, inside; the lower tip (10, 2, 5) needs voxel
        // (10, 2, 5), 3 steps away, outside.
        assert_eq!(remove_spurs(&x, one_voxel(&x, [10, 5, 5], 3)), 1);
        assert_eq!(x.face_counts(), [14, 13, 0, 0]);
        assert!(x.contains(x.face_at([10, 2, 5], 0)) && !x.contains(x.face_at([10, 8, 5], 0)));
    }

    #[test]
    fn a_path_inside_the_ball_of_its_deepest_vertex_becomes_that_vertex() {
        let x = curve(
            [10, 8, 8],
            &[([2, 2, 2], 0), ([3, 2, 2], 0), ([4, 2, 2], 0)],
        );
        // The deepest vertex is (3, 2, 2), the corner of voxel (3, 2, 2) of radius 3.
        assert_eq!(remove_spurs(&x, one_voxel(&x, [3, 2, 2], 3)), 1);
        assert_eq!(x.face_counts(), [1, 0, 0, 0]);
        assert!(x.contains(x.face_at([3, 2, 2], 0)));
        // Radius 1, the voxel alone: the path's ends (2, 2, 2) and (5, 2, 2) are no corners
        // of it, and the path stays.
        let x = curve(
            [10, 8, 8],
            &[([2, 2, 2], 0), ([3, 2, 2], 0), ([4, 2, 2], 0)],
        );
        assert_eq!(remove_spurs(&x, one_voxel(&x, [3, 2, 2], 1)), 0);
        assert_eq!(x.face_counts(), [4, 3, 0, 0]);
    }

    #[test]
    fn a_path_without_root_and_a_cycle_are_kept() {
        let mut edges: Vec<_> = (0..4).map(|i| ([i, 1, 1], 0)).collect();
        // A unit square's boundary: a cycle of four edges.
        edges.extend([
            ([6, 1, 1], 0),
            ([6, 2, 1], 0),
            ([6, 1, 1], 1),
            ([7, 1, 1], 1),
        ]);
        let x = curve([10, 5, 5], &edges);
        let before = x.face_counts();
        // Radius 2 at voxel (2, 1, 1): the path (0..=4, 1, 1) reaches 2 steps beyond it.
        assert_eq!(remove_spurs(&x, one_voxel(&x, [2, 1, 1], 2)), 0);
        assert_eq!(x.face_counts(), before);
    }

    #[test]
    fn a_branch_with_an_edge_in_a_square_is_kept() {
        let x = curve([20, 12, 12], &star());
        // A square on the upper short branch, anchored at (10, 6, 5), spanning y and z.
        x.insert_closure(x.face_at([10, 6, 5], 0b110));
        let removed = remove_spurs(&x, one_voxel(&x, [10, 5, 5], 4));
        // Only the lower short branch goes.
        assert_eq!(removed, 1);
        assert!(x.contains(x.face_at([10, 7, 5], 2)));
        assert!(!x.contains(x.face_at([10, 2, 5], 0)));
    }
}
