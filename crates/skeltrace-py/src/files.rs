//! `read_volume`: the command line's volume formats, as arrays.

use crate::errors::io_error;
use numpy::ndarray::{Array3, ShapeBuilder};
use numpy::{IntoPyArray, PyArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use skeltrace_io::{Dtype, Order, RawSpec, ReadOptions};
use std::path::PathBuf;

/// A voxel size `(sx, sy, sz)`.
type Spacing = (f64, f64, f64);

/// Reads a volume file, as ``skeltrace skeletonize`` does.
///
/// Parameters
/// ----------
/// path : str or os.PathLike
///     ``.npy``, ``.vol`` (DGtal), ``.pgm`` (PINK 3D), ``.nrrd``, ``.nii`` / ``.nii.gz``
///     (NIfTI-1), ``.tif`` / ``.tiff`` (a multi-page stack, one page per z), or raw data
///     with `shape` and `dtype`.
/// threshold : float, optional
///     Object voxels are those strictly above it (default: non-zero).
/// shape : (int, int, int), optional
///     Shape (X, Y, Z) of raw data; needs `dtype`.
/// dtype : str, optional
///     Element type of raw data: ``u1``, ``<i2``, ``>f4``, ``uint16``, ``float32``, ...
/// order : str, optional
///     Storage order of raw data: ``"x-fastest"`` (the default) or ``"z-fastest"``.
/// memory_limit : int, optional
///     Bytes the skeletonization may use (default: MemAvailable); larger volumes raise
///     MemoryError before their voxels are read.
///
/// Returns
/// -------
/// volume : (X, Y, Z) ndarray of bool
///     The object voxels; axis i is coordinate i.
/// spacing : (float, float, float) or None
///     The voxel size the file records (NIfTI, TIFF, NRRD), or None.
///
/// Raises
/// ------
/// OSError
///     When the file cannot be read (FileNotFoundError for a missing one).
/// ValueError
///     For a bad header, truncated data, a non-3D array, NaN, an empty volume or a bad
///     option; the message names the file.
/// MemoryError
///     For a volume too large to skeletonize in the memory available.
#[pyfunction]
#[pyo3(signature = (path, *, threshold = None, shape = None, dtype = None, order = None, memory_limit = None))]
pub(crate) fn read_volume<'py>(
    py: Python<'py>,
    path: PathBuf,
    threshold: Option<f64>,
    shape: Option<[usize; 3]>,
    dtype: Option<&str>,
    order: Option<&str>,
    memory_limit: Option<u64>,
) -> PyResult<(Bound<'py, PyArray3<bool>>, Option<Spacing>)> {
    let raw = match (shape, dtype) {
        (Some(shape), Some(dtype)) => Some(RawSpec {
            shape,
            dtype: dtype
                .parse::<Dtype>()
                .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?,
            order: order
                .map(|o| o.parse::<Order>())
                .transpose()
                .map_err(|e| PyValueError::new_err(format!("{}: order {e}", path.display())))?,
        }),
        (None, None) if order.is_none() => None,
        _ => {
            return Err(PyValueError::new_err(format!(
                "{}: raw data needs both shape and dtype (order is optional)",
                path.display()
            )))
        }
    };
    let options = ReadOptions {
        threshold,
        raw,
        memory_limit: memory_limit.or_else(skeltrace_io::mem_available),
    };
    let file = py
        .detach(|| skeltrace_io::read_volume_file(&path, &options))
        .map_err(io_error)?;
    let [sx, sy, sz] = file.volume.shape();
    let array = Array3::from_shape_vec((sx, sy, sz).f(), file.volume.data().to_vec())
        .expect("one value per voxel")
        .into_pyarray(py);
    Ok((array, file.spacing.map(|[x, y, z]| (x, y, z))))
}
