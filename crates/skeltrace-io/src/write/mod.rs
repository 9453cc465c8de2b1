//! Skeleton writers, chosen by the output file's extension: `.json`, `.obj`, `.ply`, `.vtk`,
//! `.swc`, `.npy` and `.png` (a picture); and [`write_volume_npy`] for test volumes.
//!
//! Every writer writes to a temporary file in the destination's directory and renames it
//! into place, so that an error never leaves a partial file behind.

mod json;
mod mesh;
mod npy;
mod preview;
mod swc;

pub use npy::{skeleton_voxels, write_volume_npy};

use crate::Error;
use skeltrace_skel::graph::SkeletonGraph;
use skeltrace_skel::Volume;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A skeleton and what is known about it: everything a skeleton file records.
#[derive(Clone, Copy, Debug)]
pub struct SkeletonRecord<'a> {
    /// The skeleton's faces, as a graph (NOTES §6).
    pub graph: &'a SkeletonGraph,
    /// The variant of Alg. 2 that produced it (`paper` or `one-pass`).
    pub variant: &'a str,
    /// Number of connected components (Betti number b0).
    pub components: usize,
    /// Number of independent cycles (Betti number b1).
    pub cycles: usize,
    /// Mean decenterness DC^cc of the skeleton's edges (Sec. 4.2); NaN (JSON `null`) when
    /// undefined.
    pub mean_decenterness: f64,
    /// Named durations of the pipeline's steps, in seconds.
    pub timings: &'a [(&'a str, f64)],
    /// Size of a voxel along x, y, z: the polygonal formats and SWC write voxel-corner
    /// coordinates times it; JSON records it beside the corner coordinates.
    pub spacing: [f64; 3],
    /// The input volume, whose projections the `.png` preview draws under the skeleton
    /// (the skeleton alone without it).
    pub volume: Option<&'a Volume>,
}

/// Writes a skeleton, in the format named by the extension of `path`:
///
/// - `.json`: the `skeltrace-skeleton` schema, version 1 (below);
/// - `.obj`: `v` lines, `l` lines (1-based), squares as `f` quads;
/// - `.ply`: ASCII, `vertex`, `edge` and `face` elements;
/// - `.vtk`: legacy ASCII `POLYDATA` with `POINTS`, `LINES` and `POLYGONS`;
/// - `.swc`: the neuron-morphology format, one line per node with its parent, cycles cut
///   by repeating a node (see below);
/// - `.npy`: a `uint8` volume of the input's shape (C order of axes x, y, z), 1 in every
///   voxel whose closed cube contains a face of the skeleton, 0 elsewhere;
/// - `.png`: a picture, three orthographic views of the edges and squares over the
///   projections of the record's volume, each view naming its axes.
///
/// The JSON object has the keys `format` (`"skeltrace-skeleton"`), `version` (1), `shape`,
/// `spacing` (`[sx, sy, sz]`, the size of a voxel; added after the first release),
/// `vertices` (`[x, y, z]` corner coordinates, integers: times `spacing` for positions), `edges` (`[i, j]` vertex indices), `squares`
/// (`[x, y, z, axis]`: lowest corner and normal axis), `cubes`, `components`, `cycles`,
/// `variant`, `timings_s` (step name to seconds) and `stats` (`endpoints`, `junctions`,
/// `branches`, `squares`, `mean_decenterness`, from [`SkeletonGraph::endpoints`],
/// [`SkeletonGraph::junctions`] and [`SkeletonGraph::branches`]). New versions only add keys.
pub fn write_skeleton(path: impl AsRef<Path>, record: &SkeletonRecord) -> Result<(), Error> {
    let path = path.as_ref();
    let writer: fn(&mut dyn Write, &SkeletonRecord) -> std::io::Result<()> =
        match SkeletonFormat::from_path(path)? {
            SkeletonFormat::Json => json::write,
            SkeletonFormat::Obj => mesh::write_obj,
            SkeletonFormat::Ply => mesh::write_ply,
            SkeletonFormat::Vtk => mesh::write_vtk,
            SkeletonFormat::Swc => swc::write,
            SkeletonFormat::Npy => npy::write_skeleton_voxels,
            SkeletonFormat::Png => preview::write_png,
        };
    write_atomically(path, |out| writer(out, record))
}

/// The skeleton file formats of [`write_skeleton`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SkeletonFormat {
    /// `.json`, the `skeltrace-skeleton` schema.
    Json,
    /// `.obj`, Wavefront OBJ.
    Obj,
    /// `.ply`, ASCII PLY.
    Ply,
    /// `.vtk`, legacy VTK `POLYDATA`.
    Vtk,
    /// `.swc`, the neuron-morphology format.
    Swc,
    /// `.npy`, a voxel volume.
    Npy,
    /// `.png`, a picture: three orthographic views.
    Png,
}

impl SkeletonFormat {
    /// The format named by the extension of `path` (case-insensitive), so that a caller can
    /// refuse a bad output name before computing anything.
    pub fn from_path(path: &Path) -> Result<Self, Error> {
        Ok(match crate::read::extension(path).as_deref() {
            Some("json") => Self::Json,
            Some("obj") => Self::Obj,
            Some("ply") => Self::Ply,
            Some("vtk") => Self::Vtk,
            Some("swc") => Self::Swc,
            Some("npy") => Self::Npy,
            Some("png") => Self::Png,
            _ => {
                return Err(Error::UnknownSkeletonFormat {
                    path: path.to_path_buf(),
                })
            }
        })
    }
}

/// Runs `write` on a temporary file beside `path`, then renames it to `path`; on any error
/// the temporary file is removed and `path` is left as it was.
pub(crate) fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), Error> {
    let error = |error| Error::Write {
        path: path.to_path_buf(),
        error,
    };
    let temp = temporary_path(path);
    let result = File::create_new(&temp).and_then(|file| {
        let mut out = BufWriter::new(file);
        write(&mut out)?;
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        std::fs::rename(&temp, path)
    });
    result.map_err(|e| {
        // The temporary file may not exist (creation failed): nothing to report then.
        let _ = std::fs::remove_file(&temp);
        error(e)
    })
}

/// `.<name>.<pid>-<n>.tmp` in the directory of `path`, unique within the process.
fn temporary_path(path: &Path) -> PathBuf {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{name}.{}-{n}.tmp", std::process::id()))
}
