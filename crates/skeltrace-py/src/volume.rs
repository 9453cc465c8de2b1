//! NumPy arrays as voxel volumes S (paper, Sec. 2), and voxel spacings.
//!
//! Axis i of the array is coordinate i of the voxels, as in the command line's `.npy`
//! input (NOTES §6): `volume[x, y, z]`. Any memory layout is read in place (C or Fortran
//! order, strided views); the one copy made is the library's x-fastest [`Volume`] of
//! booleans, one byte per voxel, which the pipeline needs anyway.

use numpy::ndarray::{ArrayView3, Axis};
use numpy::{Element, PyReadonlyArray3, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;
use skeltrace_io::Cut;
use skeltrace_skel::Volume;

/// The object voxels of `array` (any 3D array-like of bool, integers or floats): values
/// above `threshold`, or non-zero without one. NaN is refused, as in volume files.
pub(crate) fn from_array(
    py: Python<'_>,
    array: &Bound<'_, PyAny>,
    threshold: Option<f64>,
) -> PyResult<Volume> {
    if threshold.is_some_and(f64::is_nan) {
        return Err(PyValueError::new_err(
            "invalid threshold: NaN is not a threshold",
        ));
    }
    let numpy = py.import("numpy")?;
    let array = numpy.call_method1("asanyarray", (array,))?;
    let untyped = array.cast::<PyUntypedArray>()?;
    if untyped.ndim() != 3 {
        return Err(PyValueError::new_err(format!(
            "the array has shape {:?} ({} dimensions), expected a 3D volume",
            untyped.shape(),
            untyped.ndim()
        )));
    }
    if untyped.shape().contains(&0) {
        return Err(PyValueError::new_err(format!(
            "the array has shape {:?}: every dimension must be at least 1",
            untyped.shape()
        )));
    }
    let cut = Cut::new(threshold);
    if let Some(volume) = typed(py, &array, cut)? {
        return Ok(volume);
    }
    // Non-native byte order: the one case read through a converted copy.
    let dtype = untyped.dtype();
    let native = dtype.call_method1("newbyteorder", ("=",))?;
    let kind: String = dtype.getattr("kind")?.extract()?;
    if "biuf".contains(kind.as_str()) && !native.eq(&dtype)? {
        let copy = array.call_method1("astype", (native,))?;
        if let Some(volume) = typed(py, &copy, cut)? {
            return Ok(volume);
        }
    }
    Err(PyValueError::new_err(format!(
        "unsupported data type {} (supported: bool, int8/16/32/64, uint8/16/32/64, \
         float32/64)",
        dtype.str()?
    )))
}

/// [`classify`] for the first element type that `array` has; `None` for none of them.
fn typed(py: Python<'_>, array: &Bound<'_, PyAny>, cut: Cut) -> PyResult<Option<Volume>> {
    macro_rules! try_types {
        ($($t:ty => $object:expr),* $(,)?) => {
            $(if let Ok(a) = array.extract::<PyReadonlyArray3<$t>>() {
                let view = a.as_array();
                let object = $object;
                return Ok(Some(py.detach(|| classify(view, |v: $t| object(v, &cut)))
                    .map_err(nan_error)?));
            })*
        };
    }
    try_types!(
        bool => |v: bool, _: &Cut| Some(v),
        u8 => |v: u8, c: &Cut| Some(c.int(v.into())),
        i8 => |v: i8, c: &Cut| Some(c.int(v.into())),
        u16 => |v: u16, c: &Cut| Some(c.int(v.into())),
        i16 => |v: i16, c: &Cut| Some(c.int(v.into())),
        u32 => |v: u32, c: &Cut| Some(c.int(v.into())),
        i32 => |v: i32, c: &Cut| Some(c.int(v.into())),
        u64 => |v: u64, c: &Cut| Some(c.int(v.into())),
        i64 => |v: i64, c: &Cut| Some(c.int(v.into())),
        f32 => |v: f32, c: &Cut| c.float(v.into()),
        f64 => |v: f64, c: &Cut| c.float(v),
    );
    Ok(None)
}

/// The ValueError of a NaN at voxel `[x, y, z]`.
fn nan_error([x, y, z]: [usize; 3]) -> PyErr {
    PyValueError::new_err(format!("NaN at voxel ({x}, {y}, {z})"))
}

/// The volume of the voxels whose value `object` calls object, read in place whatever the
/// view's strides; `Err` holds the first NaN (`object` gives `None`), in x-fastest order.
fn classify<T: Element + Copy + Sync>(
    view: ArrayView3<'_, T>,
    object: impl Fn(T) -> Option<bool> + Sync,
) -> Result<Volume, [usize; 3]> {
    let shape: [usize; 3] = [view.shape()[0], view.shape()[1], view.shape()[2]];
    let [sx, sy, _] = shape;
    let mut data = vec![false; view.len()];
    // One z plane per task: each task writes its own contiguous plane of the x-fastest
    // volume and reads the array's plane through its strides.
    let first_nan = data
        .par_chunks_mut(sx * sy)
        .enumerate()
        .filter_map(|(z, plane)| {
            let source = view.index_axis(Axis(2), z);
            for y in 0..sy {
                for (x, &v) in source.index_axis(Axis(1), y).iter().enumerate() {
                    match object(v) {
                        Some(b) => plane[x + sx * y] = b,
                        None => return Some([x, y, z]),
                    }
                }
            }
            None
        })
        .min_by_key(|&[x, y, z]| (z, y, x));
    match first_nan {
        Some(voxel) => Err(voxel),
        None => Ok(Volume::new(shape, data).expect("one value per voxel of a valid shape")),
    }
}

/// A voxel spacing `(sx, sy, sz)`: three positive finite numbers; `None` means 1 on every
/// axis.
pub(crate) fn spacing(spacing: Option<[f64; 3]>) -> PyResult<[f64; 3]> {
    let s = spacing.unwrap_or([1.0; 3]);
    if s.iter().all(|v| v.is_finite() && *v > 0.0) {
        Ok(s)
    } else {
        Err(PyValueError::new_err(format!(
            "invalid spacing {s:?}: expected three positive finite numbers"
        )))
    }
}
