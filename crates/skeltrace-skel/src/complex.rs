//! Cubical complexes of Z³ (paper, Sec. 2, Def. 1) stored one byte per grid point.
//!
//! A face of Z³ is the product of one interval per axis, either `{a}` or `{a, a+1}`. We name
//! it by its lowest corner (its *anchor*) and the set of axes along which it extends (its
//! *mask*, 3 bits: bit `t` set means the face spans `{a_t, a_t + 1}` on axis `t`). The
//! dimension of a face is the number of set bits of its mask: mask 0 is a vertex, masks
//! 1, 2, 4 are the edges along x, y, z, masks 6, 5, 3 are the squares normal to x, y, z and
//! mask 7 is the cube. The eight faces anchored at one point are the eight bits of one
//! byte (bit `mask`), the encoding of skeletor (NOTES §1), 8× smaller than a Khalimsky grid.
//!
//! The grid of anchors is padded by one point on every side, so that the neighbours of any
//! face of a volume's complex can be read without bound checks: anchors range over
//! `-1..=X+1` on axis x, and faces anchored at `-1` or `X+1` are never present.
//!
//! Presence bits are atomic so that the parallel sub-steps of Alg. 1 can remove faces from
//! one shared complex; a sub-step's removals touch distinct faces (Cor. 6), and bytes are
//! updated with `fetch_and`, so concurrent removals in one byte are safe, or, where the
//! caller proves that no two threads write one byte, with a plain load and store
//! ([`CubicalComplex::remove_unshared`]).

use crate::Volume;
use std::sync::atomic::{AtomicU8, Ordering::Relaxed};

/// A face of Z³: an anchor (padded linear index of its lowest corner) and an axis mask.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct Face {
    /// Padded linear index of the anchor point in the complex's grid.
    pub anchor: usize,
    /// Axes spanned by the face (bit `t` for axis `t`).
    pub mask: u8,
}

impl Face {
    /// Dimension of the face: 0 vertex, 1 edge, 2 square, 3 cube.
    #[inline]
    pub fn dim(self) -> u32 {
        self.mask.count_ones()
    }
}

/// Mask of the square normal to `axis`.
#[inline]
pub fn square_mask(axis: usize) -> u8 {
    7 & !(1 << axis)
}

/// The axis of an edge mask (1, 2 or 4), or the normal axis of a square mask (6, 5 or 3).
#[inline]
pub fn mask_axis(mask: u8) -> usize {
    let single = if mask.count_ones() == 2 {
        7 & !mask
    } else {
        mask
    };
    single.trailing_zeros() as usize
}

/// A cubical complex X ⊑ F³ (Def. 1) on the padded grid of a volume.
pub struct CubicalComplex {
    shape: [usize; 3],
    dims: [usize; 3],
    strides: [usize; 3],
    cells: Vec<AtomicU8>,
}

/// Points per axis of the padded grid of a volume of `shape` voxels (anchors −1..=X+1).
fn grid_dims(shape: [usize; 3]) -> [usize; 3] {
    shape.map(|n| n + 3)
}

/// Strides of the padded grid of a volume of `shape` voxels, x fastest: what
/// [`CubicalComplex::stride`] returns, without allocating a complex.
pub(crate) fn grid_strides(shape: [usize; 3]) -> [usize; 3] {
    let dims = grid_dims(shape);
    [1, dims[0], dims[0] * dims[1]]
}

/// The sum of `strides` over each set of axes (bit t for axis t): how far below its anchor
/// lie the faces anchored lower along those axes.
pub(crate) fn axis_offsets(strides: [usize; 3]) -> [usize; 8] {
    std::array::from_fn(|axes| {
        (0..3)
            .filter(|t| axes & (1 << t) != 0)
            .map(|t| strides[t])
            .sum()
    })
}

impl CubicalComplex {
    /// The empty complex on the grid of a volume of `shape` voxels.
    pub fn empty(shape: [usize; 3]) -> Self {
        let dims = grid_dims(shape);
        let strides = grid_strides(shape);
        let n = dims[0] * dims[1] * dims[2];
        let cells = crate::memory::zeroed_vec(n);
        Self {
            shape,
            dims,
            strides,
            cells,
        }
    }

    /// The complex Ψ̂(S) of a volume: the closure of its voxels' cubes (Sec. 2).
    ///
    /// A face anchored at corner `c` with mask `m` is in Ψ̂(S) iff one of the voxels `c − δ`,
    /// `δ` a set of axes disjoint from `m`, is in S. Each grid point reads the occupancy of
    /// its 8 voxels `c − δ` and a 256-entry table turns it into the point's byte, one z
    /// plane per task. A point's occupancy is that of its left neighbour shifted by one x
    /// step, plus the four voxels of its own column, so each voxel is read four times, not
    /// eight.
    pub fn from_volume(volume: &Volume) -> Self {
        use rayon::prelude::*;
        let shape = volume.shape();
        let c = Self::empty(shape);
        let table = closure_table();
        let plane = c.strides[2];
        let row_of = |y: usize, z: usize| {
            let start = volume.index(0, y, z);
            &volume.data()[start..start + shape[0]]
        };
        c.cells
            .par_chunks(plane)
            .enumerate()
            .for_each(|(pz, cells)| {
                for py in 0..c.dims[1] {
                    // The volume rows (y − dy, z − dz) of the voxels below this grid row, by
                    // dy + 2·dz; None outside the grid.
                    let rows: [Option<&[bool]>; 4] = std::array::from_fn(|r| {
                        let (y, z) = (py.checked_sub(1 + (r & 1))?, pz.checked_sub(1 + (r >> 1))?);
                        (y < shape[1] && z < shape[2]).then(|| row_of(y, z))
                    });
                    let mut occupancy = 0usize;
                    for (px, cell) in cells[py * c.dims[0]..(py + 1) * c.dims[0]]
                        .iter()
                        .enumerate()
                    {
                        // Voxels x − 1 (δ with dx = 1) are the previous point's dx = 0 ones.
                        occupancy = (occupancy & 0b0101_0101) << 1;
                        if let Some(x) = px.checked_sub(1).filter(|&x| x < shape[0]) {
                            for (r, row) in rows.iter().enumerate() {
                                if row.is_some_and(|row| row[x]) {
                                    occupancy |= 1 << (2 * r);
                                }
                            }
                        }
                        cell.store(table[occupancy], Relaxed);
                    }
                }
            });
        c
    }

    /// Shape `[X, Y, Z]` of the volume this complex lives on.
    pub fn shape(&self) -> [usize; 3] {
        self.shape
    }

    /// Bytes used by the presence bits (one per padded grid point).
    pub fn heap_bytes(&self) -> usize {
        self.cells.len()
    }

    /// Number of padded grid points, the bound of [`Face::anchor`].
    pub fn grid_len(&self) -> usize {
        self.cells.len()
    }

    /// Stride of `axis` in the padded grid.
    #[inline]
    pub fn stride(&self, axis: usize) -> usize {
        self.strides[axis]
    }

    /// The face with anchor `corner` (unpadded coordinates, each in `-1..=shape+1`) and `mask`.
    #[inline]
    pub fn face_at(&self, corner: [i64; 3], mask: u8) -> Face {
        let anchor = (0..3)
            .map(|t| (corner[t] + 1) as usize * self.strides[t])
            .sum();
        Face { anchor, mask }
    }

    /// Unpadded coordinates of a face's anchor (its lowest corner).
    #[inline]
    pub fn corner(&self, face: Face) -> [i64; 3] {
        let a = face.anchor;
        let x = a % self.dims[0];
        let y = (a / self.dims[0]) % self.dims[1];
        let z = a / (self.dims[0] * self.dims[1]);
        [x as i64 - 1, y as i64 - 1, z as i64 - 1]
    }

    /// Whether `face` belongs to the complex.
    #[inline]
    pub fn contains(&self, face: Face) -> bool {
        self.cells[face.anchor].load(Relaxed) & (1 << face.mask) != 0
    }

    /// The eight presence bits of the faces anchored at `anchor` (bit `mask`).
    #[inline]
    pub fn bits(&self, anchor: usize) -> u8 {
        self.cells[anchor].load(Relaxed)
    }

    /// Removes every face, in parallel.
    pub fn clear(&mut self) {
        use rayon::prelude::*;
        self.cells
            .par_chunks_mut(1 << 16)
            .for_each(|chunk| chunk.iter_mut().for_each(|c| *c.get_mut() = 0));
    }

    /// Starts loading the cache line of the faces anchored at `anchor` (a hint: no effect
    /// on the result, and an anchor outside the grid is harmless).
    #[inline]
    pub(crate) fn prefetch(&self, anchor: usize) {
        crate::memory::prefetch(self.cells.as_ptr().wrapping_add(anchor));
    }

    /// Adds one face (without its closure).
    #[inline]
    pub fn insert(&self, face: Face) {
        self.cells[face.anchor].fetch_or(1 << face.mask, Relaxed);
    }

    /// Adds one face with a plain load and store, cheaper than the locked
    /// read-modify-write of [`CubicalComplex::insert`]: the caller guarantees that no other
    /// thread writes the byte of `face` meanwhile, or an update is lost.
    #[inline]
    pub(crate) fn insert_unshared(&self, face: Face) {
        let cell = &self.cells[face.anchor];
        cell.store(cell.load(Relaxed) | (1 << face.mask), Relaxed);
    }

    /// The presence bytes, one per grid point, for exclusive bulk updates.
    pub(crate) fn cells_mut(&mut self) -> &mut [AtomicU8] {
        &mut self.cells
    }

    /// Removes one face; safe to call concurrently on distinct faces.
    #[inline]
    pub fn remove(&self, face: Face) {
        self.cells[face.anchor].fetch_and(!(1 << face.mask), Relaxed);
    }

    /// Removes the present faces `a` and `b` with plain loads and stores, cheaper than the
    /// locked read-modify-write of [`CubicalComplex::remove`]: the caller guarantees that
    /// no other thread writes the bytes of `a` and `b` meanwhile, or an update is lost.
    #[inline]
    pub fn remove_unshared(&self, a: Face, b: Face) {
        if a.anchor == b.anchor {
            let cell = &self.cells[a.anchor];
            cell.store(
                cell.load(Relaxed) & !(1 << a.mask) & !(1 << b.mask),
                Relaxed,
            );
        } else {
            for face in [a, b] {
                let cell = &self.cells[face.anchor];
                cell.store(cell.load(Relaxed) & !(1 << face.mask), Relaxed);
            }
        }
    }

    /// Adds a face and all its faces (its closure f̂).
    pub fn insert_closure(&self, face: Face) {
        let mut sub = face.mask;
        loop {
            // Every face of `face` is anchored at anchor + (a subset of its axes).
            let mut offsets = face.mask;
            loop {
                let anchor = face.anchor + self.offset(offsets & !sub & face.mask);
                self.cells[anchor].fetch_or(1 << sub, Relaxed);
                if offsets == 0 {
                    break;
                }
                offsets = (offsets - 1) & face.mask;
            }
            if sub == 0 {
                break;
            }
            sub = (sub - 1) & face.mask;
        }
    }

    #[inline]
    fn offset(&self, axes: u8) -> usize {
        (0..3)
            .filter(|t| axes & (1 << t) != 0)
            .map(|t| self.strides[t])
            .sum()
    }

    /// The faces of dimension `dim(face) − 1` of `face`, with the axis and side each lies on:
    /// `(g, t, upper)` where `g` is the side of `face` at the lower (`upper == false`) or
    /// upper end of axis `t`.
    #[inline]
    pub fn facets_of(&self, face: Face) -> impl Iterator<Item = (Face, usize, bool)> + '_ {
        (0..3)
            .filter(move |t| face.mask & (1 << t) != 0)
            .flat_map(move |t| {
                let mask = face.mask & !(1 << t);
                [
                    (
                        Face {
                            anchor: face.anchor,
                            mask,
                        },
                        t,
                        false,
                    ),
                    (
                        Face {
                            anchor: face.anchor + self.strides[t],
                            mask,
                        },
                        t,
                        true,
                    ),
                ]
            })
    }

    /// The faces of dimension `dim(face) + 1` of Z³ that contain `face`, present or not, with
    /// the axis `t` they add and whether `face` is their upper side along `t`.
    #[inline]
    pub fn cofaces_of(&self, face: Face) -> impl Iterator<Item = (Face, usize, bool)> + '_ {
        (0..3)
            .filter(move |t| face.mask & (1 << t) == 0)
            .flat_map(move |t| {
                let mask = face.mask | (1 << t);
                [
                    (
                        Face {
                            anchor: face.anchor,
                            mask,
                        },
                        t,
                        false,
                    ),
                    (
                        Face {
                            anchor: face.anchor - self.strides[t],
                            mask,
                        },
                        t,
                        true,
                    ),
                ]
            })
    }

    /// If `face` is free for the complex (Def. 2), the unique face `f` that strictly contains
    /// it, with the pair's direction `Dir(f, g)` and orientation `Orient(f, g)` (Sec. 3).
    ///
    /// Only the ≤ 6 faces of the next dimension are counted: in a complex, any face strictly
    /// containing `g` contains one of them (NOTES §1).
    #[inline]
    pub fn free_coface(&self, face: Face) -> Option<(Face, usize, bool)> {
        let mut found = None;
        for c in self.cofaces_of(face) {
            if self.contains(c.0) {
                if found.is_some() {
                    return None;
                }
                found = Some(c);
            }
        }
        found
    }

    /// Whether `face` is a facet: present and contained in no other face of the complex.
    #[inline]
    pub fn is_facet(&self, face: Face) -> bool {
        self.contains(face) && self.cofaces_of(face).all(|c| !self.contains(c.0))
    }

    /// Every face of the complex, in increasing anchor order.
    pub fn faces(&self) -> impl Iterator<Item = Face> + '_ {
        self.cells.iter().enumerate().flat_map(|(anchor, bits)| {
            let bits = bits.load(Relaxed);
            (0..8u8)
                .filter(move |m| bits & (1 << m) != 0)
                .map(move |mask| Face { anchor, mask })
        })
    }

    /// Number of faces of each dimension `[vertices, edges, squares, cubes]`.
    pub fn face_counts(&self) -> [usize; 4] {
        use rayon::prelude::*;
        // The bits of each dimension's masks: vertex 0; edges 1, 2, 4; squares 3, 5, 6; cube 7.
        const BY_DIM: [u8; 4] = [0x01, 0x16, 0x68, 0x80];
        self.cells
            .par_chunks(1 << 16)
            .map(|chunk| {
                let mut n = [0usize; 4];
                for bits in chunk {
                    let bits = bits.load(Relaxed);
                    for (count, mask) in n.iter_mut().zip(BY_DIM) {
                        *count += (bits & mask).count_ones() as usize;
                    }
                }
                n
            })
            .reduce(|| [0; 4], |a, b| std::array::from_fn(|d| a[d] + b[d]))
    }

    /// Euler characteristic V − E + F − C.
    pub fn euler_characteristic(&self) -> i64 {
        let [v, e, f, c] = self.face_counts().map(|n| n as i64);
        v - e + f - c
    }
}

/// For each occupancy byte of the 8 voxels `c − δ` around a grid point `c` (bit `δ`, a set
/// of axes), the presence byte of the faces anchored at `c` in the closure of those voxels.
fn closure_table() -> [u8; 256] {
    let mut table = [0u8; 256];
    for (occupancy, byte) in table.iter_mut().enumerate() {
        for mask in 0..8u8 {
            // Face (c, mask) lies in the cube at c − δ iff δ avoids the face's own axes.
            if (0..8usize).any(|delta| delta as u8 & mask == 0 && occupancy & (1 << delta) != 0) {
                *byte |= 1 << mask;
            }
        }
    }
    table
}

impl Clone for CubicalComplex {
    fn clone(&self) -> Self {
        let cells: Vec<AtomicU8> = crate::memory::zeroed_vec(self.cells.len());
        for (to, from) in cells.iter().zip(&self.cells) {
            to.store(from.load(Relaxed), Relaxed);
        }
        Self {
            shape: self.shape,
            dims: self.dims,
            strides: self.strides,
            cells,
        }
    }
}

impl std::fmt::Debug for CubicalComplex {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [v, e, s, c] = self.face_counts();
        write!(
            f,
            "CubicalComplex({:?}: {v} vertices, {e} edges, {s} squares, {c} cubes)",
            self.shape
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_voxel_has_the_faces_of_a_cube() {
        let v = Volume::from_fn([1, 1, 1], |_, _, _| true).unwrap();
        let c = CubicalComplex::from_volume(&v);
        assert_eq!(c.face_counts(), [8, 12, 6, 1]);
        assert_eq!(c.euler_characteristic(), 1);
    }

    #[test]
    fn every_square_of_a_lone_cube_is_free_and_points_to_the_cube() {
        let v = Volume::from_fn([3, 3, 3], |x, y, z| (x, y, z) == (1, 1, 1)).unwrap();
        let c = CubicalComplex::from_volume(&v);
        let cube = c.face_at([1, 1, 1], 7);
        let squares: Vec<_> = c.facets_of(cube).collect();
        assert_eq!(squares.len(), 6);
        for (g, t, upper) in squares {
            let (f, dir, orient) = c.free_coface(g).expect("square of a lone cube is free");
            assert_eq!((f, dir, orient), (cube, t, upper));
        }
        // Edges of a cube are in two squares: not free.
        let edge = c.face_at([1, 1, 1], 1);
        assert!(c.free_coface(edge).is_none());
    }

    #[test]
    fn from_volume_equals_the_union_of_voxel_closures() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        for shape in [[1, 1, 1], [3, 2, 4], [5, 5, 5], [7, 3, 2]] {
            let v = Volume::from_fn(shape, |_, _, _| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                state.is_multiple_of(3)
            })
            .unwrap();
            let fast = CubicalComplex::from_volume(&v);
            let slow = CubicalComplex::empty(shape);
            for z in 0..shape[2] {
                for y in 0..shape[1] {
                    for x in 0..shape[0] {
                        if v.get(x as isize, y as isize, z as isize) {
                            slow.insert_closure(slow.face_at([x as i64, y as i64, z as i64], 7));
                        }
                    }
                }
            }
            assert!(fast.faces().eq(slow.faces()), "shape {shape:?}");
        }
    }

    #[test]
    fn two_voxels_sharing_a_vertex_are_one_complex() {
        let v = Volume::from_fn([2, 2, 2], |x, y, z| {
            (x, y, z) == (0, 0, 0) || (x, y, z) == (1, 1, 1)
        })
        .unwrap();
        let c = CubicalComplex::from_volume(&v);
        assert_eq!(c.face_counts(), [15, 24, 12, 2]);
        assert_eq!(c.euler_characteristic(), 1);
    }
}
