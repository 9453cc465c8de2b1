//! Building the eight-wide BVH: a binary tree by binned SAH (Wald 2007, "On fast
//! construction of SAH-based bounding volume hierarchies"; subtrees in parallel) with
//! spatial splits (Stich, Friedrich, Dietrich 2009, "Spatial splits in bounding volume
//! hierarchies"), then collapsed top-down into nodes of up to eight children by repeatedly
//! opening the child of largest surface area (as Embree's BVH8 builder does). Leaves become
//! packs of eight triangles.
//!
//! The builder works on references: a triangle and a box containing its part inside the
//! node. Where the two sides of a node's best object split overlap, it also tries splitting
//! space at a plane, cutting the references across it in two by clipping their triangles
//! exactly; so a triangle may be in several leaves (never twice in one), under a budget of
//! added references.
//!
//! Spatial splits, measured with trace_speed `--stats` against object splits only (nodes,
//! boxes hit, packs per ray, primary / secondary / shadow; SAH cost of the wide tree):
//! Cornell box unchanged (no split pays); Veach Ajar 3.50, 5.59, 1.95 / 3.63, 5.06, 1.90 /
//! 3.12, 5.93, 1.09, SAH 5.14 → 3.46, 5.52, 1.94 / 3.57, 4.94, 1.87 / same, SAH 5.09 (70
//! more references); the 1.2-million-triangle blob of `scripts/make-bench-scene`, whose
//! Cornell box walls are cut, 6.15, 7.02, 1.19 / 5.34, 5.99, 1.06 / 7.61, 7.99, 0.50, SAH
//! 12.04 → 3.70, 4.70, 1.38 / 4.00, 4.81, 1.28 / 4.00, 4.56, 0.72, SAH 9.76 (3000 more
//! references). One-thread Mrays/s (best of 3, interleaved): Cornell box 10.9 / 11.9 / 21.2
//! → 11.0 / 12.2 / 21.6 (noise); Veach Ajar 6.64 / 5.13 / 10.74 → 6.67 / 5.25 / 10.70, its
//! 256² 16-spp render as fast (1.72 s → 1.71 s) with the same bits; blob 2.86 / 2.80 / 6.10
//! → 3.40 / 3.01 / 6.60.
//!
//! Build speed: each axis's bins are swept in place (no prefix and suffix arrays), passes
//! over references gather into the caller's accumulator ([`Gather`]), each side's bounds come
//! from the partition pass, a spatial plane's crossings are computed once for the two bins
//! sharing it, and leaves keep their triangles in place. Same trees bit for bit (the
//! fingerprint test; whole-tree fingerprints of the blob, Veach Ajar and the Cornell box
//! unchanged). Wide BVH built in (trace_speed `--stats`, best of 5, interleaved, 2 threads on
//! a busy machine): blob 0.79 → 0.57 s, Veach Ajar 0.22 → 0.15 s; one thread 1.31 → 0.89 s
//! and 0.32 → 0.21 s.

use super::huge::HugeArray;
use super::lanes::{Row, LANES};
use super::pack::TrianglePack;
use super::traverse::Node;
use super::{ChildRef, WideBvh, MAX_TRIANGLES};
use crate::math::Vec3;
use rayon::prelude::*;
use std::ops::RangeInclusive;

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
/// Spatial bins per axis (Embree's number).
const SPATIAL_BINS: usize = 16;
/// A node tries spatial splits only if the two sides of its best object split share more
/// than this fraction of the root's area (Stich et al.'s alpha): elsewhere they rarely pay.
/// Stich et al.'s 1e-5 gives the same trees on Veach Ajar and the blob as 1e-3 and 1e-2
/// (3e-2 loses Veach's small gain) but tries spatial splits in many more nodes: build of
/// the wide BVH (trace_speed) Veach 0.40 s at 1e-5 (one run), 0.21 s at 1e-2 (best of 3;
/// 0.14 s with object splits only); blob 1.73 s, 0.78 s (0.52–0.6 s).
const SPATIAL_OVERLAP: f32 = 1e-2;
/// Spatial splits may add at most this many references per triangle (the trees measured
/// below use far less: Veach Ajar 0.02 %, the blob 0.25 %).
const SPLIT_BUDGET: f32 = 0.5;
/// A spatial split is taken only if its SAH cost times this is below the best object
/// split's. The greedy SAH prices each side as a leaf, which overrates spatial splits that
/// merely trim a large side's box: taking every cheaper spatial split made Veach Ajar's
/// tree worse (SAH cost of the wide tree 5.14 → 5.93, nodes per primary ray 3.5 → 5.9,
/// Mrays/s primary 6.4 → 5.3), while asking for 5 % made it slightly better and the
/// 1.2-million-triangle blob in its Cornell box much better (SAH cost 12.04 → 9.76; see
/// the module's figures). At 1.1 the blob's shadow rays test 1.8 packs instead of 0.5, and
/// from 1.3 on no spatial split remains.
const SPATIAL_PENALTY: f32 = 1.05;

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

    /// The common part of two boxes ([`Aabb::EMPTY`] if none).
    #[inline]
    pub(crate) fn intersect(self, o: Aabb) -> Aabb {
        let b = Aabb {
            lo: self.lo.max(o.lo),
            hi: self.hi.min(o.hi),
        };
        if b.is_empty() {
            Aabb::EMPTY
        } else {
            b
        }
    }

    /// Whether the box contains no point (a flat box contains some).
    #[inline]
    pub(crate) fn is_empty(self) -> bool {
        self.lo.cmpgt(self.hi).any()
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

/// A triangle's share of a node (Stich et al. 2009): the triangle, and a box containing the
/// triangle's part inside the node, smaller than the triangle's box once a spatial split has
/// cut it.
#[derive(Clone, Copy, Debug)]
struct Reference {
    bounds: Aabb,
    triangle: u32,
}

impl Reference {
    /// Twice the centroid of the box: only the centroids' order matters.
    #[inline]
    fn centroid(&self) -> Vec3 {
        self.bounds.lo + self.bounds.hi
    }

    /// The coordinate of [`Reference::centroid`] along `axis`.
    #[inline]
    fn centroid_on(&self, axis: usize) -> f32 {
        self.bounds.lo[axis] + self.bounds.hi[axis]
    }
}

/// The box of the part of `triangle` with `lo <= p[axis] <= hi` (`lo <= hi`), empty if
/// there is none: the box of the clipped polygon, whose vertices are the triangle's
/// vertices in the slab and its edges' crossings of the two planes (Sutherland–Hodgman). A
/// half-space has an infinite `lo` or `hi`. The crossings are widened by their rounding, so
/// the box contains the exact part.
pub(crate) fn clip_triangle(triangle: &[Vec3; 3], axis: usize, lo: f32, hi: f32) -> Aabb {
    vertices_between(triangle, axis, lo, hi)
        .union(plane_crossings(triangle, axis, lo))
        .union(plane_crossings(triangle, axis, hi))
}

/// The box of the vertices of `triangle` with `lo <= p[axis] <= hi`.
#[inline]
fn vertices_between(triangle: &[Vec3; 3], axis: usize, lo: f32, hi: f32) -> Aabb {
    triangle
        .iter()
        .filter(|p| (lo..=hi).contains(&p[axis]))
        .fold(Aabb::EMPTY, |b, &p| b.grow(p))
}

/// The box of the points where the edges of `triangle` cross the plane `p[axis] = plane`
/// strictly between their ends ([`crossing`]); empty if none (always for an infinite plane).
#[inline]
fn plane_crossings(triangle: &[Vec3; 3], axis: usize, plane: f32) -> Aabb {
    let mut bounds = Aabb::EMPTY;
    for k in 0..3 {
        let (p, q) = (triangle[k], triangle[(k + 1) % 3]);
        if p[axis].min(q[axis]) < plane && plane < p[axis].max(q[axis]) {
            bounds = bounds.union(crossing(p, q, axis, plane));
        }
    }
    bounds
}

/// A box around the point where segment `pq` crosses the plane `p[axis] = plane` (strictly
/// between them): the computed point, widened by a bound on its rounding (a few ulps of the
/// endpoints), within the segment's box.
fn crossing(p: Vec3, q: Vec3, axis: usize, plane: f32) -> Aabb {
    let s = (plane - p[axis]) / (q[axis] - p[axis]);
    let x = p + (q - p) * s;
    let error = (p.abs() + q.abs()) * (4.0 * f32::EPSILON);
    let (mut lo, mut hi) = ((x - error).max(p.min(q)), (x + error).min(p.max(q)));
    lo[axis] = plane;
    hi[axis] = plane;
    Aabb { lo, hi }
}

/// A node of the binary tree: a leaf lists its triangles, each once, in place (at most
/// [`MAX_LEAF`]: one allocation fewer per leaf).
enum BinaryNode {
    Leaf {
        bounds: Aabb,
        count: usize,
        triangles: [u32; MAX_LEAF],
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

/// The boxes and centroids of a range of references.
#[derive(Clone, Copy)]
struct RangeBounds {
    bounds: Aabb,
    centroids: Aabb,
}

impl RangeBounds {
    #[inline]
    fn add(&mut self, r: &Reference) {
        self.bounds = self.bounds.union(r.bounds);
        self.centroids = self.centroids.grow(r.centroid());
    }
}

impl Gather for RangeBounds {
    const EMPTY: RangeBounds = RangeBounds {
        bounds: Aabb::EMPTY,
        centroids: Aabb::EMPTY,
    };

    fn merge(&mut self, o: &RangeBounds) {
        self.bounds = self.bounds.union(o.bounds);
        self.centroids = self.centroids.union(o.centroids);
    }
}

/// Reference counts and boxes of the centroid bins of each axis (object splits).
#[derive(Clone, Copy)]
struct Bins {
    count: [[usize; BINS]; 3],
    bounds: [[Aabb; BINS]; 3],
}

impl Bins {
    #[inline]
    fn add(&mut self, r: &Reference, binning: &Binning) {
        for (a, b) in binning.bins(r.centroid()).into_iter().enumerate() {
            self.count[a][b] += 1;
            self.bounds[a][b] = self.bounds[a][b].union(r.bounds);
        }
    }
}

impl Gather for Bins {
    const EMPTY: Bins = Bins {
        count: [[0; BINS]; 3],
        bounds: [[Aabb::EMPTY; BINS]; 3],
    };

    fn merge(&mut self, o: &Bins) {
        for a in 0..3 {
            for b in 0..BINS {
                self.count[a][b] += o.count[a][b];
                self.bounds[a][b] = self.bounds[a][b].union(o.bounds[a][b]);
            }
        }
    }
}

/// The spatial bins of each axis: how many references start and end in each, and the box of
/// the references' parts chopped into it (Stich et al. 2009, Sec. 4.2).
#[derive(Clone, Copy)]
struct SpatialBins {
    entries: [[usize; SPATIAL_BINS]; 3],
    exits: [[usize; SPATIAL_BINS]; 3],
    bounds: [[Aabb; SPATIAL_BINS]; 3],
}

impl Gather for SpatialBins {
    const EMPTY: SpatialBins = SpatialBins {
        entries: [[0; SPATIAL_BINS]; 3],
        exits: [[0; SPATIAL_BINS]; 3],
        bounds: [[Aabb::EMPTY; SPATIAL_BINS]; 3],
    };

    fn merge(&mut self, o: &SpatialBins) {
        for a in 0..3 {
            for b in 0..SPATIAL_BINS {
                self.entries[a][b] += o.entries[a][b];
                self.exits[a][b] += o.exits[a][b];
                self.bounds[a][b] = self.bounds[a][b].union(o.bounds[a][b]);
            }
        }
    }
}

/// The bin of a coordinate along one axis: `(c − lo) · scale`, clamped.
#[derive(Clone, Copy)]
struct Binning {
    lo: Vec3,
    scale: Vec3,
    /// Bins in use, at most [`BINS`] (or [`SPATIAL_BINS`]).
    count: usize,
}

impl Binning {
    /// `count` bins spanning `extent`; axes of zero extent get scale 0 (one bin).
    fn new(extent: Aabb, count: usize) -> Self {
        let size = extent.hi - extent.lo;
        let scale = Vec3::select(
            size.cmpgt(Vec3::ZERO),
            Vec3::splat(count as f32 * (1.0 - 1e-6)) / size,
            Vec3::ZERO,
        );
        Self {
            lo: extent.lo,
            scale,
            count,
        }
    }

    /// The bin of coordinate `c` along `axis`.
    #[inline]
    fn bin(&self, c: f32, axis: usize) -> usize {
        (((c - self.lo[axis]) * self.scale[axis]) as usize).min(self.count - 1)
    }

    /// The bins of a point on the three axes: [`Binning::bin`] lane by lane.
    #[inline]
    fn bins(&self, c: Vec3) -> [usize; 3] {
        let b = ((c - self.lo) * self.scale).as_uvec3();
        b.min(glam::UVec3::splat(self.count as u32 - 1))
            .to_array()
            .map(|b| b as usize)
    }

    /// The plane between bins `bin − 1` and `bin` (about; [`Binning::bin`] decides which
    /// reference lies where).
    fn plane(&self, axis: usize, bin: usize) -> f32 {
        self.lo[axis] + bin as f32 / self.scale[axis]
    }

    /// Calls `part` with each bin of `bins` along `axis` and the box of the part of
    /// `triangle` in it: [`clip_triangle`] to the bin's [`Binning::slab`], with the crossings
    /// of each plane computed once for the two bins sharing it.
    fn clip(
        &self,
        triangle: &[Vec3; 3],
        axis: usize,
        bins: RangeInclusive<usize>,
        mut part: impl FnMut(usize, Aabb),
    ) {
        let mut below = plane_crossings(triangle, axis, self.slab(axis, *bins.start()).0);
        for bin in bins {
            let (lo, hi) = self.slab(axis, bin);
            let above = plane_crossings(triangle, axis, hi);
            part(
                bin,
                vertices_between(triangle, axis, lo, hi)
                    .union(below)
                    .union(above),
            );
            below = above;
        }
    }

    /// The span of bin `bin` along `axis`, unbounded at the ends so that no part is lost to
    /// rounding.
    fn slab(&self, axis: usize, bin: usize) -> (f32, f32) {
        let lo = if bin == 0 {
            f32::NEG_INFINITY
        } else {
            self.plane(axis, bin)
        };
        let hi = if bin + 1 == self.count {
            f32::INFINITY
        } else {
            self.plane(axis, bin + 1)
        };
        (lo, hi)
    }
}

/// How to split a node's references in two.
#[derive(Clone, Copy)]
enum SplitKind {
    /// By centroid bin: references with a centroid bin below `bin` go left.
    Object,
    /// At a spatial bin plane: references ending below bin `bin` go left, those starting
    /// from it go right, and those across are cut in two.
    Spatial,
}

/// The best split of a range found by a sweep: its kind, the axis, the first bin of the
/// right side, the cost relative to one block test over the node's whole area, the area
/// shared by the two sides' boxes, and the sides' reference counts (at most, for a spatial
/// split).
#[derive(Clone, Copy)]
struct Split {
    kind: SplitKind,
    axis: usize,
    bin: usize,
    cost: f32,
    overlap: f32,
    counts: (usize, usize),
}

/// The best split at the planes between the first `bins` bins of each axis, if any leaves
/// references on both sides: a sweep over the bins' boxes (`bounds`) and the counts of
/// references on the left of the planes after each bin (`left_counts`) and on the right of
/// those before it (`right_counts`; the two are equal for object splits). `area` is the
/// node's box's half area, `max_refs` the most references the two sides may hold together.
/// Planes are tried in order of axis, then of bin, the first of equal costs kept.
fn sweep<const B: usize>(
    kind: SplitKind,
    bins: usize,
    bounds: &[[Aabb; B]; 3],
    left_counts: &[[usize; B]; 3],
    right_counts: &[[usize; B]; 3],
    area: f32,
    max_refs: usize,
) -> Option<Split> {
    let mut best: Option<Split> = None;
    // At `b`, for the plane before bin `b` of the current axis: the right side's term of the
    // cost (half area times blocks) and its reference count.
    let mut suffix = [(0.0, 0); B];
    for axis in 0..3 {
        let (mut right, mut nr) = (Aabb::EMPTY, 0);
        for b in (1..bins).rev() {
            right = right.union(bounds[axis][b]);
            nr += right_counts[axis][b];
            suffix[b] = (right.half_area() * blocks(nr), nr);
        }
        let (mut left, mut nl) = (Aabb::EMPTY, 0);
        for (bin, &(right_cost, nr)) in suffix.iter().enumerate().take(bins).skip(1) {
            left = left.union(bounds[axis][bin - 1]);
            nl += left_counts[axis][bin - 1];
            if nl == 0 || nr == 0 || nl + nr > max_refs {
                continue;
            }
            let cost = NODE_COST + (left.half_area() * blocks(nl) + right_cost) / area;
            if best.as_ref().is_none_or(|s| cost < s.cost) {
                best = Some(Split {
                    kind,
                    axis,
                    bin,
                    cost,
                    overlap: 0.0,
                    counts: (nl, nr),
                });
            }
        }
    }
    // Only the best split's overlap is needed: its sides' boxes again, rather than at every
    // improvement on the way.
    best.map(|s| {
        let side = |b: &[Aabb]| b.iter().fold(Aabb::EMPTY, |u, &b| u.union(b));
        let (left, right) = bounds[s.axis][..bins].split_at(s.bin);
        Split {
            overlap: side(left).intersect(side(right)).half_area(),
            ..s
        }
    })
}

/// What a pass over references gathers (boxes, bins): it starts empty, and what is gathered
/// over two parts of a range merges into that of the whole.
trait Gather: Send + Sized {
    /// Nothing gathered yet.
    const EMPTY: Self;

    /// Adds what `o` gathered.
    fn merge(&mut self, o: &Self);
}

/// `fold` over `refs` into `acc`, in place; long ranges in parallel chunks, each from
/// [`Gather::EMPTY`], merged.
#[inline]
fn fold_references<T: Gather>(
    refs: &[Reference],
    acc: &mut T,
    fold: impl Fn(&mut T, &Reference) + Sync,
) {
    if refs.len() > PARALLEL_MIN {
        let chunks = refs
            .par_chunks(PARALLEL_MIN)
            .map(|chunk| {
                let mut part = T::EMPTY;
                chunk.iter().for_each(|r| fold(&mut part, r));
                part
            })
            .reduce(
                || T::EMPTY,
                |mut a, b| {
                    a.merge(&b);
                    a
                },
            );
        acc.merge(&chunks);
    } else {
        refs.iter().for_each(|r| fold(acc, r));
    }
}

/// The binary tree builder over references to the triangles.
struct Builder<'a> {
    triangles: &'a [[Vec3; 3]],
    /// Half the area of the root's box, which [`SPATIAL_OVERLAP`] is relative to.
    root_area: f32,
    /// [`MAX_SAH_DEPTH`], or less in tests.
    max_sah_depth: usize,
}

impl Builder<'_> {
    /// Boxes of the references, and of their centroids.
    fn range_bounds(&self, refs: &[Reference]) -> RangeBounds {
        let mut range = RangeBounds::EMPTY;
        fold_references(refs, &mut range, RangeBounds::add);
        range
    }

    /// The best object split: by binned SAH over the references' centroids (Wald 2007).
    fn object_split(
        &self,
        refs: &[Reference],
        range: &RangeBounds,
        binning: &Binning,
    ) -> Option<Split> {
        let mut bins = Bins::EMPTY;
        fold_references(refs, &mut bins, |bins, r| bins.add(r, binning));
        let area = range.bounds.half_area().max(f32::MIN_POSITIVE);
        sweep(
            SplitKind::Object,
            binning.count,
            &bins.bounds,
            &bins.count,
            &bins.count,
            area,
            refs.len(),
        )
    }

    /// The best spatial split (Stich et al. 2009): each reference chopped into the spatial
    /// bins it spans, each part's box that of the triangle clipped to the bin
    /// ([`clip_triangle`]) within the reference's box; at most `budget` references added.
    fn spatial_split(
        &self,
        refs: &[Reference],
        bounds: Aabb,
        budget: usize,
    ) -> Option<(Split, Binning)> {
        let binning = Binning::new(bounds, SPATIAL_BINS);
        let mut bins = SpatialBins::EMPTY;
        fold_references(refs, &mut bins, |bins, r| {
            let (firsts, lasts) = (binning.bins(r.bounds.lo), binning.bins(r.bounds.hi));
            for (a, (first, last)) in firsts.into_iter().zip(lasts).enumerate() {
                bins.entries[a][first] += 1;
                bins.exits[a][last] += 1;
                if first == last {
                    bins.bounds[a][first] = bins.bounds[a][first].union(r.bounds);
                    continue;
                }
                let triangle = &self.triangles[r.triangle as usize];
                binning.clip(triangle, a, first..=last, |b, part| {
                    bins.bounds[a][b] = bins.bounds[a][b].union(part.intersect(r.bounds));
                });
            }
        });
        let area = bounds.half_area().max(f32::MIN_POSITIVE);
        sweep(
            SplitKind::Spatial,
            SPATIAL_BINS,
            &bins.bounds,
            &bins.entries,
            &bins.exits,
            area,
            refs.len() + budget,
        )
        .map(|s| (s, binning))
    }

    /// Splits `refs` at `split` of `binning`, cutting the references across the plane in
    /// two; a part left empty by rounding is dropped (the other then holds all of the
    /// reference's triangle part). Returns the two sides and their bounds.
    fn spatial_partition(
        &self,
        refs: &[Reference],
        binning: &Binning,
        split: &Split,
    ) -> [(Vec<Reference>, RangeBounds); 2] {
        let (axis, plane) = (split.axis, binning.plane(split.axis, split.bin));
        let mut sides = [
            (Vec::with_capacity(split.counts.0), RangeBounds::EMPTY),
            (Vec::with_capacity(split.counts.1), RangeBounds::EMPTY),
        ];
        let [left, right] = &mut sides;
        let mut push_left = |r: Reference| {
            left.1.add(&r);
            left.0.push(r);
        };
        let mut push_right = |r: Reference| {
            right.1.add(&r);
            right.0.push(r);
        };
        for r in refs {
            if binning.bin(r.bounds.hi[axis], axis) < split.bin {
                push_left(*r);
            } else if binning.bin(r.bounds.lo[axis], axis) >= split.bin {
                push_right(*r);
            } else {
                let triangle = &self.triangles[r.triangle as usize];
                let part = |lo, hi| Reference {
                    bounds: clip_triangle(triangle, axis, lo, hi).intersect(r.bounds),
                    triangle: r.triangle,
                };
                let (l, h) = (part(f32::NEG_INFINITY, plane), part(plane, f32::INFINITY));
                match (l.bounds.is_empty(), h.bounds.is_empty()) {
                    (true, false) => push_right(h),
                    (false, true) => push_left(l),
                    (false, false) => {
                        push_left(l);
                        push_right(h);
                    }
                    // Both empty can only come from rounding: keep the reference whole.
                    (true, true) => push_left(*r),
                }
            }
        }
        sides
    }

    /// Splits `refs` at the median centroid along the widest centroid axis; returns the
    /// left half's length.
    fn median_split(&self, refs: &mut [Reference], range: &RangeBounds) -> usize {
        let axis = (range.centroids.hi - range.centroids.lo).max_position();
        let key = |r: &Reference| r.centroid()[axis];
        let mid = refs.len() / 2;
        refs.select_nth_unstable_by(mid, |a, b| key(a).total_cmp(&key(b)));
        mid
    }

    /// The best split of a node of `refs` by SAH, an object split or, where the object
    /// split's sides overlap by more than [`SPATIAL_OVERLAP`] of the root's area and the
    /// budget allows, a spatial one.
    fn best_split(
        &self,
        refs: &[Reference],
        range: &RangeBounds,
        budget: usize,
    ) -> (Option<Split>, Binning) {
        let n = refs.len();
        let binning = Binning::new(range.centroids, n.clamp(MIN_BINS, BINS));
        let object = self.object_split(refs, range, &binning);
        let overlaps = object
            .as_ref()
            .is_none_or(|s| s.overlap > SPATIAL_OVERLAP * self.root_area);
        if budget == 0 || !overlaps {
            return (object, binning);
        }
        match self.spatial_split(refs, range.bounds, budget) {
            Some((s, spatial))
                if object
                    .as_ref()
                    .is_none_or(|o| s.cost * SPATIAL_PENALTY < o.cost) =>
            {
                (Some(s), spatial)
            }
            _ => (object, binning),
        }
    }

    /// The subtree over `refs`, whose bounds are `range`, which may add up to `budget`
    /// references by spatial splits.
    fn build(
        &self,
        refs: &mut [Reference],
        range: &RangeBounds,
        budget: usize,
        depth: usize,
    ) -> BinaryNode {
        let n = refs.len();
        let leaf = |refs: &[Reference]| {
            debug_assert!(refs.len() <= MAX_LEAF);
            let mut triangles = [0; MAX_LEAF];
            for (t, r) in triangles.iter_mut().zip(refs) {
                *t = r.triangle;
            }
            BinaryNode::Leaf {
                bounds: range.bounds,
                count: refs.len(),
                triangles,
            }
        };
        if n <= 1 {
            return leaf(refs);
        }
        if depth >= self.max_sah_depth {
            if n <= MAX_LEAF {
                return leaf(refs);
            }
            let mid = self.median_split(refs, range);
            return self.halves(range.bounds, refs, mid, budget, depth);
        }
        let (split, binning) = self.best_split(refs, range, budget);
        match split {
            Some(s) if n <= MAX_LEAF && s.cost >= blocks(n) => leaf(refs),
            Some(
                s @ Split {
                    kind: SplitKind::Spatial,
                    ..
                },
            ) => {
                let [(mut left, l), (mut right, r)] = self.spatial_partition(refs, &binning, &s);
                let budget = budget.saturating_sub(left.len() + right.len() - n);
                self.inner(
                    range.bounds,
                    (&mut left, &l),
                    (&mut right, &r),
                    budget,
                    depth,
                )
            }
            Some(s) => {
                let (mid, [l, r]) =
                    partition(refs, |r| binning.bin(r.centroid_on(s.axis), s.axis) < s.bin);
                let (left, right) = refs.split_at_mut(mid);
                self.inner(range.bounds, (left, &l), (right, &r), budget, depth)
            }
            // All centroids equal: any halving is as good as another.
            None if n > MAX_LEAF => self.halves(range.bounds, refs, n / 2, budget, depth),
            None => leaf(refs),
        }
    }

    /// The node over `refs[..mid]` and `refs[mid..]`, whose box is `bounds`.
    fn halves(
        &self,
        bounds: Aabb,
        refs: &mut [Reference],
        mid: usize,
        budget: usize,
        depth: usize,
    ) -> BinaryNode {
        let (left, right) = refs.split_at_mut(mid);
        let (l, r) = (self.range_bounds(left), self.range_bounds(right));
        self.inner(bounds, (left, &l), (right, &r), budget, depth)
    }

    /// The node over two sides (references and their bounds), built in parallel for big
    /// nodes; the duplication budget is shared in proportion to their sizes (as Embree
    /// does), so the tree does not depend on the threads' timing.
    fn inner(
        &self,
        bounds: Aabb,
        (left, left_range): (&mut [Reference], &RangeBounds),
        (right, right_range): (&mut [Reference], &RangeBounds),
        budget: usize,
        depth: usize,
    ) -> BinaryNode {
        let (nl, n) = (left.len(), left.len() + right.len());
        let left_budget = (budget as u64 * nl as u64 / n as u64) as usize;
        let right_budget = budget - left_budget;
        let mut build_left = || self.build(left, left_range, left_budget, depth + 1);
        let mut build_right = || self.build(right, right_range, right_budget, depth + 1);
        let children = if n > PARALLEL_MIN {
            rayon::join(build_left, build_right)
        } else {
            (build_left(), build_right())
        };
        BinaryNode::Inner {
            bounds,
            children: Box::new([children.0, children.1]),
        }
    }
}

/// Reorders `refs` so that those going `left` come first, by one pass swapping each to the
/// end of the left run (the order of each side, which the leaves keep, is that pass's);
/// returns the left side's length and the bounds of both sides.
fn partition(
    refs: &mut [Reference],
    left: impl Fn(&Reference) -> bool,
) -> (usize, [RangeBounds; 2]) {
    let mut mid = 0;
    let mut sides = [RangeBounds::EMPTY; 2];
    for i in 0..refs.len() {
        // Tested in place: the axis picked at run time would send a copy through memory.
        let goes_left = left(&refs[i]);
        let r = refs[i];
        if goes_left {
            sides[0].add(&r);
            refs[i] = refs[mid];
            refs[mid] = r;
            mid += 1;
        } else {
            sides[1].add(&r);
        }
    }
    (mid, sides)
}

/// The binary tree over `triangles` (not empty), with spatial splits adding at most
/// `split_budget` references per triangle.
fn binary_tree(triangles: &[[Vec3; 3]], max_sah_depth: usize, split_budget: f32) -> BinaryNode {
    let mut refs: Vec<Reference> = (0..triangles.len() as u32)
        .into_par_iter()
        .map(|i| Reference {
            bounds: Aabb::of_triangle(&triangles[i as usize]),
            triangle: i,
        })
        .collect();
    let n = refs.len();
    let budget = ((n as f64 * split_budget as f64) as usize).min(MAX_TRIANGLES.saturating_sub(n));
    let mut builder = Builder {
        triangles,
        root_area: 0.0,
        max_sah_depth,
    };
    let range = builder.range_bounds(&refs);
    builder.root_area = range.bounds.half_area();
    builder.build(&mut refs, &range, budget, 0)
}

/// Collapses the binary tree into eight-wide nodes, in depth-first order, and lays the
/// leaves' triangles out in lanes, a leaf's triangles in consecutive lanes.
struct Collapser<'a> {
    triangles: &'a [[Vec3; 3]],
    ids: &'a [(u32, u32)],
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
            BinaryNode::Leaf {
                count, triangles, ..
            } => {
                let first = self.place(*count);
                for &i in &triangles[..*count] {
                    self.lanes.push(self.triangles[i as usize]);
                    self.lane_ids.push(self.ids[i as usize]);
                }
                ChildRef::leaf(first, *count)
            }
            BinaryNode::Inner { children, .. } => {
                ChildRef::node(self.node(&[&children[0], &children[1]]))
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
    fn node(&mut self, first: &[&BinaryNode]) -> usize {
        let mut children = [first[0]; LANES];
        children[..first.len()].copy_from_slice(first);
        let mut len = first.len();
        while len < LANES {
            let widest = children[..len]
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
            children[len] = &grand[1];
            len += 1;
        }
        let index = self.nodes.len();
        // Empty slots keep the empty box, which no ray meets.
        let (inf, neg_inf) = ([f32::INFINITY; LANES], [f32::NEG_INFINITY; LANES]);
        let mut bounds = [inf, inf, inf, neg_inf, neg_inf, neg_inf];
        let mut refs = [ChildRef::EMPTY; LANES];
        self.nodes.push(Node {
            bounds: bounds.map(Row),
            children: refs,
        });
        // Leaves first, so that sibling leaves lie in the same packs.
        let is_leaf = |c: &&&BinaryNode| matches!(c, BinaryNode::Leaf { .. });
        let leaves = children[..len].iter().filter(is_leaf);
        let inner = children[..len].iter().filter(|c| !is_leaf(c));
        for (lane, c) in leaves.chain(inner).enumerate() {
            let b = c.bounds();
            for a in 0..3 {
                bounds[a][lane] = b.lo[a];
                bounds[3 + a][lane] = b.hi[a];
            }
            refs[lane] = self.child(c);
        }
        self.nodes[index] = Node {
            bounds: bounds.map(Row),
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
    build_with(triangles, ids, max_sah_depth, SPLIT_BUDGET)
}

/// [`build_with_depth`], with spatial splits adding at most `split_budget` references per
/// triangle (and never more than the node layout addresses).
fn build_with(
    triangles: &[[Vec3; 3]],
    ids: &[(u32, u32)],
    max_sah_depth: usize,
    split_budget: f32,
) -> WideBvh {
    if triangles.is_empty() {
        return WideBvh {
            nodes: HugeArray::from_slice(&[]),
            packs: HugeArray::from_slice(&[]),
            ids: Vec::new(),
            root: None,
        };
    }
    let tree = binary_tree(triangles, max_sah_depth, split_budget);
    let mut collapser = Collapser {
        triangles,
        ids,
        nodes: Vec::with_capacity(triangles.len() / LANES),
        lane_ids: Vec::with_capacity(2 * triangles.len()),
        lanes: Vec::with_capacity(2 * triangles.len()),
    };
    // The root is always a node, so that rays missing the scene's box stop at once.
    let root = match &tree {
        BinaryNode::Inner { children, .. } => collapser.node(&[&children[0], &children[1]]),
        leaf => collapser.node(&[leaf]),
    };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::test_scenes::{lcg, random_rays};
    use crate::accel::wide::lanes::Portable;
    use crate::accel::wide::traverse::PreparedRay;
    use crate::accel::WatertightRay;
    use proptest::prelude::*;

    type Point = [f64; 3];

    fn to_f64(p: Vec3) -> Point {
        [p.x as f64, p.y as f64, p.z as f64]
    }

    /// The polygon `poly` clipped to `sign · (p[axis] − plane) ≥ 0`, in double precision
    /// (Sutherland–Hodgman): the reference for [`clip_triangle`].
    fn clip_polygon(poly: &[Point], axis: usize, plane: f64, sign: f64) -> Vec<Point> {
        let inside = |p: &Point| sign * (p[axis] - plane) >= 0.0;
        let mut out = Vec::new();
        for (k, p) in poly.iter().enumerate() {
            let q = &poly[(k + 1) % poly.len()];
            if inside(p) {
                out.push(*p);
            }
            if inside(p) != inside(q) {
                let s = (plane - p[axis]) / (q[axis] - p[axis]);
                let mut x: Point = std::array::from_fn(|a| p[a] + (q[a] - p[a]) * s);
                x[axis] = plane;
                out.push(x);
            }
        }
        out
    }

    /// Points in `[-2, 2]³`, half of them on a grid of quarters, so that vertices often lie
    /// on the clipping planes or share their coordinates.
    fn point() -> impl Strategy<Value = Vec3> {
        prop_oneof![
            prop::array::uniform3(-2.0f32..2.0).prop_map(Vec3::from),
            prop::array::uniform3(-8i32..8).prop_map(|a| Vec3::from(a.map(|x| x as f32 * 0.25))),
        ]
    }

    /// A slab bound: finite (on the grid or not) or infinite.
    fn bound(infinity: f32) -> impl Strategy<Value = f32> {
        prop_oneof![
            -2.5f32..2.5,
            (-8i32..8).prop_map(|x| x as f32 * 0.25),
            Just(infinity),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(3000))]

        /// The clipped box contains every point of the triangle in the slab (samples, and
        /// the double-precision clipped polygon), and is that polygon's box within
        /// rounding; it is empty exactly when the triangle misses the slab.
        #[test]
        fn clipping_gives_the_box_of_the_part_in_the_slab(
            t in [point(), point(), point()],
            axis in 0usize..3,
            lo in bound(f32::NEG_INFINITY),
            hi in bound(f32::INFINITY),
        ) {
            let (lo, hi) = (lo.min(hi), lo.max(hi));
            let clipped = clip_triangle(&t, axis, lo, hi);
            let v = t.map(to_f64);
            let poly = clip_polygon(&v, axis, lo as f64, 1.0);
            let poly = clip_polygon(&poly, axis, hi as f64, -1.0);
            prop_assert_eq!(clipped.is_empty(), poly.is_empty(), "{:?} {:?}", clipped, poly);
            if poly.is_empty() {
                return Ok(());
            }
            let (blo, bhi) = (to_f64(clipped.lo), to_f64(clipped.hi));
            let scale = 1.0 + v.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
            let inside = |p: &Point, tol: f64| (0..3).all(|a| blo[a] - tol <= p[a] && p[a] <= bhi[a] + tol);
            for p in &poly {
                prop_assert!(inside(p, 1e-12 * scale), "vertex {:?} outside {:?}", p, clipped);
            }
            for a in 0..3 {
                let plo = poly.iter().map(|p| p[a]).fold(f64::INFINITY, f64::min);
                let phi = poly.iter().map(|p| p[a]).fold(f64::NEG_INFINITY, f64::max);
                prop_assert!(plo - blo[a] <= 1e-5 * scale && bhi[a] - phi <= 1e-5 * scale,
                    "axis {}: box {:?}, polygon {}..{}", a, clipped, plo, phi);
            }
            for i in 0..=20 {
                for j in 0..=20 - i {
                    let (u, w) = (i as f64 / 20.0, j as f64 / 20.0);
                    let p: Point = std::array::from_fn(|a| v[0][a] + u * (v[1][a] - v[0][a]) + w * (v[2][a] - v[0][a]));
                    if (lo as f64..=hi as f64).contains(&p[axis]) {
                        prop_assert!(inside(&p, 1e-12 * scale), "sample {:?} outside {:?}", p, clipped);
                    }
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2000))]

        /// Clipping to a run of bins gives, bin by bin, the bits of [`clip_triangle`] to the
        /// bin's slab (the spatial binning relies on it for the same trees).
        #[test]
        fn clipping_to_bins_matches_clipping_to_each_slab(
            t in [point(), point(), point()],
            axis in 0usize..3,
            extent in [point(), point()],
            count in 1usize..=SPATIAL_BINS,
            ends in (0usize..SPATIAL_BINS, 0usize..SPATIAL_BINS),
        ) {
            let extent = Aabb { lo: extent[0].min(extent[1]), hi: extent[0].max(extent[1]) };
            let binning = Binning::new(extent, count);
            let (first, last) = (ends.0.min(ends.1) % count, ends.0.max(ends.1) % count);
            let (first, last) = (first.min(last), first.max(last));
            let mut seen = Vec::new();
            binning.clip(&t, axis, first..=last, |b, part| seen.push((b, part)));
            prop_assert_eq!(seen.len(), last - first + 1);
            for (k, (b, part)) in seen.into_iter().enumerate() {
                prop_assert_eq!(b, first + k);
                let (lo, hi) = binning.slab(axis, b);
                let want = clip_triangle(&t, axis, lo, hi);
                let bits = |a: Aabb| [a.lo.to_array(), a.hi.to_array()].map(|v| v.map(f32::to_bits));
                prop_assert_eq!(bits(part), bits(want), "bin {} of {}..={}", b, first, last);
            }
        }
    }

    /// `n` seeded triangles in `[-4, 4]³`, a third of each kind: long thin slivers (two far
    /// vertices, the third close to one of them), large slanted ones, and small ones; ids
    /// `(0, i)`.
    fn sliver_scene(seed: u64, n: usize) -> (Vec<[Vec3; 3]>, Vec<(u32, u32)>) {
        let mut st = seed;
        let mut r = || lcg(&mut st) * 2.0 - 1.0;
        let mut v = |size: f32| Vec3::new(r(), r(), r()) * size;
        let triangles = (0..n)
            .map(|i| match i % 3 {
                0 => {
                    let (a, b) = (v(4.0), v(4.0));
                    [a, b, b + v(0.05)]
                }
                1 => [v(4.0), v(4.0), v(4.0)],
                _ => {
                    let c = v(4.0);
                    [c + v(0.2), c + v(0.2), c + v(0.2)]
                }
            })
            .collect();
        (triangles, (0..n as u32).map(|i| (0, i)).collect())
    }

    /// The leaves of `bvh` (box and triangle indices), after checking on the way that every
    /// node's box contains its children's, that each lane holds its triangle's vertices, and
    /// that no leaf holds a triangle twice.
    fn leaves(bvh: &WideBvh, triangles: &[[Vec3; 3]]) -> Vec<(Aabb, Vec<u32>)> {
        let lane_box = |node: &Node, lane: usize| Aabb {
            lo: Vec3::from(std::array::from_fn(|a| node.bounds[a].0[lane])),
            hi: Vec3::from(std::array::from_fn(|a| node.bounds[3 + a].0[lane])),
        };
        let mut out = Vec::new();
        let mut todo = vec![(bvh.root.expect("a root"), None::<Aabb>)];
        while let Some((r, parent)) = todo.pop() {
            let node = &bvh.nodes[r.0 as usize];
            for lane in (0..LANES).filter(|&l| node.children[l] != ChildRef::EMPTY) {
                let b = lane_box(node, lane);
                assert!(!b.is_empty());
                if let Some(p) = parent {
                    assert!(p.contains(b), "{p:?} does not contain its child {b:?}");
                }
                let child = node.children[lane];
                let Some((first, count)) = child.leaf_lanes() else {
                    todo.push((child, Some(b)));
                    continue;
                };
                let mut held: Vec<u32> = (first..first + count)
                    .map(|l| {
                        let i = bvh.ids[l].1;
                        let v = [0, 1, 2].map(|k| bvh.packs[l / LANES].vertex(l % LANES, k));
                        assert_eq!(v, triangles[i as usize]);
                        i
                    })
                    .collect();
                held.sort_unstable();
                let before = held.len();
                held.dedup();
                assert_eq!(held.len(), before, "a leaf holds a triangle twice");
                out.push((b, held));
            }
        }
        out
    }

    /// Whether `p` is in `b` (in double precision).
    fn in_box(b: &Aabb, p: &Point) -> bool {
        let (lo, hi) = (to_f64(b.lo), to_f64(b.hi));
        (0..3).all(|a| lo[a] <= p[a] && p[a] <= hi[a])
    }

    /// On scenes of slivers and large triangles: boxes contain their children, no leaf
    /// holds a triangle twice, every point of every triangle (samples) lies in the box of a
    /// leaf holding it, the references stay within the budget, and spatial splits happen
    /// (more references than triangles) exactly when there is a budget.
    #[test]
    fn spatial_split_trees_cover_every_triangle_within_the_budget() {
        for (seed, n, split_budget) in [(1, 600, 0.5), (2, 1500, 1.0), (3, 900, 0.1), (4, 600, 0.0)]
        {
            let (triangles, ids) = sliver_scene(seed, n);
            let bvh = build_with(&triangles, &ids, MAX_SAH_DEPTH, split_budget);
            let leaves = leaves(&bvh, &triangles);
            let mut holders = vec![Vec::new(); n];
            for (k, (_, held)) in leaves.iter().enumerate() {
                for &i in held {
                    holders[i as usize].push(k);
                }
            }
            let references: usize = holders.iter().map(Vec::len).sum();
            let max = n + (n as f32 * split_budget) as usize;
            assert!(references <= max, "{references} references, budget {max}");
            if split_budget > 0.0 {
                assert!(references > n, "seed {seed}: no spatial split");
            } else {
                assert_eq!(references, n);
            }
            for (i, t) in triangles.iter().enumerate() {
                let v = t.map(to_f64);
                for a in 0..=10 {
                    for b in 0..=10 - a {
                        let (u, w) = (a as f64 / 10.0, b as f64 / 10.0);
                        let p: Point = std::array::from_fn(|c| {
                            (1.0 - u - w) * v[0][c] + u * v[1][c] + w * v[2][c]
                        });
                        assert!(
                            holders[i].iter().any(|&k| in_box(&leaves[k].0, &p)),
                            "seed {seed}: point {p:?} of triangle {i} in no leaf holding it"
                        );
                    }
                }
            }
        }
    }

    /// Closest hits and occlusion on a sliver scene built with spatial splits are those of
    /// testing every triangle.
    #[test]
    fn spatial_split_trees_match_brute_force() {
        let (triangles, ids) = sliver_scene(5, 1200);
        let bvh = build_with(&triangles, &ids, MAX_SAH_DEPTH, 1.0);
        let mut hits = 0;
        for ray in random_rays(6, 3000) {
            let wr = WatertightRay::new(&ray);
            let want = triangles
                .iter()
                .filter_map(|t| wr.intersect(t, ray.t_max).map(|(t, _)| t))
                .min_by(f32::total_cmp);
            let prepared = PreparedRay::new(Portable, &ray);
            let got = bvh.closest_hit(&ray, &prepared);
            assert_eq!(
                got.as_ref().map(|h| h.t.to_bits()),
                want.map(f32::to_bits),
                "{ray:?}"
            );
            if let Some(h) = got {
                let t = &triangles[bvh.ids[h.index].1 as usize];
                assert_eq!(wr.intersect(t, ray.t_max).map(|(t, _)| t), Some(h.t));
                hits += 1;
            }
            assert_eq!(bvh.occluded(&ray, &prepared), want.is_some(), "{ray:?}");
        }
        assert!(hits > 500, "only {hits} hits");
    }

    /// FNV-1a over the bits of every node (boxes and children), every pack's vertices and
    /// every lane's ids, in memory order: equal only for the same tree.
    fn fingerprint(bvh: &WideBvh) -> u64 {
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        let mut eat = |word: u32| {
            for byte in word.to_le_bytes() {
                hash = (hash ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
        };
        for node in bvh.nodes.iter() {
            for (plane, lane) in (0..6).flat_map(|p| (0..LANES).map(move |l| (p, l))) {
                eat(node.bounds[plane].0[lane].to_bits());
            }
            node.children.iter().for_each(|c| eat(c.0));
        }
        for (pack, lane, k) in (0..bvh.packs.len())
            .flat_map(|p| (0..LANES).flat_map(move |l| (0..3).map(move |k| (p, l, k))))
        {
            let v = bvh.packs[pack].vertex(lane, k);
            v.to_array().iter().for_each(|x| eat(x.to_bits()));
        }
        for &(shape, prim) in &bvh.ids {
            eat(shape);
            eat(prim);
        }
        eat(bvh.root.map_or(u32::MAX, |r| r.0));
        hash
    }

    /// The trees of seeded scenes are those the builder made before its speed-ups (commit
    /// 510d586): the build may get faster but must take the same decisions, bit for bit.
    /// Covers object and spatial splits, the parallel path (over [`PARALLEL_MIN`]
    /// references) and the median splits below the SAH depth. A deliberate change of the
    /// tree must update these fingerprints (and say why).
    #[test]
    fn trees_keep_their_fingerprints() {
        for (seed, n, max_sah_depth, split_budget, want) in [
            (11, 9000, MAX_SAH_DEPTH, SPLIT_BUDGET, 0xe163_14f5_de82_13be),
            (12, 2000, MAX_SAH_DEPTH, 0.0, 0x1730_14d7_3d13_7ede),
            (13, 1500, 5, SPLIT_BUDGET, 0x1507_094c_4e11_5499),
        ] {
            let (triangles, ids) = sliver_scene(seed, n);
            let bvh = build_with(&triangles, &ids, max_sah_depth, split_budget);
            assert_eq!(fingerprint(&bvh), want, "seed {seed}");
        }
    }
}
