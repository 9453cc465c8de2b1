//! The nearest skeleton node of every void voxel, along the void (NOTES §7): a multi-source
//! breadth-first search from the nodes, 26-connected as the void itself.

use crate::grid::VoxelGrid;
use std::collections::VecDeque;

/// No node: the voxel is solid, or outside the camera's void.
pub const NO_NODE: u32 = u32::MAX;

/// For each voxel of `grid`, the node first reached from it through the `void` voxels, or
/// [`NO_NODE`]. `nodes[n]` is node `n`'s position in voxel-corner coordinates; it starts the
/// search from the void voxels around that corner (in node order, so ties go to the lower
/// node).
pub fn nearest_nodes(grid: &VoxelGrid, void: &[bool], nodes: &[[u32; 3]]) -> Vec<u32> {
    let mut owner = vec![NO_NODE; grid.len()];
    let mut queue = VecDeque::new();
    for (n, c) in nodes.iter().enumerate() {
        for k in 0..8 {
            let v = [0, 1, 2].map(|axis| (c[axis] as usize + (k >> axis & 1)).checked_sub(1));
            let [Some(x), Some(y), Some(z)] = v else {
                continue;
            };
            if x >= grid.dims[0] || y >= grid.dims[1] || z >= grid.dims[2] {
                continue;
            }
            let i = grid.index([x, y, z]);
            if void[i] && owner[i] == NO_NODE {
                owner[i] = n as u32;
                queue.push_back(i);
            }
        }
    }
    while let Some(i) = queue.pop_front() {
        for w in grid.neighbours(grid.coords(i)) {
            let j = grid.index(w);
            if void[j] && owner[j] == NO_NODE {
                owner[j] = owner[i];
                queue.push_back(j);
            }
        }
    }
    owner
}

#[cfg(test)]
mod tests {
    use super::*;
    use skeltrace_render::math::Vec3;

    /// Brute force: the node at the smallest 26-connected path length through the void
    /// from a voxel (Chebyshev steps), found by a search from each voxel.
    fn reachable_from(grid: &VoxelGrid, void: &[bool], start: usize) -> Vec<u32> {
        let mut dist = vec![u32::MAX; grid.len()];
        let mut queue = VecDeque::from([start]);
        dist[start] = 0;
        while let Some(i) = queue.pop_front() {
            for w in grid.neighbours(grid.coords(i)) {
                let j = grid.index(w);
                if void[j] && dist[j] == u32::MAX {
                    dist[j] = dist[i] + 1;
                    queue.push_back(j);
                }
            }
        }
        dist
    }

    #[test]
    fn every_void_voxel_maps_to_a_nearest_node_it_reaches_through_the_void() {
        let grid = VoxelGrid::over(Vec3::ZERO, Vec3::new(10.0, 7.0, 5.0), 10).unwrap();
        let mut rng = 99u64;
        let mut next = |m: u64| {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 33) % m
        };
        for _ in 0..5 {
            let void: Vec<bool> = (0..grid.len()).map(|_| next(100) < 70).collect();
            let nodes: Vec<[u32; 3]> = (0..6)
                .map(|_| [next(11) as u32, next(8) as u32, next(6) as u32])
                .collect();
            let owner = nearest_nodes(&grid, &void, &nodes);
            // The seed voxels of each node, as the search defines them.
            let seeds: Vec<Vec<usize>> = nodes
                .iter()
                .map(|c| {
                    (0..grid.len())
                        .filter(|&i| {
                            let v = grid.coords(i);
                            void[i]
                                && (0..3)
                                    .all(|a| v[a] + 1 == c[a] as usize || v[a] == c[a] as usize)
                        })
                        .collect()
                })
                .collect();
            for i in 0..grid.len() {
                if !void[i] {
                    assert_eq!(owner[i], NO_NODE);
                    continue;
                }
                let dist = reachable_from(&grid, &void, i);
                let best = seeds
                    .iter()
                    .map(|s| s.iter().map(|&v| dist[v]).min().unwrap_or(u32::MAX))
                    .min()
                    .unwrap();
                if best == u32::MAX {
                    assert_eq!(owner[i], NO_NODE, "voxel {i} reaches no node");
                } else {
                    let own = seeds[owner[i] as usize]
                        .iter()
                        .map(|&v| dist[v])
                        .min()
                        .unwrap();
                    assert_eq!(
                        own, best,
                        "voxel {i}: node {} is not a nearest one",
                        owner[i]
                    );
                }
            }
        }
    }
}
