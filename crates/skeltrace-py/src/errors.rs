//! Library errors as Python exceptions, with the command line's one-line messages.
//!
//! Bad input (a malformed header, a non-3D array, an empty volume, an unknown option) is a
//! `ValueError`; a file that cannot be read or written an `OSError` of the matching
//! subclass (`FileNotFoundError`, `PermissionError`, ...); a volume or image too large for
//! the memory a `MemoryError`, raised before anything large is allocated.

use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyIsADirectoryError, PyMemoryError, PyOSError,
    PyPermissionError, PyRuntimeError, PyValueError,
};
use pyo3::PyErr;
use std::io::ErrorKind;

/// An `OSError` of the subclass Python itself raises for `kind`, with `message`.
pub(crate) fn os_error(kind: ErrorKind, message: String) -> PyErr {
    match kind {
        ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
        ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
        ErrorKind::AlreadyExists => PyFileExistsError::new_err(message),
        ErrorKind::IsADirectory => PyIsADirectoryError::new_err(message),
        _ => PyOSError::new_err(message),
    }
}

/// A skeleton library error about an array (no file): `context` says what failed.
pub(crate) fn skel_error(error: skeltrace_skel::Error, context: &str) -> PyErr {
    use skeltrace_skel::Error;
    let message = format!("{context}: {error}");
    match error {
        Error::TooLarge { .. } => PyMemoryError::new_err(message),
        Error::ThreadPool(_) => PyRuntimeError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A file error of skeltrace-io; its message names the file already.
pub(crate) fn io_error(error: skeltrace_io::Error) -> PyErr {
    use skeltrace_io::Error;
    let message = error.to_string();
    match &error {
        Error::Read { error, .. } | Error::Write { error, .. } => os_error(error.kind(), message),
        Error::TooLarge { .. } => PyMemoryError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A scene error of skeltrace-scene (located: file, line, plugin).
pub(crate) fn scene_error(error: skeltrace_scene::SceneError) -> PyErr {
    use skeltrace_scene::SceneError;
    let message = error.to_string();
    match &error {
        SceneError::Io { error, .. } => os_error(error.kind(), message),
        _ => PyValueError::new_err(message),
    }
}

/// An image error of skeltrace-render (reading or writing an image file).
pub(crate) fn image_error(error: skeltrace_render::image_io::ImageError) -> PyErr {
    use skeltrace_render::image_io::ImageError;
    let message = error.to_string();
    match &error {
        ImageError::Io { error, .. } => os_error(error.kind(), message),
        _ => PyValueError::new_err(message),
    }
}
