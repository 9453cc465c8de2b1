//! `render` (a Mitsuba 3 scene, as `skeltrace render`) and `compare` (as `skeltrace compare`).

use crate::errors::{image_error, scene_error};
use crate::interruptible;
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray3, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use skeltrace_io::{mem_available, Bytes};
use skeltrace_render::accel::AccelBackend;
use skeltrace_render::image_io::{read_rgb, RgbImage};
use skeltrace_render::job::{load, settle_budget};
use skeltrace_render::metrics;
use skeltrace_render::render::{peak_memory_estimate, render as render_film, RenderBudget};
use skeltrace_render::render::{RenderSettings, SceneRadiance};
use skeltrace_render::scene::SceneOptions;
use std::collections::HashMap;
use std::ops::ControlFlow;
use std::path::PathBuf;
use std::time::Duration;

/// Camera samples per pass at most, an eighth of the command line's passes: with two
/// threads, a Ctrl-C waits for at most about a pass, a fraction of a second in release
/// builds.
const INTERRUPTIBLE_PASS_SAMPLES: u64 = 1 << 19;

/// Renders a Mitsuba 3 scene, as ``skeltrace render`` does.
///
/// Parameters
/// ----------
/// scene : str or os.PathLike
///     A Mitsuba 3 XML file, a bare ``.obj`` (with its MTL), or a built-in scene
///     (``"cornell"``, ``"corridor"``).
/// spp : int, optional
///     Samples per pixel (default: the scene's sampler ``sample_count``), rounded up as
///     Mitsuba rounds it for stratified samplers.
/// time : float, optional
///     Render for this many seconds instead (whole passes of independent samples).
/// seed : int, optional
///     Seed of the sample streams (default 0); the image does not depend on `threads`.
/// threads : int, optional
///     Worker threads (default: all cores).
/// defines : dict of str to str, optional
///     Values of the scene's ``<default>`` parameters, as Mitsuba's ``-D name=value``.
/// accel : str, optional
///     Acceleration structure: ``"wide"`` (skeltrace's own SIMD BVH, the default) or
///     ``"obvhs"``.
/// lenient : bool, optional
///     Replace unsupported plugins with a grey diffuse, with a warning, instead of failing.
///
/// Returns
/// -------
/// image : (H, W, 3) ndarray of float32
///     Linear RGB, row 0 at the top.
/// info : dict
///     What the command line's sidecar JSON records: ``spp``, ``time``, ``seed``,
///     ``resolution``, ``crop``, ``integrator``, ``max_depth``, ``threads``, ``accel``,
///     ``sampler``, ``requested_spp`` (when rounded) and ``warnings``.
///
/// Raises
/// ------
/// ValueError
///     For a scene with an error (located: file, line, plugin) or a bad option.
/// OSError
///     When the scene or a file it names cannot be read.
/// MemoryError
///     For an image whose buffers would not fit in the available memory.
/// KeyboardInterrupt
///     On Ctrl-C, which stops the render (the passes done are dropped).
///
/// Examples
/// --------
/// >>> import skeltrace
/// >>> image, info = skeltrace.render("cornell", spp=4, defines={"resx": "32", "resy": "24"})
/// >>> image.shape, info["spp"]
/// ((24, 32, 3), 4)
#[pyfunction]
#[pyo3(signature = (scene, *, spp = None, time = None, seed = 0, threads = None, defines = None, accel = None, lenient = false))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn render<'py>(
    py: Python<'py>,
    scene: PathBuf,
    spp: Option<u32>,
    time: Option<f64>,
    seed: u64,
    threads: Option<usize>,
    defines: Option<HashMap<String, String>>,
    accel: Option<&str>,
    lenient: bool,
) -> PyResult<(Bound<'py, PyArray3<f32>>, Bound<'py, PyDict>)> {
    let requested = match (spp, time) {
        (Some(_), Some(_)) => return Err(PyValueError::new_err("give spp or time, not both")),
        (Some(0), None) => return Err(PyValueError::new_err("spp must be at least 1")),
        (Some(n), None) => Some(RenderBudget::Spp(n)),
        (None, Some(t)) if !(t.is_finite() && t > 0.0) => {
            return Err(PyValueError::new_err(
                "time must be a positive number of seconds",
            ))
        }
        (None, Some(t)) => Some(RenderBudget::Time(Duration::from_secs_f64(t))),
        (None, None) => None,
    };
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1"));
    }
    let accel = accel
        .map(str::parse::<AccelBackend>)
        .transpose()
        .map_err(PyValueError::new_err)?;
    let mut defines: Vec<(String, String)> = defines.unwrap_or_default().into_iter().collect();
    defines.sort();
    let scene_name = scene.to_string_lossy().into_owned();
    let options = SceneOptions { lenient, accel };
    let loaded = py
        .detach(|| load(&scene_name, &defines, options))
        .map_err(scene_error)?;
    let mut warnings: Vec<String> = loaded.scene.warnings.clone();
    warnings.extend(loaded.camera_warnings.iter().cloned());
    let camera = &loaded.camera;
    let kind = camera.sampler.kind;
    let requested = requested.unwrap_or(RenderBudget::Spp(camera.sampler.sample_count));
    let budget = settle_budget(requested, kind, |w| warnings.push(w))
        .map_err(|e| PyValueError::new_err(format!("{scene_name}: {e}")))?;
    let mut settings = RenderSettings::new(budget);
    settings.seed = seed;
    let crop = camera.film.crop;
    let pixels = u64::from(crop.width) * u64::from(crop.height);
    // Ctrl-C stops a render between tiles of a pass; smaller passes than the command
    // line's bound that wait (the image does not depend on the passes).
    let cap = (INTERRUPTIBLE_PASS_SAMPLES / pixels.max(1)).max(1) as u32;
    settings.spp_per_pass = settings.pass_size(pixels, None).min(cap);
    let needed = peak_memory_estimate(camera, &settings);
    if let Some(available) = mem_available().filter(|&a| needed > a) {
        let (width, height) = camera.film.image_size();
        return Err(PyMemoryError::new_err(format!(
            "{scene_name}: a {width}×{height} image needs about {} to render, but only {} is \
             available (MemAvailable in /proc/meminfo)",
            Bytes(needed),
            Bytes(available)
        )));
    }
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n);
    }
    let pool = pool
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start the worker threads: {e}")))?;
    let radiance = SceneRadiance {
        scene: &loaded.scene,
        integrator: &loaded.path,
    };
    let rendered = interruptible(py, |cancel| {
        pool.install(|| {
            render_film(camera, &radiance, &settings, cancel, &mut |_| {
                ControlFlow::Continue(())
            })
        })
    })?;
    let image = py.detach(|| rendered.film.develop());
    let info = PyDict::new(py);
    info.set_item("scene", &scene_name)?;
    info.set_item("spp", rendered.spp)?;
    info.set_item("time", rendered.elapsed.as_secs_f64())?;
    info.set_item("seed", seed)?;
    info.set_item("resolution", (camera.film.width, camera.film.height))?;
    let crop_info = PyDict::new(py);
    crop_info.set_item("offset_x", crop.x0)?;
    crop_info.set_item("offset_y", crop.y0)?;
    crop_info.set_item("width", crop.width)?;
    crop_info.set_item("height", crop.height)?;
    info.set_item("crop", crop_info)?;
    info.set_item("integrator", &loaded.integrator_name)?;
    info.set_item("max_depth", loaded.max_depth)?;
    info.set_item("threads", pool.current_num_threads())?;
    info.set_item("accel", loaded.scene.accel_backend().name())?;
    info.set_item("sampler", settings.sampling(kind).kind().name())?;
    if let (RenderBudget::Spp(asked), RenderBudget::Spp(done)) = (requested, budget) {
        if asked != done {
            info.set_item("requested_spp", asked)?;
        }
    }
    info.set_item("warnings", warnings)?;
    Ok((to_array(py, &image), info))
}

/// An image as an `(H, W, 3)` float32 array.
fn to_array<'py>(py: Python<'py>, image: &RgbImage) -> Bound<'py, PyArray3<f32>> {
    let (w, h) = (image.width as usize, image.height as usize);
    let flat: Vec<f32> = image.data.iter().flatten().copied().collect();
    Array3::from_shape_vec((h, w, 3), flat)
        .expect("three channels per pixel")
        .into_pyarray(py)
}

/// An image argument: a path (EXR, HDR, PNG, JPEG) or an `(H, W, 3)` array of linear RGB.
fn image_argument(arg: &Bound<'_, PyAny>, name: &str) -> PyResult<RgbImage> {
    if let Ok(array) = arg.extract::<PyReadonlyArray3<f32>>() {
        return from_array(array.as_array(), name);
    }
    if let Ok(array) = arg.extract::<PyReadonlyArray3<f64>>() {
        return from_array(array.as_array().mapv(|v| v as f32).view(), name);
    }
    if arg
        .cast::<numpy::PyUntypedArray>()
        .is_ok_and(|a| a.ndim() != 3)
    {
        return Err(PyValueError::new_err(format!(
            "{name}: expected an (H, W, 3) array of float32 or float64"
        )));
    }
    let path: PathBuf = arg.extract()?;
    read_rgb(&path).map_err(image_error)
}

/// An `(H, W, 3)` array as an image.
fn from_array(a: numpy::ndarray::ArrayView3<'_, f32>, name: &str) -> PyResult<RgbImage> {
    let &[h, w, c] = a.shape() else {
        unreachable!("a 3D view")
    };
    if c != 3 {
        return Err(PyValueError::new_err(format!(
            "{name}: expected an (H, W, 3) array, got shape ({h}, {w}, {c})"
        )));
    }
    let data = (0..h * w)
        .map(|i| std::array::from_fn(|k| a[[i / w, i % w, k]]))
        .collect();
    Ok(RgbImage {
        width: w as u32,
        height: h as u32,
        data,
    })
}

/// Error metrics of an image against a reference, as ``skeltrace compare`` prints them.
///
/// Parameters
/// ----------
/// image, reference : str, os.PathLike or (H, W, 3) ndarray
///     Image files (EXR, HDR, PNG, JPEG) or arrays of linear RGB, of the same size.
///
/// Returns
/// -------
/// dict
///     ``mse`` (linear), ``relmse`` (relative), and ``srgb8_mse``, the paper's MSE of 8-bit
///     sRGB values (NOTES §8).
///
/// Examples
/// --------
/// >>> import numpy as np, skeltrace
/// >>> a = np.full((2, 2, 3), 0.5, np.float32)
/// >>> skeltrace.compare(a, a)["mse"]
/// 0.0
#[pyfunction]
pub(crate) fn compare<'py>(
    py: Python<'py>,
    image: &Bound<'py, PyAny>,
    reference: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyDict>> {
    let a = image_argument(image, "image")?;
    let b = image_argument(reference, "reference")?;
    if (a.width, a.height) != (b.width, b.height) {
        return Err(PyValueError::new_err(format!(
            "images differ in size: image is {}x{}, reference is {}x{}",
            a.width, a.height, b.width, b.height
        )));
    }
    let size = |e: metrics::SizeMismatch| PyValueError::new_err(e.to_string());
    let out = PyDict::new(py);
    out.set_item("mse", metrics::mse(&a.data, &b.data).map_err(size)?)?;
    out.set_item("relmse", metrics::rel_mse(&a.data, &b.data).map_err(size)?)?;
    out.set_item(
        "srgb8_mse",
        metrics::srgb8_mse(&a.data, &b.data).map_err(size)?,
    )?;
    Ok(out)
}
