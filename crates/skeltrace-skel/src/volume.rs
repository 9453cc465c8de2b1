//! Binary voxel volumes: the input S ⊂ Z³ of the pipeline (paper, Sec. 2).

use crate::Error;

/// A binary voxel volume: the set S of object voxels on an `X × Y × Z` grid.
///
/// Coordinate `i` of a voxel is axis `i` of the grid (NOTES §6). Voxels are stored
/// x-fastest: the linear index of `(x, y, z)` is `x + X·(y + Y·z)`, the order of DGtal,
/// PINK and NRRD files.
#[derive(Clone, PartialEq, Eq)]
pub struct Volume {
    shape: [usize; 3],
    data: Vec<bool>,
}

impl Volume {
    /// Wraps voxel values stored x-fastest; `data.len()` must equal `X·Y·Z`.
    pub fn new(shape: [usize; 3], data: Vec<bool>) -> Result<Self, Error> {
        let expected = shape.iter().try_fold(1usize, |a, &b| a.checked_mul(b));
        if shape.contains(&0) {
            return Err(Error::InvalidShape {
                shape,
                reason: "every dimension must be at least 1",
            });
        }
        match expected {
            Some(n) if n == data.len() => Ok(Self { shape, data }),
            Some(n) => Err(Error::DataLength {
                expected: n,
                got: data.len(),
            }),
            None => Err(Error::InvalidShape {
                shape,
                reason: "the voxel count overflows usize",
            }),
        }
    }

    /// An empty (all background) volume of the given shape.
    pub fn empty(shape: [usize; 3]) -> Result<Self, Error> {
        let n = shape
            .iter()
            .try_fold(1usize, |a, &b| a.checked_mul(b))
            .unwrap_or(0);
        Self::new(shape, vec![false; n])
    }

    /// Builds a volume by evaluating `inside(x, y, z)` at every voxel.
    pub fn from_fn(
        shape: [usize; 3],
        mut inside: impl FnMut(usize, usize, usize) -> bool,
    ) -> Result<Self, Error> {
        let mut v = Self::empty(shape)?;
        for z in 0..shape[2] {
            for y in 0..shape[1] {
                for x in 0..shape[0] {
                    let i = v.index(x, y, z);
                    v.data[i] = inside(x, y, z);
                }
            }
        }
        Ok(v)
    }

    /// Grid dimensions `[X, Y, Z]`.
    pub fn shape(&self) -> [usize; 3] {
        self.shape
    }

    /// Number of voxels of the grid, `X·Y·Z`.
    pub fn len(&self) -> usize {
        self.data.len()
    }

    /// Whether the grid has no voxel (never true for a constructed volume).
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Linear index of voxel `(x, y, z)`.
    #[inline]
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.shape[0] * (y + self.shape[1] * z)
    }

    /// Whether voxel `(x, y, z)` belongs to the object; `false` outside the grid.
    #[inline]
    pub fn get(&self, x: isize, y: isize, z: isize) -> bool {
        let [sx, sy, sz] = self.shape;
        if x < 0 || y < 0 || z < 0 || x as usize >= sx || y as usize >= sy || z as usize >= sz {
            return false;
        }
        self.data[self.index(x as usize, y as usize, z as usize)]
    }

    /// Sets voxel `(x, y, z)`; panics outside the grid (a programming error).
    #[inline]
    pub fn set(&mut self, x: usize, y: usize, z: usize, value: bool) {
        let i = self.index(x, y, z);
        self.data[i] = value;
    }

    /// Voxel values, x-fastest.
    pub fn data(&self) -> &[bool] {
        &self.data
    }

    /// Number of object voxels.
    pub fn count(&self) -> usize {
        self.data.iter().filter(|&&b| b).count()
    }
}

impl std::fmt::Debug for Volume {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [x, y, z] = self.shape;
        write!(f, "Volume({x}×{y}×{z}, {} object voxels)", self.count())
    }
}
