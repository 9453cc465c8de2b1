//! The skeleton library's error type.

/// Everything that can go wrong in the skeleton library.
#[derive(Debug, thiserror::Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// A grid shape with a zero or overflowing dimension.
    #[error("invalid volume shape {shape:?}: {reason}")]
    InvalidShape {
        /// The shape that was given.
        shape: [usize; 3],
        /// Why it was refused.
        reason: &'static str,
    },
    /// Voxel data whose length does not match the shape.
    #[error("voxel data has {got} values, expected {expected} for the shape")]
    DataLength {
        /// `X·Y·Z`.
        expected: usize,
        /// The length that was given.
        got: usize,
    },
    /// A volume with no object voxel: there is nothing to skeletonize.
    #[error("the volume has no object voxel")]
    EmptyVolume,
    /// A volume whose pipeline would need more memory than allowed.
    #[error("the volume {shape:?} needs about {needed_bytes} bytes, more than the limit of {limit_bytes} bytes")]
    TooLarge {
        /// The grid shape.
        shape: [usize; 3],
        /// Estimated peak memory of the pipeline.
        needed_bytes: u64,
        /// The limit in force.
        limit_bytes: u64,
    },
    /// The worker thread pool requested could not be built.
    #[error("cannot build a pool of worker threads: {0}")]
    ThreadPool(String),
}
