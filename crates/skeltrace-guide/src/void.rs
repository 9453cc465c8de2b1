//! The void of a scene (NOTES §7): the voxels no surface touches, keeping only those the
//! camera's rays can reach through the void.

use crate::grid::VoxelGrid;
use skeltrace_render::math::{Ray, Vec2, Vec3};
use skeltrace_render::scene::Scene;
use skeltrace_render::sensors::Sensor;
use std::collections::VecDeque;

/// Camera rays cast per side of the film to find where the camera's void is.
const SEED_RAYS_PER_SIDE: usize = 64;

/// The voxels of `grid` crossed by `ray` for `t ∈ [0, t_end)` inside the grid, in order
/// (Amanatides and Woo's traversal).
pub fn voxels_along(grid: &VoxelGrid, ray: &Ray, t_end: f32) -> Vec<usize> {
    let hi = grid.origin
        + Vec3::new(
            grid.dims[0] as f32,
            grid.dims[1] as f32,
            grid.dims[2] as f32,
        ) * grid.voxel;
    let inv = ray.d.recip();
    let (ta, tb) = ((grid.origin - ray.o) * inv, (hi - ray.o) * inv);
    let t0 = ta.min(tb).max_element().max(0.0);
    let t1 = ta.max(tb).min_element().min(t_end);
    if t0.is_nan() || t1.is_nan() || t0 >= t1 {
        return Vec::new();
    }
    // Just inside the grid, so that rounding puts the first voxel on the right side.
    let start = ray.at(t0 + (1e-3 * grid.voxel).min(0.5 * (t1 - t0)));
    let q = (start - grid.origin) / grid.voxel;
    let mut v = [0i64; 3];
    let mut step = [0i64; 3];
    let mut t_next = [f32::INFINITY; 3];
    let mut t_delta = [f32::INFINITY; 3];
    for axis in 0..3 {
        v[axis] = (q[axis].floor() as i64).clamp(0, grid.dims[axis] as i64 - 1);
        if ray.d[axis] != 0.0 {
            step[axis] = if ray.d[axis] > 0.0 { 1 } else { -1 };
            let boundary =
                grid.origin[axis] + (v[axis] + i64::from(ray.d[axis] > 0.0)) as f32 * grid.voxel;
            t_next[axis] = (boundary - ray.o[axis]) * inv[axis];
            t_delta[axis] = grid.voxel * inv[axis].abs();
        }
    }
    let mut out = Vec::new();
    loop {
        out.push(grid.index(v.map(|c| c as usize)));
        let axis = (0..3)
            .min_by(|&a, &b| t_next[a].total_cmp(&t_next[b]))
            .expect("three axes");
        if t_next[axis] >= t1 {
            return out;
        }
        v[axis] += step[axis];
        if v[axis] < 0 || v[axis] >= grid.dims[axis] as i64 {
            return out;
        }
        t_next[axis] += t_delta[axis];
    }
}

/// The void voxels that camera rays cross before their first hit: where the camera's
/// component of the void is. Rays through a grid of film positions (pinhole rays through
/// the aperture's centre).
pub fn camera_seeds(
    scene: &Scene,
    sensor: &Sensor,
    grid: &VoxelGrid,
    solid: &[bool],
) -> Vec<usize> {
    let n = SEED_RAYS_PER_SIDE;
    let mut seeds = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let film = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            let ray = sensor.sample_ray(film, Vec2::splat(0.5));
            let t_hit = scene.intersect(&ray).map_or(f32::INFINITY, |si| si.t);
            seeds.extend(
                voxels_along(grid, &ray, t_hit)
                    .into_iter()
                    .filter(|&v| !solid[v]),
            );
        }
    }
    seeds.sort_unstable();
    seeds.dedup();
    seeds
}

/// The void voxels 26-connected through the void to a seed (the connectivity of the object in
/// its cubical complex, NOTES §1), x-fastest.
pub fn reachable_void(grid: &VoxelGrid, solid: &[bool], seeds: &[usize]) -> Vec<bool> {
    let mut reached = vec![false; grid.len()];
    let mut queue = VecDeque::new();
    for &s in seeds.iter().filter(|&&s| !solid[s]) {
        if !reached[s] {
            reached[s] = true;
            queue.push_back(s);
        }
    }
    while let Some(i) = queue.pop_front() {
        for w in grid.neighbours(grid.coords(i)) {
            let j = grid.index(w);
            if !solid[j] && !reached[j] {
                reached[j] = true;
                queue.push_back(j);
            }
        }
    }
    reached
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the voxels whose box the segment meets, by sampling it densely.
    fn sampled(grid: &VoxelGrid, ray: &Ray, t_end: f32) -> Vec<usize> {
        let mut out: Vec<usize> = (0..20_000)
            .filter_map(|k| grid.voxel_of(ray.at(t_end * (k as f32 + 0.5) / 20_000.0)))
            .map(|v| grid.index(v))
            .collect();
        out.dedup();
        out
    }

    #[test]
    fn traversal_visits_the_voxels_a_segment_crosses_in_order() {
        let grid =
            VoxelGrid::over(Vec3::new(-1.0, -2.0, 0.0), Vec3::new(3.0, 2.0, 3.0), 16).unwrap();
        let mut rng = 12345u64;
        let mut next = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 40) as f32 / (1u64 << 24) as f32
        };
        for _ in 0..200 {
            let o = Vec3::new(next() * 6.0 - 2.0, next() * 6.0 - 3.0, next() * 5.0 - 1.0);
            let d = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize();
            let ray = Ray::new(o, d);
            let t_end = 8.0;
            let exact = voxels_along(&grid, &ray, t_end);
            let brute = sampled(&grid, &ray, t_end);
            // Dense sampling may miss a corner clipped by less than its step; every voxel it
            // finds must be visited, in the same order.
            let mut it = exact.iter();
            for v in &brute {
                assert!(
                    it.any(|e| e == v),
                    "ray {o} {d}: {v} missing or out of order"
                );
            }
            assert!(
                exact.len() <= brute.len() + 4,
                "{} vs {}",
                exact.len(),
                brute.len()
            );
        }
    }

    #[test]
    fn void_is_the_component_of_the_seeds() {
        // Two rooms split by a wall at x = 4, with a one-voxel diagonal hole that only
        // 26-connectivity passes.
        let grid = VoxelGrid::over(Vec3::ZERO, Vec3::new(8.0, 4.0, 4.0), 8).unwrap();
        let mut solid = vec![false; grid.len()];
        for z in 0..4 {
            for y in 0..4 {
                solid[grid.index([4, y, z])] = true;
            }
        }
        let sealed = reachable_void(&grid, &solid, &[grid.index([0, 0, 0])]);
        assert_eq!(sealed.iter().filter(|&&r| r).count(), 4 * 4 * 4);
        solid[grid.index([4, 2, 2])] = false;
        let open = reachable_void(&grid, &solid, &[grid.index([0, 0, 0])]);
        assert_eq!(open.iter().filter(|&&r| r).count(), 8 * 4 * 4 - 15);
        assert!(!open[grid.index([4, 1, 1])]);
    }
}
