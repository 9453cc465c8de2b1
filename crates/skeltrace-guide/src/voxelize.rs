//! Conservative voxelization of a scene's surfaces (NOTES §7): a voxel is solid when any
//! surface touches its closed box.
//!
//! Triangles are tested with the separating-axis triangle/box test (Akenine-Möller 2001), in
//! `f64`, touching counting as overlap. Each triangle visits only the voxels its plane
//! crosses: for every column of voxels along the axis its normal is closest to, the plane's
//! range over the column bounds the voxels to test, so the work is linear in the voxels a
//! triangle covers, not in its bounding box. Analytic shapes (sphere, disk, cylinder) are
//! tessellated through their own parameterisation ([`Geometry::sample_position`]) and their
//! triangles tested against boxes grown by the tessellation's measured distance to the true
//! surface, which keeps the result conservative.

use crate::grid::VoxelGrid;
use glam::DVec3;
use rayon::prelude::*;
use skeltrace_render::geometry::Geometry;
use skeltrace_render::math::{Vec2, Vec3};
use skeltrace_render::scene::Scene;
use std::sync::atomic::{AtomicU64, Ordering};

/// A set of voxels of a grid, one bit each, that threads can add to concurrently.
struct AtomicBits(Vec<AtomicU64>);

impl AtomicBits {
    fn new(len: usize) -> Self {
        Self((0..len.div_ceil(64)).map(|_| AtomicU64::new(0)).collect())
    }

    #[inline]
    fn insert(&self, i: usize) {
        self.0[i / 64].fetch_or(1 << (i % 64), Ordering::Relaxed);
    }

    fn into_bools(self, len: usize) -> Vec<bool> {
        let words: Vec<u64> = self.0.into_iter().map(AtomicU64::into_inner).collect();
        (0..len)
            .map(|i| words[i / 64] >> (i % 64) & 1 == 1)
            .collect()
    }
}

/// The solid voxels of `grid`: those whose closed box meets a surface of the scene
/// (x-fastest, as [`VoxelGrid::index`]).
pub fn voxelize(scene: &Scene, grid: &VoxelGrid) -> Vec<bool> {
    let solid = AtomicBits::new(grid.len());
    for shape in scene.shapes() {
        let soup = TriangleSoup::of(&shape.geometry, grid.voxel);
        soup.triangles.par_iter().for_each(|tri| {
            for_each_touched_voxel(grid, tri, soup.tolerance, |i| solid.insert(i));
        });
    }
    solid.into_bools(grid.len())
}

/// Triangles standing for a shape, and how far (at most) the true surface lies from them.
pub struct TriangleSoup {
    /// The triangles, world space.
    pub triangles: Vec<[Vec3; 3]>,
    /// An upper bound of the distance from any point of the shape to the triangles.
    pub tolerance: f64,
}

impl TriangleSoup {
    /// The triangles of `geometry`: a mesh's own, or a tessellation of an analytic shape
    /// with cells no wider than about `voxel / 2`.
    pub fn of(geometry: &Geometry, voxel: f32) -> Self {
        match geometry {
            Geometry::Mesh(mesh) => Self {
                triangles: (0..mesh.triangle_count())
                    .map(|i| mesh.triangle(i))
                    .collect(),
                tolerance: 0.0,
            },
            _ => Self::tessellate(geometry, voxel),
        }
    }

    /// A grid of `m × m` cells over the shape's parameter square, two triangles a cell. The
    /// tolerance is twice the largest distance, over points sampled inside every cell, from
    /// the surface to the cell's triangles (the surfaces are smooth, so the sampled maximum is
    /// close to the true one), plus a part in 10⁵ of the shape's size for rounding.
    fn tessellate(geometry: &Geometry, voxel: f32) -> Self {
        let (lo, hi) = geometry.bounds();
        let size = (hi - lo).length();
        let m = ((std::f32::consts::PI * size / (0.5 * voxel)).ceil() as usize).clamp(8, 1024);
        let at = |i: usize, j: usize| {
            geometry
                .sample_position(Vec2::new(i as f32 / m as f32, j as f32 / m as f32))
                .p
        };
        let points: Vec<Vec3> = (0..=m)
            .flat_map(|j| (0..=m).map(move |i| (i, j)))
            .map(|(i, j)| at(i, j))
            .collect();
        let p = |i: usize, j: usize| points[i + (m + 1) * j];
        let cells: Vec<([Vec3; 3], [Vec3; 3], f64)> = (0..m * m)
            .into_par_iter()
            .map(|c| {
                let (i, j) = (c % m, c / m);
                let a = [p(i, j), p(i + 1, j), p(i + 1, j + 1)];
                let b = [p(i, j), p(i + 1, j + 1), p(i, j + 1)];
                let mut gap = 0f64;
                for (fi, fj) in [
                    (1, 1),
                    (1, 2),
                    (2, 1),
                    (2, 2),
                    (3, 3),
                    (1, 3),
                    (3, 1),
                    (2, 3),
                    (3, 2),
                ] {
                    let u = Vec2::new(
                        (i as f32 + fi as f32 / 4.0) / m as f32,
                        (j as f32 + fj as f32 / 4.0) / m as f32,
                    );
                    let q = dvec(geometry.sample_position(u).p);
                    let d = point_triangle_distance(q, a.map(dvec))
                        .min(point_triangle_distance(q, b.map(dvec)));
                    gap = gap.max(d);
                }
                (a, b, gap)
            })
            .collect();
        let gap = cells.iter().map(|c| c.2).fold(0.0, f64::max);
        Self {
            triangles: cells.iter().flat_map(|c| [c.0, c.1]).collect(),
            tolerance: 2.0 * gap + 1e-5 * size as f64,
        }
    }
}

#[inline]
fn dvec(v: Vec3) -> DVec3 {
    DVec3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// Calls `f` with the linear index of every voxel of `grid` whose box, grown by `tolerance`
/// on every side, meets triangle `tri`.
pub fn for_each_touched_voxel(
    grid: &VoxelGrid,
    tri: &[Vec3; 3],
    tolerance: f64,
    mut f: impl FnMut(usize),
) {
    let v = tri.map(dvec);
    let origin = dvec(grid.origin);
    let h = grid.voxel as f64;
    // Touching counts, and the test runs in f64 on f32 data: a hair of slack keeps a
    // triangle lying exactly on a voxel face in both voxels.
    let slack = tolerance + 1e-9 * h * (1.0 + origin.abs().max_element() / h);
    let lo = v[0].min(v[1]).min(v[2]) - slack;
    let hi = v[0].max(v[1]).max(v[2]) + slack;
    let range = |axis: usize| -> Option<(usize, usize)> {
        let a = ((lo[axis] - origin[axis]) / h).floor().max(0.0);
        let b = ((hi[axis] - origin[axis]) / h).floor();
        let last = grid.dims[axis] as f64 - 1.0;
        (a <= last && b >= 0.0).then(|| (a as usize, b.min(last) as usize))
    };
    let (Some(rx), Some(ry), Some(rz)) = (range(0), range(1), range(2)) else {
        return;
    };
    let ranges = [rx, ry, rz];
    let n = (v[1] - v[0]).cross(v[2] - v[0]);
    let k = if n.x.abs() >= n.y.abs() && n.x.abs() >= n.z.abs() {
        0
    } else if n.y.abs() >= n.z.abs() {
        1
    } else {
        2
    };
    let (a, b) = ((k + 1) % 3, (k + 2) % 3);
    let half = DVec3::splat(0.5 * h + slack);
    let d = n.dot(v[0]);
    for ia in ranges[a].0..=ranges[a].1 {
        for ib in ranges[b].0..=ranges[b].1 {
            let Some((k0, k1)) = column_span(grid, n, d, [k, a, b], [ia, ib], slack, ranges[k])
            else {
                continue;
            };
            for ik in k0..=k1 {
                let mut c = [0usize; 3];
                (c[a], c[b], c[k]) = (ia, ib, ik);
                let center = origin + (DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) + 0.5) * h;
                if triangle_box_overlap(center, half, v) {
                    f(grid.index(c));
                }
            }
        }
    }
}

/// The voxels along axis `k` of column `(ia, ib)` (axes `a`, `b`) that the plane `n·p = d`
/// can meet, within `range`: the plane's k-coordinate over the column, grown by `slack`,
/// is extreme at the column's corners. All of `range` when the plane is parallel to `k`.
fn column_span(
    grid: &VoxelGrid,
    n: DVec3,
    d: f64,
    [k, a, b]: [usize; 3],
    [ia, ib]: [usize; 2],
    slack: f64,
    range: (usize, usize),
) -> Option<(usize, usize)> {
    if n[k] == 0.0 {
        return Some(range);
    }
    let origin = dvec(grid.origin);
    let h = grid.voxel as f64;
    let side = |axis: usize, i: usize| {
        let lo = origin[axis] + i as f64 * h - slack;
        [lo, lo + h + 2.0 * slack]
    };
    let (mut zlo, mut zhi) = (f64::INFINITY, f64::NEG_INFINITY);
    for pa in side(a, ia) {
        for pb in side(b, ib) {
            let z = (d - n[a] * pa - n[b] * pb) / n[k];
            zlo = zlo.min(z);
            zhi = zhi.max(z);
        }
    }
    let first = ((zlo - slack - origin[k]) / h).floor().max(range.0 as f64);
    let last = ((zhi + slack - origin[k]) / h).floor().min(range.1 as f64);
    (first <= last).then_some((first as usize, last as usize))
}

/// Whether triangle `tri` meets the closed box of centre `center` and half-sizes `half`: no
/// separating axis among the box's three normals, the triangle's normal and the nine cross
/// products of box and triangle edges (Akenine-Möller, *Fast 3D triangle-box overlap
/// testing*, 2001). Touching is overlap.
pub fn triangle_box_overlap(center: DVec3, half: DVec3, tri: [DVec3; 3]) -> bool {
    let v = tri.map(|p| p - center);
    let separated = |axis: DVec3| {
        let p = v.map(|q| q.dot(axis));
        let r = half.dot(axis.abs());
        p[0].min(p[1]).min(p[2]) > r || p[0].max(p[1]).max(p[2]) < -r
    };
    let edges = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    for unit in [DVec3::X, DVec3::Y, DVec3::Z] {
        if separated(unit) || edges.iter().any(|e| separated(unit.cross(*e))) {
            return false;
        }
    }
    !separated(edges[0].cross(edges[1]))
}

/// Distance from `p` to the closed triangle `tri` (Ericson, *Real-Time Collision Detection*,
/// 5.1.5: the closest point by Voronoi regions).
pub fn point_triangle_distance(p: DVec3, tri: [DVec3; 3]) -> f64 {
    let [a, b, c] = tri;
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return ap.length();
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return bp.length();
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (p - (a + ab * (d1 / (d1 - d3)))).length();
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return cp.length();
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (p - (a + ac * (d2 / (d2 - d6)))).length();
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (p - (b + (c - b) * w)).length();
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    (p - (a + ab * v + ac * w)).length()
}

#[cfg(test)]
mod tests;
