//! The voxel grid laid over a scene: cubic voxels over the scene's bounds.

use skeltrace_render::math::Vec3;

/// A grid of cubic voxels: voxel `(x, y, z)` is the box `origin + voxel · [x, x+1] × …`.
/// Linear indices are x-fastest, as [`skeltrace_skel::Volume`]'s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VoxelGrid {
    /// World position of the grid's lowest corner.
    pub origin: Vec3,
    /// Edge length of a voxel (world units).
    pub voxel: f32,
    /// Number of voxels along each axis.
    pub dims: [usize; 3],
}

impl VoxelGrid {
    /// The grid over the box `(lo, hi)` with `resolution` voxels along its longest side;
    /// the other sides get as many as cover them. `None` for an empty or non-finite box or a
    /// resolution of 0.
    pub fn over(lo: Vec3, hi: Vec3, resolution: usize) -> Option<Self> {
        let extent = hi - lo;
        let longest = extent.max_element();
        if !(longest > 0.0 && longest.is_finite() && lo.is_finite()) || resolution == 0 {
            return None;
        }
        let voxel = longest / resolution as f32;
        let dims = extent
            .to_array()
            .map(|e| ((e / voxel).ceil() as usize).clamp(1, resolution));
        Some(Self {
            origin: lo,
            voxel,
            dims,
        })
    }

    /// Number of voxels.
    pub fn len(&self) -> usize {
        self.dims.iter().product()
    }

    /// Whether the grid has no voxel (never, for a grid from [`VoxelGrid::over`]).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Linear index of voxel `v`.
    #[inline]
    pub fn index(&self, v: [usize; 3]) -> usize {
        v[0] + self.dims[0] * (v[1] + self.dims[1] * v[2])
    }

    /// The voxel of linear index `i`.
    #[inline]
    pub fn coords(&self, i: usize) -> [usize; 3] {
        let [nx, ny, _] = self.dims;
        [i % nx, (i / nx) % ny, i / (nx * ny)]
    }

    /// The voxel containing world point `p`, or `None` outside the grid.
    #[inline]
    pub fn voxel_of(&self, p: Vec3) -> Option<[usize; 3]> {
        let q = (p - self.origin) / self.voxel;
        let mut v = [0; 3];
        for axis in 0..3 {
            let c = q[axis].floor();
            if !(c >= 0.0 && (c as usize) < self.dims[axis]) {
                return None;
            }
            v[axis] = c as usize;
        }
        Some(v)
    }

    /// World position of voxel-corner coordinates `c` (the skeleton's vertices, NOTES §6).
    #[inline]
    pub fn corner(&self, c: [u32; 3]) -> Vec3 {
        self.origin + Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32) * self.voxel
    }

    /// World position of the centre of voxel `v`.
    #[inline]
    pub fn center(&self, v: [usize; 3]) -> Vec3 {
        self.origin + (Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32) + 0.5) * self.voxel
    }

    /// The 26 neighbours of voxel `v` inside the grid (voxels sharing a face, an edge or a
    /// vertex: the connectivity of the object in a cubical complex, NOTES §1).
    pub fn neighbours(&self, v: [usize; 3]) -> impl Iterator<Item = [usize; 3]> + '_ {
        (0..27).filter(|&k| k != 13).filter_map(move |k| {
            let d = [k % 3, (k / 3) % 3, k / 9];
            let mut w = [0; 3];
            for axis in 0..3 {
                let c = (v[axis] + d[axis]).checked_sub(1)?;
                if c >= self.dims[axis] {
                    return None;
                }
                w[axis] = c;
            }
            Some(w)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_covers_the_box_with_cubic_voxels() {
        let g = VoxelGrid::over(Vec3::new(-1.0, 0.0, 2.0), Vec3::new(3.0, 1.0, 2.5), 64).unwrap();
        assert_eq!(g.dims, [64, 16, 8]);
        assert!((g.voxel - 4.0 / 64.0).abs() < 1e-7);
        let inside = Vec3::new(2.99, 0.99, 2.49);
        assert_eq!(g.voxel_of(inside), Some([63, 15, 7]));
        assert_eq!(g.voxel_of(Vec3::new(3.01, 0.5, 2.2)), None);
        let i = g.index([5, 7, 3]);
        assert_eq!(g.coords(i), [5, 7, 3]);
        assert_eq!(g.voxel_of(g.center([5, 7, 3])), Some([5, 7, 3]));
    }

    #[test]
    fn neighbours_are_the_26_inside_the_grid() {
        let g = VoxelGrid::over(Vec3::ZERO, Vec3::splat(1.0), 4).unwrap();
        assert_eq!(g.neighbours([1, 1, 1]).count(), 26);
        assert_eq!(g.neighbours([0, 0, 0]).count(), 7);
        assert_eq!(g.neighbours([3, 0, 2]).count(), 11);
        assert!(VoxelGrid::over(Vec3::ZERO, Vec3::ZERO, 4).is_none());
    }
}
