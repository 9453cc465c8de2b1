//! Generated test shapes: voxel volumes of known topology, parameterised by a size, for tests,
//! benchmarks and the command line's `builtin:NAME` inputs ([`by_name`], [`NAMES`]).
//!
//! Every named shape lies strictly inside its grid (it touches no border voxel), so its
//! topology does not depend on the convention that the outside is background. Box-shaped parts
//! are laid out on a lattice of `u = size / 16` voxels, so that parts that must stay apart are
//! at least `u ≥ 2` voxels apart at every allowed size.

use crate::Volume;
use rayon::prelude::*;

/// Smallest size accepted by [`by_name`]; the shape functions raise smaller sizes to it.
pub const MIN_SIZE: usize = 32;

/// Largest size accepted by [`by_name`]; the shape functions lower larger sizes to it.
pub const MAX_SIZE: usize = 1024;

/// The names understood by [`by_name`].
pub const NAMES: [&str; 7] = [
    "tube",
    "l_corridor",
    "solid_torus",
    "hand",
    "sphere_with_tunnels",
    "furnished_room_void",
    "noise",
];

/// The named shape at `size` (see each function's documentation), or `None` if the name is
/// not one of [`NAMES`] or `size` is outside `MIN_SIZE..=MAX_SIZE`. `"noise"` is
/// [`smooth_noise`] on a `size³` grid with seed 1 and fill 0.5.
pub fn by_name(name: &str, size: usize) -> Option<Volume> {
    if !(MIN_SIZE..=MAX_SIZE).contains(&size) {
        return None;
    }
    Some(match name {
        "tube" => tube(size),
        "l_corridor" => l_corridor(size),
        "solid_torus" => solid_torus(size),
        "hand" => hand(size),
        "sphere_with_tunnels" => sphere_with_tunnels(size),
        "furnished_room_void" => furnished_room_void(size),
        "noise" => smooth_noise([size; 3], 1, 0.5),
        _ => return None,
    })
}

/// `size` clamped to `MIN_SIZE..=MAX_SIZE`.
fn clamp(size: usize) -> usize {
    size.clamp(MIN_SIZE, MAX_SIZE)
}

/// Builds a volume from a predicate on voxel centres `(x + ½, y + ½, z + ½)`.
fn from_centres(shape: [usize; 3], inside: impl Fn([f64; 3]) -> bool) -> Volume {
    Volume::from_fn(shape, |x, y, z| {
        inside([x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5])
    })
    .expect("shape sizes are clamped to a valid range")
}

/// Whether integer point `p` lies in the box `lo ≤ p < hi`.
fn in_box(p: [usize; 3], lo: [usize; 3], hi: [usize; 3]) -> bool {
    (0..3).all(|t| lo[t] <= p[t] && p[t] < hi[t])
}

/// A straight solid cylinder along x on a `n × n/2 × n/2` grid: radius n/8, from x = n/8 to
/// 7n/8. Contractible: one component, no tunnel, no cavity (χ = 1).
pub fn tube(size: usize) -> Volume {
    let n = clamp(size);
    let (c, r) = (n as f64 / 4.0, n as f64 / 8.0);
    from_centres([n, n / 2, n / 2], |[x, y, z]| {
        (r..n as f64 - r).contains(&x) && (y - c).powi(2) + (z - c).powi(2) < r * r
    })
}

/// An L-shaped corridor of square section on a `n × n × n/4` grid: an arm along x and an arm
/// along y, each n/5 wide, meeting at a right angle. Contractible (χ = 1).
pub fn l_corridor(size: usize) -> Volume {
    let n = clamp(size);
    let (w, h) = (n / 5, n / 4);
    Volume::from_fn([n, n, h], |x, y, z| {
        let p = [x, y, z];
        in_box(p, [1, 1, 1], [n - 1, 1 + w, h - 1])
            || in_box(p, [n - 1 - w, 1, 1], [n - 1, n - 1, h - 1])
    })
    .expect("shape sizes are clamped to a valid range")
}

/// A solid torus on a `n × n × n/2` grid, around the z axis through the grid's centre:
/// major radius 0.32 n, minor radius 0.12 n. One tunnel (χ = 0).
pub fn solid_torus(size: usize) -> Volume {
    let n = clamp(size) as f64;
    let (big, small) = (0.32 * n, 0.12 * n);
    let c = [n / 2.0, n / 2.0, n / 4.0];
    from_centres([n as usize, n as usize, n as usize / 2], |[x, y, z]| {
        let rho = ((x - c[0]).powi(2) + (y - c[1]).powi(2)).sqrt();
        (rho - big).powi(2) + (z - c[2]).powi(2) < small * small
    })
}

/// A blocky hand on a `n × n × n/4` grid (u = n/16): a palm of 7u × 5u × 2u, four fingers
/// u wide and 4u to 6u long pointing along +y, u apart, and a thumb 3u long pointing along −x.
/// Contractible (χ = 1); a slice y = const through the fingers meets four of them.
pub fn hand(size: usize) -> Volume {
    let n = clamp(size);
    let u = n / 16;
    let (z0, z1) = (u, 3 * u);
    let finger_tips = [12 * u, 13 * u, 13 * u, 11 * u];
    Volume::from_fn([n, n, 4 * u], |x, y, z| {
        let p = [x, y, z];
        let palm = in_box(p, [4 * u, 2 * u, z0], [11 * u, 7 * u, z1]);
        let thumb = in_box(p, [u, 3 * u, z0], [4 * u, 4 * u, z1]);
        let finger = finger_tips.iter().enumerate().any(|(k, &tip)| {
            let x0 = 4 * u + 2 * k * u;
            in_box(p, [x0, 7 * u, z0], [x0 + u, tip, z1])
        });
        palm || thumb || finger
    })
    .expect("shape sizes are clamped to a valid range")
}

/// A ball of radius 0.42 n centred in a `n³` grid, pierced by three straight tunnels of
/// radius 0.07 n along x, y and z, each 0.2 n off the centre so that no two tunnels meet.
/// A handlebody of genus 3 (χ = 1 − 3 = −2).
pub fn sphere_with_tunnels(size: usize) -> Volume {
    let n = clamp(size) as f64;
    let (c, big, t, o) = (n / 2.0, 0.42 * n, 0.07 * n, 0.2 * n);
    // Distance² from p to the line along `axis` through `at` (two other coordinates).
    let tunnel = |p: [f64; 3], axis: usize, at: [f64; 2]| {
        let others = [(axis + 1) % 3, (axis + 2) % 3];
        (p[others[0]] - at[0]).powi(2) + (p[others[1]] - at[1]).powi(2) < t * t
    };
    let m = n as usize;
    from_centres([m, m, m], |p| {
        let ball = p.iter().map(|&q| (q - c).powi(2)).sum::<f64>() < big * big;
        // Along x at (y, z) = (c + o, c); along y at (z, x) = (c + o, c); along z at
        // (x, y) = (c − o, c): pairwise more than 2t apart.
        ball && !tunnel(p, 0, [c + o, c]) && !tunnel(p, 1, [c + o, c]) && !tunnel(p, 2, [c - o, c])
    })
}

/// The empty space of a closed room on a `n × n × n/2` grid (u = n/16): one-voxel walls,
/// floor and ceiling (the grid's border) enclose a table (a top on four legs), two chairs
/// (a seat on four legs, with a back) on either side of it, and a shelf of two boards fixed to
/// the back wall. The void is connected; each piece of furniture standing on four legs adds
/// three tunnels under it, the boards none: genus 3 · 3 = 9, χ = 1 − 9 = −8.
pub fn furnished_room_void(size: usize) -> Volume {
    let n = clamp(size);
    let u = n / 16;
    let t = (u / 2).max(1);
    let furniture = furniture(u, t);
    Volume::from_fn([n, n, 8 * u], |x, y, z| {
        let p = [x, y, z];
        let interior = in_box(p, [1, 1, 1], [n - 1, n - 1, 8 * u - 1]);
        interior && !furniture.iter().any(|&(lo, hi)| in_box(p, lo, hi))
    })
    .expect("shape sizes are clamped to a valid range")
}

/// The furniture of [`furnished_room_void`] as boxes `(lo, hi)`, for lattice unit `u` and
/// board thickness `t`.
fn furniture(u: usize, t: usize) -> Vec<([usize; 3], [usize; 3])> {
    let mut boxes = Vec::new();
    // A top over [x0, x1) × [y0, y1) at height z, on legs of side `leg` from the floor.
    let mut on_legs = |x0: usize, x1: usize, y0: usize, y1: usize, z: usize, leg: usize| {
        boxes.push(([x0, y0, z], [x1, y1, z + t]));
        for (lx, ly) in [
            (x0, y0),
            (x1 - leg, y0),
            (x0, y1 - leg),
            (x1 - leg, y1 - leg),
        ] {
            boxes.push(([lx, ly, 1], [lx + leg, ly + leg, z]));
        }
    };
    // The table, and a chair on each side of it, backs away from the table.
    on_legs(5 * u, 11 * u, 5 * u, 10 * u, 4 * u, u);
    let chair_leg = (u / 2).max(1);
    on_legs(2 * u, 4 * u, 6 * u, 8 * u, 2 * u, chair_leg);
    on_legs(12 * u, 14 * u, 6 * u, 8 * u, 2 * u, chair_leg);
    let back_z = (2 * u + t, 5 * u);
    boxes.push(([2 * u, 6 * u, back_z.0], [2 * u + t, 8 * u, back_z.1]));
    boxes.push(([14 * u - t, 6 * u, back_z.0], [14 * u, 8 * u, back_z.1]));
    // The shelf: two boards against the back wall (y = n − 1 = 16u − 1).
    for z in [3 * u, 5 * u] {
        boxes.push(([4 * u, 14 * u, z], [12 * u, 16 * u - 1, z + t]));
    }
    boxes
}

/// Radius of the box filter of [`smooth_noise`]; three passes approximate a Gaussian of
/// σ ≈ 2.4 voxels.
const BLUR_RADIUS: usize = 2;

/// A seeded random volume with smooth features: white noise (splitmix64 of the seed and the
/// voxel index, so no external generator) blurred by three box filters along each axis, then
/// thresholded so that a fraction `fill` (clamped to [0, 1]) of the voxels is object, to the
/// resolution of a 2¹⁶-bin histogram of the field. Deterministic for a given `shape`, `seed`
/// and `fill`, whatever the number of threads. It may touch the grid's border.
///
/// # Panics
///
/// If a dimension of `shape` is 0 or the voxel count overflows.
pub fn smooth_noise(shape: [usize; 3], seed: u64, fill: f64) -> Volume {
    let fill = if fill.is_nan() {
        0.0
    } else {
        fill.clamp(0.0, 1.0)
    };
    let n: usize = shape.iter().product();
    let mut field: Vec<f32> = (0..n)
        .into_par_iter()
        .map(|i| (splitmix64(seed ^ splitmix64(i as u64)) >> 40) as f32 / (1u32 << 24) as f32)
        .collect();
    let [sx, sy, sz] = shape;
    for _ in 0..3 {
        for (inner, len) in [(1, sx), (sx, sy), (sx * sy, sz)] {
            box_blur(&mut field, inner, len, BLUR_RADIUS);
        }
    }
    let threshold = quantile_threshold(&field, fill);
    let data = field.par_iter().map(|&v| v >= threshold).collect();
    Volume::new(shape, data).expect("smooth_noise needs a valid shape")
}

/// splitmix64 (Steele, Lea, Flood 2014): a fast, well-mixed 64-bit hash of `x`.
fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Mean over a window of `2·radius + 1` rows (fewer at the ends) along one axis of a grid
/// stored as blocks of `len` rows of `inner` values. A ring of `radius + 1` rows keeps the
/// original values the running sum still needs after they are overwritten.
fn box_blur(data: &mut [f32], inner: usize, len: usize, radius: usize) {
    data.par_chunks_mut(inner * len).for_each(|block| {
        let mut sum = vec![0f32; inner];
        for row in block.chunks(inner).take(radius + 1) {
            sum.iter_mut().zip(row).for_each(|(s, &v)| *s += v);
        }
        let mut ring = vec![0f32; inner * (radius + 1)];
        for i in 0..len {
            if i > 0 {
                if i + radius < len {
                    let add = &block[(i + radius) * inner..(i + radius + 1) * inner];
                    sum.iter_mut().zip(add).for_each(|(s, &v)| *s += v);
                }
                if i > radius {
                    let slot = (i - radius - 1) % (radius + 1);
                    let sub = &ring[slot * inner..(slot + 1) * inner];
                    sum.iter_mut().zip(sub).for_each(|(s, &v)| *s -= v);
                }
            }
            let row = &mut block[i * inner..(i + 1) * inner];
            let slot = i % (radius + 1);
            ring[slot * inner..(slot + 1) * inner].copy_from_slice(row);
            let count = ((i + radius).min(len - 1) + 1 - i.saturating_sub(radius)) as f32;
            row.iter_mut().zip(&sum).for_each(|(v, &s)| *v = s / count);
        }
    });
}

/// The value t such that about a fraction `fill` of `field` is ≥ t, from a histogram of 2¹⁶
/// bins over the field's range (the field's maximum plus one step when `fill` is 0).
fn quantile_threshold(field: &[f32], fill: f64) -> f32 {
    const BINS: usize = 1 << 16;
    let (lo, hi) = field
        .par_iter()
        .fold(
            || (f32::INFINITY, f32::NEG_INFINITY),
            |(a, b), &v| (a.min(v), b.max(v)),
        )
        .reduce(
            || (f32::INFINITY, f32::NEG_INFINITY),
            |(a, b), (c, d)| (a.min(c), b.max(d)),
        );
    let scale = (BINS - 1) as f32 / (hi - lo).max(f32::MIN_POSITIVE);
    let bin = |v: f32| (((v - lo) * scale) as usize).min(BINS - 1);
    let histogram = field
        .par_chunks(1 << 16)
        .map(|chunk| {
            let mut h = vec![0usize; BINS];
            chunk.iter().for_each(|&v| h[bin(v)] += 1);
            h
        })
        .reduce(
            || vec![0usize; BINS],
            |mut a, b| {
                a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                a
            },
        );
    // Walk down from the top bin while taking the next bin brings the count closer to the
    // target; the threshold is the lower edge of the last bin taken.
    let target = fill * field.len() as f64;
    let mut above = 0usize;
    let mut first = BINS;
    while first > 0 {
        let next = above + histogram[first - 1];
        if (next as f64 - target).abs() > (above as f64 - target).abs() {
            break;
        }
        above = next;
        first -= 1;
    }
    if first == BINS {
        return f32::INFINITY;
    }
    lo + first as f32 / scale
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::CubicalComplex;

    fn euler(v: &Volume) -> i64 {
        CubicalComplex::from_volume(v).euler_characteristic()
    }

    /// Components of the object under 26-adjacency (the connectivity of its complex, NOTES
    /// §1), by flood fill.
    fn components_26(v: &Volume) -> usize {
        let [sx, sy, _] = v.shape();
        let mut seen = vec![false; v.len()];
        let mut count = 0;
        for start in 0..v.len() {
            if !v.data()[start] || seen[start] {
                continue;
            }
            count += 1;
            seen[start] = true;
            let mut stack = vec![start];
            while let Some(i) = stack.pop() {
                let (x, y, z) = (
                    (i % sx) as isize,
                    (i / sx % sy) as isize,
                    (i / (sx * sy)) as isize,
                );
                for dz in -1..=1 {
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let (a, b, c) = (x + dx, y + dy, z + dz);
                            if v.get(a, b, c) {
                                let j = v.index(a as usize, b as usize, c as usize);
                                if !seen[j] {
                                    seen[j] = true;
                                    stack.push(j);
                                }
                            }
                        }
                    }
                }
            }
        }
        count
    }

    fn touches_border(v: &Volume) -> bool {
        let [sx, sy, sz] = v.shape();
        (0..sz).any(|z| {
            (0..sy).any(|y| {
                (0..sx).any(|x| {
                    let border =
                        x == 0 || y == 0 || z == 0 || x == sx - 1 || y == sy - 1 || z == sz - 1;
                    border && v.get(x as isize, y as isize, z as isize)
                })
            })
        })
    }

    /// Each named shape at two sizes: one component, inside the grid, the Euler
    /// characteristic its documentation states.
    #[test]
    fn shapes_have_their_documented_topology() {
        let expected = [
            ("tube", 1),
            ("l_corridor", 1),
            ("solid_torus", 0),
            ("hand", 1),
            ("sphere_with_tunnels", -2),
            ("furnished_room_void", -8),
        ];
        for size in [32, 48] {
            for (name, chi) in expected {
                let v = by_name(name, size).unwrap();
                assert!(v.count() > 0, "{name} at {size} is empty");
                assert_eq!(components_26(&v), 1, "{name} at {size}");
                assert!(!touches_border(&v), "{name} at {size} touches the border");
                assert_eq!(euler(&v), chi, "{name} at {size}");
            }
        }
    }

    /// Connected components of the object in the plane y = `y` (4-adjacency is enough: the
    /// fingers are boxes).
    fn slice_components(v: &Volume, y: usize) -> usize {
        let [sx, _, sz] = v.shape();
        let inside = |x: usize, z: usize| v.get(x as isize, y as isize, z as isize);
        let mut seen = vec![false; sx * sz];
        let mut count = 0;
        for start in 0..sx * sz {
            if seen[start] || !inside(start % sx, start / sx) {
                continue;
            }
            count += 1;
            seen[start] = true;
            let mut stack = vec![start];
            while let Some(i) = stack.pop() {
                let (x, z) = (i % sx, i / sx);
                let near = [
                    (x.wrapping_sub(1), z),
                    (x + 1, z),
                    (x, z.wrapping_sub(1)),
                    (x, z + 1),
                ];
                for (a, b) in near {
                    if a < sx && b < sz && inside(a, b) && !seen[a + sx * b] {
                        seen[a + sx * b] = true;
                        stack.push(a + sx * b);
                    }
                }
            }
        }
        count
    }

    #[test]
    fn hand_has_four_fingers_and_a_thumb() {
        let v = hand(64);
        let u = 4;
        assert_eq!(slice_components(&v, 10 * u), 4);
        // Thumb and palm are one piece in the thumb's plane; past the palm, nothing sticks
        // out along −x but the thumb.
        assert_eq!(slice_components(&v, 3 * u), 1);
        let left_of_palm = (0..v.len())
            .filter(|&i| v.data()[i] && i % 64 < 4 * u)
            .count();
        assert_eq!(left_of_palm, 3 * u * u * 2 * u);
    }

    #[test]
    fn noise_fill_is_as_requested_and_deterministic() {
        for (seed, fill) in [(1, 0.1), (2, 0.3), (3, 0.5), (4, 0.8)] {
            let v = smooth_noise([40, 36, 28], seed, fill);
            let measured = v.count() as f64 / v.len() as f64;
            assert!(
                (measured - fill).abs() < 0.02,
                "seed {seed}: {measured} for {fill}"
            );
            assert_eq!(v, smooth_noise([40, 36, 28], seed, fill));
            assert_ne!(v, smooth_noise([40, 36, 28], seed + 100, fill));
        }
        assert_eq!(smooth_noise([8, 8, 8], 0, 0.0).count(), 0);
        assert_eq!(smooth_noise([8, 8, 8], 0, 1.0).count(), 512);
    }

    /// The blur is smoothing: neighbouring voxels agree far more often than in white noise.
    #[test]
    fn noise_is_smooth() {
        let v = smooth_noise([48, 48, 48], 7, 0.5);
        let d = v.data();
        let same = (0..d.len() - 1)
            .filter(|&i| i % 48 != 47 && d[i] == d[i + 1])
            .count();
        let pairs = 47 * 48 * 48;
        assert!(same as f64 / pairs as f64 > 0.8, "{same} of {pairs}");
    }

    /// The running-sum blur equals the mean over the window computed directly.
    #[test]
    fn box_blur_is_the_window_mean() {
        let (inner, len, blocks, radius) = (3, 11, 2, 2);
        let original: Vec<f32> = (0..inner * len * blocks)
            .map(|i| (splitmix64(i as u64) % 1000) as f32)
            .collect();
        let mut blurred = original.clone();
        box_blur(&mut blurred, inner, len, radius);
        for b in 0..blocks {
            for i in 0..len {
                for k in 0..inner {
                    let window = i.saturating_sub(radius)..(i + radius + 1).min(len);
                    let count = window.len() as f32;
                    let mean = window
                        .map(|j| original[b * inner * len + j * inner + k])
                        .sum::<f32>()
                        / count;
                    let got = blurred[b * inner * len + i * inner + k];
                    assert!((got - mean).abs() < 1e-3, "{got} vs {mean}");
                }
            }
        }
    }

    #[test]
    fn by_name_knows_every_name_and_refuses_others() {
        for name in NAMES {
            assert!(by_name(name, MIN_SIZE).is_some(), "{name}");
        }
        assert!(by_name("cube", 64).is_none());
        assert!(by_name("tube", MIN_SIZE - 1).is_none());
        assert!(by_name("tube", MAX_SIZE + 1).is_none());
    }
}
