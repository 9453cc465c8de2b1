//! Building the eight-wide BVH: a binary tree by binned SAH over the triangles' boxes (Wald
//! 2007, "On fast construction of SAH-based bounding volume hierarchies"; subtrees in
//! parallel), then collapsed top-down into nodes of up to eight children by repeatedly
//! opening the child of largest surface area (as Embree's BVH8 builder does). Leaves become
//! packs of eight triangles.

use super::huge::HugeArray;
use super::lanes::{F8, LANES};
use super::pack::TrianglePack;
use super::traverse::Node;
use super::{ChildRef, WideBvh};
use crate::math::Vec3;
use rayon::prelude::*;

/// Centroid bins per axis, at most: a node of `n` triangles uses `n` bins (at least
/// [`MIN_BINS`]), so that the small nodes, which are most of them, sweep fewer empty bins
/// (Veach Ajar: load and build 0.75 s → 0.73 s; Embree takes 0.63 s).
const BINS: usize = 32;
/// Centroid bins per axis, at least.
const MIN_BINS: usize = 4;
/// Cost of a binary interior node relative to testing one block of triangles (an
/// eight-wide node replaces about three binary levels). Measured with trace_speed (one thread, Mrays/s primary /
/// secondary / shadow): Veach Ajar 6.0 / 4.5 / 11.0 at 0.3, 5.0–5.7 / 3.7–4.9 / 10.6 at 0.15,
/// 5.8 / 5.0 / 7.6 at 0.6.
const NODE_COST: f32 = 0.3;
/// The SAH counts triangles in blocks of this many: with blocks of a whole pack (8) the
/// leaves are fuller but larger, which costs shadow rays (Cornell box 15 → 21 Mrays/s,
/// Veach Ajar 8.3 → 11.0 with blocks of 4; 1 or 2 are slower on both).
const SAH_BLOCK: usize = 4;
/// Largest leaf (triangles): two packs.
pub(crate) const MAX_LEAF: usize = 2 * LANES;
/// Below this depth of the binary tree, splits are at the object median of the widest
/// centroid axis instead of by SAH: a bound on the depth whatever the input (SAH may split
/// off one triangle at a time on pathological inputs).
const MAX_SAH_DEPTH: usize = 64;
/// Nodes with more triangles than this build their two subtrees in parallel.
const PARALLEL_MIN: usize = 4096;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Aabb {
    pub lo: Vec3,
    pub hi: Vec3,
}

impl Aabb {
    /// The box containing nothing, identity of [`Aabb::union`].
    pub const EMPTY: Aabb = Aabb {
        lo: Vec3::INFINITY,
        hi: Vec3::NEG_INFINITY,
    };

    /// The box of a triangle.
    pub fn of_triangle(t: &[Vec3; 3]) -> Self {
        Self {
            lo: t[0].min(t[1]).min(t[2]),
            hi: t[0].max(t[1]).max(t[2]),
        }
    }

    #[inline]
    fn union(self, o: Aabb) -> Aabb {
        Aabb {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }

    #[inline]
    fn grow(self, p: Vec3) -> Aabb {
        Aabb {
            lo: self.lo.min(p),
            hi: self.hi.max(p),
        }
    }

    /// Half the surface area (the SAH only compares areas); 0 for the empty box.
    #[inline]
    fn half_area(self) -> f32 {
        let e = (self.hi - self.lo).max(Vec3::ZERO);
        e.x * e.y + e.y * e.z + e.z * e.x
    }

    /// Whether `o` lies inside (bounds included).
    #[cfg(test)]
    pub fn contains(self, o: Aabb) -> bool {
        self.lo.cmple(o.lo).all() && o.hi.cmple(self.hi).all()
    }
}

/// A node of the binary tree: a leaf is a range of the triangle order.
enum BinaryNode {
    Leaf {
        bounds: Aabb,
        start: usize,
        count: usize,
    },
    Inner {
        bounds: Aabb,
        children: Box<[BinaryNode; 2]>,
    },
}

impl BinaryNode {
    fn bounds(&self) -> Aabb {
        match self {
            BinaryNode::Leaf { bounds, .. } | BinaryNode::Inner { bounds, .. } => *bounds,
        }
    }
}

/// The SAH's cost of testing `n` triangles: the number of blocks of [`SAH_BLOCK`] (see
/// there) they fill.
#[inline]
fn blocks(n: usize) -> f32 {
    n.div_ceil(SAH_BLOCK) as f32
}

/// The boxes and centroids of a range of triangles.
#[derive(Clone, Copy)]
struct RangeBounds {
    bounds: Aabb,
    centroids: Aabb,
}

impl RangeBounds {
    const EMPTY: RangeBounds = RangeBounds {
        bounds: Aabb::EMPTY,
        centroids: Aabb::EMPTY,
    };

    fn merge(self, o: RangeBounds) -> RangeBounds {
        RangeBounds {
            bounds: self.bounds.union(o.bounds),
            centroids: self.centroids.union(o.centroids),
        }
    }
}

/// Triangle counts and boxes of the centroid bins of each axis.
#[derive(Clone, Copy)]
struct Bins {
    count: [[usize; BINS]; 3],
    bounds: [[Aabb; BINS]; 3],
}

impl Bins {
    fn merge(mut self, o: Bins) -> Bins {
        for a in 0..3 {
            for b in 0..BINS {
                self.count[a][b] += o.count[a][b];
                self.bounds[a][b] = self.bounds[a][b].union(o.bounds[a][b]);
            }
        }
        self
    }
}

/// The bin of a centroid along one axis: `(c − lo) · scale`, clamped.
#[derive(Clone, Copy)]
struct Binning {
    lo: Vec3,
    scale: Vec3,
    /// Bins in use, at most [`BINS`].
    count: usize,
}

impl Binning {
    /// `count` bins spanning `centroids`; axes of zero extent get scale 0 (one bin).
    fn new(centroids: Aabb, count: usize) -> Self {
        let extent = centroids.hi - centroids.lo;
        let scale = Vec3::select(
            extent.cmpgt(Vec3::ZERO),
            Vec3::splat(count as f32 * (1.0 - 1e-6)) / extent,
            Vec3::ZERO,
        );
        Self {
            lo: centroids.lo,
            scale,
            count,
        }
    }

    #[inline]
    fn bin(&self, c: Vec3, axis: usize) -> usize {
        (((c[axis] - self.lo[axis]) * self.scale[axis]) as usize).min(self.count - 1)
    }
}

/// The best SAH split of a range: the axis, the first bin of the right side, and the cost
/// relative to one block test over the node's whole area.
struct Split {
    axis: usize,
    bin: usize,
    cost: f32,
}

/// The binary tree builder over the triangles' boxes and centroids.
struct Builder<'a> {
    boxes: &'a [Aabb],
    centroids: &'a [Vec3],
    /// [`MAX_SAH_DEPTH`], or less in tests.
    max_sah_depth: usize,
}

impl Builder<'_> {
    /// Boxes of the triangles of `order`, in parallel for long ranges.
    fn range_bounds(&self, order: &[u32]) -> RangeBounds {
        let fold = |chunk: &[u32]| {
            chunk.iter().fold(RangeBounds::EMPTY, |r, &i| RangeBounds {
                bounds: r.bounds.union(self.boxes[i as usize]),
                centroids: r.centroids.grow(self.centroids[i as usize]),
            })
        };
        if order.len() > PARALLEL_MIN {
            order
                .par_chunks(PARALLEL_MIN)
                .map(fold)
                .reduce(|| RangeBounds::EMPTY, RangeBounds::merge)
        } else {
            fold(order)
        }
    }

    /// The centroid bins of `order`, in parallel for long ranges.
    fn bins(&self, order: &[u32], binning: &Binning) -> Bins {
        let empty = Bins {
            count: [[0; BINS]; 3],
            bounds: [[Aabb::EMPTY; BINS]; 3],
        };
        let fold = |chunk: &[u32]| {
            let mut bins = empty;
            for &i in chunk {
                let c = self.centroids[i as usize];
                for a in 0..3 {
                    let b = binning.bin(c, a);
                    bins.count[a][b] += 1;
                    bins.bounds[a][b] = bins.bounds[a][b].union(self.boxes[i as usize]);
                }
            }
            bins
        };
        if order.len() > PARALLEL_MIN {
            order
                .par_chunks(PARALLEL_MIN)
                .map(fold)
                .reduce(|| empty, Bins::merge)
        } else {
            fold(order)
        }
    }

    /// The cheapest split between bins on any axis, if the centroids are not all equal.
    fn best_split(&self, order: &[u32], range: &RangeBounds, binning: &Binning) -> Option<Split> {
        let bins = self.bins(order, binning);
        let area = range.bounds.half_area().max(f32::MIN_POSITIVE);
        let mut best: Option<Split> = None;
        for a in 0..3 {
            // Right-side costs of each split position, swept from the right.
            let mut right_cost = [0.0f32; BINS];
            let (mut bounds, mut count) = (Aabb::EMPTY, 0);
            for b in (1..binning.count).rev() {
                bounds = bounds.union(bins.bounds[a][b]);
                count += bins.count[a][b];
                right_cost[b] = bounds.half_area() * blocks(count);
            }
            let (mut bounds, mut count) = (Aabb::EMPTY, 0);
            for (b, &right) in right_cost.iter().enumerate().take(binning.count).skip(1) {
                bounds = bounds.union(bins.bounds[a][b - 1]);
                count += bins.count[a][b - 1];
                if count == 0 || count == order.len() {
                    continue;
                }
                let cost = NODE_COST + (bounds.half_area() * blocks(count) + right) / area;
                if best.as_ref().is_none_or(|s| cost < s.cost) {
                    best = Some(Split {
                        axis: a,
                        bin: b,
                        cost,
                    });
                }
            }
        }
        best
    }

    /// Splits `order` at the median centroid along the widest centroid axis; returns the
    /// left half's length.
    fn median_split(&self, order: &mut [u32], range: &RangeBounds) -> usize {
        let axis = (range.centroids.hi - range.centroids.lo).max_position();
        let key = |i: &u32| self.centroids[*i as usize][axis];
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |a, b| key(a).total_cmp(&key(b)));
        mid
    }

    /// The subtree over `order`, whose first triangle is at `start` in the whole order.
    fn build(&self, order: &mut [u32], start: usize, depth: usize) -> BinaryNode {
        let n = order.len();
        let range = self.range_bounds(order);
        let leaf = BinaryNode::Leaf {
            bounds: range.bounds,
            start,
            count: n,
        };
        if n <= 1 {
            return leaf;
        }
        let binning = Binning::new(range.centroids, n.clamp(MIN_BINS, BINS));
        let mid = if depth >= self.max_sah_depth {
            if n <= MAX_LEAF {
                return leaf;
            }
            self.median_split(order, &range)
        } else {
            match self.best_split(order, &range, &binning) {
                Some(s) if n > MAX_LEAF || s.cost < blocks(n) => partition(order, |i| {
                    binning.bin(self.centroids[i as usize], s.axis) < s.bin
                }),
                // All centroids equal: any halving is as good as another.
                None if n > MAX_LEAF => n / 2,
                _ => return leaf,
            }
        };
        let (left, right) = order.split_at_mut(mid);
        let children = if n > PARALLEL_MIN {
            rayon::join(
                || self.build(left, start, depth + 1),
                || self.build(right, start + mid, depth + 1),
            )
        } else {
            (
                self.build(left, start, depth + 1),
                self.build(right, start + mid, depth + 1),
            )
        };
        BinaryNode::Inner {
            bounds: range.bounds,
            children: Box::new([children.0, children.1]),
        }
    }
}

/// Reorders `v` so that the elements satisfying `left` come first; returns their count.
fn partition(v: &mut [u32], left: impl Fn(u32) -> bool) -> usize {
    let mut mid = 0;
    for i in 0..v.len() {
        if left(v[i]) {
            v.swap(i, mid);
            mid += 1;
        }
    }
    mid
}

/// Collapses the binary tree into eight-wide nodes, in depth-first order, and lays the
/// leaves' triangles out in lanes, a leaf's triangles in consecutive lanes.
struct Collapser<'a> {
    triangles: &'a [[Vec3; 3]],
    ids: &'a [(u32, u32)],
    order: &'a [u32],
    /// The wide nodes so far, depth-first.
    nodes: Vec<Node>,
    /// The `(shape, triangle)` of each lane so far (`u32::MAX` for padding).
    lane_ids: Vec<(u32, u32)>,
    /// The triangle of each lane so far (NaN for padding), packed at the end.
    lanes: Vec<[Vec3; 3]>,
}

impl Collapser<'_> {
    /// The reference to `node`'s contents: its lanes if a leaf, else a new wide node.
    fn child(&mut self, node: &BinaryNode) -> ChildRef {
        match node {
            BinaryNode::Leaf { start, count, .. } => {
                let first = self.place(*count);
                for &i in &self.order[*start..start + count] {
                    self.lanes.push(self.triangles[i as usize]);
                    self.lane_ids.push(self.ids[i as usize]);
                }
                ChildRef::leaf(first, *count)
            }
            BinaryNode::Inner { children, .. } => {
                ChildRef::node(self.node(children.iter().collect()))
            }
        }
    }

    /// The first lane for a leaf of `count` triangles: the next free lane, unless the leaf
    /// would then span more packs than it must, in which case the current pack is padded.
    /// Small leaves thus share packs (Veach Ajar and a 1.2-million-triangle mesh: packs 48 %
    /// full → 94 %, half the memory; rays/s unchanged), and at least half of all lanes hold
    /// triangles (a pack closed early is followed by one fuller than the rest of it).
    fn place(&mut self, count: usize) -> usize {
        let offset = self.lanes.len() % LANES;
        if offset != 0 && (offset + count).div_ceil(LANES) > count.div_ceil(LANES) {
            let padding = LANES - offset;
            self.lanes
                .extend(std::iter::repeat_n([Vec3::NAN; 3], padding));
            self.lane_ids
                .extend(std::iter::repeat_n((u32::MAX, u32::MAX), padding));
        }
        self.lanes.len()
    }

    /// A wide node over `children`, after opening the largest interior ones until there
    /// are eight; returns its index.
    fn node(&mut self, mut children: Vec<&BinaryNode>) -> usize {
        while children.len() < LANES {
            let widest = children
                .iter()
                .enumerate()
                .filter(|(_, c)| matches!(c, BinaryNode::Inner { .. }))
                .max_by(|(_, a), (_, b)| a.bounds().half_area().total_cmp(&b.bounds().half_area()));
            let Some((
                i,
                BinaryNode::Inner {
                    children: grand, ..
                },
            )) = widest
            else {
                break;
            };
            children[i] = &grand[0];
            children.push(&grand[1]);
        }
        let index = self.nodes.len();
        // Empty slots keep the empty box, which no ray meets.
        let (inf, neg_inf) = ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
        let mut bounds = [inf, inf, inf, neg_inf, neg_inf, neg_inf];
        let mut refs = [ChildRef::EMPTY; LANES];
        self.nodes.push(Node {
            bounds: bounds.map(F8::from_array),
            children: refs,
        });
        // Leaves first, so that sibling leaves lie in the same packs.
        let is_leaf = |c: &&BinaryNode| matches!(c, BinaryNode::Leaf { .. });
        let (leaves, inner): (Vec<_>, Vec<_>) = children.into_iter().partition(is_leaf);
        for (lane, c) in leaves.into_iter().chain(inner).enumerate() {
            let b = c.bounds();
            for a in 0..3 {
                bounds[a][lane] = b.lo[a];
                bounds[3 + a][lane] = b.hi[a];
            }
            refs[lane] = self.child(c);
        }
        self.nodes[index] = Node {
            bounds: bounds.map(F8::from_array),
            children: refs,
        };
        index
    }
}

/// The wide BVH over `triangles`, whose `(shape, primitive)` are `ids`.
pub(crate) fn build(triangles: &[[Vec3; 3]], ids: &[(u32, u32)]) -> WideBvh {
    build_with_depth(triangles, ids, MAX_SAH_DEPTH)
}

/// [`build`], with SAH splits only above binary depth `max_sah_depth`.
pub(crate) fn build_with_depth(
    triangles: &[[Vec3; 3]],
    ids: &[(u32, u32)],
    max_sah_depth: usize,
) -> WideBvh {
    if triangles.is_empty() {
        return WideBvh {
            nodes: HugeArray::from_slice(&[]),
            packs: HugeArray::from_slice(&[]),
            ids: Vec::new(),
            root: None,
        };
    }
    let boxes: Vec<Aabb> = triangles.par_iter().map(Aabb::of_triangle).collect();
    // Twice the centroids: only their order matters.
    let centroids: Vec<Vec3> = boxes.par_iter().map(|b| b.lo + b.hi).collect();
    let mut order: Vec<u32> = (0..triangles.len() as u32).collect();
    let builder = Builder {
        boxes: &boxes,
        centroids: &centroids,
        max_sah_depth,
    };
    let tree = builder.build(&mut order, 0, 0);
    let mut collapser = Collapser {
        triangles,
        ids,
        order: &order,
        nodes: Vec::with_capacity(triangles.len() / LANES),
        lane_ids: Vec::with_capacity(2 * triangles.len()),
        lanes: Vec::with_capacity(2 * triangles.len()),
    };
    // The root is always a node, so that rays missing the scene's box stop at once.
    let root = collapser.node(match &tree {
        BinaryNode::Inner { children, .. } => children.iter().collect(),
        leaf => vec![leaf],
    });
    let Collapser {
        nodes,
        mut lane_ids,
        mut lanes,
        ..
    } = collapser;
    let padding = lanes.len().next_multiple_of(LANES) - lanes.len();
    lanes.extend(std::iter::repeat_n([Vec3::NAN; 3], padding));
    lane_ids.extend(std::iter::repeat_n((u32::MAX, u32::MAX), padding));
    let packs = HugeArray::from_fn(lanes.len() / LANES, |p| {
        TrianglePack::new(&lanes[p * LANES..(p + 1) * LANES])
    });
    WideBvh {
        nodes: HugeArray::from_slice(&nodes),
        packs,
        ids: lane_ids,
        root: Some(ChildRef::node(root)),
    }
}
