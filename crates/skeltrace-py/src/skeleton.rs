//! `skeletonize` (CurvilinearSkeleton, paper Alg. 2) and the `Skeleton` it returns.

use crate::errors::{io_error, skel_error};
use crate::interruptible;
use numpy::ndarray::{Array2, Array3, ShapeBuilder};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArray3};
use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use skeltrace_io::SkeletonRecord;
use skeltrace_skel::graph::SkeletonGraph;
use skeltrace_skel::{Betti, Progress, SkeletonOptions, Variant, Volume};
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};

/// The curvilinear skeleton of a 3D volume (Chaussard et al., DGCI 2013, Alg. 2).
///
/// Parameters
/// ----------
/// volume : (X, Y, Z) array_like of bool, int or float
///     The object S: voxels that are non-zero, or above `threshold`. Axis i is coordinate i.
///     Any memory layout (C or Fortran order, strided views) is read in place.
/// variant : str, optional
///     The form of Alg. 2, one of `skeltrace.VARIANTS`: ``"pruned"`` (the default: the
///     authors' one-pass filter without its spurs), ``"one-pass"`` (the authors' code) or
///     ``"paper"`` (as printed).
/// threshold : float, optional
///     Object voxels are those strictly above it (default: non-zero).
/// threads : int, optional
///     Worker threads (default: all cores).
/// spacing : (float, float, float), optional
///     Size of a voxel along x, y, z, for the skeleton's coordinates (default: 1, 1, 1).
///
/// Returns
/// -------
/// Skeleton
///     A thin subcomplex of the volume's cubical complex with its topology (components and
///     cycles), read as a graph.
///
/// Raises
/// ------
/// ValueError
///     For a volume that is not 3D, has no object voxel, holds NaN, or for a bad option.
/// MemoryError
///     For a volume whose skeletonization would not fit in the available memory.
/// KeyboardInterrupt
///     On Ctrl-C, which stops the computation.
///
/// Examples
/// --------
/// >>> import numpy as np, skeltrace
/// >>> tube = np.zeros((22, 7, 7), bool); tube[1:21, 1:6, 1:6] = True
/// >>> s = skeltrace.skeletonize(tube)
/// >>> s.components, s.cycles, s.stats["endpoints"]
/// (1, 0, 2)
#[pyfunction]
#[pyo3(signature = (volume, *, variant = None, threshold = None, threads = None, spacing = None))]
pub(crate) fn skeletonize(
    py: Python<'_>,
    volume: &Bound<'_, PyAny>,
    variant: Option<&str>,
    threshold: Option<f64>,
    threads: Option<usize>,
    spacing: Option<[f64; 3]>,
) -> PyResult<Skeleton> {
    let variant = match variant {
        None => Variant::default(),
        Some(name) => name
            .parse::<Variant>()
            .map_err(|e| PyValueError::new_err(e.to_string()))?,
    };
    let spacing = crate::volume::spacing(spacing)?;
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads must be at least 1"));
    }
    let volume = crate::volume::from_array(py, volume, threshold)?;
    let memory_limit = skeltrace_io::mem_available();
    let result = interruptible(py, |cancel| {
        stoppable(cancel, |progress| {
            let options = SkeletonOptions {
                variant,
                threads,
                progress: Some(progress),
                memory_limit,
            };
            skeltrace_skel::curvilinear_skeleton(&volume, &options)
        })
    })?;
    let skeleton = match result {
        Some(result) => result.map_err(|e| skel_error(e, "cannot skeletonize"))?,
        // Only a pending signal stops a run, and it raised above.
        None => return Err(PyKeyboardInterrupt::new_err("skeletonize was stopped")),
    };
    Ok(Skeleton {
        graph: skeleton.graph(),
        variant: skeleton.variant,
        betti: skeleton.betti,
        mean_decenterness: skeleton.mean_decenterness,
        timings: skeleton.timings,
        spacing,
    })
}

/// Why a stoppable run unwound: its cancel flag was set.
struct Stopped;

/// Runs `job` with a progress callback that stops it once `cancel` is set: `None` then.
///
/// The skeleton library reports progress at every stage and after every layer of a
/// collapse but has no way to be cancelled, so the callback unwinds out of the pipeline
/// with [`resume_unwind`] (which, unlike a panic, prints nothing); everything the run
/// allocated is dropped on the way. The stop comes at the next report: within a stage of
/// the maps, or a layer of the collapse.
pub(crate) fn stoppable<T>(
    cancel: &AtomicBool,
    job: impl FnOnce(&(dyn Fn(Progress) + Sync)) -> T,
) -> Option<T> {
    let check = |_: Progress| {
        if cancel.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Stopped));
        }
    };
    match catch_unwind(AssertUnwindSafe(|| job(&check))) {
        Ok(value) => Some(value),
        Err(payload) if payload.is::<Stopped>() => None,
        Err(payload) => resume_unwind(payload),
    }
}

/// A curvilinear skeleton, read as a graph (NOTES §6).
///
/// Attributes
/// ----------
/// vertices : (N, 3) ndarray of float64
///     Vertex positions: voxel-corner coordinates (voxel (x, y, z) spans [x, x+1] × ...)
///     times the spacing.
/// edges : (M, 2) ndarray of int64
///     Vertex indices of each edge.
/// squares : (K, 4) ndarray of int64
///     Squares left in the skeleton (rare): lowest corner (x, y, z) and normal axis.
/// branches : list of ndarray of int64
///     Vertex indices of each branch: a path between two vertices of degree other than 2,
///     or a closed loop.
/// components : int
///     Connected components (Betti number b0), those of the input.
/// cycles : int
///     Independent cycles (Betti number b1), those of the input.
/// stats : dict
///     Counts (``vertices``, ``edges``, ``squares``, ``cubes``, ``endpoints``,
///     ``junctions``, ``branches``) and ``mean_decenterness``, the mean DC over the
///     skeleton's vertices (0 = on the medial axis).
/// timings : dict
///     Seconds spent in each stage of the pipeline, in order.
/// shape : (int, int, int)
///     Shape of the input volume.
/// spacing : (float, float, float)
///     Voxel size used for `vertices`.
/// variant : str
///     The variant of Alg. 2 that produced it.
#[pyclass(module = "skeltrace", frozen)]
pub(crate) struct Skeleton {
    graph: SkeletonGraph,
    variant: Variant,
    betti: Betti,
    mean_decenterness: f64,
    timings: Vec<(&'static str, f64)>,
    spacing: [f64; 3],
}

#[pymethods]
impl Skeleton {
    #[getter]
    fn vertices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = self.spacing;
        let n = self.graph.vertices.len();
        Array2::from_shape_fn((n, 3), |(i, t)| f64::from(self.graph.vertices[i][t]) * s[t])
            .into_pyarray(py)
    }

    #[getter]
    fn edges<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let e = &self.graph.edges;
        Array2::from_shape_fn((e.len(), 2), |(i, k)| i64::from(e[i][k])).into_pyarray(py)
    }

    #[getter]
    fn squares<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<i64>> {
        let q = &self.graph.squares;
        Array2::from_shape_fn((q.len(), 4), |(i, k)| match k {
            3 => i64::from(q[i].1),
            t => i64::from(q[i].0[t]),
        })
        .into_pyarray(py)
    }

    #[getter]
    fn branches<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let arrays = self.graph.branches().into_iter().map(|b| {
            let v: Vec<i64> = b.vertices.into_iter().map(i64::from).collect();
            PyArray1::from_vec(py, v)
        });
        PyList::new(py, arrays)
    }

    #[getter]
    fn components(&self) -> usize {
        self.betti.components
    }

    #[getter]
    fn cycles(&self) -> usize {
        self.betti.cycles
    }

    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let g = &self.graph;
        let stats = PyDict::new(py);
        stats.set_item("vertices", g.vertices.len())?;
        stats.set_item("edges", g.edges.len())?;
        stats.set_item("squares", g.squares.len())?;
        stats.set_item("cubes", g.cubes)?;
        stats.set_item("endpoints", g.endpoints().len())?;
        stats.set_item("junctions", g.junctions().len())?;
        stats.set_item("branches", g.branches().len())?;
        stats.set_item("mean_decenterness", self.mean_decenterness)?;
        Ok(stats)
    }

    #[getter]
    fn timings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let timings = PyDict::new(py);
        for (stage, seconds) in &self.timings {
            timings.set_item(stage, seconds)?;
        }
        Ok(timings)
    }

    #[getter]
    fn shape(&self) -> (usize, usize, usize) {
        let [x, y, z] = self.graph.shape;
        (x, y, z)
    }

    #[getter]
    fn spacing(&self) -> (f64, f64, f64) {
        let [x, y, z] = self.spacing;
        (x, y, z)
    }

    #[getter]
    fn variant(&self) -> &'static str {
        self.variant.name()
    }

    /// The skeleton as voxels, as the command line's ``.npy`` output.
    ///
    /// Returns
    /// -------
    /// (X, Y, Z) ndarray of uint8
    ///     1 in every voxel whose closed cube contains a face of the skeleton, 0 elsewhere.
    fn to_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<u8>> {
        let [sx, sy, sz] = self.graph.shape;
        let marked = py.detach(|| skeltrace_io::skeleton_voxels(&self.graph));
        let data = marked.into_iter().map(u8::from).collect();
        Array3::from_shape_vec((sx, sy, sz).f(), data)
            .expect("one value per voxel")
            .into_pyarray(py)
    }

    /// The skeleton as a `networkx.Graph` (networkx must be installed).
    ///
    /// Nodes are the vertex indices, with their position (times the spacing) as attribute
    /// ``pos``; edges are the skeleton's edges. The graph's attributes hold ``shape``,
    /// ``spacing`` and ``variant``. Its cycle basis has `cycles` cycles.
    fn to_networkx<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let networkx = py.import("networkx")?;
        let graph = networkx.call_method0("Graph")?;
        let attrs = graph.getattr("graph")?;
        attrs.set_item("shape", self.shape())?;
        attrs.set_item("spacing", self.spacing())?;
        attrs.set_item("variant", self.variant())?;
        let s = self.spacing;
        let nodes = PyList::empty(py);
        for (i, v) in self.graph.vertices.iter().enumerate() {
            let pos = (0..3).map(|t| f64::from(v[t]) * s[t]).collect::<Vec<_>>();
            let data = PyDict::new(py);
            data.set_item("pos", pyo3::types::PyTuple::new(py, pos)?)?;
            nodes.append((i, data))?;
        }
        graph.call_method1("add_nodes_from", (nodes,))?;
        let edges: Vec<(u32, u32)> = self.graph.edges.iter().map(|&[a, b]| (a, b)).collect();
        graph.call_method1("add_edges_from", (edges,))?;
        Ok(graph)
    }

    /// Writes the skeleton in the format of `path`'s extension, as the command line does.
    ///
    /// Parameters
    /// ----------
    /// path : str or os.PathLike
    ///     ``.json``, ``.obj``, ``.ply``, ``.vtk``, ``.swc``, ``.npy`` (voxels) or ``.png``
    ///     (three views over the object's projection, when the volume is given).
    /// volume : array_like, optional
    ///     The input volume, for the ``.png`` preview's grey projection.
    ///
    /// Raises
    /// ------
    /// ValueError
    ///     For an unknown extension.
    /// OSError
    ///     When the file cannot be written (nothing is left behind).
    #[pyo3(signature = (path, volume = None))]
    fn save(
        &self,
        py: Python<'_>,
        path: PathBuf,
        volume: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let volume: Option<Volume> = match volume {
            Some(v) => Some(crate::volume::from_array(py, v, None)?),
            None => None,
        };
        let record = SkeletonRecord {
            graph: &self.graph,
            variant: self.variant.name(),
            components: self.betti.components,
            cycles: self.betti.cycles,
            mean_decenterness: self.mean_decenterness,
            timings: &self.timings,
            spacing: self.spacing,
            volume: volume.as_ref(),
        };
        py.detach(|| skeltrace_io::write_skeleton(&path, &record))
            .map_err(io_error)
    }

    fn __repr__(&self) -> String {
        let [x, y, z] = self.graph.shape;
        format!(
            "<skeltrace.Skeleton of a {x}×{y}×{z} volume: {} vertices, {} edges, {} squares, \
             {} components, {} cycles ({} variant)>",
            self.graph.vertices.len(),
            self.graph.edges.len(),
            self.graph.squares.len(),
            self.betti.components,
            self.betti.cycles,
            self.variant
        )
    }
}
