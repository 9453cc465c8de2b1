//! The distance map D1, the opening function Ω1 and the decenterness map DC1 (paper, Sec. 4.2,
//! Def. 10; NOTES §4).
//!
//! All maps are `u16` per voxel, stored x-fastest like [`Volume`], and 0 on the background.
//!
//! - [`distance_map`]: D1(x) = min over y ∈ S^c of d1(x, y), the L1 (6-connected) distance to
//!   the complement; everything outside the grid belongs to the complement. Computed by a
//!   separable L1 transform: linear time, parallel over lines.
//! - [`opening_function`]: Ω1(x) = max{ D1(y) : d1(x, y) < D1(y) }, the radius of the largest
//!   maximal 1-ball of S containing x. Exact, by a near-linear propagation (NOTES §4, all
//!   radii at once).
//! - [`decenterness`]: DC1 = Ω1 − D1 ≥ 0 (Def. 10).

use crate::Volume;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU16, AtomicU8, Ordering::Relaxed};

/// Frontiers of at least this many voxels are expanded in parallel; smaller ones are not
/// worth the scheduling cost.
/// Tests lower it so that the parallel paths run on small volumes.
const PAR_FRONTIER: usize = if cfg!(test) { 64 } else { 1 << 14 };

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
/// Method (NOTES §4's, reordered: there the radii run one after the other, each pruned by a
/// separate map of the best budget so far, one sweep per radius and budget): every centre y
/// sends a wave of radius D1(y) with the budget D1(y) − 1; each 6-step costs 1, so the wave
/// reaches exactly the voxels of y's ball, and Ω1(x) is the largest radius of the waves
/// reaching x. All radii are propagated together, by
/// decreasing budget: the waves of budget b are those arriving from budget b + 1 and those
/// starting at the centres of radius b + 1. A wave (b, r) through x is needed only if no
/// wave (b', r') with b' ≥ b and r' ≥ r went through x before, since that one reaches
/// every voxel it reaches, with a radius as large. Budgets decrease, so the earlier waves
/// all had a budget at least b, and the test is r > `omega[x]`, the largest radius through x
/// so far: omega is both the result and the pruning. A voxel expanded at budget b
/// propagates the radius of the wave that put it in the frontier.
/// The balls lie inside S (their radius is the distance to S^c), so propagation needs no
/// bound or membership test.
///
/// Cost: one sweep of the frontier per budget, max D1 sweeps in all, each over the waves of
/// every radius at once; a voxel is expanded at most once per increase of its omega.
/// Measured on `smooth_noise` (D1 ≤ 11): 0.97 expansions per object voxel at 256³, 0.99 at
/// 512³.
///
/// Frontiers are expanded in parallel with atomic `fetch_max` on omega: a voxel may enter a
/// frontier twice (a wave of a larger radius arriving after a smaller one), but only
/// genuine waves are propagated and every needed one is, so the result does not depend on
/// the schedule.
///
/// Memory: omega (one byte per voxel while propagating when max D1 ≤ 255, two otherwise), the
/// index of candidate centres (four bytes each, 15 % of the object voxels on
/// noise) and the frontiers (eight bytes per wave), then the result.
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
    let centres = Centres::new(volume.shape(), d1);
    // One byte per voxel while propagating when the radii allow: half the memory that the
    // frontiers' scattered reads and writes go through.
    if centres.max_radius() <= u8::MAX as u16 {
        propagate::<AtomicU8>(volume.shape(), &centres)
    } else {
        propagate::<AtomicU16>(volume.shape(), &centres)
    }
}

/// The propagation of [`opening_function`] with omega held in cells of type `C`, which must
/// hold every radius of `centres`.
fn propagate<C: RadiusCell>(shape: [usize; 3], centres: &Centres) -> Vec<u16> {
    let omega: Vec<C> = crate::memory::zeroed_vec(shape.iter().product());
    let [sx, sy, _] = shape;
    let steps = [1, sx, sx * sy];
    // Two frontiers, reused from budget to budget: at 512³ they exceed the size up to which
    // the allocator recycles freed memory, and fresh pages would be zeroed at every budget.
    let (mut frontier, mut next) = (Vec::new(), Vec::new());
    for budget in (0..centres.max_radius()).rev() {
        centres.start_waves(budget + 1, &omega, &mut frontier);
        if budget == 0 {
            break;
        }
        expand(&frontier, steps, &omega, &mut next);
        std::mem::swap(&mut frontier, &mut next);
    }
    C::into_map(omega)
}

/// An atomic cell of omega: `u8` or `u16`.
trait RadiusCell: crate::memory::Zeroable + Sync + Send + Sized {
    /// The radius stored.
    fn get(&self) -> u16;

    /// Raises the cell to `r` if below; whether it was below.
    fn raise(&self, r: u16) -> bool;

    /// The cells as a plain map.
    fn into_map(cells: Vec<Self>) -> Vec<u16>;
}

impl RadiusCell for AtomicU8 {
    #[inline(always)]
    fn get(&self) -> u16 {
        self.load(Relaxed).into()
    }

    #[inline(always)]
    fn raise(&self, r: u16) -> bool {
        let r = r as u8;
        self.fetch_max(r, Relaxed) < r
    }

    fn into_map(cells: Vec<Self>) -> Vec<u16> {
        cells.par_iter().map(RadiusCell::get).collect()
    }
}

impl RadiusCell for AtomicU16 {
    #[inline(always)]
    fn get(&self) -> u16 {
        self.load(Relaxed)
    }

    #[inline(always)]
    fn raise(&self, r: u16) -> bool {
        self.fetch_max(r, Relaxed) < r
    }

    fn into_map(cells: Vec<Self>) -> Vec<u16> {
        cells.into_iter().map(AtomicU16::into_inner).collect()
    }
}

/// A wave through a voxel, with the radius of the ball it comes from.
#[derive(Clone, Copy)]
struct Wave {
    voxel: u32,
    radius: u16,
}

/// Expands every wave of `frontier` to the six neighbours of its voxel; replaces the
/// contents of `next` with the waves that raise a neighbour's omega. The radius travels
/// with the wave rather than being read from omega when expanding: omega may have been
/// raised meanwhile by a wave of the next, smaller, budget.
fn expand<C: RadiusCell>(frontier: &[Wave], steps: [usize; 3], omega: &[C], next: &mut Vec<Wave>) {
    let visit = |waves: &[Wave], next: &mut Vec<Wave>| {
        for (i, wave) in waves.iter().enumerate() {
            // Start loading the rows and planes of a voxel a few entries ahead (its x
            // neighbours share its cache line).
            if let Some(ahead) = waves.get(i + 8) {
                let at = omega.as_ptr().wrapping_add(ahead.voxel as usize);
                for s in &steps[1..] {
                    crate::memory::prefetch(at.wrapping_add(*s));
                    crate::memory::prefetch(at.wrapping_sub(*s));
                }
            }
            let (v, radius) = (wave.voxel as usize, wave.radius);
            for s in steps {
                for n in [v - s, v + s] {
                    // A plain load first: most neighbours already have a radius as large,
                    // and the read-modify-write is much dearer than the load.
                    if omega[n].get() >= radius {
                        continue;
                    }
                    if omega[n].raise(radius) {
                        next.push(Wave {
                            voxel: n as u32,
                            radius,
                        });
                    }
                }
            }
        }
    };
    next.clear();
    if frontier.len() < PAR_FRONTIER {
        visit(frontier, next);
    } else {
        let parts: Vec<Vec<Wave>> = frontier
            .par_chunks(PAR_FRONTIER / 4)
            .map(|waves| {
                let mut part = Vec::new();
                visit(waves, &mut part);
                part
            })
            .collect();
        next.reserve(parts.iter().map(Vec::len).sum());
        parts.iter().for_each(|part| next.extend_from_slice(part));
    }
}

/// The voxels that can be centres of a propagated ball, sorted by D1 (a counting sort), in
/// increasing index within each radius, so that the centres of one radius are read, and
/// their balls expanded, in memory order rather than scattered over the grid.
///
/// A voxel x with a 6-neighbour y of D1(y) = D1(x) + 1 is left out: y's ball, or a larger
/// one through y, passes y with budget D1(x) or more, so x receives at least D1(x) − 1
/// before radius D1(x) is reached and is never a centre. This keeps the index small (the
/// L1 medial axis and a little more) and its construction is a stencil sweep of D1.
struct Centres {
    /// Candidate voxels, those of radius r at `starts[r]..starts[r + 1]`.
    order: Vec<u32>,
    /// `max_radius + 2` offsets into `order`; `starts[0] == starts[1] == 0` (radius 0 is
    /// the background).
    starts: Vec<usize>,
}

impl Centres {
    /// Builds the index in one sweep of D1, one z plane per task, each listing its
    /// candidates in order; a counting sort then moves them to their radius' range, planes
    /// in order within a range, so the index does not depend on the number of threads.
    fn new(shape: [usize; 3], d1: &[u16]) -> Self {
        let plane = shape[0] * shape[1];
        let max_radius = d1.par_iter().copied().max().unwrap_or(0) as usize;
        let found: Vec<(Vec<u32>, Vec<usize>)> = (0..shape[2])
            .into_par_iter()
            .map(|z| {
                let mut voxels = Vec::new();
                let mut count = vec![0; max_radius + 1];
                for_each_candidate(shape, d1, z, |i, r| {
                    voxels.push((i + z * plane) as u32);
                    count[r as usize] += 1;
                });
                (voxels, count)
            })
            .collect();
        let mut starts = vec![0; max_radius + 2];
        for r in 1..=max_radius {
            starts[r + 1] = starts[r] + found.iter().map(|(_, c)| c[r]).sum::<usize>();
        }
        let mut order = vec![0u32; starts[max_radius + 1]];
        // Carve `order` into one slice per plane and radius, planes in order within each
        // radius.
        let mut slices: Vec<Vec<&mut [u32]>> = (0..shape[2]).map(|_| Vec::new()).collect();
        let mut rest = &mut order[..];
        for r in 0..=max_radius {
            for (z, (_, count)) in found.iter().enumerate() {
                let (head, tail) = std::mem::take(&mut rest).split_at_mut(count[r]);
                slices[z].push(head);
                rest = tail;
            }
        }
        slices
            .par_iter_mut()
            .zip(&found)
            .for_each(|(ranges, (voxels, _))| {
                let mut filled = vec![0; max_radius + 1];
                for &v in voxels {
                    let r = d1[v as usize] as usize;
                    ranges[r][filled[r]] = v;
                    filled[r] += 1;
                }
            });
        Self { order, starts }
    }

    /// The largest D1, 0 for an empty volume.
    fn max_radius(&self) -> u16 {
        (self.starts.len() - 2) as u16
    }

    /// Starts the waves of the candidates of D1 = r: those through which no wave of a
    /// radius as large went yet are appended to `frontier`, with omega raised to r.
    fn start_waves<C: RadiusCell>(&self, r: u16, omega: &[C], frontier: &mut Vec<Wave>) {
        let r_ = r as usize;
        let candidates = &self.order[self.starts[r_]..self.starts[r_ + 1]];
        let start = |&c: &u32| {
            omega[c as usize].raise(r).then_some(Wave {
                voxel: c,
                radius: r,
            })
        };
        if candidates.len() < PAR_FRONTIER {
            frontier.extend(candidates.iter().filter_map(start));
        } else {
            let started: Vec<Wave> = candidates
                .par_iter()
                .with_min_len(PAR_FRONTIER)
                .filter_map(start)
                .collect();
            frontier.extend_from_slice(&started);
        }
    }
}

/// Calls `visit(i, r)` for each object voxel of z plane `z` (i its index in the plane, r
/// its D1) that has no 6-neighbour of D1 r + 1, in increasing order; outside the grid
/// counts as background.
fn for_each_candidate(shape: [usize; 3], d1: &[u16], z: usize, mut visit: impl FnMut(usize, u16)) {
    let [sx, sy, sz] = shape;
    let background = vec![0u16; sx];
    let row = |y: Option<usize>, z: Option<usize>| match (y, z) {
        (Some(y), Some(z)) if y < sy && z < sz => {
            let start = sx * (y + sy * z);
            &d1[start..start + sx]
        }
        _ => &background[..],
    };
    // The row with a background voxel at each end, so that the x neighbours are slices too.
    let mut padded = vec![0u16; sx + 2];
    let mut keep = vec![false; sx];
    for y in 0..sy {
        let here = row(Some(y), Some(z));
        padded[1..=sx].copy_from_slice(here);
        let sides = [
            row(y.checked_sub(1), Some(z)),
            row(Some(y + 1), Some(z)),
            row(Some(y), z.checked_sub(1)),
            row(Some(y), Some(z + 1)),
        ];
        candidates_of_row(&padded, sides, &mut keep);
        for (x, _) in keep.iter().enumerate().filter(|(_, &k)| k) {
            visit(x + sx * y, here[x]);
        }
    }
}

/// `keep[x]` = whether voxel x of a row is an object voxel with no 6-neighbour of D1 one
/// more than its own: `padded` is the row's D1 with a 0 at each end, `sides` the rows
/// beside it in y and z. Straight element-wise code, which the compiler vectorises.
fn candidates_of_row(padded: &[u16], sides: [&[u16]; 4], keep: &mut [bool]) {
    let n = keep.len();
    let (left, here, right) = (&padded[..n], &padded[1..n + 1], &padded[2..n + 2]);
    let [a, b, c, d] = sides.map(|s| &s[..n]);
    for x in 0..n {
        let up = here[x].wrapping_add(1);
        keep[x] = (here[x] != 0)
            & (left[x] != up)
            & (right[x] != up)
            & (a[x] != up)
            & (b[x] != up)
            & (c[x] != up)
            & (d[x] != up);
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
        fn centre_index_lists_the_voxels_with_no_neighbour_one_deeper(v in volumes()) {
            let d = distance_map(&v);
            let [sx, sy, sz] = v.shape();
            let at = |x: isize, y: isize, z: isize| {
                let inside = (0..sx as isize).contains(&x)
                    && (0..sy as isize).contains(&y)
                    && (0..sz as isize).contains(&z);
                if inside { d[v.index(x as usize, y as usize, z as usize)] } else { 0 }
            };
            let max = d.iter().copied().max().unwrap_or(0);
            let mut expected = vec![Vec::new(); max as usize + 1];
            for (i, &r) in d.iter().enumerate() {
                let (x, y, z) = ((i % sx) as isize, (i / sx % sy) as isize, (i / (sx * sy)) as isize);
                let neighbours = [
                    at(x - 1, y, z), at(x + 1, y, z), at(x, y - 1, z),
                    at(x, y + 1, z), at(x, y, z - 1), at(x, y, z + 1),
                ];
                if r > 0 && !neighbours.contains(&(r + 1)) {
                    expected[r as usize].push(i as u32);
                }
            }
            let centres = Centres::new(v.shape(), &d);
            prop_assert_eq!(centres.max_radius(), max);
            for (r, voxels) in expected.iter().enumerate().skip(1) {
                let got = &centres.order[centres.starts[r]..centres.starts[r + 1]];
                prop_assert_eq!(got, &voxels[..], "radius {}", r);
            }
        }

        #[test]
        fn opening_function_matches_the_definition(v in volumes()) {
            let d = distance_map(&v);
            let omega = opening_function(&v, &d);
            prop_assert_eq!(&omega, &brute_opening(&v, &d));
            // The two-byte cells, used when some radius exceeds 255, on the same volumes.
            let wide = propagate::<AtomicU16>(v.shape(), &Centres::new(v.shape(), &d));
            prop_assert_eq!(&wide, &omega);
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
