//! Test oracles shared by the integration tests: a seeded generator, random volumes, a
//! literal (slow) Alg. 1, literal Def. 7-8 dates, and brute-force D1 and Ω1.
#![allow(dead_code)] // each test file uses a different part of the helpers

use skeltrace_skel::{CubicalComplex, Face, Volume};
use std::collections::HashMap;

/// splitmix64: a small seeded generator, enough for test inputs.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
}

/// Independent voxels, each in S with probability `density`.
pub fn random_volume(shape: [usize; 3], density: f64, rng: &mut Rng) -> Volume {
    Volume::from_fn(shape, |_, _, _| rng.uniform() < density).unwrap()
}

/// A blobby volume: white noise box-blurred `passes` times and thresholded at its median,
/// so that about half the voxels are in S, with thick parts, thin parts and holes.
pub fn blobby_volume(shape: [usize; 3], passes: usize, rng: &mut Rng) -> Volume {
    let [sx, sy, sz] = shape;
    let n = sx * sy * sz;
    let mut field: Vec<f64> = (0..n).map(|_| rng.uniform()).collect();
    let idx = |x: usize, y: usize, z: usize| x + sx * (y + sy * z);
    for _ in 0..passes {
        let mut next = vec![0.0; n];
        for z in 0..sz {
            for y in 0..sy {
                for x in 0..sx {
                    let mut sum = 0.0;
                    let mut count = 0.0;
                    for (dx, dy, dz) in [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        for sign in [-1i64, 1] {
                            let (a, b, c) = (
                                x as i64 + sign * dx,
                                y as i64 + sign * dy,
                                z as i64 + sign * dz,
                            );
                            if a >= 0
                                && b >= 0
                                && c >= 0
                                && (a as usize) < sx
                                && (b as usize) < sy
                                && (c as usize) < sz
                            {
                                sum += field[idx(a as usize, b as usize, c as usize)];
                                count += 1.0;
                            }
                        }
                    }
                    next[idx(x, y, z)] = sum / count;
                }
            }
        }
        field = next;
    }
    let mut sorted = field.clone();
    sorted.sort_by(f64::total_cmp);
    let median = sorted[n / 2];
    Volume::from_fn(shape, |x, y, z| field[idx(x, y, z)] > median).unwrap()
}

/// A random tree of voxels: each new voxel touches exactly one voxel of S, through a
/// square, so Ψ̂(S) stays contractible.
pub fn voxel_tree(shape: [usize; 3], voxels: usize, rng: &mut Rng) -> Volume {
    let mut v = Volume::empty(shape).unwrap();
    let c = shape.map(|n| n / 2);
    v.set(c[0], c[1], c[2], true);
    let mut members = vec![c];
    for _ in 0..voxels * 20 {
        if members.len() >= voxels {
            break;
        }
        let base = members[rng.below(members.len())];
        let axis = rng.below(3);
        let mut p = base.map(|a| a as i64);
        p[axis] += if rng.below(2) == 0 { -1 } else { 1 };
        if (0..3).any(|t| p[t] < 0 || p[t] >= shape[t] as i64) {
            continue;
        }
        let mut touching = 0;
        for dz in -1..=1 {
            for dy in -1..=1 {
                for dx in -1..=1 {
                    if (dx, dy, dz) != (0, 0, 0)
                        && v.get(
                            (p[0] + dx) as isize,
                            (p[1] + dy) as isize,
                            (p[2] + dz) as isize,
                        )
                    {
                        touching += 1;
                    }
                }
            }
        }
        if touching == 1 && !v.get(p[0] as isize, p[1] as isize, p[2] as isize) {
            let q = p.map(|a| a as usize);
            v.set(q[0], q[1], q[2], true);
            members.push(q);
        }
    }
    v
}

/// The set of faces of a complex.
pub fn face_set(x: &CubicalComplex) -> Vec<Face> {
    x.faces().collect()
}

/// A random subcomplex of `x`: the closure of about `fraction` of its edges.
pub fn random_inhibitors(x: &CubicalComplex, fraction: f64, rng: &mut Rng) -> CubicalComplex {
    let w = CubicalComplex::empty(x.shape());
    for f in x.faces().filter(|f| f.dim() == 1) {
        if rng.uniform() < fraction {
            w.insert_closure(f);
        }
    }
    w
}

/// Alg. 1 read literally: each layer scans every face for Border(X), closes it into L,
/// then each of the 18 sub-steps scans every face for the free pairs of its direction,
/// orientation and dimension, and removes those with g ∉ W, f ∈ L and g ∈ L together.
/// Returns the number of layers run.
pub fn naive_par_dir_collapse(x: &CubicalComplex, w: &CubicalComplex, layers: Option<u32>) -> u32 {
    let mut run = 0;
    let limit = layers.unwrap_or(u32::MAX);
    loop {
        let free: Vec<(Face, Face)> = x
            .faces()
            .filter_map(|g| x.free_coface(g).map(|(f, _, _)| (f, g)))
            .collect();
        if run >= limit || free.iter().all(|&(_, g)| w.contains(g)) {
            return run;
        }
        let l = CubicalComplex::empty(x.shape());
        for &(f, _) in &free {
            l.insert_closure(f);
        }
        for t in 0..3 {
            for upper in [false, true] {
                for d in [3, 2, 1] {
                    let pairs: Vec<(Face, Face)> = x
                        .faces()
                        .filter(|g| !w.contains(*g))
                        .filter_map(|g| match x.free_coface(g) {
                            Some((f, dir, orient))
                                if dir == t
                                    && orient == upper
                                    && f.dim() == d
                                    && l.contains(f)
                                    && l.contains(g) =>
                            {
                                Some((f, g))
                            }
                            _ => None,
                        })
                        .collect();
                    for (f, g) in pairs {
                        x.remove(f);
                        x.remove(g);
                    }
                }
            }
        }
        run += 1;
    }
}

/// Birth and death of every face of `x` (Def. 7-8) read literally: rerun the literal
/// Alg. 1 from scratch with ℓ = 0, 1, 2, ... and note when each face is first a facet or
/// gone, and first gone. `None` is +∞.
pub fn literal_dates(x: &CubicalComplex) -> HashMap<Face, (Option<u16>, Option<u16>)> {
    let faces = face_set(x);
    let mut dates: HashMap<Face, (Option<u16>, Option<u16>)> =
        faces.iter().map(|&f| (f, (None, None))).collect();
    let mut layers = 0u32;
    loop {
        let y = x.clone();
        let ran = naive_par_dir_collapse(&y, &CubicalComplex::empty(x.shape()), Some(layers));
        for &f in &faces {
            let entry = dates.get_mut(&f).unwrap();
            let gone = !y.contains(f);
            if entry.0.is_none() && (gone || y.is_facet(f)) {
                entry.0 = Some(layers as u16);
            }
            if entry.1.is_none() && gone {
                entry.1 = Some(layers as u16);
            }
        }
        if ran < layers {
            return dates;
        }
        layers += 1;
    }
}

/// D1 read literally: the L1 distance from each voxel of S to the nearest voxel outside S,
/// everything outside the grid being outside S; 0 outside S.
pub fn brute_distance(v: &Volume) -> Vec<u16> {
    let [sx, sy, sz] = v.shape();
    let mut out = vec![0u16; v.len()];
    let coords: Vec<[i64; 3]> = (0..sz as i64)
        .flat_map(|z| (0..sy as i64).flat_map(move |y| (0..sx as i64).map(move |x| [x, y, z])))
        .collect();
    let outside: Vec<[i64; 3]> = coords
        .iter()
        .copied()
        .filter(|p| !v.get(p[0] as isize, p[1] as isize, p[2] as isize))
        .collect();
    for p in &coords {
        if !v.get(p[0] as isize, p[1] as isize, p[2] as isize) {
            continue;
        }
        let to_rim = (0..3)
            .map(|t| (p[t] + 1).min(v.shape()[t] as i64 - p[t]))
            .min()
            .unwrap();
        let to_hole = outside
            .iter()
            .map(|q| (0..3).map(|t| (p[t] - q[t]).abs()).sum::<i64>())
            .min()
            .unwrap_or(i64::MAX);
        out[v.index(p[0] as usize, p[1] as usize, p[2] as usize)] = to_rim.min(to_hole) as u16;
    }
    out
}

/// Ω1 read literally: Ω1(x) = max{ D1(y) : d1(x, y) < D1(y) } for x ∈ S, 0 elsewhere.
pub fn brute_opening(v: &Volume, d1: &[u16]) -> Vec<u16> {
    let [sx, sy, sz] = v.shape();
    let inside: Vec<([i64; 3], u16)> = (0..sz)
        .flat_map(|z| (0..sy).flat_map(move |y| (0..sx).map(move |x| (x, y, z))))
        .filter(|&(x, y, z)| v.get(x as isize, y as isize, z as isize))
        .map(|(x, y, z)| ([x as i64, y as i64, z as i64], d1[v.index(x, y, z)]))
        .collect();
    let mut out = vec![0u16; v.len()];
    for &(p, _) in &inside {
        out[v.index(p[0] as usize, p[1] as usize, p[2] as usize)] = inside
            .iter()
            .filter(|(q, dq)| (0..3).map(|t| (p[t] - q[t]).abs()).sum::<i64>() < *dq as i64)
            .map(|&(_, dq)| dq)
            .max()
            .unwrap();
    }
    out
}
