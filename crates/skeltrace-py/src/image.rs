//! `render` (a Mitsuba 3 scene, as `skeltrace render`, plain or skeleton-guided: the methods
//! of [`skeltrace_guide::methods`]) and `compare` (as `skeltrace compare`).

use crate::errors::{image_error, scene_error};
use crate::interruptible;
use numpy::ndarray::Array3;
use numpy::{IntoPyArray, PyArray3, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::{PyMemoryError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use skeltrace_guide::methods::{self, MethodOptions, VOXELS};
use skeltrace_io::{mem_available, Bytes};
use skeltrace_render::accel::AccelBackend;
use skeltrace_render::image_io::{read_rgb, RgbImage};
use skeltrace_render::integrators::GuidingSettings;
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
/// guiding : {"none", "skeleton"}, optional
///     Direction sampling, as ``--guiding``: ``"none"`` (the default: BSDF sampling with
///     next-event estimation and MIS, as Mitsuba's ``path``) or ``"skeleton"``: at each
///     bounce off a non-delta surface, a lobe toward the importance point of the nearest node
///     of the skeleton of the scene's void, mixed with BSDF sampling (paper Sec. 5; unbiased).
///     A scene that cannot be guided (no light, a camera shut away from every light, a grid
///     too coarse for the camera's room, no shape) renders plain path tracing, with a warning.
/// guide_prob : float, optional
///     Probability ``c`` of sampling the guiding lobe instead of the BSDF, in [0, 1)
///     (default 0.25), as ``--guide-prob``.
/// skeleton_strength : float, optional
///     Exponent ``s`` of the guiding lobe ``(s+1)/2π cos^s``, finite and >= 0 (default 8):
///     larger is narrower, as ``--skeleton-strength``.
/// voxels : int, optional
///     Voxels along the scene's longest side for the void's skeleton, 2 to 2048 (default:
///     128, fewer when the grid would exceed 2**19 voxels), as ``--voxels``.
/// cache : bool, optional
///     Load the skeleton guide from the guide cache and store it there (default), as the
///     command line does (``$SKELTRACE_CACHE_DIR``, else ``$XDG_CACHE_HOME/skeltrace/guide``,
///     else ``~/.cache/skeltrace/guide``); ``False`` is ``--no-cache``.
///
/// Returns
/// -------
/// image : (H, W, 3) ndarray of float32
///     Linear RGB, row 0 at the top.
/// info : dict
///     What the command line's sidecar JSON records: ``spp``, ``time`` (the preprocessing
///     included), ``preprocessing_time``, ``guiding``, ``seed``, ``resolution``, ``crop``,
///     ``integrator``, ``max_depth``, ``threads``, ``accel``, ``sampler``, ``requested_spp``
///     (when rounded) and ``warnings`` (what the command line prints as warnings: the
///     scene's, the sampler's and the guide's). ``guiding`` is the sidecar's: ``method``,
///     and for ``"skeleton"`` the settings, the grid, the skeleton's ``nodes``, ``edges``,
///     ``guided_nodes`` and ``light_nodes``, ``preprocessing_s`` with ``timings_s``, and
///     ``cache`` (``"hit"``, ``"miss"`` or ``"off"``) with ``cache_file``; after a fallback,
///     ``method`` is ``"none"``, with ``requested`` and ``fallback_reason``.
///
/// Raises
/// ------
/// ValueError
///     For a scene with an error (located: file, line, plugin) or a bad option (the message
///     names the parameter).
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
/// >>> image, info = skeltrace.render("corridor", spp=1, defines={"res": "8"},
/// ...                                guiding="skeleton", voxels=40, cache=False)
/// >>> info["guiding"]["method"], info["guiding"]["sampling"], info["guiding"]["cache"]
/// ('skeleton', 'mixture', 'off')
#[pyfunction]
#[pyo3(signature = (
    scene, *, spp = None, time = None, seed = 0, threads = None, defines = None, accel = None,
    lenient = false, guiding = "none", guide_prob = None, skeleton_strength = None,
    voxels = None, cache = true
))]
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
    guiding: &str,
    guide_prob: Option<f32>,
    skeleton_strength: Option<f32>,
    voxels: Option<i64>,
    cache: bool,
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
    let method_options = method_options(guiding, guide_prob, skeleton_strength, voxels, cache)?;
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
    // The method's preprocessing (the skeleton guide) counts in a time budget and in
    // `time`, as on the command line.
    let prepared = py
        .detach(|| {
            pool.install(|| {
                methods::build(
                    guiding,
                    &loaded.scene,
                    camera,
                    &loaded.path,
                    &method_options,
                )
            })
        })
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    warnings.extend(prepared.warnings.iter().cloned());
    if let RenderBudget::Time(t) = &mut settings.budget {
        *t = t.saturating_sub(prepared.seconds);
    }
    let radiance = SceneRadiance {
        scene: &loaded.scene,
        integrator: prepared.integrator.as_ref(),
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
    let preprocessing = prepared.seconds.as_secs_f64();
    info.set_item("time", rendered.elapsed.as_secs_f64() + preprocessing)?;
    info.set_item("preprocessing_time", preprocessing)?;
    info.set_item("guiding", json_object(py, &prepared.facts)?)?;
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

/// The [`MethodOptions`] of `render`'s guiding arguments (`None`: the library's defaults),
/// checked before anything is loaded, with the command line's messages prefixed by the
/// parameter at fault.
fn method_options(
    guiding: &str,
    guide_prob: Option<f32>,
    skeleton_strength: Option<f32>,
    voxels: Option<i64>,
    cache: bool,
) -> PyResult<MethodOptions> {
    methods::check(guiding).map_err(|e| PyValueError::new_err(format!("guiding: {e}")))?;
    let defaults = GuidingSettings::default();
    let settings = GuidingSettings {
        guide_prob: guide_prob.unwrap_or(defaults.guide_prob),
        exponent: skeleton_strength.unwrap_or(defaults.exponent),
    };
    // Each setting beside the other's default, so that the error names the one at fault.
    let alone = [
        ("guide_prob", settings.guide_prob, defaults.exponent),
        ("skeleton_strength", defaults.guide_prob, settings.exponent),
    ];
    for (name, guide_prob, exponent) in alone {
        GuidingSettings {
            guide_prob,
            exponent,
        }
        .validate()
        .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))?;
    }
    let voxels = voxels
        .map(|n| {
            usize::try_from(n)
                .ok()
                .filter(|n| VOXELS.contains(n))
                .ok_or_else(|| {
                    PyValueError::new_err(format!(
                        "voxels must be between {} and {}, found {n}",
                        VOXELS.start(),
                        VOXELS.end()
                    ))
                })
        })
        .transpose()?;
    Ok(MethodOptions {
        guiding: settings,
        voxels,
        use_cache: cache,
    })
}

/// A JSON object (a method's facts) as the dict `json.loads` would give.
fn json_object<'py>(
    py: Python<'py>,
    map: &serde_json::Map<String, serde_json::Value>,
) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for (key, value) in map {
        dict.set_item(key, json_value(py, value)?)?;
    }
    Ok(dict)
}

/// A JSON value as the object `json.loads` would give (integers stay integers).
fn json_value<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match value {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => n.as_f64().into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            let items = items
                .iter()
                .map(|v| json_value(py, v))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Object(map) => json_object(py, map)?.into_any(),
    })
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
