//! Volume readers: one module per format, chosen by the file's extension.
//!
//! Every reader parses its header into a [`Layout`] (shape, element type, storage order) and
//! hands over a stream positioned at the voxel data; [`read_volume`] then checks that the
//! pipeline fits in memory *before* allocating the voxels, decodes the values and returns a
//! [`Volume`] whose coordinate `i` is axis `i` of the data (NOTES §6).

mod header;
mod nifti;
mod npy;
mod nrrd;
mod pgm;
mod raw;
mod tiff;
mod vol;

pub(crate) use npy::MAGIC as NPY_MAGIC;

use crate::dtype::{decode, Cut, DecodeError, Dtype};
use crate::Error;
use skeltrace_skel::Volume;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};

/// Which axis varies fastest in the stored data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Order {
    /// x fastest, z slowest: DGtal, PINK, NRRD, NumPy with `fortran_order: True`.
    #[default]
    XFastest,
    /// z fastest, x slowest: NumPy's C order of an array indexed `[x, y, z]`.
    ZFastest,
}

impl std::str::FromStr for Order {
    type Err = String;

    /// `x-fastest` or `z-fastest`, the names of the command line's `--order`.
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "x-fastest" => Ok(Order::XFastest),
            "z-fastest" => Ok(Order::ZFastest),
            _ => Err(format!("{s:?}: expected x-fastest or z-fastest")),
        }
    }
}

/// How to read a headerless raw file: its shape, element type and storage order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RawSpec {
    /// `[X, Y, Z]`.
    pub shape: [usize; 3],
    /// Type and byte order of each value.
    pub dtype: Dtype,
    /// Storage order; `None` means x fastest.
    pub order: Option<Order>,
}

/// Options of [`read_volume`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReadOptions {
    /// Object voxels are those strictly above the threshold; `None` means non-zero.
    pub threshold: Option<f64>,
    /// Read the file as raw data of this shape and type, whatever its extension.
    pub raw: Option<RawSpec>,
    /// Memory the pipeline may use, in bytes; `None` means `MemAvailable` of
    /// `/proc/meminfo` (no check when that cannot be read).
    pub memory_limit: Option<u64>,
}

/// What a header says about the voxel data that follows it.
#[derive(Clone, Copy, Debug)]
struct Layout {
    /// `[X, Y, Z]`, each at least 1.
    shape: [u64; 3],
    dtype: Dtype,
    order: Order,
    /// Whether the data stream is decompressed (its errors are then corrupt data).
    compressed: bool,
}

/// An opened volume file: its layout, the voxel size it records, and a stream positioned
/// at the voxel data.
struct Opened {
    layout: Layout,
    spacing: Option<[f64; 3]>,
    data: Box<dyn Read>,
}

/// A volume read from a file, with the voxel size the file records.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumeFile {
    /// The object voxels.
    pub volume: Volume,
    /// Size of a voxel along x, y, z, when the format records it (NIfTI `pixdim`, TIFF
    /// resolution and ImageJ `spacing`, NRRD `spacings`).
    pub spacing: Option<[f64; 3]>,
}

/// Reads a voxel volume: `.npy`, `.vol` (DGtal), `.pgm` (PINK 3D), `.nrrd`, `.nii` or
/// `.nii.gz` (NIfTI-1), `.tif` or `.tiff` (a multi-page stack, one page per z), or raw
/// data when `options.raw` is given.
///
/// Non-zero values (or values above `options.threshold`) are object voxels. Errors name the
/// file and the problem: unreadable file, bad header, truncated data, non-3D array,
/// unsupported type, NaN, empty volume, or a volume too large for the available memory
/// (refused before the voxel data is allocated).
pub fn read_volume(path: impl AsRef<Path>, options: &ReadOptions) -> Result<Volume, Error> {
    read_volume_file(path, options).map(|file| file.volume)
}

/// [`read_volume`], with the voxel spacing the file records.
pub fn read_volume_file(
    path: impl AsRef<Path>,
    options: &ReadOptions,
) -> Result<VolumeFile, Error> {
    let path = path.as_ref();
    if options.threshold.is_some_and(f64::is_nan) {
        return Err(Error::Option {
            path: path.to_path_buf(),
            option: "threshold",
            message: "NaN is not a threshold".into(),
        });
    }
    let file = File::open(path).map_err(|error| Error::Read {
        path: path.to_path_buf(),
        error,
    })?;
    let input = BufReader::new(file);
    let opened = match (options.raw, extension(path).as_deref()) {
        (Some(spec), _) => raw::open(path, input, spec)?,
        (None, Some("npy")) => npy::open(path, input)?,
        (None, Some("vol")) => vol::open(path, input)?,
        (None, Some("pgm")) => pgm::open(path, input)?,
        (None, Some("nrrd")) => nrrd::open(path, input)?,
        (None, Some("nii")) => nifti::open(path, input, false)?,
        (None, Some("gz")) if is_nii_gz(path) => nifti::open(path, input, true)?,
        (None, Some("tif" | "tiff")) => return tiff::read(path, input, options),
        (None, Some("nhdr")) => {
            return Err(Error::Unsupported {
                path: path.to_path_buf(),
                what: "detached NRRD headers (.nhdr); attach the data in a .nrrd".into(),
            })
        }
        (None, Some("raw")) => {
            return Err(Error::Option {
                path: path.to_path_buf(),
                option: "raw layout",
                message: "raw data needs its shape and type (--shape X,Y,Z --dtype D)".into(),
            })
        }
        (None, _) => {
            return Err(Error::UnknownFormat {
                path: path.to_path_buf(),
            })
        }
    };
    load(path, opened, options)
}

/// Whether `path` ends in `.nii.gz` (any case).
fn is_nii_gz(path: &Path) -> bool {
    path.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.to_ascii_lowercase().ends_with(".nii.gz"))
}

/// The lower-case extension of `path`.
pub(crate) fn extension(path: &Path) -> Option<String> {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
}

/// Checks memory, decodes the data in storage order, and reorders it x-fastest.
fn load(path: &Path, opened: Opened, options: &ReadOptions) -> Result<VolumeFile, Error> {
    let Opened {
        layout,
        spacing,
        mut data,
    } = opened;
    check_memory(path, layout.shape, options.memory_limit)?;
    let shape = layout.shape.map(|n| n as usize);
    let n = shape.iter().product::<usize>();
    let expected = (n * layout.dtype.scalar.size()) as u64;
    let stored = decode(&mut data, layout.dtype, n, Cut::new(options.threshold)).map_err(|e| {
        let path = path.to_path_buf();
        match e {
            DecodeError::Truncated { found } => Error::Truncated {
                path,
                expected,
                found,
            },
            DecodeError::Trailing => Error::TrailingData { path, expected },
            DecodeError::NaN { index } => Error::NaN {
                path,
                voxel: storage_coords(index, shape, layout.order),
            },
            DecodeError::Io(error) if layout.compressed => Error::Decompress { path, error },
            DecodeError::Io(error) => Error::Read { path, error },
        }
    })?;
    let volume = match layout.order {
        Order::XFastest => Volume::new(shape, stored),
        Order::ZFastest => {
            let [_, sy, sz] = shape;
            Volume::from_fn(shape, |x, y, z| stored[z + sz * (y + sy * x)])
        }
    }
    .map_err(|error| Error::Volume {
        path: path.to_path_buf(),
        error,
    })?;
    finish(path, volume, spacing, options)
}

/// Refuses a volume without object voxels.
fn finish(
    path: &Path,
    volume: Volume,
    spacing: Option<[f64; 3]>,
    options: &ReadOptions,
) -> Result<VolumeFile, Error> {
    if volume.count() == 0 {
        return Err(Error::EmptyVolume {
            path: path.to_path_buf(),
            threshold: options.threshold,
        });
    }
    Ok(VolumeFile { volume, spacing })
}

/// Voxel `(x, y, z)` of the value at `index` in storage order.
fn storage_coords(index: usize, [sx, sy, sz]: [usize; 3], order: Order) -> [usize; 3] {
    match order {
        Order::XFastest => [index % sx, (index / sx) % sy, index / (sx * sy)],
        Order::ZFastest => [index / (sy * sz), (index / sz) % sy, index % sz],
    }
}

/// Refuses a volume whose pipeline would not fit in memory, before anything is allocated.
fn check_memory(path: &Path, shape: [u64; 3], limit: Option<u64>) -> Result<(), Error> {
    let (available, limit_source) = match limit {
        Some(l) => (l, "the given memory limit"),
        None => match mem_available() {
            Some(m) => (m, "MemAvailable in /proc/meminfo"),
            None => return Ok(()),
        },
    };
    // The pipeline's own estimate, plus the volume it works on (one byte per voxel).
    let voxels = shape.iter().fold(1u64, |a, &n| a.saturating_mul(n));
    let needed = peak_memory_estimate(shape).saturating_add(voxels);
    if needed > available {
        return Err(Error::TooLarge {
            path: path.to_path_buf(),
            shape,
            needed_bytes: needed,
            available_bytes: available,
            limit_source,
        });
    }
    Ok(())
}

/// [`skeltrace_skel::peak_memory_estimate`] for a header's shape; `u64::MAX` for grids so
/// large that the estimate's arithmetic could overflow (they could never fit anyway).
fn peak_memory_estimate(shape: [u64; 3]) -> u64 {
    // Below 2^57 grid points the estimate (a few tens of bytes per point) fits in a u64.
    const MAX_POINTS: u64 = 1 << 57;
    let points = shape
        .iter()
        .try_fold(1u64, |a, &n| a.checked_mul(n.checked_add(3)?));
    match points {
        Some(p) if p <= MAX_POINTS => {
            skeltrace_skel::peak_memory_estimate(shape.map(|n| n as usize))
        }
        _ => u64::MAX,
    }
}

/// `MemAvailable` of `/proc/meminfo`, in bytes: the memory limit [`read_volume`] applies
/// by default; `None` where it cannot be read.
pub fn mem_available() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024)
}

/// A header error for `path`.
fn header_error(path: &Path, field: impl Into<String>, message: impl Into<String>) -> Error {
    Error::Header {
        path: PathBuf::from(path),
        field: field.into(),
        message: message.into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn storage_coords_inverts_the_linear_index(sx in 1usize..6, sy in 1usize..6, sz in 1usize..6, seed: usize) {
            let index = seed % (sx * sy * sz);
            let [x, y, z] = storage_coords(index, [sx, sy, sz], Order::XFastest);
            prop_assert_eq!(x + sx * (y + sy * z), index);
            let [x, y, z] = storage_coords(index, [sx, sy, sz], Order::ZFastest);
            prop_assert_eq!(z + sz * (y + sy * x), index);
            prop_assert!(x < sx && y < sy && z < sz);
        }
    }

    #[test]
    fn mem_available_is_read_on_linux() {
        let m = mem_available().expect("/proc/meminfo has MemAvailable");
        assert!(m > 1 << 20, "MemAvailable {m} bytes");
    }
}
