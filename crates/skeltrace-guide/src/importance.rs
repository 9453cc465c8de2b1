//! Light nodes, the visibility-weighted shortest paths and the importance points of the
//! skeleton's nodes (paper Sec. 5, NOTES §7).
//!
//! For each light, its *light node* `n_L` is the node nearest to the light among those that
//! see it. A Dijkstra search from `n_L` weighs an edge 1 when `n_L` sees both its ends and
//! 10 otherwise, so that paths prefer the part of the skeleton the light reaches. Each node
//! follows the light whose search reaches it at the lowest cost. Its *importance point* is
//! the barycenter of `V_n`: the nodes along its shortest path toward `n_L`, from the node
//! itself on, as long as the node sees them.

use rayon::prelude::*;
use skeltrace_render::emitters::Emitter;
use skeltrace_render::math::{Ray, Vec2, Vec3};
use skeltrace_render::scene::Scene;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// Edge weight of Dijkstra's search for an edge the light node sees (NOTES §7).
pub const SEEN_EDGE_WEIGHT: u32 = 1;
/// Edge weight for an edge the light node does not see.
pub const UNSEEN_EDGE_WEIGHT: u32 = 10;
/// Points sampled on each emitter to decide whether a node sees it (stratified, 4 × 4).
const LIGHT_SAMPLES_PER_SIDE: usize = 4;

/// The skeleton as a graph in world space.
#[derive(Clone, Debug, Default)]
pub struct WorldGraph {
    /// Node positions (world space).
    pub positions: Vec<Vec3>,
    /// `neighbours[offsets[n]..offsets[n + 1]]` are the nodes joined to `n` by an edge.
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
}

impl WorldGraph {
    /// The graph of `positions` and undirected `edges`.
    pub fn new(positions: Vec<Vec3>, edges: &[[u32; 2]]) -> Self {
        let mut degree = vec![0u32; positions.len() + 1];
        for &[a, b] in edges {
            degree[a as usize + 1] += 1;
            degree[b as usize + 1] += 1;
        }
        let mut offsets = degree;
        for i in 1..offsets.len() {
            offsets[i] += offsets[i - 1];
        }
        let mut fill = offsets.clone();
        let mut neighbours = vec![0u32; 2 * edges.len()];
        for &[a, b] in edges {
            for (from, to) in [(a, b), (b, a)] {
                neighbours[fill[from as usize] as usize] = to;
                fill[from as usize] += 1;
            }
        }
        Self {
            positions,
            offsets,
            neighbours,
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the graph has no node.
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The nodes joined to `n`.
    pub fn neighbours(&self, n: u32) -> &[u32] {
        let (a, b) = (self.offsets[n as usize], self.offsets[n as usize + 1]);
        &self.neighbours[a as usize..b as usize]
    }

    /// The edges, each once (`a < b`).
    pub fn edges(&self) -> impl Iterator<Item = [u32; 2]> + '_ {
        (0..self.len() as u32)
            .flat_map(move |a| self.neighbours(a).iter().map(move |&b| [a, b]))
            .filter(|[a, b]| a < b)
    }
}

/// Whether nothing blocks the segment between `a` and `b`.
pub fn sees(scene: &Scene, a: Vec3, b: Vec3) -> bool {
    let d = b - a;
    let dist = d.length();
    if dist <= 0.0 {
        return true;
    }
    let mut ray = Ray::new(a, d / dist);
    ray.t_max = dist * (1.0 - 1e-4);
    !scene.occluded(&ray)
}

/// How far a node is from an emitter it sees: the shortest unblocked distance to the points
/// sampled on it. For an emitter at infinity, the distance to the scene's bounds along the
/// unblocked directions: its light enters through the scene's openings.
pub fn distance_to_light(scene: &Scene, emitter: &dyn Emitter, p: Vec3) -> Option<f32> {
    let n = LIGHT_SAMPLES_PER_SIDE;
    let (lo, hi) = scene.bounds();
    let mut best: Option<f32> = None;
    for k in 0..n * n {
        let u = Vec2::new(
            ((k % n) as f32 + 0.5) / n as f32,
            ((k / n) as f32 + 0.5) / n as f32,
        );
        let Some((ds, _)) = emitter.sample_direction(p, u) else {
            continue;
        };
        let mut ray = Ray::new(p, ds.d);
        let dist = if ds.dist.is_finite() {
            ray.t_max = ds.dist * (1.0 - 1e-4);
            ds.dist
        } else {
            exit_distance(lo, hi, p, ds.d)
        };
        if !scene.occluded(&ray) && best.is_none_or(|b| dist < b) {
            best = Some(dist);
        }
    }
    best
}

/// Distance from `p` (inside the box) along unit `d` to the box's boundary.
fn exit_distance(lo: Vec3, hi: Vec3, p: Vec3, d: Vec3) -> f32 {
    let inv = d.recip();
    let (ta, tb) = ((lo - p) * inv, (hi - p) * inv);
    ta.max(tb).min_element().max(0.0)
}

/// One light's search: its light node and, per node, the cost and the next node toward it.
#[derive(Clone, Debug)]
pub struct LightTree {
    /// Index of the emitter in [`Scene::emitters`].
    pub emitter: usize,
    /// The light node `n_L`.
    pub light_node: u32,
    /// Dijkstra's cost from each node to `n_L` (`u32::MAX`: not connected).
    pub cost: Vec<u32>,
    /// The next node on each node's shortest path toward `n_L` (`u32::MAX` at `n_L` and for
    /// nodes not connected).
    pub toward: Vec<u32>,
}

/// What a light's nodes see of it: for each node, its distance to the light when it sees
/// it ([`distance_to_light`]).
pub fn light_distances(
    scene: &Scene,
    graph: &WorldGraph,
    emitter: &dyn Emitter,
) -> Vec<Option<f32>> {
    graph
        .positions
        .par_iter()
        .map(|&p| distance_to_light(scene, emitter, p))
        .collect()
}

/// The light node: the node nearest to the light among the nodes that see it (ties to the
/// lower index), from [`light_distances`].
pub fn light_node(distances: &[Option<f32>]) -> Option<u32> {
    distances
        .iter()
        .enumerate()
        .filter_map(|(i, d)| d.map(|d| (d, i as u32)))
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
        .map(|(_, i)| i)
}

/// Dijkstra's search from `light_node`, an edge weighing [`SEEN_EDGE_WEIGHT`] when the light
/// node sees both its ends, [`UNSEEN_EDGE_WEIGHT`] otherwise.
pub fn light_tree(scene: &Scene, graph: &WorldGraph, emitter: usize, light_node: u32) -> LightTree {
    let source = graph.positions[light_node as usize];
    let seen: Vec<bool> = graph
        .positions
        .par_iter()
        .map(|&p| sees(scene, source, p))
        .collect();
    let mut cost = vec![u32::MAX; graph.len()];
    let mut toward = vec![u32::MAX; graph.len()];
    let mut heap = BinaryHeap::new();
    cost[light_node as usize] = 0;
    heap.push(Reverse((0u32, light_node)));
    while let Some(Reverse((c, n))) = heap.pop() {
        if c > cost[n as usize] {
            continue;
        }
        for &m in graph.neighbours(n) {
            let w = if seen[n as usize] && seen[m as usize] {
                SEEN_EDGE_WEIGHT
            } else {
                UNSEEN_EDGE_WEIGHT
            };
            let next = c + w;
            // Ties go to the lower index, so the tree does not depend on the heap's order.
            let better =
                next < cost[m as usize] || (next == cost[m as usize] && n < toward[m as usize]);
            if better {
                cost[m as usize] = next;
                toward[m as usize] = n;
                heap.push(Reverse((next, m)));
            }
        }
    }
    LightTree {
        emitter,
        light_node,
        cost,
        toward,
    }
}

/// For each node, the light tree it follows: the one with the lowest cost (the first on a
/// tie); `None` for nodes no light tree reaches.
pub fn closest_light(trees: &[LightTree], nodes: usize) -> Vec<Option<u32>> {
    (0..nodes)
        .map(|n| {
            trees
                .iter()
                .enumerate()
                .filter(|(_, t)| t.cost[n] != u32::MAX)
                .min_by_key(|(i, t)| (t.cost[n], *i))
                .map(|(i, _)| i as u32)
        })
        .collect()
}

/// The importance point of node `n` along `tree`: the barycenter of the nodes of its path
/// toward the light node, from `n` on, as long as `n` sees them (`V_n`, NOTES §7).
///
/// Beyond the notes: a path that turns around a corner it sees past can put the barycenter
/// inside the wall, or behind it, where a lobe toward it points past the corner. The
/// barycenter kept is that of the longest prefix of `V_n` whose barycenter `in_void` accepts
/// and `n` sees (`n` alone always qualifies: it is a node of the void's skeleton).
pub fn importance_point(
    scene: &Scene,
    graph: &WorldGraph,
    tree: &LightTree,
    n: u32,
    in_void: &(dyn Fn(Vec3) -> bool + Sync),
) -> Vec3 {
    let origin = graph.positions[n as usize];
    let (mut sum, mut count) = (origin, 1u32);
    let mut best = origin;
    let mut m = tree.toward[n as usize];
    while m != u32::MAX {
        let p = graph.positions[m as usize];
        if !sees(scene, origin, p) {
            break;
        }
        sum += p;
        count += 1;
        let barycenter = sum / count as f32;
        if in_void(barycenter) && sees(scene, origin, barycenter) {
            best = barycenter;
        }
        m = tree.toward[m as usize];
    }
    best
}

/// The importance point of every node (`None` where no light tree reaches it).
pub fn importance_points(
    scene: &Scene,
    graph: &WorldGraph,
    trees: &[LightTree],
    in_void: &(dyn Fn(Vec3) -> bool + Sync),
) -> Vec<Option<Vec3>> {
    let follows = closest_light(trees, graph.len());
    (0..graph.len() as u32)
        .into_par_iter()
        .map(|n| {
            let tree = &trees[follows[n as usize]? as usize];
            Some(importance_point(scene, graph, tree, n, in_void))
        })
        .collect()
}
