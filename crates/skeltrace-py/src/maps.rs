//! The maps of Sec. 4.2 (D1, Ω1) and the dates of the collapse (Def. 7-9), as arrays.

use crate::interruptible;
use crate::skeleton::stoppable;
use numpy::ndarray::{Array3, ShapeBuilder};
use numpy::{IntoPyArray, PyArray3};
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError};
use pyo3::prelude::*;
use skeltrace_io::Bytes;
use skeltrace_skel::distance::{distance_map, opening_function};
use skeltrace_skel::{par_dir_collapse, CollapseOptions, CubicalComplex, DateSelection, Dates};

/// The date of a face that never comes: +∞ in Def. 7-8 (a face never removed, or one that
/// stays in X without ever being a facet).
pub(crate) const INFINITE: i32 = -1;

/// The date array's value at Khalimsky points that are not faces of Ψ̂(S).
pub(crate) const ABSENT: i32 = -2;

/// An x-fastest per-voxel map as an `(X, Y, Z)` array (Fortran order, no copy).
fn voxel_array<T: numpy::Element>(
    py: Python<'_>,
    shape: [usize; 3],
    map: Vec<T>,
) -> Bound<'_, PyArray3<T>> {
    Array3::from_shape_vec((shape[0], shape[1], shape[2]).f(), map)
        .expect("one value per voxel")
        .into_pyarray(py)
}

/// The L1 distance map D1 (paper, Sec. 4.2).
///
/// Parameters
/// ----------
/// volume : (X, Y, Z) array_like
///     The object S: non-zero voxels, or voxels above `threshold`.
/// threshold : float, optional
///     Object voxels are those strictly above it (default: non-zero).
///
/// Returns
/// -------
/// (X, Y, Z) ndarray of uint16
///     For each object voxel, the L1 (6-connected) distance to the nearest background
///     voxel, the outside of the grid counting as background; 0 on the background. It is
///     ``scipy.ndimage.distance_transform_cdt(np.pad(S, 1), "taxicab")[1:-1, 1:-1, 1:-1]``.
///
/// Examples
/// --------
/// >>> import numpy as np, skeltrace
/// >>> skeltrace.distance_l1(np.ones((7, 5, 5), bool))[:, 2, 2]
/// array([1, 2, 3, 3, 3, 2, 1], dtype=uint16)
#[pyfunction]
#[pyo3(signature = (volume, *, threshold = None))]
pub(crate) fn distance_l1<'py>(
    py: Python<'py>,
    volume: &Bound<'py, PyAny>,
    threshold: Option<f64>,
) -> PyResult<Bound<'py, PyArray3<u16>>> {
    let volume = crate::volume::from_array(py, volume, threshold)?;
    let d1 = py.detach(|| distance_map(&volume));
    Ok(voxel_array(py, volume.shape(), d1))
}

/// The opening function Ω1 (paper, Sec. 4.2).
///
/// Parameters
/// ----------
/// volume : (X, Y, Z) array_like
///     The object S: non-zero voxels, or voxels above `threshold`.
/// threshold : float, optional
///     Object voxels are those strictly above it (default: non-zero).
///
/// Returns
/// -------
/// (X, Y, Z) ndarray of uint16
///     For each object voxel x, Ω1(x) = max{D1(y) : d1(x, y) < D1(y)}, the radius of the
///     largest L1 ball inside S that contains x; 0 on the background. The decenterness
///     DC1 (Def. 10) is ``opening_l1(S) - distance_l1(S)``.
///
/// Examples
/// --------
/// >>> import numpy as np, skeltrace
/// >>> skeltrace.opening_l1(np.ones((7, 5, 5), bool))[:, 2, 2]
/// array([3, 3, 3, 3, 3, 3, 3], dtype=uint16)
#[pyfunction]
#[pyo3(signature = (volume, *, threshold = None))]
pub(crate) fn opening_l1<'py>(
    py: Python<'py>,
    volume: &Bound<'py, PyAny>,
    threshold: Option<f64>,
) -> PyResult<Bound<'py, PyArray3<u16>>> {
    let volume = crate::volume::from_array(py, volume, threshold)?;
    let omega = py.detach(|| opening_function(&volume, &distance_map(&volume)));
    Ok(voxel_array(py, volume.shape(), omega))
}

/// The birth, death and lifespan arrays of [`collapse_dates`].
type DateArrays<'py> = (
    Bound<'py, PyArray3<i32>>,
    Bound<'py, PyArray3<i32>>,
    Bound<'py, PyArray3<i32>>,
);

/// Birth, death and lifespan of every face in the free collapse of Ψ̂(S) (Def. 7-9).
///
/// Runs ParDirCollapse(Ψ̂(S), ∅, +∞) (Alg. 1), the first pass of the ``"paper"`` variant,
/// and records the dates of every face.
///
/// Parameters
/// ----------
/// volume : (X, Y, Z) array_like
///     The object S: non-zero voxels, or voxels above `threshold`.
/// threshold : float, optional
///     Object voxels are those strictly above it (default: non-zero).
///
/// Returns
/// -------
/// birth, death, lifespan : (2X+1, 2Y+1, 2Z+1) ndarray of int32
///     Indexed on the Khalimsky grid: the face whose lowest corner is (x, y, z) and which
///     spans the axes t of a set A is at ``[2x + (0 in A), 2y + (1 in A), 2z + (2 in A)]``;
///     so vertices have even coordinates, cubes odd ones, and the cube of voxel (x, y, z)
///     is at ``[2x+1, 2y+1, 2z+1]``. Values are layers (Birth 0 for the faces that are
///     facets of Ψ̂(S)), `skeltrace.INFINITE` (-1) for +∞, and `skeltrace.ABSENT` (-2) at
///     points that are not faces of Ψ̂(S). Lifespan = Death − Birth, +∞ when Death is.
///
/// Raises
/// ------
/// MemoryError
///     When the three arrays (12 bytes per Khalimsky point) would not fit in memory.
#[pyfunction]
#[pyo3(signature = (volume, *, threshold = None))]
pub(crate) fn collapse_dates<'py>(
    py: Python<'py>,
    volume: &Bound<'py, PyAny>,
    threshold: Option<f64>,
) -> PyResult<DateArrays<'py>> {
    let volume = crate::volume::from_array(py, volume, threshold)?;
    let [kx, ky, kz] = volume.shape().map(|n| 2 * n + 1);
    let points = (kx as u64) * (ky as u64) * (kz as u64);
    if let Some(available) = skeltrace_io::mem_available() {
        let needed = 12 * points + skeltrace_skel::peak_memory_estimate(volume.shape());
        if needed > available {
            return Err(PyMemoryError::new_err(format!(
                "the dates of a {kx}×{ky}×{kz} Khalimsky grid need about {}, but only {} is \
                 available (MemAvailable in /proc/meminfo)",
                Bytes(needed),
                Bytes(available)
            )));
        }
    }
    let result = interruptible(py, |cancel| {
        stoppable(cancel, |progress| {
            let mut x = CubicalComplex::from_volume(&volume);
            let complex = CubicalComplex::from_volume(&volume);
            let dates = Dates::new(&x, DateSelection::ALL);
            let mut w = CubicalComplex::empty(volume.shape());
            let fraction = |f: f64| {
                progress(skeltrace_skel::Progress {
                    stage: "collapse",
                    fraction: f,
                })
            };
            let options = CollapseOptions {
                dates: Some(&dates),
                progress: Some(&fraction),
                ..Default::default()
            };
            par_dir_collapse(&mut x, &mut w, &options);
            khalimsky(&complex, &dates, [kx, ky, kz])
        })
    })?;
    let dates = result.ok_or_else(|| PyKeyboardInterrupt::new_err("collapse_dates was stopped"))?;
    let [birth, death, lifespan] = dates.map(|d| d.into_pyarray(py));
    Ok((birth, death, lifespan))
}

/// The dates of the faces of `complex` on the Khalimsky grid of `dims` points.
fn khalimsky(complex: &CubicalComplex, dates: &Dates, dims: [usize; 3]) -> [Array3<i32>; 3] {
    let encode = |d: Option<u16>| d.map_or(INFINITE, i32::from);
    let mut out = [(); 3].map(|_| Array3::from_elem((dims[0], dims[1], dims[2]).f(), ABSENT));
    for face in complex.faces() {
        let c = complex.corner(face);
        let k: [usize; 3] =
            std::array::from_fn(|t| 2 * c[t] as usize + usize::from(face.mask >> t & 1));
        let k = (k[0], k[1], k[2]);
        out[0][k] = encode(dates.birth(face));
        out[1][k] = encode(dates.death(face));
        out[2][k] = encode(dates.lifespan(face));
    }
    out
}
