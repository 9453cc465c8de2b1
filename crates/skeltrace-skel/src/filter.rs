//! CurvilinearSkeleton (paper, Alg. 2; NOTES §5): the parameter-free filtered thinning, and
//! the public pipeline from a volume to a skeleton.
//!
//! An edge is kept (put in the inhibitor set W of Alg. 1) when it lived long as a facet
//! compared with how far from the medial axis it lies:
//!
//! Lifespan(e) > DC^cc(e) + Birth(e) − D^cc(e),
//!
//! with D^cc, DC^cc the largest D1 and DC1 = Ω1 − D1 over the voxels of S whose cube
//! contains e (Sec. 4.2). Two variants are offered, see [`Variant`].

use crate::collapse::{par_dir_collapse, CollapseOptions, EdgeGuard, MAX_GRID_POINTS};
use crate::complex::{axis_offsets, grid_strides, CubicalComplex, Face};
use crate::dates::{DateSelection, Dates};
use crate::distance::{distance_map, opening_function};
use crate::graph::SkeletonGraph;
use crate::spurs::remove_spurs;
use crate::topology::{betti, Betti};
use crate::{Error, Volume};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};
use std::time::Instant;

/// Which form of Alg. 2 to run.
///
/// The default is [`Variant::Pruned`], by measurement (`docs/skeleton-vs-authors.md`;
/// examples `authors_differences` on the shared volumes and `compare_variants` on every
/// generated shape at sizes 40 and 64 and on smooth noise at four fills and two seeds, each
/// in the six orders of its axes): every variant keeps the topology exactly everywhere;
/// pruned keeps the tips of the tube, corridor, hand, torus and room, and leaves 44 % fewer
/// endpoints than one-pass over all the inputs and orders (3782 against 6782; paper 9618),
/// 53 % fewer on the five shared volumes (37 against 79, the authors' code 49), for a mean
/// decenterness within 4 % of one-pass and the same time and memory. One-pass and paper
/// stay for reproducing the authors' code and the paper.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Variant {
    /// Alg. 2 as printed: a full ParDirCollapse(X, ∅, +∞) records births and deaths; W is
    /// the set of edges with Lifespan > DC^cc + Birth − D^cc (edges that never die are in
    /// W); the result is ParDirCollapse(X, W, +∞) run again from the original X.
    Paper,
    /// The authors' code (NOTES §5): a single ParDirCollapse(X, W, +∞) from W = ∅, where an
    /// edge about to be removed in layer δ is added to W instead when
    /// (δ − 1) − Birth > DC^cc + Birth − D^cc, Birth being its birth in this constrained run.
    /// It differs from [`Variant::Paper`] in three ways: births are those of the constrained
    /// collapse, not of the free one; the lifespan counts δ − 1 layers, not δ; and an edge
    /// kept early blocks its neighbours' removal, which changes their dates. It needs no
    /// second pass and no copy of X.
    OnePass,
    /// [`Variant::OnePass`], then its spurs removed: the terminal branches that lie inside
    /// the L1 ball of radius D^cc around their root, so end inside the object's thickness
    /// (see [`spurs`](crate::spurs)). Parameter-free, and a collapse, so the topology is
    /// that of the one-pass result.
    #[default]
    Pruned,
}

impl Variant {
    /// Every variant, the default first.
    pub const ALL: [Variant; 3] = [Variant::Pruned, Variant::OnePass, Variant::Paper];

    /// The variant's name on the command line: `pruned`, `one-pass` or `paper`.
    pub fn name(self) -> &'static str {
        match self {
            Variant::Paper => "paper",
            Variant::OnePass => "one-pass",
            Variant::Pruned => "pruned",
        }
    }
}

impl std::fmt::Display for Variant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A variant name that is neither `paper` nor `one-pass`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown skeleton variant {got:?}: expected \"pruned\", \"one-pass\" or \"paper\"")]
pub struct ParseVariantError {
    /// The name that was given.
    pub got: String,
}

impl std::str::FromStr for Variant {
    type Err = ParseVariantError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Variant::ALL
            .into_iter()
            .find(|v| v.name() == s)
            .ok_or_else(|| ParseVariantError { got: s.to_owned() })
    }
}

/// A progress report: the running stage and the fraction of it done, in `[0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Name of the stage (the names of [`Skeleton::timings`]).
    pub stage: &'static str,
    /// Fraction of the stage done; for collapses, the fraction of X's faces removed, which
    /// need not reach 1.
    pub fraction: f64,
}

/// Options of [`curvilinear_skeleton`]; `Default` runs the default variant on the current
/// rayon pool with no progress report and no memory limit.
#[derive(Clone, Copy, Default)]
pub struct SkeletonOptions<'a> {
    /// The form of Alg. 2.
    pub variant: Variant,
    /// Number of worker threads; `None` uses the current rayon pool.
    pub threads: Option<usize>,
    /// Called a few hundred times at most with the stage and its progress.
    pub progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    /// Refuse volumes whose [`peak_memory_estimate`] exceeds this many bytes.
    pub memory_limit: Option<u64>,
}

/// A curvilinear skeleton and what is known of it.
#[derive(Debug)]
pub struct Skeleton {
    /// The result of Alg. 2, a subcomplex of Ψ̂(S) with the same homotopy type.
    pub complex: CubicalComplex,
    /// The variant that produced it.
    pub variant: Variant,
    /// Betti numbers of the result (those of Ψ̂(S), collapses preserving homotopy).
    pub betti: Betti,
    /// Mean DC^cc of the result's vertices with respect to the input X (0 = on the medial
    /// axis): how centred the skeleton is.
    pub mean_decenterness: f64,
    /// Seconds spent in each stage, in order.
    pub timings: Vec<(&'static str, f64)>,
}

/// The per-voxel maps of Sec. 4.2 for a volume, x-fastest like [`Volume`], 0 outside S.
#[derive(Clone, Copy, Debug)]
pub struct Maps<'a> {
    /// D1: L1 distance of each voxel to the complement.
    pub distance: &'a [u16],
    /// Ω1: the opening function.
    pub opening: &'a [u16],
}

/// Bytes per voxel of the collapse's queues and their transient copies, with L's marks: 4
/// bytes per queued face, measured at 0.5 faces per voxel at the peak (first layer) on
/// half-filled smooth noise, and 5.7 bytes per voxel in all.
const COLLAPSE_BYTES_PER_VOXEL: u64 = 7;

/// Bytes per voxel of D1, Ω1 and the scratch of Ω1's computation (measured 7.4).
const MAPS_BYTES_PER_VOXEL: u64 = 8;

/// Estimated peak memory in bytes of [`curvilinear_skeleton`] on a volume of `shape`, for
/// either variant, not counting the volume itself. Per grid point p of the complex and voxel
/// n, the peaks of [`Variant::Paper`] are its free collapse (X, W and the edges' births and
/// deaths: 14 p, plus the collapse's own memory) and the maps' computation beside the dates
/// (12 p plus the maps); [`Variant::OnePass`] stays below (X, W, births: 8 p, plus the maps'
/// results, 4 n, plus the collapse). Dates are counted at two bytes each, the case of a
/// collapse beyond 254 layers ([`Dates`]); below, they take half that.
pub fn peak_memory_estimate(shape: [usize; 3]) -> u64 {
    let p: u64 = shape.iter().map(|&n| n as u64 + 3).product();
    let n: u64 = shape.iter().map(|&n| n as u64).product();
    (14 * p + COLLAPSE_BYTES_PER_VOXEL * n).max(12 * p + MAPS_BYTES_PER_VOXEL * n)
}

/// CurvilinearSkeleton(Ψ̂(S)) (Alg. 2) of a volume S: the public pipeline.
///
/// Computes D1 and Ω1 ([`distance`](crate::distance)), runs the chosen [`Variant`] of
/// Alg. 2 and measures the result. Errors: [`Error::EmptyVolume`] when S is empty,
/// [`Error::TooLarge`] when the estimated memory exceeds `options.memory_limit` (checked
/// before allocating), [`Error::InvalidShape`] when the grid exceeds the queues' 32-bit
/// face indices, and [`Error::ThreadPool`] when the requested pool cannot be built.
///
/// # Example
/// ```
/// use skeltrace_skel::{curvilinear_skeleton, SkeletonOptions, Volume};
/// // A straight 3×3 tube along x: its skeleton is a path.
/// let tube = Volume::from_fn([12, 3, 3], |_, _, _| true).unwrap();
/// let skeleton = curvilinear_skeleton(&tube, &SkeletonOptions::default()).unwrap();
/// assert_eq!(skeleton.betti.components, 1);
/// assert_eq!(skeleton.graph().endpoints().len(), 2);
/// ```
pub fn curvilinear_skeleton(volume: &Volume, options: &SkeletonOptions) -> Result<Skeleton, Error> {
    check_volume(volume, options)?;
    in_pool(options.threads, || {
        let mut stages = Stages::new(options.progress);
        run(
            volume,
            None,
            options.variant,
            Experiment::default(),
            &mut stages,
        )
    })
}

impl Skeleton {
    /// The result as a graph of vertices and edges (NOTES §6).
    pub fn graph(&self) -> SkeletonGraph {
        SkeletonGraph::from_complex(&self.complex)
    }
}

/// CurvilinearSkeleton(Ψ̂(S)) (Alg. 2) of a volume S, with D1 and Ω1 already computed (to
/// compare variants on the same maps, or to supply maps from elsewhere).
///
/// Errors: those of [`curvilinear_skeleton`], and [`Error::DataLength`] when a map does
/// not have one value per voxel.
pub fn curvilinear_skeleton_with_maps(
    volume: &Volume,
    maps: Maps,
    options: &SkeletonOptions,
) -> Result<Skeleton, Error> {
    curvilinear_skeleton_experiment(volume, maps, options, Experiment::default())
}

/// Switches of the measurements in `docs/skeleton-vs-authors.md` (example
/// `authors_differences`), each reproducing one way in which the authors' code differs from
/// this crate. Not a user option: the default is the pipeline as shipped.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Experiment {
    /// Carry D1 and DC1 to a face from every voxel whose cube contains it, background
    /// voxels included (their values in the given maps), as the authors' `cca_getfacedist`
    /// does, instead of from the voxels of S only.
    pub background_values: bool,
}

/// [`curvilinear_skeleton_with_maps`] with the switches of an [`Experiment`].
#[doc(hidden)]
pub fn curvilinear_skeleton_experiment(
    volume: &Volume,
    maps: Maps,
    options: &SkeletonOptions,
    experiment: Experiment,
) -> Result<Skeleton, Error> {
    for map in [maps.distance, maps.opening] {
        if map.len() != volume.len() {
            return Err(Error::DataLength {
                expected: volume.len(),
                got: map.len(),
            });
        }
    }
    check_volume(volume, options)?;
    in_pool(options.threads, || {
        let mut stages = Stages::new(options.progress);
        run(volume, Some(maps), options.variant, experiment, &mut stages)
    })
}

/// Refuses empty volumes and volumes over the memory limit, before anything is allocated.
fn check_volume(volume: &Volume, options: &SkeletonOptions) -> Result<(), Error> {
    let shape = volume.shape();
    let points: u64 = shape.iter().map(|&n| n as u64 + 3).product();
    let needed = peak_memory_estimate(shape);
    if points > MAX_GRID_POINTS as u64 {
        return Err(Error::InvalidShape {
            shape,
            reason: "more than 2^29 grid points (about 800³ voxels): face indices are 32-bit",
        });
    }
    if let Some(limit) = options.memory_limit.filter(|&limit| needed > limit) {
        return Err(Error::TooLarge {
            shape,
            needed_bytes: needed,
            limit_bytes: limit,
        });
    }
    if !volume.data().contains(&true) {
        return Err(Error::EmptyVolume);
    }
    Ok(())
}

/// Runs `job` on a pool of `threads` threads, or on the current pool.
fn in_pool<T: Send>(threads: Option<usize>, job: impl FnOnce() -> T + Send) -> Result<T, Error> {
    match threads {
        None => Ok(job()),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(job))
            .map_err(|e| Error::ThreadPool(e.to_string())),
    }
}

/// Alg. 2 and the result's statistics, on the current pool.
fn run(
    volume: &Volume,
    given: Option<Maps>,
    variant: Variant,
    experiment: Experiment,
    stages: &mut Stages,
) -> Skeleton {
    // The free collapse of Alg. 2 needs no map: it runs before the maps are allocated.
    let dates = (variant == Variant::Paper).then(|| free_collapse(volume, stages));
    let fields = face_maps(volume, given, experiment, stages);
    let complex = match dates {
        Some(dates) => constrained_by_lifespans(&fields, dates, stages),
        None => one_pass(&fields, stages),
    };
    if variant == Variant::Pruned {
        stages.run("spurs", |_| {
            remove_spurs(&complex, |anchor| fields.voxel_distance(anchor))
        });
    }
    let mean_decenterness = stages.run("decenterness", |_| fields.mean_decenterness(&complex));
    drop(fields);
    let betti = stages.run("topology", |_| betti(&complex));
    Skeleton {
        complex,
        variant,
        betti,
        mean_decenterness,
        timings: std::mem::take(&mut stages.timings),
    }
}

/// The face maps from the given D1 and Ω1, or from maps computed now and dropped once
/// packed.
fn face_maps<'a>(
    volume: &'a Volume,
    given: Option<Maps>,
    experiment: Experiment,
    stages: &mut Stages,
) -> FaceMaps<'a> {
    match given {
        Some(maps) => FaceMaps::new(volume, maps, experiment.background_values),
        None => {
            let distance = stages.run("distance map", |_| distance_map(volume));
            let opening = stages.run("opening function", |_| opening_function(volume, &distance));
            let maps = Maps {
                distance: &distance,
                opening: &opening,
            };
            FaceMaps::new(volume, maps, false)
        }
    }
}

/// Alg. 2, first half: ParDirCollapse(X, ∅, +∞), recording the edges' births and deaths.
fn free_collapse(volume: &Volume, stages: &mut Stages) -> Dates {
    let mut x = stages.run("complex", |_| CubicalComplex::from_volume(volume));
    let dates = Dates::new(&x, DateSelection::EDGES);
    let mut w = CubicalComplex::empty(volume.shape());
    stages.run("collapse", |progress| {
        let options = CollapseOptions {
            dates: Some(&dates),
            progress: Some(progress),
            ..Default::default()
        };
        par_dir_collapse(&mut x, &mut w, &options)
    });
    dates
}

/// Alg. 2, second half: W from the lifespans, then ParDirCollapse(X, W, +∞) from X again.
fn constrained_by_lifespans(
    fields: &FaceMaps,
    dates: Dates,
    stages: &mut Stages,
) -> CubicalComplex {
    let mut x = stages.run("complex", |_| CubicalComplex::from_volume(fields.volume));
    let mut w = CubicalComplex::empty(fields.volume.shape());
    stages.run("inhibitors", |_| fields.select_edges(&x, &dates, &w));
    drop(dates);
    stages.run("constrained collapse", |progress| {
        let options = CollapseOptions {
            progress: Some(progress),
            ..Default::default()
        };
        par_dir_collapse(&mut x, &mut w, &options)
    });
    x
}

/// The authors' single constrained collapse, W growing through [`OnePassGuard`].
fn one_pass(fields: &FaceMaps, stages: &mut Stages) -> CubicalComplex {
    let mut x = stages.run("complex", |_| CubicalComplex::from_volume(fields.volume));
    let dates = Dates::new(&x, DateSelection::EDGE_BIRTHS);
    let mut w = CubicalComplex::empty(fields.volume.shape());
    let guard = OnePassGuard { fields };
    stages.run("constrained collapse", |progress| {
        let options = CollapseOptions {
            dates: Some(&dates),
            guard: Some(&guard),
            progress: Some(progress),
            ..Default::default()
        };
        par_dir_collapse(&mut x, &mut w, &options)
    });
    x
}

/// D1 and DC1 of a volume, read on the faces of its complex (D^cc, DC^cc of Sec. 4.2).
///
/// Stored on the complex's grid rather than the volume's: the grid point where a voxel's
/// cube is anchored holds `D1 << 16 | DC1` of that voxel (0 outside S and in the padding).
/// The voxels whose cube contains a face are then the grid points below its anchor along
/// subsets of its free axes, one array is read instead of three, and no coordinate is
/// computed: the one-pass guard reads these values for every edge it is asked about.
struct FaceMaps<'a> {
    volume: &'a Volume,
    packed: Vec<u32>,
    /// Sum of the grid's strides over each set of axes (bit t for axis t).
    offsets: [usize; 8],
}

impl<'a> FaceMaps<'a> {
    /// Packs `maps` onto the grid of the complex of `volume`, on the voxels of S (on every
    /// voxel with `background`, an [`Experiment`]). DC1 is clamped at 0, which only maps of
    /// another volume (Ω1 < D1) need.
    fn new(volume: &'a Volume, maps: Maps, background: bool) -> Self {
        let strides = grid_strides(volume.shape());
        let offsets = axis_offsets(strides);
        let [sx, sy, sz] = volume.shape();
        let mut packed: Vec<u32> = crate::memory::zeroed_vec(strides[2] * (sz + 3));
        packed
            .par_chunks_mut(strides[2])
            .enumerate()
            .filter(|(pz, _)| (1..=sz).contains(pz))
            .for_each(|(pz, plane)| {
                for y in 0..sy {
                    for x in 0..sx {
                        let v = volume.index(x, y, pz - 1);
                        if background || volume.data()[v] {
                            let d = maps.distance[v];
                            let dc = maps.opening[v].saturating_sub(d);
                            plane[x + 1 + (y + 1) * strides[1]] =
                                u32::from(d) << 16 | u32::from(dc);
                        }
                    }
                }
            });
        Self {
            volume,
            packed,
            offsets,
        }
    }

    /// (D^cc(f), DC^cc(f)) of `face`: the largest D1 and DC1 over the voxels of S whose
    /// cube contains it, the voxels `corner − δ`, δ ⊆ axes ∉ mask.
    #[inline]
    fn face_values(&self, face: Face) -> (i64, i64) {
        let free = 7 & !face.mask;
        let (mut d, mut dc) = (0, 0);
        let mut delta = free;
        loop {
            let v = self.packed[face.anchor - self.offsets[delta as usize]];
            d = d.max(v >> 16);
            dc = dc.max(v & 0xffff);
            if delta == 0 {
                break;
            }
            delta = (delta - 1) & free;
        }
        (i64::from(d), i64::from(dc))
    }

    /// D1 of the voxel whose cube is anchored at grid point `anchor`, 0 outside S.
    fn voxel_distance(&self, anchor: usize) -> i64 {
        i64::from(self.packed[anchor] >> 16)
    }

    /// Starts loading the values [`FaceMaps::face_values`] reads for `face`.
    #[inline]
    fn prefetch(&self, face: Face) {
        let free = 7 & !face.mask;
        let base = self.packed.as_ptr().wrapping_add(face.anchor);
        // The x neighbours share a cache line; the rows and planes below do not.
        for axes in [0, free & 6, free & 2, free & 4] {
            crate::memory::prefetch(base.wrapping_sub(self.offsets[axes as usize]));
        }
    }

    /// Alg. 2, line 1: puts into `w` (closed) every edge of `x` = Ψ̂(S) with
    /// Lifespan > DC^cc + Birth − D^cc, or that never dies.
    fn select_edges(&self, x: &CubicalComplex, dates: &Dates, w: &CubicalComplex) {
        let plane = x.stride(2);
        (0..x.grid_len() / plane).into_par_iter().for_each(|z| {
            for anchor in z * plane..(z + 1) * plane {
                let bits = x.bits(anchor);
                for mask in [1u8, 2, 4].into_iter().filter(|m| bits & (1 << m) != 0) {
                    let edge = Face { anchor, mask };
                    let keep = match dates.death(edge) {
                        None => true,
                        Some(death) => {
                            let birth = dates.birth(edge).unwrap_or(death) as i64;
                            let (d, dc) = self.face_values(edge);
                            death as i64 - birth > dc + birth - d
                        }
                    };
                    if keep {
                        w.insert_closure(edge);
                    }
                }
            }
        });
    }

    /// Mean DC^cc over the vertices of `skeleton`, with respect to the input S.
    fn mean_decenterness(&self, skeleton: &CubicalComplex) -> f64 {
        let (sum, count) = (0..skeleton.grid_len())
            .into_par_iter()
            .filter(|&a| skeleton.bits(a) & 1 != 0)
            .map(|anchor| (self.face_values(Face { anchor, mask: 0 }).1 as f64, 1usize))
            .reduce(|| (0.0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        if count == 0 {
            0.0
        } else {
            sum / count as f64
        }
    }
}

/// The one-pass test (NOTES §5): keep an edge removed in layer δ when
/// (δ − 1) − Birth > DC^cc + Birth − D^cc.
///
/// Only edges born before layer δ can pass, which spares most calls the maps' reads. Proof:
/// an edge e about to be removed lies in no cube of X (it is the maximal face f of its pair,
/// or the g of a square f, and a cube containing g would hold two squares containing g). So
/// the cube of every voxel containing e has died, in layer δ or before; and a cube dies no
/// earlier than layer D1 of its voxel, since a layer removes only cubes of L, which have a
/// free square at the layer's start, hence a 6-neighbour already gone (by induction, gone
/// in an earlier layer; D1 counts the outside of the grid as background). Thus
/// D^cc(e) ≤ δ, and with DC^cc ≥ 0 the test needs (δ − 1) − 2·Birth + δ > 0, that is
/// Birth < δ.
struct OnePassGuard<'a> {
    fields: &'a FaceMaps<'a>,
}

impl EdgeGuard for OnePassGuard<'_> {
    fn keep(&self, edge: Face, birth: u32, layer: u32) -> bool {
        if birth >= layer {
            // The lemma above, checked wherever debug assertions are on (the tests).
            debug_assert!(self.fields.face_values(edge).0 <= i64::from(layer));
            return false;
        }
        let (d, dc) = self.fields.face_values(edge);
        let birth = birth as i64;
        (layer as i64 - 1) - birth > dc + birth - d
    }

    fn prefetch(&self, edge: Face, birth: u32, layer: u32) {
        // `keep` reads the maps only for edges born before the layer (the lemma above).
        if birth < layer {
            self.fields.prefetch(edge);
        }
    }
}

/// Times the stages of the pipeline and forwards throttled progress reports.
struct Stages<'a> {
    progress: Option<&'a (dyn Fn(Progress) + Sync)>,
    timings: Vec<(&'static str, f64)>,
}

impl<'a> Stages<'a> {
    fn new(progress: Option<&'a (dyn Fn(Progress) + Sync)>) -> Self {
        Self {
            progress,
            timings: Vec::new(),
        }
    }

    /// Runs `job` as stage `name`, giving it a fraction-done callback, and records its time.
    fn run<T>(&mut self, name: &'static str, job: impl FnOnce(&(dyn Fn(f64) + Sync)) -> T) -> T {
        let start = Instant::now();
        // Reports at steps of at least 1% (f64 bits of the last fraction sent).
        let last = AtomicU64::new(f64::NEG_INFINITY.to_bits());
        let report = |fraction: f64| {
            if let Some(progress) = self.progress {
                if fraction - f64::from_bits(last.load(Relaxed)) >= 0.01 {
                    last.store(fraction.to_bits(), Relaxed);
                    progress(Progress {
                        stage: name,
                        fraction: fraction.clamp(0.0, 1.0),
                    });
                }
            }
        };
        report(0.0);
        let out = job(&report);
        if let Some(progress) = self.progress {
            progress(Progress {
                stage: name,
                fraction: 1.0,
            });
        }
        self.timings.push((name, start.elapsed().as_secs_f64()));
        out
    }
}
