//! The I/O crate's error type: every variant names the file it is about.

use std::path::PathBuf;

/// Everything that can go wrong while reading a volume or writing a skeleton.
///
/// Each variant carries the path of the file concerned; `Display` is one line of the form
/// `<path>: <problem>`, suitable for a command-line error message. Underlying errors are
/// part of that line, not a `source()` chain, so that chain printers do not repeat them.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The file does not exist or cannot be opened or read.
    #[error("{}: cannot read: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
    /// The file's extension names no supported format.
    #[error("{}: unknown volume format (expected .npy, .vol, .pgm, .nrrd, .nii, .nii.gz, .tif, .tiff, or --shape/--dtype for raw data)", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
    },
    /// The output file's extension names no supported skeleton format.
    #[error("{}: unknown skeleton format (expected .json, .obj, .ply, .vtk, .swc, .npy or .png)", path.display())]
    UnknownSkeletonFormat {
        /// The file.
        path: PathBuf,
    },
    /// A header is malformed: `field` names the field or line, `message` what was expected.
    #[error("{}: bad header: {field}: {message}", path.display())]
    Header {
        /// The file.
        path: PathBuf,
        /// The header field or line at fault.
        field: String,
        /// What was found and what was expected.
        message: String,
    },
    /// A feature of the format that skeltrace does not read (e.g. a detached NRRD data file).
    #[error("{}: not supported: {what}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// The feature.
        what: String,
    },
    /// An element type that the reader does not handle.
    #[error("{}: unsupported data type {dtype:?} (supported: bool, int8/16/32/64, uint8/16/32/64, float32/64)", path.display())]
    UnsupportedDtype {
        /// The file.
        path: PathBuf,
        /// The data type as written in the file.
        dtype: String,
    },
    /// An array that is not three-dimensional.
    #[error("{}: the array has shape {shape:?} ({} dimensions), expected a 3D volume", path.display(), shape.len())]
    NotThreeD {
        /// The file.
        path: PathBuf,
        /// The array's shape as stored.
        shape: Vec<u64>,
    },
    /// The data ends before the `X·Y·Z` values the header announces.
    #[error("{}: truncated data: expected {expected} bytes, found {found}", path.display())]
    Truncated {
        /// The file.
        path: PathBuf,
        /// Bytes of voxel data the header announces (after decompression).
        expected: u64,
        /// Bytes actually present.
        found: u64,
    },
    /// More data follows the `X·Y·Z` values the header announces (wrong shape or type?).
    #[error("{}: data continues past the {expected} bytes expected for the shape and type", path.display())]
    TrailingData {
        /// The file.
        path: PathBuf,
        /// Bytes of voxel data the header announces.
        expected: u64,
    },
    /// Compressed data that cannot be decompressed.
    #[error("{}: corrupt compressed data: {error}", path.display())]
    Decompress {
        /// The file.
        path: PathBuf,
        /// The decoder's error.
        error: std::io::Error,
    },
    /// A NaN in floating-point voxel data: it is neither object nor background.
    #[error("{}: NaN at voxel ({}, {}, {})", path.display(), voxel[0], voxel[1], voxel[2])]
    NaN {
        /// The file.
        path: PathBuf,
        /// Coordinates `(x, y, z)` of the first NaN in storage order.
        voxel: [usize; 3],
    },
    /// A volume with no object voxel: there is nothing to skeletonize.
    #[error("{}: the volume has no object voxel{}", path.display(), match threshold {
        Some(t) => format!(" (no value above the threshold {t})"),
        None => " (every value is zero)".to_string(),
    })]
    EmptyVolume {
        /// The file.
        path: PathBuf,
        /// The threshold in force, if any.
        threshold: Option<f64>,
    },
    /// A volume whose skeletonization would need more memory than is available.
    ///
    /// Raised before the voxel data is allocated.
    #[error("{}: the volume {}×{}×{} needs about {} to skeletonize, but only {} is available ({limit_source})",
        path.display(), shape[0], shape[1], shape[2], Bytes(*needed_bytes), Bytes(*available_bytes))]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The grid shape `[X, Y, Z]`.
        shape: [u64; 3],
        /// Estimated peak memory of the pipeline.
        needed_bytes: u64,
        /// The memory available or allowed.
        available_bytes: u64,
        /// Where the limit comes from (`MemAvailable in /proc/meminfo` or the given limit).
        limit_source: &'static str,
    },
    /// An invalid reading option (threshold, raw shape or type), named by `option`.
    #[error("{}: invalid {option}: {message}", path.display())]
    Option {
        /// The file being read.
        path: PathBuf,
        /// The option at fault.
        option: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// The volume library refused the data (shape or length).
    #[error("{}: {error}", path.display())]
    Volume {
        /// The file.
        path: PathBuf,
        /// The volume library's error.
        error: skeltrace_skel::Error,
    },
    /// The output file cannot be written; nothing is left behind.
    #[error("{}: cannot write: {error}", path.display())]
    Write {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
}

/// A byte count displayed with a binary unit, e.g. `1.5 GiB (1610612736 bytes)`.
pub struct Bytes(pub u64);

impl std::fmt::Display for Bytes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const UNITS: [&str; 5] = ["bytes", "KiB", "MiB", "GiB", "TiB"];
        let mut value = self.0 as f64;
        let mut unit = 0;
        while value >= 1024.0 && unit + 1 < UNITS.len() {
            value /= 1024.0;
            unit += 1;
        }
        if unit == 0 {
            write!(f, "{} bytes", self.0)
        } else {
            write!(f, "{value:.1} {} ({} bytes)", UNITS[unit], self.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn byte_counts_use_binary_units() {
        assert_eq!(Bytes(512).to_string(), "512 bytes");
        assert_eq!(Bytes(1536).to_string(), "1.5 KiB (1536 bytes)");
        assert_eq!(Bytes(3 << 30).to_string(), "3.0 GiB (3221225472 bytes)");
    }
}
