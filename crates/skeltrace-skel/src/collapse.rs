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
//! # Memory access
//! A sub-step's pairs are spread over the whole grid, and the work per pair is a few
//! dozen byte reads around it, so the collapse is bound by memory latency rather than by
//! arithmetic. Hence: queues in buckets of two z planes, each run by one task while its
//! planes stay in cache, with no sort of a whole queue (a bucket is deduplicated with a
//! bitmap instead); prefetches a few entries ahead in every loop over a bucket; loops
//! specialised by direction and mask, so that the coface counts are straight code; and
//! huge pages for the large arrays.
//!
//! # Determinism
//! The set of pairs removed by a sub-step is a function of X, W and L alone (Cor. 6: the
//! removals of one sub-step do not change which of its pairs are free, and a face that an
//! edge guard puts into W is never the g of another pair of the sub-step), whatever the
//! order of its queue, and a queue is deduplicated before its sub-step runs. So the result
//! and the dates do not depend on the number of threads, although the order of the
//! queues' entries does.

use crate::complex::{axis_offsets, CubicalComplex, Face};
use crate::dates::Dates;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering::Relaxed};
use std::sync::{Mutex, MutexGuard};

/// `$body` with `$T` a constant equal to the direction `$t` (0, 1 or 2): code generic
/// over it unrolls its loops over axes.
macro_rules! with_const_axis {
    ($t:expr, $T:ident => $body:expr) => {
        match $t {
            0 => {
                const $T: usize = 0;
                $body
            }
            1 => {
                const $T: usize = 1;
                $body
            }
            _ => {
                const $T: usize = 2;
                $body
            }
        }
    };
}

/// `$body` with `$M` a constant equal to the face mask `$mask` (0..8): with a face's mask
/// known, the loops over its facets and cofaces unroll to straight code.
macro_rules! with_const_mask {
    ($mask:expr, $M:ident => $body:expr) => {
        with_const_mask!(@arms $mask, $M, $body, 0 1 2 3 4 5 6 7)
    };
    (@arms $mask:expr, $M:ident, $body:expr, $($m:literal)*) => {
        match $mask {
            $($m => {
                const $M: u8 = $m;
                $body
            })*
            _ => unreachable!("a mask has three bits"),
        }
    };
}

/// Decides, when an edge is about to be removed, whether to add it to W instead (the
/// one-pass variant of Alg. 2, [`Variant::OnePass`](crate::Variant::OnePass)).
pub trait EdgeGuard: Sync {
    /// Whether `edge`, born at `birth` (Def. 8, as recorded so far; the current layer if it
    /// was never a facet), must be kept rather than removed in `layer` (1-based).
    fn keep(&self, edge: Face, birth: u32, layer: u32) -> bool;

    /// Starts loading what [`EdgeGuard::keep`] will read when asked about `edge`, `birth`
    /// and `layer`, a little before it is asked (a hint; the default does nothing). Called
    /// for the edges f of (edge, vertex) pairs only, once their birth is known: the edge g
    /// of a (square, edge) pair is born in the layer that removes it, which a guard usually
    /// decides on without reading anything.
    fn prefetch(&self, _edge: Face, _birth: u32, _layer: u32) {}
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

/// Z planes per slab: the unit of the queues' buckets and of the parallel tasks. At least
/// two, so that everything a pair anchored in slab k reads or writes lies in slabs k − 1 to
/// k + 1 (see [`Collapser::sub_step`] and [`Collapser::after_removals`]).
const SLAB_PLANES: usize = 2;

/// How many queue entries ahead the loops over a bucket prefetch: the grid points of an
/// entry are usually far from the previous entry's, and waiting for each in turn would
/// bound the collapse by memory latency.
const PREFETCH_AHEAD: usize = 16;

/// Chunks of L's marks of 2^9 grid points (about one x row at 512³ voxels) are cleared
/// together when any of their faces is marked.
const TOUCHED_CHUNK_BITS: u32 = 9;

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

    /// 0 or 1, distinct for the masks of the faces g of this sub-step's pairs: a vertex
    /// when f is an edge, the square normal to t when f is a cube, and when f is a square
    /// the edge along either other axis (1 for the higher one).
    #[inline]
    fn g_slot(self, mask: u8) -> usize {
        usize::from(self.d == 2 && mask == if self.t == 2 { 2 } else { 4 })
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

/// Where the cofaces of the eight faces anchored at one grid point are, bit-parallel over
/// their masks (bit m for the face of mask m): what [`Collapser::cofaces`] counts face by
/// face, from the byte of the point and those one stride below along x, y and z, for the
/// scan of the whole grid, where branching on every face would cost more than the reads.
struct CofaceCounts {
    /// `sides[2 t + upper]`: bit m set iff the face of mask m (without t) has its coface
    /// along t on that side, anchored at the point (lower) or one stride below (upper).
    sides: [u8; 6],
}

impl CofaceCounts {
    fn new(here: u8, below: [u8; 3]) -> Self {
        // The masks without bit t; the coface of such a mask m along t is bit m + 2^t.
        const WITHOUT: [u8; 3] = [0x55, 0x33, 0x0f];
        Self {
            sides: std::array::from_fn(|i| {
                let t = i / 2;
                let byte = if i % 2 == 0 { here } else { below[t] };
                (byte >> (1 << t)) & WITHOUT[t]
            }),
        }
    }

    /// The present faces (of `here`) with no coface, and with exactly one.
    fn facets_and_free(&self, here: u8) -> (u8, u8) {
        let (mut one, mut more) = (0u8, 0u8);
        for &side in &self.sides {
            more |= one & side;
            one ^= side;
        }
        (here & !(one | more), here & one & !more)
    }

    /// The sub-step of the free pair of the face of mask `m`, which has one coface.
    fn sub_step_of(&self, m: u8) -> usize {
        let i = self
            .sides
            .iter()
            .position(|side| side & (1 << m) != 0)
            .expect("a free face has a coface");
        SubStep::index(i / 2, i % 2 == 1, m.count_ones() + 1)
    }
}

/// The free faces waiting for one sub-step, in buckets of [`SLAB_PLANES`] z planes by
/// anchor. A sub-step sorts and runs each bucket on its own, and the faces that its pairs
/// free land in the buckets of the neighbouring slabs, so no step of a layer sorts or
/// sweeps a whole queue, and every step is parallel.
struct Queue {
    buckets: Vec<Mutex<Vec<u32>>>,
}

impl Queue {
    fn new(slabs: usize) -> Self {
        Self {
            buckets: (0..slabs).map(|_| Mutex::new(Vec::new())).collect(),
        }
    }

    /// The bucket of slab `k`. Only one task touches a bucket at a time, or several that
    /// all append; the lock is never contended for long.
    #[inline]
    fn bucket(&self, k: usize) -> MutexGuard<'_, Vec<u32>> {
        self.buckets[k]
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// One bit per face of a slab that one sub-step can queue, all clear between uses:
/// deduplicates a bucket in linear time. A sub-step's faces g have one or two masks
/// ([`SubStep::g_slot`]), so two bits per grid point suffice, a quarter of a bitmap of
/// every face: the bitmap stays in cache beside the slab's grid points.
struct SeenFaces {
    bits: Vec<u64>,
}

impl SeenFaces {
    fn new(slab: usize) -> Self {
        Self {
            bits: vec![0; (slab * 2).div_ceil(64)],
        }
    }

    /// Drops the repeated entries of `bucket`, faces g of `step` anchored in a slab from
    /// `first`, keeping the first copy of each.
    fn dedup(&mut self, bucket: &mut Vec<u32>, first: usize, step: SubStep) {
        let bit_of = |e: u32| {
            let g = unpack(e);
            2 * (g.anchor - first) + step.g_slot(g.mask)
        };
        bucket.retain(|&e| {
            let i = bit_of(e);
            let (word, bit) = (&mut self.bits[i / 64], 1u64 << (i % 64));
            let fresh = *word & bit == 0;
            *word |= bit;
            fresh
        });
        for &e in bucket.iter() {
            self.bits[bit_of(e) / 64] = 0;
        }
    }
}

/// Scratch of type `T` kept for each worker thread of the pool across sub-steps: rayon's
/// `map_init` would build one for each split of every parallel loop, and a slab's bitmap
/// ([`SeenFaces`], 130 KiB at 512³ voxels) would be allocated and zeroed several times per
/// sub-step.
struct PerThread<T> {
    slots: Vec<Mutex<Option<T>>>,
}

impl<T> PerThread<T> {
    /// Slots for the threads of the current pool, and one for any other thread.
    fn new() -> Self {
        Self {
            slots: (0..=rayon::current_num_threads())
                .map(|_| Mutex::new(None))
                .collect(),
        }
    }

    /// Runs `job` on this thread's scratch, made by `make` on first use.
    fn with<R>(&self, make: impl FnOnce() -> T, job: impl FnOnce(&mut T) -> R) -> R {
        let last = self.slots.len() - 1;
        let i = rayon::current_thread_index().map_or(last, |i| i.min(last));
        let mut slot = self.slots[i]
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        job(slot.get_or_insert_with(make))
    }
}

/// Free faces found by one task, by sub-step and by slab relative to the task's own:
/// `lists[b][o]` goes to bucket `k + o − 1` of queue `b`, for a task on slab `k`. Reused
/// from task to task, empty between them, to save allocations.
struct Fresh {
    lists: Vec<[Vec<u32>; 3]>,
}

impl Fresh {
    fn new() -> Self {
        Self {
            lists: vec![Default::default(); SUB_STEPS],
        }
    }
}

/// The rows of X (grid points one x line apart, as offsets from g's anchor) that
/// [`Collapser::examine_pair`] reads after removing a pair (f, g) of one sub-step with one
/// mask of g: the anchors of the facets of f and g, and of their cofaces, with x
/// neighbours counted in the same row (they usually share its cache line). The rows
/// depend on the sub-step: an upper pair reaches two strides below g along its
/// direction, a lower one only one, so a fixed neighbourhood would miss lines or fetch
/// lines never read.
#[derive(Clone, Copy, Debug, Default)]
struct PairRows {
    offsets: [usize; PairRows::MAX],
    len: usize,
}

impl PairRows {
    /// More rows than any pair reads (at most 3 y by 3 z offsets, bounded in the tests).
    const MAX: usize = 9;

    /// The rows read for g of mask `g_mask` in `step`; none when `g_mask` cannot be the g
    /// of the sub-step (it spans the sub-step's direction).
    fn new(g_mask: u8, step: SubStep, strides: [usize; 3]) -> Self {
        let mut rows = Self::default();
        if g_mask & (1 << step.t) != 0 {
            return rows;
        }
        let unit = |t: usize| std::array::from_fn::<i64, 3, _>(|a| i64::from(a == t));
        let add = |p: [i64; 3], q: [i64; 3], sign: i64| std::array::from_fn(|a| p[a] + sign * q[a]);
        let f_mask = g_mask | (1 << step.t);
        let f_pos = if step.upper {
            add([0; 3], unit(step.t), -1)
        } else {
            [0; 3]
        };
        let facets = |pos: [i64; 3], mask: u8| {
            (0..3)
                .filter(move |t| mask & (1 << t) != 0)
                .flat_map(move |t| {
                    let m = mask & !(1 << t);
                    [(pos, m), (add(pos, unit(t), 1), m)]
                })
        };
        let examined = facets(f_pos, f_mask)
            .filter(|&(pos, m)| (pos, m) != ([0; 3], g_mask))
            .chain(facets([0; 3], g_mask));
        for (pos, mask) in examined {
            rows.insert(pos, strides);
            for t in (0..3).filter(|t| mask & (1 << t) == 0) {
                rows.insert(add(pos, unit(t), -1), strides);
            }
        }
        rows
    }

    /// Adds the row of the grid point at `pos` relative to g, unless already there.
    fn insert(&mut self, pos: [i64; 3], strides: [usize; 3]) {
        let offset = (pos[1] * strides[1] as i64 + pos[2] * strides[2] as i64) as usize;
        if !self.offsets().contains(&offset) {
            assert!(self.len < Self::MAX, "a pair reads more rows than expected");
            self.offsets[self.len] = offset;
            self.len += 1;
        }
    }

    fn offsets(&self) -> &[usize] {
        &self.offsets[..self.len]
    }
}

struct Collapser<'a> {
    x: &'a CubicalComplex,
    w: &'a CubicalComplex,
    /// The faces f of the free pairs (f, g) at the start of the layer: L = closure of
    /// Border(X) is the set of their faces, so f ∈ L is read on f's cofaces (see
    /// [`Collapser::in_border_closure`]) instead of writing whole closures.
    tops: CubicalComplex,
    /// Whether each chunk of 2^[`TOUCHED_CHUNK_BITS`] grid points of `tops` holds a mark:
    /// clearing the marked chunks only costs less than a memset of the whole grid at each
    /// layer, and less than keeping the list of marked faces (four bytes each).
    touched: Vec<AtomicBool>,
    strides: [usize; 3],
    /// Sum of the strides of each set of axes (bit t for axis t).
    offsets: [usize; 8],
    /// Grid points per slab.
    slab: usize,
    /// What the removal of a pair reads around it, by sub-step and mask of g.
    rows: Vec<[PairRows; 8]>,
    options: &'a CollapseOptions<'a>,
    queues: Vec<Queue>,
    seen: PerThread<SeenFaces>,
    fresh: PerThread<Fresh>,
    /// Entries in all queues, duplicates included.
    queued: AtomicUsize,
    faces_at_start: u64,
}

impl<'a> Collapser<'a> {
    fn new(
        x: &'a mut CubicalComplex,
        w: &'a mut CubicalComplex,
        options: &'a CollapseOptions<'a>,
    ) -> Self {
        let strides = [0, 1, 2].map(|t| x.stride(t));
        let offsets = axis_offsets(strides);
        let slab = SLAB_PLANES * strides[2];
        let slabs = x.grid_len().div_ceil(slab);
        let faces_at_start = x.face_counts().iter().sum::<usize>() as u64;
        Self {
            tops: CubicalComplex::empty(x.shape()),
            touched: (0..x.grid_len().div_ceil(1 << TOUCHED_CHUNK_BITS))
                .map(|_| AtomicBool::new(false))
                .collect(),
            x,
            w,
            strides,
            offsets,
            slab,
            rows: (0..SUB_STEPS)
                .map(|b| {
                    std::array::from_fn(|g| PairRows::new(g as u8, SubStep::from_index(b), strides))
                })
                .collect(),
            options,
            queues: (0..SUB_STEPS).map(|_| Queue::new(slabs)).collect(),
            seen: PerThread::new(),
            fresh: PerThread::new(),
            queued: AtomicUsize::new(0),
            faces_at_start,
        }
    }

    fn slabs(&self) -> usize {
        self.queues[0].buckets.len()
    }

    /// The grid points of slab `k`.
    fn slab_range(&self, k: usize) -> std::ops::Range<usize> {
        k * self.slab..((k + 1) * self.slab).min(self.x.grid_len())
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
            let removable = self.build_border_closure();
            stats.peak_queue = stats.peak_queue.max(self.queued.load(Relaxed));
            if removable == 0 {
                break;
            }
            stats.layers += 1;
            if let Some(dates) = self.options.dates {
                dates.prepare_layer(stats.layers);
            }
            for b in 0..SUB_STEPS {
                stats.removed_pairs += self.sub_step(b, stats.layers) as u64;
                stats.peak_queue = stats.peak_queue.max(self.queued.load(Relaxed));
            }
            self.clear_border_marks();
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
    #[inline(always)]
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
    #[inline(always)]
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

    /// Queues every free face of the initial X and records the birth (0) of its facets,
    /// one slab per task: the faces found in a slab fill its own buckets, in order.
    fn scan_free_faces(&mut self) {
        let this = &*self;
        (0..self.slabs()).into_par_iter().for_each(|k| {
            let mut found = vec![Vec::new(); SUB_STEPS];
            for anchor in this.slab_range(k) {
                let here = this.x.bits(anchor);
                if here == 0 {
                    continue;
                }
                // A present face is anchored inside the padding: the points below exist.
                let below = this.strides.map(|stride| this.x.bits(anchor - stride));
                let counts = CofaceCounts::new(here, below);
                let (facets, free) = counts.facets_and_free(here);
                let mut faces = facets | free;
                while faces != 0 {
                    let mask = faces.trailing_zeros() as u8;
                    faces &= faces - 1;
                    let face = Face { anchor, mask };
                    if free & (1 << mask) != 0 {
                        found[counts.sub_step_of(mask)].push(pack(face));
                    } else if let Some(dates) = this.options.dates {
                        dates.record_birth(face, 0);
                    }
                }
            }
            for (queue, mut faces) in this.queues.iter().zip(found) {
                faces.shrink_to_fit();
                this.queued.fetch_add(faces.len(), Relaxed);
                *queue.bucket(k) = faces;
            }
        });
    }

    /// Drops the queued faces that are no longer free and marks the f of every remaining
    /// free pair, which defines L. Returns the number of free faces outside W.
    ///
    /// One task per slab runs all the sub-steps' buckets of the slab, so that its grid
    /// points are read from cache after the first bucket, and the slabs run in two phases
    /// of one parity, as in [`Collapser::sub_step`]: a task marks faces f anchored in its
    /// slab or one plane below, so while a phase runs each byte of L's marks is written by
    /// one task only, with a plain load and store.
    fn build_border_closure(&self) -> usize {
        (0..2)
            .map(|parity| {
                (parity..self.slabs())
                    .into_par_iter()
                    .step_by(2)
                    .map(|k| self.mark_border_of_slab(k))
                    .sum::<usize>()
            })
            .sum()
    }

    /// [`Collapser::build_border_closure`] for the buckets of slab `k`.
    fn mark_border_of_slab(&self, k: usize) -> usize {
        let mut removable = 0;
        for (b, queue) in self.queues.iter().enumerate() {
            let step = SubStep::from_index(b);
            let mut bucket = queue.bucket(k);
            let before = bucket.len();
            let mut kept = 0;
            for i in 0..before {
                if let Some(&ahead) = bucket.get(i + PREFETCH_AHEAD) {
                    let g = unpack(ahead);
                    self.x.prefetch(g.anchor);
                    self.x.prefetch(self.coface(g, step).anchor);
                }
                let e = bucket[i];
                let g = unpack(e);
                let f = self.coface(g, step);
                if self.x.contains(g) && self.x.contains(f) {
                    self.tops.insert_unshared(f);
                    self.touched[f.anchor >> TOUCHED_CHUNK_BITS].store(true, Relaxed);
                    removable += usize::from(!self.w.contains(g));
                    bucket[kept] = e;
                    kept += 1;
                }
            }
            bucket.truncate(kept);
            self.queued.fetch_sub(before - kept, Relaxed);
        }
        removable
    }

    /// Clears L's marks at the end of a layer, in the chunks that hold some. After the
    /// first layers the free faces are few and most of the grid holds none.
    fn clear_border_marks(&mut self) {
        let Self { tops, touched, .. } = self;
        tops.cells_mut()
            .par_chunks_mut(1 << TOUCHED_CHUNK_BITS)
            .zip(touched.par_iter_mut())
            .with_min_len(64)
            .filter(|(_, touched)| touched.load(Relaxed))
            .for_each(|(cells, touched)| {
                cells.iter_mut().for_each(|c| *c.get_mut() = 0);
                *touched.get_mut() = false;
            });
    }

    /// One sub-step of `layer`: removes the free pairs of queue `b` that are in L and not
    /// blocked by W, then queues the faces they made free and records births. Returns the
    /// number of pairs removed.
    ///
    /// The buckets run in two phases, the even slabs in parallel, then the odd ones.
    /// Disjointness, which lets the removals clear bits with plain load-store pairs rather
    /// than locked read-modify-writes: a pair anchored (g) in slab k writes the bytes of g
    /// and f, anchored at g or one stride lower, so within slabs k − 1 and k; two slabs of
    /// the same parity are two apart, so while one phase runs each byte of X is written by
    /// one task only.
    fn sub_step(&self, b: usize, layer: u32) -> usize {
        let step = SubStep::from_index(b);
        let mut removed = Vec::with_capacity(self.slabs());
        for parity in 0..2 {
            let phase: Vec<(usize, Vec<u32>)> = (parity..self.slabs())
                .into_par_iter()
                .step_by(2)
                .map(|k| {
                    let pairs = self.seen.with(
                        || SeenFaces::new(self.slab),
                        |seen| self.try_remove_bucket(b, k, step, layer, seen),
                    );
                    (k, pairs)
                })
                .filter(|(_, pairs)| !pairs.is_empty())
                .collect();
            removed.extend(phase);
        }
        let count = removed.iter().map(|(_, pairs)| pairs.len()).sum();
        removed.par_iter().for_each(|(k, pairs)| {
            self.fresh.with(Fresh::new, |fresh| {
                self.after_removals(*k, pairs, step, layer, fresh)
            })
        });
        count
    }

    /// Deduplicates bucket `k` of queue `b` (a face reached from two removed pairs is
    /// queued twice), then [`Collapser::try_remove`]s each entry, keeping the faces that
    /// stay free. Returns the removed pairs' packed faces g. The bucket is not sorted: its
    /// faces all lie in one slab, whose grid points stay in cache while it runs.
    fn try_remove_bucket(
        &self,
        b: usize,
        k: usize,
        step: SubStep,
        layer: u32,
        seen: &mut SeenFaces,
    ) -> Vec<u32> {
        let mut bucket = self.queues[b].bucket(k);
        let before = bucket.len();
        seen.dedup(&mut bucket, k * self.slab, step);
        let (removed, kept) =
            with_const_axis!(step.t, T => self.try_remove_along::<T>(&mut bucket, step, layer));
        bucket.truncate(kept);
        // Buckets grow by doubling as faces arrive; bound what they keep of it.
        bucket.shrink_to(2 * kept);
        self.queued.fetch_sub(before - kept, Relaxed);
        removed
    }

    /// The loop of [`Collapser::try_remove_bucket`] for a sub-step in direction `T`:
    /// returns the removed entries and moves the kept ones to the front, returning their
    /// count.
    fn try_remove_along<const T: usize>(
        &self,
        bucket: &mut [u32],
        step: SubStep,
        layer: u32,
    ) -> (Vec<u32>, usize) {
        let step = SubStep { t: T, ..step };
        let mut removed = Vec::with_capacity(bucket.len());
        let mut kept = 0;
        for i in 0..bucket.len() {
            if let Some(&ahead) = bucket.get(i + PREFETCH_AHEAD) {
                self.prefetch_pair(unpack(ahead), step);
            }
            if let Some(&nearer) = bucket.get(i + PREFETCH_AHEAD / 2) {
                self.prefetch_guard(unpack(nearer), step, layer);
            }
            let e = bucket[i];
            let g = unpack(e);
            let outcome = with_const_mask!(g.mask, G => self.try_remove(Face { anchor: g.anchor, mask: G }, step, layer));
            match outcome {
                Outcome::Removed => removed.push(e),
                Outcome::Kept => {
                    bucket[kept] = e;
                    kept += 1;
                }
                Outcome::Gone => {}
            }
        }
        (removed, kept)
    }

    /// Prefetches what [`Collapser::try_remove`] first reads of the pair of `g`: the bytes
    /// of g and f in X, of g in W, of f and the faces containing it in L's marks (see
    /// [`Collapser::in_border_closure`]: anchored lower along f's free axes, a row or a
    /// plane away for y and z), and for an edge f guarded its birth and what the guard
    /// reads.
    #[inline]
    fn prefetch_pair(&self, g: Face, step: SubStep) {
        let f = self.coface(g, step);
        self.x.prefetch(g.anchor);
        self.x.prefetch(f.anchor);
        self.w.prefetch(g.anchor);
        let rows = 6 & !f.mask;
        let mut lower = rows;
        loop {
            self.tops
                .prefetch(f.anchor.wrapping_sub(self.offsets[lower as usize]));
            if lower == 0 {
                break;
            }
            lower = (lower - 1) & rows;
        }
        if let (Some(dates), Some(_), 1) = (self.options.dates, self.options.guard, step.d) {
            dates.prefetch(f);
        }
    }

    /// Prefetches what the guard reads for the edge f of the pair of `g`, given its birth,
    /// which [`Collapser::prefetch_pair`] loaded some entries earlier: a guard reads
    /// nothing for most edges (see [`EdgeGuard::prefetch`]), and fetching their lines
    /// anyway would take memory bandwidth from the loads that are needed.
    #[inline]
    fn prefetch_guard(&self, g: Face, step: SubStep, layer: u32) {
        if let (Some(guard), Some(dates), 1) = (self.options.guard, self.options.dates, step.d) {
            let f = self.coface(g, step);
            guard.prefetch(f, dates.birth(f).map_or(layer, u32::from), layer);
        }
    }

    /// Removes the free pair (f, g) of `step` if it is still there, in L and allowed. Must
    /// run while no other task writes the bytes of f and g (see [`Collapser::sub_step`]),
    /// and g is tried once (its bucket is deduplicated). No other pair of the sub-step
    /// removes f or g (Cor. 6), so both stay present until cleared here.
    #[inline(always)]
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
                if guard.keep(edge, birth, layer) {
                    // g is in the closure of the edge: the pair is blocked from now on.
                    self.w.insert_closure(edge);
                    return Outcome::Kept;
                }
            }
        }
        self.x.remove_unshared(g, f);
        Outcome::Removed
    }

    /// Examines the faces whose coface count the removed pairs of slab `k` lowered: the
    /// other facets of each f, and the facets of each g. Those left with no coface are born
    /// (Def. 8), those left with one are free and join the queue of their pair's sub-step.
    /// Runs after every removal of the sub-step, and only reads X, so all slabs run at
    /// once. The faces examined are anchored at most one stride from g or f, so in slabs
    /// k − 1 to k + 1.
    fn after_removals(
        &self,
        k: usize,
        removed: &[u32],
        step: SubStep,
        layer: u32,
        fresh: &mut Fresh,
    ) {
        // Bucket of h relative to slab k − 1 (wrapping below slab 0, whose tasks reach no
        // lower): two comparisons rather than a division.
        let (lower, upper) = (k * self.slab, (k + 1) * self.slab);
        let mut push = |h: Face, b: usize| {
            let o = usize::from(h.anchor >= lower) + usize::from(h.anchor >= upper);
            fresh.lists[b][o].push(pack(h));
        };
        with_const_axis!(step.t, T => self.examine_around::<T>(removed, step, layer, &mut push));
        let below = k.wrapping_sub(1);
        for (queue, lists) in self.queues.iter().zip(&mut fresh.lists) {
            for (o, list) in lists.iter_mut().enumerate() {
                if !list.is_empty() {
                    self.queued.fetch_add(list.len(), Relaxed);
                    queue.bucket(below.wrapping_add(o)).extend_from_slice(list);
                    list.clear();
                }
            }
        }
    }

    /// The loop of [`Collapser::after_removals`] over the removed pairs of a sub-step in
    /// direction `T`, with `push` receiving each face made free and its sub-step.
    fn examine_around<const T: usize>(
        &self,
        removed: &[u32],
        step: SubStep,
        layer: u32,
        push: &mut impl FnMut(Face, usize),
    ) {
        let b = SubStep::index(step.t, step.upper, step.d);
        // The same sub-step, its direction a constant.
        let step = SubStep { t: T, ..step };
        for (i, &e) in removed.iter().enumerate() {
            if let Some(&ahead) = removed.get(i + PREFETCH_AHEAD) {
                self.prefetch_neighbourhood(unpack(ahead), b);
            }
            let g = unpack(e);
            with_const_mask!(g.mask, G => self.examine_pair::<T, G>(g.anchor, step, layer, push));
        }
    }

    /// Examines the faces around one removed pair (f, g), g with mask `G` in direction `T`.
    #[inline(always)]
    fn examine_pair<const T: usize, const G: u8>(
        &self,
        g_anchor: usize,
        step: SubStep,
        layer: u32,
        push: &mut impl FnMut(Face, usize),
    ) {
        let g = Face {
            anchor: g_anchor,
            mask: G,
        };
        let f = self.coface(g, step);
        self.record_removal(f, g, layer);
        // Written out rather than through `for_each_facet` and closures, which the
        // compiler would not inline nine times over.
        for t in 0..3 {
            if f.mask & (1 << t) != 0 {
                let mask = f.mask & !(1 << t);
                for anchor in [f.anchor, f.anchor + self.strides[t]] {
                    let h = Face { anchor, mask };
                    if h != g {
                        self.examine_and_push(h, layer, push);
                    }
                }
            }
        }
        for t in 0..3 {
            if G & (1 << t) != 0 {
                let mask = G & !(1 << t);
                for anchor in [g.anchor, g.anchor + self.strides[t]] {
                    self.examine_and_push(Face { anchor, mask }, layer, push);
                }
            }
        }
    }

    /// [`Collapser::examine`], and `push` of the face if it became free.
    #[inline(always)]
    fn examine_and_push(&self, h: Face, layer: u32, push: &mut impl FnMut(Face, usize)) {
        if let Some(b) = self.examine(h, layer) {
            push(h, b);
        }
    }

    /// Prefetches the rows of X that [`Collapser::examine_pair`] reads around the removed
    /// pair of `g` (see [`PairRows`]).
    #[inline]
    fn prefetch_neighbourhood(&self, g: Face, b: usize) {
        for &offset in self.rows[b][g.mask as usize].offsets() {
            self.x.prefetch(g.anchor.wrapping_add(offset));
        }
    }

    /// Records the dates of a removed pair (f, g). Done after the sub-step's removals
    /// rather than in [`Collapser::try_remove`]: the dates are usually far in memory, and
    /// their stores would be waited for by the next pair's removals. No removal of the
    /// sub-step reads them: it reads the births of its faces f only, which are never the g
    /// of a pair of the same dimension.
    #[inline]
    fn record_removal(&self, f: Face, g: Face, layer: u32) {
        if let Some(dates) = self.options.dates {
            dates.record_death(f, layer);
            dates.record_death(g, layer);
            // g had the coface f until now: it was not a facet before this layer.
            dates.record_birth(g, layer);
        }
    }

    /// Records the birth of `h` if it became a facet; returns the sub-step of its free pair
    /// if it became free. A face reached from two removed pairs is queued twice: the copies
    /// are harmless, as a bucket is deduplicated before its sub-step runs.
    #[inline(always)]
    fn examine(&self, h: Face, layer: u32) -> Option<usize> {
        if !self.x.contains(h) {
            return None;
        }
        match self.cofaces(h) {
            Cofaces::None => {
                if let Some(dates) = self.options.dates {
                    dates.record_birth(h, layer);
                }
                None
            }
            Cofaces::One(b) => Some(b),
            Cofaces::Many => None,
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
    use std::collections::BTreeSet;

    /// The rows read around a removed pair, from the complex's own face iterators: the
    /// facets of f but g, the facets of g, and the cofaces of each.
    fn rows_read(c: &CubicalComplex, g: Face, step: SubStep) -> BTreeSet<usize> {
        let f_anchor = if step.upper {
            g.anchor - c.stride(step.t)
        } else {
            g.anchor
        };
        let f = Face {
            anchor: f_anchor,
            mask: g.mask | (1 << step.t),
        };
        let examined = c
            .facets_of(f)
            .map(|(h, _, _)| h)
            .filter(|&h| h != g)
            .chain(c.facets_of(g).map(|(h, _, _)| h));
        let [_, gy, gz] = c.corner(g);
        let mut rows = BTreeSet::new();
        for h in examined {
            for anchor in std::iter::once(h.anchor).chain(c.cofaces_of(h).map(|(k, _, _)| k.anchor))
            {
                let [_, y, z] = c.corner(Face { anchor, mask: 0 });
                let offset = (y - gy) * c.stride(1) as i64 + (z - gz) * c.stride(2) as i64;
                rows.insert(offset as usize);
            }
        }
        rows
    }

    proptest! {
        /// The bit-parallel counts agree with the complex's own facet and free-face tests
        /// on every face of a random grid of bytes (not a complex: counting needs none).
        #[test]
        fn coface_counts_agree_with_facets_and_free_faces(
            bytes in proptest::collection::vec(any::<u8>(), 5 * 5 * 5),
        ) {
            let c = CubicalComplex::empty([3, 3, 3]);
            for (i, &byte) in bytes.iter().enumerate() {
                let corner = [i % 5, i / 5 % 5, i / 25].map(|v| v as i64);
                for mask in (0..8u8).filter(|m| byte & (1 << m) != 0) {
                    c.insert(c.face_at(corner, mask));
                }
            }
            let strides = [0, 1, 2].map(|t| c.stride(t));
            for corner in (0..27).map(|i| [1 + i % 3, 1 + i / 3 % 3, 1 + i / 9].map(|v| v as i64)) {
                let anchor = c.face_at(corner, 0).anchor;
                let here = c.bits(anchor);
                let counts = CofaceCounts::new(here, strides.map(|s| c.bits(anchor - s)));
                let (facets, free) = counts.facets_and_free(here);
                for mask in 0..8u8 {
                    let face = Face { anchor, mask };
                    prop_assert_eq!(facets & (1 << mask) != 0, c.is_facet(face));
                    let expected = c
                        .free_coface(face)
                        .filter(|_| c.contains(face))
                        .map(|(f, t, upper)| SubStep::index(t, upper, f.dim()));
                    let got = (free & (1 << mask) != 0).then(|| counts.sub_step_of(mask));
                    prop_assert_eq!(got, expected, "{:?}", face);
                }
            }
        }
    }

    #[test]
    fn pair_rows_are_the_rows_the_examination_reads() {
        let c = CubicalComplex::empty([7, 6, 5]);
        let strides = [0, 1, 2].map(|t| c.stride(t));
        for b in 0..SUB_STEPS {
            let step = SubStep::from_index(b);
            for mask in 0..8u8 {
                let rows = PairRows::new(mask, step, strides);
                let got: BTreeSet<usize> = rows.offsets().iter().copied().collect();
                assert_eq!(got.len(), rows.offsets().len(), "repeated rows");
                if mask & (1 << step.t) != 0 {
                    assert!(got.is_empty());
                } else if mask.count_ones() + 1 == step.d {
                    let g = c.face_at([2, 2, 2], mask);
                    assert_eq!(got, rows_read(&c, g, step), "sub-step {b}, mask {mask}");
                }
            }
        }
    }

    proptest! {
        /// A bucket with repeats, in any order, keeps the first copy of each face, in order,
        /// and leaves the marks clear for the next bucket.
        #[test]
        fn seen_faces_dedup_keeps_first_copies_in_order(
            slab in 1usize..200,
            first in 0usize..1000,
            b in 0..SUB_STEPS,
            picks in proptest::collection::vec((any::<usize>(), any::<bool>()), 0..400),
        ) {
            let mut seen = SeenFaces::new(slab);
            let step = SubStep::from_index(b);
            let masks: Vec<u8> = (0..8u8)
                .filter(|m| m & (1 << step.t) == 0 && m.count_ones() + 1 == step.d)
                .collect();
            let bucket: Vec<u32> = picks
                .iter()
                .map(|&(p, second)| {
                    let mask = masks[usize::from(second) % masks.len()];
                    pack(Face { anchor: first + p % slab, mask })
                })
                .collect();
            let mut expected = Vec::new();
            for &e in &bucket {
                if !expected.contains(&e) {
                    expected.push(e);
                }
            }
            for _ in 0..2 {
                let mut got = bucket.clone();
                seen.dedup(&mut got, first, step);
                prop_assert_eq!(&got, &expected);
            }
            prop_assert!(seen.bits.iter().all(|&w| w == 0));
        }
    }
}
