//! ParDirCollapse (paper, Alg. 1; NOTES §2): directional parallel collapse of a cubical
//! complex, layer by layer, with an inhibitor set W.
//!
//! One layer computes L = closure of Border(X) once, then runs 18 sub-steps in the printed
//! order — direction t = x, y, z; orientation s = 0, 1; dimension d = 3, 2, 1 of f — each
//! removing every free pair (f, g) of the *current* X with that direction, orientation and
//! dimension, g ∉ W and f ∈ L (then g ∈ L too, L being closed). By Cor. 6 the pairs of one
//! sub-step can be removed together, so a sub-step runs in parallel.
//!
//! # Linear time
//! A face becomes free at most once: cofaces are only ever removed, so once it has exactly
//! one coface f it keeps f until f or itself goes, and then it is never free again. Each
//! free face g waits in the queue of its sub-step (t, s, d), packed in a `u32` (anchor and
//! mask; f is recovered from t and s). Removing (f, g) changes the coface counts of the
//! faces of f only: the facets of f (which may become facets, i.e. be born, or free) and
//! of g (which may become free). Only those are examined, so the work is proportional to
//! the number of faces, plus the queue of each layer.
//!
//! # Determinism
//! The set of pairs removed by a sub-step is a function of X, W and L alone (Cor. 6: the
//! removals of one sub-step do not change which of its pairs are free), queues are split
//! into chunks or slabs whose results are concatenated in order, and a queue is
//! deduplicated before its sub-step runs, so the result and the dates do not depend on the
//! number of threads.

use crate::complex::{CubicalComplex, Face};
use crate::dates::Dates;
use rayon::prelude::*;

/// Decides, when an edge is about to be removed, whether to add it to W instead (the
/// one-pass variant of Alg. 2, [`Variant::OnePass`](crate::Variant::OnePass)).
pub trait EdgeGuard: Sync {
    /// Whether `edge`, anchored at `corner` (unpadded) and born at `birth` (Def. 8, as
    /// recorded so far; the current layer if it was never a facet), must be kept rather
    /// than removed in `layer` (1-based).
    fn keep(&self, edge: Face, corner: [i64; 3], birth: u32, layer: u32) -> bool;
}

/// Parameters of [`par_dir_collapse`] besides X and W.
#[derive(Clone, Copy, Default)]
pub struct CollapseOptions<'a> {
    /// ℓ, the number of layers to run; `None` for +∞ (until no free face outside W remains).
    pub layers: Option<u32>,
    /// Where to record birth and death dates (Def. 7-8), if anywhere.
    pub dates: Option<&'a Dates>,
    /// Adds edges to W during the collapse; needs `dates` recording edges.
    pub guard: Option<&'a dyn EdgeGuard>,
    /// Called after each layer with the fraction of X's faces removed so far.
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
}

/// What a run of [`par_dir_collapse`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CollapseStats {
    /// Number of layers run (executions of Alg. 1's main loop).
    pub layers: u32,
    /// Number of free pairs removed.
    pub removed_pairs: u64,
    /// Largest number of queued free faces, at the start of a layer or after a sub-step.
    pub peak_queue: usize,
}

/// Largest number of grid points whose faces fit the 29 bits of a queue entry's anchor.
pub const MAX_GRID_POINTS: usize = 1 << 29;

/// ParDirCollapse(X, W, ℓ) (Alg. 1): collapses `x` in place, never removing a face of `w`.
///
/// `w` is the inhibitor set W, a subcomplex on the same grid: a pair (f, g) is removed only
/// if g ∉ W, and since W is closed, f ∈ W would imply g ∈ W, so no face of W is removed. W
/// may grow during the run through [`CollapseOptions::guard`]. With `layers: None` the
/// result has no free face outside W. Runs on the current rayon pool.
///
/// Panics (programming errors) if the grids of X, W and the dates differ, if the grid has
/// more than [`MAX_GRID_POINTS`] points, or if a guard is given without edges' dates.
pub fn par_dir_collapse(
    x: &mut CubicalComplex,
    w: &mut CubicalComplex,
    options: &CollapseOptions,
) -> CollapseStats {
    assert_eq!(x.shape(), w.shape(), "X and W must share their grid");
    assert!(
        x.grid_len() <= MAX_GRID_POINTS,
        "grid too large for u32 queues"
    );
    if let Some(dates) = options.dates {
        assert_eq!(dates.len_points(), x.grid_len(), "dates of another grid");
    }
    assert!(
        options.guard.is_none()
            || options
                .dates
                .is_some_and(|d| [1, 2, 4].iter().all(|&m| d.selection().contains(m))),
        "an edge guard needs the edges' birth dates"
    );
    Collapser::new(x, w, options).run()
}

/// Z planes per slab of [`Collapser::try_remove_all`]: at least one, so that a slab spans
/// every stride; two give enough slabs per phase to balance the threads.
const SLAB_PLANES: usize = 2;

/// Queue entries per parallel task.
const CHUNK: usize = 4096;

/// Number of sub-steps of a layer: 3 directions × 2 orientations × 3 dimensions.
const SUB_STEPS: usize = 18;

/// The sub-step (t, s, d) as an index in the printed loop order.
#[derive(Clone, Copy)]
struct SubStep {
    t: usize,
    upper: bool,
    d: u32,
}

impl SubStep {
    #[inline]
    fn index(t: usize, upper: bool, d: u32) -> usize {
        (t * 2 + upper as usize) * 3 + (3 - d as usize)
    }

    #[inline]
    fn from_index(b: usize) -> Self {
        Self {
            t: b / 6,
            upper: (b / 3) % 2 == 1,
            d: 3 - (b % 3) as u32,
        }
    }
}

#[inline]
fn pack(face: Face) -> u32 {
    ((face.anchor as u32) << 3) | face.mask as u32
}

#[inline]
fn unpack(entry: u32) -> Face {
    Face {
        anchor: (entry >> 3) as usize,
        mask: (entry & 7) as u8,
    }
}

/// Coface count of a present face and, when it is 1, the sub-step of its free pair.
enum Cofaces {
    None,
    One(usize),
    Many,
}

struct Collapser<'a> {
    x: &'a CubicalComplex,
    w: &'a CubicalComplex,
    /// The faces f of the free pairs (f, g) at the start of the layer: L = closure of
    /// Border(X) is the set of their faces, so f ∈ L is read on f's cofaces (see
    /// [`Collapser::in_border_closure`]) instead of writing whole closures.
    tops: CubicalComplex,
    strides: [usize; 3],
    /// Sum of the strides of each set of axes (bit t for axis t).
    offsets: [usize; 8],
    options: &'a CollapseOptions<'a>,
    queues: [Vec<u32>; SUB_STEPS],
    faces_at_start: u64,
}

impl<'a> Collapser<'a> {
    fn new(
        x: &'a mut CubicalComplex,
        w: &'a mut CubicalComplex,
        options: &'a CollapseOptions<'a>,
    ) -> Self {
        let strides = [0, 1, 2].map(|t| x.stride(t));
        let offsets: [usize; 8] = std::array::from_fn(|axes| {
            (0..3)
                .filter(|t| axes & (1 << t) != 0)
                .map(|t| strides[t])
                .sum()
        });
        let faces_at_start = x.face_counts().iter().sum::<usize>() as u64;
        Self {
            tops: CubicalComplex::empty(x.shape()),
            x,
            w,
            strides,
            offsets,
            options,
            queues: Default::default(),
            faces_at_start,
        }
    }

    fn run(mut self) -> CollapseStats {
        self.scan_free_faces();
        let mut stats = CollapseStats {
            layers: 0,
            removed_pairs: 0,
            peak_queue: 0,
        };
        let limit = self.options.layers.unwrap_or(u32::MAX);
        while stats.layers < limit {
            let (border, removable) = self.build_border_closure();
            stats.peak_queue = stats.peak_queue.max(border.len());
            if removable == 0 {
                self.clear_border_closure(&border);
                break;
            }
            stats.layers += 1;
            for b in 0..SUB_STEPS {
                stats.removed_pairs += self.sub_step(b, stats.layers) as u64;
                let queued = self.queues.iter().map(Vec::len).sum();
                stats.peak_queue = stats.peak_queue.max(queued);
            }
            self.clear_border_closure(&border);
            if let Some(progress) = self.options.progress {
                let removed = 2 * stats.removed_pairs;
                progress(removed as f64 / self.faces_at_start.max(1) as f64);
            }
        }
        stats
    }

    /// The coface f of a free face g in sub-step `step`.
    #[inline]
    fn coface(&self, g: Face, step: SubStep) -> Face {
        let anchor = if step.upper {
            g.anchor - self.strides[step.t]
        } else {
            g.anchor
        };
        Face {
            anchor,
            mask: g.mask | (1 << step.t),
        }
    }

    /// Whether `f` ∈ L: some face containing `f` (itself included) is the f of a free pair
    /// at the layer's start. Those faces add a set A of axes to f's mask and are anchored
    /// lower along a subset of A; f itself, the usual answer, is tried first.
    #[inline]
    fn in_border_closure(&self, f: Face) -> bool {
        let free = 7 & !f.mask;
        let mut added = 0u8;
        loop {
            let mask = f.mask | added;
            let mut lower = added;
            loop {
                let top = Face {
                    anchor: f.anchor - self.offsets[lower as usize],
                    mask,
                };
                if self.tops.contains(top) {
                    return true;
                }
                if lower == 0 {
                    break;
                }
                lower = (lower - 1) & added;
            }
            if added == free {
                return false;
            }
            // Next subset of `free` in increasing order.
            added = (added.wrapping_sub(free)) & free;
        }
    }

    /// Counts the present faces of dimension dim(g) + 1 containing the present face `g`.
    #[inline]
    fn cofaces(&self, g: Face) -> Cofaces {
        let mut count = 0;
        let mut last = 0;
        let here = self.x.bits(g.anchor);
        for t in 0..3 {
            if g.mask & (1 << t) != 0 {
                continue;
            }
            let bit = 1u8 << (g.mask | (1 << t));
            if here & bit != 0 {
                count += 1;
                last = SubStep::index(t, false, g.dim() + 1);
            }
            if self.x.bits(g.anchor - self.strides[t]) & bit != 0 {
                count += 1;
                last = SubStep::index(t, true, g.dim() + 1);
            }
        }
        match count {
            0 => Cofaces::None,
            1 => Cofaces::One(last),
            _ => Cofaces::Many,
        }
    }

    /// Queues every free face of the initial X and records the birth (0) of its facets.
    fn scan_free_faces(&mut self) {
        let plane = self.strides[2];
        let planes = self.x.grid_len() / plane;
        // A few planes per task, and batches appended to the queues as they come, so that
        // the scan holds no second copy of the queues.
        const PLANES_PER_BATCH: usize = 64;
        for first in (0..planes).step_by(PLANES_PER_BATCH) {
            let this = &*self;
            let found: Vec<Vec<Vec<u32>>> = (first..planes.min(first + PLANES_PER_BATCH))
                .into_par_iter()
                .map(|z| this.scan_plane(z * plane..(z + 1) * plane))
                .collect();
            self.append_exact(found);
        }
    }

    /// The free faces anchored in `anchors`, by sub-step; records the birth (0) of facets.
    fn scan_plane(&self, anchors: std::ops::Range<usize>) -> Vec<Vec<u32>> {
        let mut found = vec![Vec::new(); SUB_STEPS];
        for anchor in anchors {
            let bits = self.x.bits(anchor);
            for mask in (0..8u8).filter(|m| bits & (1 << m) != 0) {
                let face = Face { anchor, mask };
                match self.cofaces(face) {
                    Cofaces::None => {
                        if let Some(dates) = self.options.dates {
                            dates.record_birth(face, 0);
                        }
                    }
                    Cofaces::One(b) => found[b].push(pack(face)),
                    Cofaces::Many => {}
                }
            }
        }
        found
    }

    /// Drops the queued faces that are no longer free and marks the f of every remaining
    /// free pair, which defines L. Returns the packed faces f (to clear the marks
    /// afterwards) and the number of free faces outside W.
    fn build_border_closure(&mut self) -> (Vec<u32>, usize) {
        let mut border = Vec::new();
        let mut removable = 0;
        for b in 0..SUB_STEPS {
            let step = SubStep::from_index(b);
            let mut queue = std::mem::take(&mut self.queues[b]);
            queue.retain(|&e| {
                let g = unpack(e);
                self.x.contains(g) && self.x.contains(self.coface(g, step))
            });
            border.extend(queue.iter().map(|&e| pack(self.coface(unpack(e), step))));
            removable += queue
                .iter()
                .filter(|&&e| !self.w.contains(unpack(e)))
                .count();
            self.queues[b] = queue;
        }
        let tops = &self.tops;
        border.par_iter().with_min_len(CHUNK).for_each(|&f| {
            tops.insert(unpack(f));
        });
        (border, removable)
    }

    fn clear_border_closure(&self, border: &[u32]) {
        let tops = &self.tops;
        border.par_iter().with_min_len(CHUNK).for_each(|&f| {
            tops.remove(unpack(f));
        });
    }

    /// One sub-step of `layer`: removes the free pairs of queue `b` that are in L and not
    /// blocked by W, then queues the faces they made free and records births.
    fn sub_step(&mut self, b: usize, layer: u32) -> usize {
        let step = SubStep::from_index(b);
        let mut queue = std::mem::take(&mut self.queues[b]);
        sort_and_dedup(&mut queue);
        let outcomes = self.try_remove_all(&queue, step, layer);
        let removed: Vec<u32> = queue
            .iter()
            .zip(&outcomes)
            .filter(|(_, o)| **o == Outcome::Removed)
            .map(|(&e, _)| e)
            .collect();
        let mut kept = outcomes.iter().map(|o| *o == Outcome::Kept);
        queue.retain(|_| kept.next() == Some(true));
        drop(outcomes);
        queue.shrink_to_fit();
        self.queues[b] = queue;
        self.after_removals(&removed, step, layer);
        removed.len()
    }

    /// [`Collapser::try_remove`] on each entry of the sorted, deduplicated `queue`, in
    /// slabs of [`SLAB_PLANES`] z planes: the even slabs in parallel, then the odd ones.
    ///
    /// Disjointness, which lets the removals clear bits with plain load-store pairs rather
    /// than locked read-modify-writes: a pair anchored (g) in slab k writes only the bytes
    /// of g and f, anchored at g or one stride lower, so within [(k − 1)·S, (k + 1)·S) for
    /// a slab of S ≥ every stride grid points. Two slabs of the same parity are at least
    /// 2·S apart, so while one phase runs each byte of X is written by one task only.
    fn try_remove_all(&self, queue: &[u32], step: SubStep, layer: u32) -> Vec<Outcome> {
        let slab = SLAB_PLANES * self.strides[2];
        let slab_of = |e: u32| unpack(e).anchor / slab;
        let mut outcomes = vec![Outcome::Gone; queue.len()];
        let mut parities: [Vec<(&[u32], &mut [Outcome])>; 2] = Default::default();
        let (mut entries, mut rest) = (queue, &mut outcomes[..]);
        while let Some(&first) = entries.first() {
            let k = slab_of(first);
            let len = entries.partition_point(|&e| slab_of(e) == k);
            let (slab_entries, later) = entries.split_at(len);
            let (slab_outcomes, others) = rest.split_at_mut(len);
            parities[k % 2].push((slab_entries, slab_outcomes));
            (entries, rest) = (later, others);
        }
        for slabs in parities {
            slabs.into_par_iter().for_each(|(entries, outcomes)| {
                for (&e, outcome) in entries.iter().zip(outcomes) {
                    *outcome = self.try_remove(unpack(e), step, layer);
                }
            });
        }
        outcomes
    }

    /// Removes the free pair (f, g) of `step` if it is still there, in L and allowed. Must
    /// run while no other task writes the bytes of f and g (see
    /// [`Collapser::try_remove_all`]), and g is not queued twice (the queue is deduplicated).
    /// No other pair of the sub-step removes f or g (Cor. 6), so both stay present until
    /// cleared here.
    #[inline]
    fn try_remove(&self, g: Face, step: SubStep, layer: u32) -> Outcome {
        let f = self.coface(g, step);
        if !self.x.contains(g) || !self.x.contains(f) {
            return Outcome::Gone;
        }
        if self.w.contains(g) || !self.in_border_closure(f) {
            return Outcome::Kept;
        }
        if let Some(guard) = self.options.guard {
            let dates = self.options.dates.expect("checked in par_dir_collapse");
            // An edge g of a pair (square, g) has the coface f: it was never a facet, and
            // is born now. An edge f of a pair (f, vertex) is a facet with a recorded birth.
            let edge = match step.d {
                2 => Some((g, layer)),
                1 => Some((f, dates.birth(f).map_or(layer, u32::from))),
                _ => None,
            };
            if let Some((edge, birth)) = edge {
                if guard.keep(edge, self.x.corner(edge), birth, layer) {
                    // g is in the closure of the edge: the pair is blocked from now on.
                    self.w.insert_closure(edge);
                    return Outcome::Kept;
                }
            }
        }
        self.x.remove_unshared(g, f);
        Outcome::Removed
    }

    /// Examines the faces whose coface count the removed pairs lowered: the other facets
    /// of each f, and the facets of each g. Those left with no coface are born (Def. 8),
    /// those left with one are free and join the queue of their pair's sub-step.
    fn after_removals(&mut self, removed: &[u32], step: SubStep, layer: u32) {
        let this = &*self;
        let parts: Vec<Vec<Vec<u32>>> = removed
            .par_chunks(CHUNK)
            .map(|chunk| {
                let mut fresh = vec![Vec::new(); SUB_STEPS];
                for &e in chunk {
                    let g = unpack(e);
                    let f = this.coface(g, step);
                    this.record_removal(f, g, layer);
                    this.for_each_facet(f, |h| {
                        if h != g {
                            this.examine(h, layer, &mut fresh);
                        }
                    });
                    this.for_each_facet(g, |h| this.examine(h, layer, &mut fresh));
                }
                fresh
            })
            .collect();
        self.append_exact(parts);
    }

    /// Records the dates of a removed pair (f, g). Done here rather than in
    /// [`Collapser::try_remove`]: the dates are usually far in memory, and their stores
    /// would be waited for by the next pair's locked removals, not by the loads done here.
    /// No removal of the sub-step reads them: it reads the births of its faces f only,
    /// which are never the g of a pair of the same dimension.
    #[inline]
    fn record_removal(&self, f: Face, g: Face, layer: u32) {
        if let Some(dates) = self.options.dates {
            dates.record_death(f, layer);
            dates.record_death(g, layer);
            // g had the coface f until now: it was not a facet before this layer.
            dates.record_birth(g, layer);
        }
    }

    /// Appends per-task lists of free faces to the queues, growing them exactly: during a
    /// layer they can hold about one face per voxel, and doubling would waste as much.
    fn append_exact(&mut self, parts: Vec<Vec<Vec<u32>>>) {
        for (b, queue) in self.queues.iter_mut().enumerate() {
            queue.reserve_exact(parts.iter().map(|p| p[b].len()).sum());
        }
        for part in parts {
            for (queue, fresh) in self.queues.iter_mut().zip(part) {
                queue.extend(fresh);
            }
        }
    }

    /// Calls `op` on the faces of dimension dim(face) − 1 of `face`.
    #[inline]
    fn for_each_facet(&self, face: Face, mut op: impl FnMut(Face)) {
        for t in 0..3 {
            if face.mask & (1 << t) != 0 {
                let mask = face.mask & !(1 << t);
                op(Face {
                    anchor: face.anchor,
                    mask,
                });
                op(Face {
                    anchor: face.anchor + self.strides[t],
                    mask,
                });
            }
        }
    }

    /// Records the birth of `h` if it became a facet, or queues it if it became free. A face
    /// reached from two removed pairs is queued twice: the copies are harmless, as the
    /// queue is deduplicated before its sub-step runs (see [`sort_and_dedup`]).
    #[inline]
    fn examine(&self, h: Face, layer: u32, fresh: &mut [Vec<u32>]) {
        if !self.x.contains(h) {
            return;
        }
        match self.cofaces(h) {
            Cofaces::None => {
                if let Some(dates) = self.options.dates {
                    dates.record_birth(h, layer);
                }
            }
            Cofaces::One(b) => fresh[b].push(pack(h)),
            Cofaces::Many => {}
        }
    }
}

/// Sorts a queue by anchor and drops duplicate entries.
///
/// In anchor order, the sub-step sweeps the grid once instead of once per run of faces
/// queued by earlier sub-steps, and a face queued twice is tried once. The entries kept
/// from the last run of the sub-step are still sorted: only those queued since are sorted
/// (by radix), then merged with the rest, the scratch holding only the new entries.
fn sort_and_dedup(queue: &mut Vec<u32>) {
    let sorted = queue
        .windows(2)
        .position(|w| w[0] > w[1])
        .map_or(queue.len(), |i| i + 1);
    let tail = radix_sorted(&mut queue[sorted..]);
    merge_into(queue, sorted, &tail);
    queue.dedup();
}

/// Bits of the key sorted by each pass of [`radix_sorted`].
const RADIX_BITS: u32 = 11;

/// `keys` sorted by least-significant-digit radix sort, as many passes as the largest key
/// needs: linear time, where a comparison sort costs a log factor. `keys` is the other
/// buffer of the passes, and is left in no particular order.
fn radix_sorted(keys: &mut [u32]) -> Vec<u32> {
    let max = keys.iter().copied().max().unwrap_or(0);
    let passes = (u32::BITS - max.leading_zeros()).div_ceil(RADIX_BITS);
    let mut scratch = vec![0u32; keys.len()];
    let (mut from, mut to) = (&mut *keys, &mut scratch[..]);
    for pass in 0..passes {
        let digit = |k: u32| ((k >> (pass * RADIX_BITS)) & ((1 << RADIX_BITS) - 1)) as usize;
        let mut next = vec![0usize; 1 << RADIX_BITS];
        for &k in from.iter() {
            next[digit(k)] += 1;
        }
        let mut start = 0;
        for slot in next.iter_mut() {
            (*slot, start) = (start, start + *slot);
        }
        for &k in from.iter() {
            let slot = &mut next[digit(k)];
            to[*slot] = k;
            *slot += 1;
        }
        std::mem::swap(&mut from, &mut to);
    }
    if passes % 2 == 0 {
        scratch.copy_from_slice(keys);
    }
    scratch
}

/// Overwrites `queue` with the merge of its sorted prefix `queue[..sorted]` and the sorted
/// `tail` (as long as the rest), from the back so that nothing is overwritten before it is
/// read.
fn merge_into(queue: &mut [u32], sorted: usize, tail: &[u32]) {
    let (mut i, mut j) = (sorted, tail.len());
    for k in (0..queue.len()).rev() {
        if j == 0 {
            break;
        }
        if i > 0 && queue[i - 1] > tail[j - 1] {
            queue[k] = queue[i - 1];
            i -= 1;
        } else {
            queue[k] = tail[j - 1];
            j -= 1;
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// f or g was already removed: g is no longer free.
    Gone,
    /// Still free but not removable in this sub-step (outside L, or g ∈ W).
    Kept,
    /// Removed now.
    Removed,
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// A queue made of a sorted run and arbitrary entries appended after it (the shape
        /// of a sub-step's queue), with duplicates and keys of every width.
        #[test]
        fn sort_and_dedup_equals_a_comparison_sort(
            mut prefix in proptest::collection::vec(any::<u32>(), 0..300),
            tail in proptest::collection::vec(any::<u32>(), 0..300),
            width in 1u32..=32,
        ) {
            let narrow = |k: u32| k >> (32 - width);
            prefix.sort_unstable();
            let mut queue: Vec<u32> = prefix.iter().chain(&tail).map(|&k| narrow(k)).collect();
            let mut expected = queue.clone();
            expected.sort_unstable();
            expected.dedup();
            sort_and_dedup(&mut queue);
            prop_assert_eq!(queue, expected);
        }
    }
}
