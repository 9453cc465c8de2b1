//! The distance map D1, the opening function Ω1 and the decenterness map DC1 (paper, Sec. 4.2,
//! Def. 10; NOTES §4).
//!
//! All maps are `u16` per voxel, stored x-fastest like [`Volume`], and 0 on the background.
//!
//! - [`distance_map`]: D1(x) = min over y ∈ S^c of d1(x, y), the L1 (6-connected) distance to
//!   the complement; everything outside the grid belongs to the complement. Computed by a
//!   separable L1 transform: linear time, parallel over lines.
//! - [`opening_function`]: Ω1(x) = max{ D1(y) : d1(x, y) < D1(y) }, the radius of the largest
//!   maximal 1-ball of S containing x. Exact, by the near-linear propagation of NOTES §4.
//! - [`decenterness`]: DC1 = Ω1 − D1 ≥ 0 (Def. 10).

use crate::Volume;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU16, Ordering::Relaxed};

/// Frontiers of at least this many voxels are expanded in parallel; smaller ones are not
/// worth the scheduling cost.
/// Tests lower it so that the parallel paths run on small volumes.
const PAR_FRONTIER: usize = if cfg!(test) { 64 } else { 1 << 14 };

/// Side of the cubic blocks used to find the centres of a given radius without scanning the
/// whole grid once per radius.
const BLOCK: usize = 4;

/// The L1 distance map D1(S) (paper, Sec. 4.2): for each object voxel, the L1 distance to the
/// nearest background voxel, the outside of the grid counting as background; 0 on the
/// background.
///
/// D1 is separable: D1(x) = min over y of (d_x(y) + |y − x| along the other axes), so one
/// forward and one backward sweep per axis give it in linear time. Lines are swept in
/// parallel; the result does not depend on the number of threads.
pub fn distance_map(volume: &Volume) -> Vec<u16> {
    let [sx, sy, _] = volume.shape();
    // Object voxels start at "infinity", background at 0.
    let mut d: Vec<u16> = crate::memory::zeroed_vec(volume.len());
    d.par_iter_mut()
        .zip(volume.data().par_iter())
        .for_each(|(d, &b)| *d = if b { u16::MAX } else { 0 });
    // Along x: the distance to the nearest background voxel of the row (outside the row
    // counts as background).
    d.par_chunks_mut(sx).for_each(|row| sweep_line(row, 1));
    // Along y: inside each z slice, combine rows with |Δy|.
    d.par_chunks_mut(sx * sy)
        .for_each(|slice| sweep_rows(slice, sx, relax_row));
    // Along z: combine slices with |Δz|; parallel inside each slice.
    sweep_rows(&mut d, sx * sy, relax_row_parallel);
    d
}

/// Forward then backward sweep `v[i] = min(v[i], v[i ∓ stride] + 1)` along one line of a
/// contiguous slice, with 0 beyond both ends (the outside of the grid is background).
fn sweep_line(line: &mut [u16], stride: usize) {
    let n = line.len();
    let mut prev = 0u16;
    for i in (0..n).step_by(stride) {
        prev = line[i].min(prev.saturating_add(1));
        line[i] = prev;
    }
    prev = 0;
    for i in (0..n).step_by(stride).rev() {
        prev = line[i].min(prev.saturating_add(1));
        line[i] = prev;
    }
}

/// The sweeps of [`sweep_line`] applied to a slice made of rows of `row` values: each row is
/// relaxed against the previous (then the next) one by `relax`, element-wise.
fn sweep_rows(data: &mut [u16], row: usize, relax: impl Fn(&mut [u16], Option<&[u16]>)) {
    let rows = data.len() / row;
    relax(&mut data[..row], None);
    for r in 1..rows {
        let (done, rest) = data.split_at_mut(r * row);
        relax(&mut rest[..row], Some(&done[(r - 1) * row..]));
    }
    relax(&mut data[(rows - 1) * row..], None);
    for r in (0..rows - 1).rev() {
        let (head, done) = data.split_at_mut((r + 1) * row);
        relax(&mut head[r * row..], Some(&done[..row]));
    }
}

/// [`relax_row`] with the row split across threads (for whole z slices).
fn relax_row_parallel(cur: &mut [u16], prev: Option<&[u16]>) {
    match prev {
        None => cur
            .par_chunks_mut(PAR_FRONTIER)
            .for_each(|c| relax_row(c, None)),
        Some(p) => cur
            .par_chunks_mut(PAR_FRONTIER)
            .zip(p.par_chunks(PAR_FRONTIER))
            .for_each(|(c, p)| relax_row(c, Some(p))),
    }
}

/// `cur[i] = min(cur[i], prev[i] + 1)`, with `prev` all 0 (background) when absent: the
/// first and last rows border the outside of the grid.
#[inline]
fn relax_row(cur: &mut [u16], prev: Option<&[u16]>) {
    match prev {
        None => cur.iter_mut().for_each(|c| *c = (*c).min(1)),
        Some(p) => cur
            .iter_mut()
            .zip(p)
            .for_each(|(c, &p)| *c = (*c).min(p.saturating_add(1))),
    }
}

/// The exact opening function Ω1(S) (paper, Sec. 4.2): for each object voxel x, the largest
/// D1(y) over the centres y whose maximal 1-ball {z : d1(y, z) < D1(y)} contains x; 0 on the
/// background. `d1` must be [`distance_map`] of `volume`.
///
/// Method (NOTES §4): balls are propagated by radius r, from max D1 down to 1. The centres of
/// radius r start with the budget r − 1 and each 6-step costs 1, so a ball reaches exactly the
/// voxels z with d1(y, z) ≤ r − 1. `best[z]` keeps the largest budget already propagated
/// through z; z is expanded again only with a strictly larger budget, because a smaller one
/// reaches nothing new. Radii are decreasing, so the first radius that reaches a voxel is its
/// Ω1. The balls lie inside S (their radius is the distance to S^c), so propagation needs no
/// bound or membership test.
///
/// Cost: a voxel is expanded once per increase of its best budget, so at most D1(x) times
/// (smaller balls nearer to it raise the budget of a voxel a larger ball already labelled).
/// Measured: 1.3 expansions per object voxel on `smooth_noise` at 256³ (D1 ≤ 11), 7 on the
/// 256³ `furnished_room_void` (D1 ≤ 55).
///
/// Each radius is a breadth-first sweep by decreasing budget; large frontiers are expanded in
/// parallel with atomic `fetch_max` on `best`, which makes the set of expanded voxels, and so
/// the result, independent of the schedule. Memory: the result and one `u16` scratch map, plus
/// the frontiers (voxel indices of the current and next budget).
///
/// # Panics
///
/// If `d1.len()` differs from the number of voxels of `volume`, or if the grid has more than
/// 2³² voxels (frontiers hold `u32` indices).
pub fn opening_function(volume: &Volume, d1: &[u16]) -> Vec<u16> {
    assert_eq!(d1.len(), volume.len(), "D1 map of another volume");
    assert!(
        u32::try_from(volume.len()).is_ok(),
        "opening_function supports grids of at most 2^32 voxels"
    );
    let omega: Vec<AtomicU16> = crate::memory::zeroed_vec(d1.len());
    // best[z] = 1 + the largest budget propagated through z; 0 = not reached yet.
    let best: Vec<AtomicU16> = crate::memory::zeroed_vec(d1.len());
    let mut blocks = CentreBlocks::new(volume.shape(), d1);
    let [sx, sy, _] = volume.shape();
    let steps = [1, sx, sx * sy];
    let mut active = Vec::new();
    for r in (1..=blocks.max_radius).rev() {
        blocks.update_active(&mut active, r);
        let mut frontier = blocks.centres(&active, r, d1, &best);
        // Centres of radius r are reached by the ball of radius r: Ω1 ≥ D1 = r. Centres are
        // distinct, so the tasks touch distinct voxels.
        frontier
            .par_iter()
            .with_min_len(PAR_FRONTIER)
            .for_each(|&c| {
                if best[c as usize].swap(r, Relaxed) == 0 {
                    omega[c as usize].store(r, Relaxed);
                }
            });
        // Budget of the frontier, stored + 1 like `best`.
        let mut level = r;
        while level > 1 && !frontier.is_empty() {
            level -= 1;
            frontier = expand(&frontier, level, r, steps, &best, &omega);
        }
    }
    omega.into_iter().map(AtomicU16::into_inner).collect()
}

/// Expands every voxel of `frontier` to its six neighbours with the budget stored as `level`
/// (budget + 1); returns the neighbours whose best budget this raises. A neighbour reached
/// for the first time gets Ω1 = `radius`.
fn expand(
    frontier: &[u32],
    level: u16,
    radius: u16,
    steps: [usize; 3],
    best: &[AtomicU16],
    omega: &[AtomicU16],
) -> Vec<u32> {
    let visit = |voxels: &[u32]| {
        let mut next = Vec::new();
        for (i, &v) in voxels.iter().enumerate() {
            // The frontier is in no spatial order: start loading the rows and planes of a
            // voxel a few entries ahead (its x neighbours share its cache line).
            if let Some(&ahead) = voxels.get(i + 8) {
                let at = best.as_ptr().wrapping_add(ahead as usize);
                for s in &steps[1..] {
                    crate::memory::prefetch(at.wrapping_add(*s));
                    crate::memory::prefetch(at.wrapping_sub(*s));
                }
            }
            let v = v as usize;
            for s in steps {
                for n in [v - s, v + s] {
                    // A plain load first: most neighbours already have a budget as large,
                    // and the read-modify-write is much dearer than the load.
                    if best[n].load(Relaxed) >= level {
                        continue;
                    }
                    let old = best[n].fetch_max(level, Relaxed);
                    if old < level {
                        if old == 0 {
                            omega[n].store(radius, Relaxed);
                        }
                        next.push(n as u32);
                    }
                }
            }
        }
        next
    };
    if frontier.len() < PAR_FRONTIER {
        visit(frontier)
    } else {
        frontier
            .par_chunks(PAR_FRONTIER / 4)
            .map(visit)
            .reduce(Vec::new, |mut a, b| {
                a.extend_from_slice(&b);
                a
            })
    }
}

/// The grid cut into blocks of `BLOCK³` voxels, each with the range of D1 over its object
/// voxels. D1 is 1-Lipschitz, so a block's range spans at most 3·(BLOCK − 1) + 1 radii and
/// looking for the centres of every radius scans each voxel a bounded number of times.
struct CentreBlocks {
    shape: [usize; 3],
    counts: [usize; 3],
    /// (min, max) of D1 over the object voxels of each block; (u16::MAX, 0) if none.
    ranges: Vec<(u16, u16)>,
    /// Block indices by decreasing max D1.
    by_max: Vec<u32>,
    /// Position in `by_max` of the next block to activate.
    next: usize,
    max_radius: u16,
}

impl CentreBlocks {
    fn new(shape: [usize; 3], d1: &[u16]) -> Self {
        let counts = shape.map(|n| n.div_ceil(BLOCK));
        let mut ranges = vec![(u16::MAX, 0u16); counts.iter().product()];
        // One layer of blocks (BLOCK z planes) per task: the layers' ranges are disjoint.
        ranges
            .par_chunks_mut(counts[0] * counts[1])
            .enumerate()
            .for_each(|(bz, layer)| {
                for z in bz * BLOCK..((bz + 1) * BLOCK).min(shape[2]) {
                    for y in 0..shape[1] {
                        let row = shape[0] * (y + shape[1] * z);
                        let block_row = counts[0] * (y / BLOCK);
                        for (x, &d) in d1[row..row + shape[0]].iter().enumerate() {
                            if d > 0 {
                                let r = &mut layer[block_row + x / BLOCK];
                                *r = (r.0.min(d), r.1.max(d));
                            }
                        }
                    }
                }
            });
        let mut by_max: Vec<u32> = (0..ranges.len() as u32)
            .filter(|&b| ranges[b as usize].1 > 0)
            .collect();
        by_max.sort_by_key(|&b| std::cmp::Reverse(ranges[b as usize].1));
        let max_radius = by_max.first().map_or(0, |&b| ranges[b as usize].1);
        Self {
            shape,
            counts,
            ranges,
            by_max,
            next: 0,
            max_radius,
        }
    }

    /// Brings `active` to the blocks whose D1 range contains `r`, for decreasing `r`.
    fn update_active(&mut self, active: &mut Vec<u32>, r: u16) {
        while let Some(&b) = self.by_max.get(self.next) {
            if self.ranges[b as usize].1 < r {
                break;
            }
            active.push(b);
            self.next += 1;
        }
        active.retain(|&b| self.ranges[b as usize].0 <= r);
    }

    /// The voxels of D1 = r in the `active` blocks that no larger ball has already covered
    /// with budget r − 1 or more (their ball lies inside the one that did).
    fn centres(&self, active: &[u32], r: u16, d1: &[u16], best: &[AtomicU16]) -> Vec<u32> {
        let [sx, sy, sz] = self.shape;
        let [bx, by, _] = self.counts;
        let scan = |&b: &u32| {
            let b = b as usize;
            let (x0, y0, z0) = (
                (b % bx) * BLOCK,
                (b / bx % by) * BLOCK,
                b / (bx * by) * BLOCK,
            );
            let mut found = Vec::new();
            for z in z0..(z0 + BLOCK).min(sz) {
                for y in y0..(y0 + BLOCK).min(sy) {
                    let row = sx * (y + sy * z);
                    for i in row + x0..row + (x0 + BLOCK).min(sx) {
                        if d1[i] == r && best[i].load(Relaxed) < r {
                            found.push(i as u32);
                        }
                    }
                }
            }
            found
        };
        if active.len() * BLOCK.pow(3) < PAR_FRONTIER {
            active.iter().flat_map(scan).collect()
        } else {
            active.par_iter().flat_map_iter(scan).collect()
        }
    }
}

/// The decenterness map DC1 = Ω1 − D1 (Def. 10), ≥ 0 everywhere since every voxel lies in its
/// own maximal ball.
///
/// # Panics
///
/// If the maps have different lengths, or if some Ω1 is below D1 (they are not the maps of
/// one volume).
pub fn decenterness(d1: &[u16], omega: &[u16]) -> Vec<u16> {
    assert_eq!(d1.len(), omega.len(), "D1 and Ω1 of different volumes");
    d1.par_iter()
        .zip(omega)
        .map(|(&d, &o)| o.checked_sub(d).expect("Ω1 ≥ D1 for maps of one volume"))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// D1 by its definition: the smallest L1 distance to a background voxel (the outside of
    /// the grid is reached through the nearest border).
    fn brute_distance(v: &Volume) -> Vec<u16> {
        let reach = v.shape().into_iter().max().unwrap() as i64;
        brute_distance_within(v, reach)
    }

    /// Ω1 by its definition: the max of D1(y) over all y with d1(x, y) < D1(y). Only the y
    /// within max D1 of x on every axis can qualify, so only those are tried.
    fn brute_opening(v: &Volume, d: &[u16]) -> Vec<u16> {
        let [sx, sy, sz] = v.shape();
        let reach = *d.iter().max().unwrap_or(&0) as usize;
        let window = |c: usize, n: usize| c.saturating_sub(reach)..(c + reach + 1).min(n);
        let mut out = vec![0u16; v.len()];
        for z in 0..sz {
            for y in 0..sy {
                for x in 0..sx {
                    let i = v.index(x, y, z);
                    if d[i] == 0 {
                        continue;
                    }
                    for c in window(z, sz) {
                        for b in window(y, sy) {
                            for a in window(x, sx) {
                                let dj = d[v.index(a, b, c)];
                                let dist = x.abs_diff(a) + y.abs_diff(b) + z.abs_diff(c);
                                if dist < dj as usize {
                                    out[i] = out[i].max(dj);
                                }
                            }
                        }
                    }
                }
            }
        }
        out
    }

    /// A random volume of up to 9×9×9 voxels with object density `fill`.
    fn volumes() -> impl Strategy<Value = Volume> {
        (
            [1usize..10, 1usize..10, 1usize..10],
            0.3f64..1.0,
            any::<u64>(),
        )
            .prop_map(|(shape, fill, seed)| {
                let mut state = seed;
                Volume::from_fn(shape, |_, _, _| {
                    state = state
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    ((state >> 11) as f64 / (1u64 << 53) as f64) < fill
                })
                .unwrap()
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        #[test]
        fn distance_map_matches_the_definition(v in volumes()) {
            prop_assert_eq!(distance_map(&v), brute_distance(&v));
        }

        #[test]
        fn opening_function_matches_the_definition(v in volumes()) {
            let d = distance_map(&v);
            let omega = opening_function(&v, &d);
            prop_assert_eq!(&omega, &brute_opening(&v, &d));
            let dc = decenterness(&d, &omega);
            prop_assert!(dc.iter().zip(&d).all(|(&c, &d)| d > 0 || c == 0));
        }
    }

    /// Larger balls than the random volumes have, against the definitions: the generated
    /// shapes (thick parts, tunnels, a room's void) at their smallest size.
    #[test]
    fn maps_of_generated_shapes_match_the_definitions() {
        for name in ["sphere_with_tunnels", "furnished_room_void", "hand"] {
            let v = crate::shapes::by_name(name, crate::shapes::MIN_SIZE).unwrap();
            let d = distance_map(&v);
            assert_eq!(d, brute_distance_within(&v, 24), "{name}");
            assert_eq!(opening_function(&v, &d), brute_opening(&v, &d), "{name}");
        }
    }

    /// D1 by its definition, trying only the background voxels within `r` of x on every axis
    /// (and the outside of the grid, through the nearest border); exact when `r` exceeds every
    /// D1 of the shape, which the function asserts.
    fn brute_distance_within(v: &Volume, r: i64) -> Vec<u16> {
        let [sx, sy, sz] = v.shape().map(|n| n as i64);
        let mut out = vec![0u16; v.len()];
        for z in 0..sz {
            for y in 0..sy {
                for x in 0..sx {
                    if !v.get(x as isize, y as isize, z as isize) {
                        continue;
                    }
                    let mut best = [x + 1, sx - x, y + 1, sy - y, z + 1, sz - z]
                        .into_iter()
                        .min()
                        .unwrap();
                    for c in (z - r).max(0)..(z + r + 1).min(sz) {
                        for b in (y - r).max(0)..(y + r + 1).min(sy) {
                            for a in (x - r).max(0)..(x + r + 1).min(sx) {
                                if !v.get(a as isize, b as isize, c as isize) {
                                    best = best.min((a - x).abs() + (b - y).abs() + (c - z).abs());
                                }
                            }
                        }
                    }
                    assert!(best <= r, "r too small for this shape");
                    out[v.index(x as usize, y as usize, z as usize)] = best as u16;
                }
            }
        }
        out
    }

    #[test]
    fn distance_inside_a_full_grid_is_the_distance_to_the_border() {
        let v = Volume::from_fn([7, 5, 9], |_, _, _| true).unwrap();
        let d = distance_map(&v);
        for z in 0..9 {
            for y in 0..5 {
                for x in 0..7 {
                    let to_border = [x + 1, 7 - x, y + 1, 5 - y, z + 1, 9 - z];
                    assert_eq!(
                        d[v.index(x, y, z)] as usize,
                        *to_border.iter().min().unwrap()
                    );
                }
            }
        }
    }
}
