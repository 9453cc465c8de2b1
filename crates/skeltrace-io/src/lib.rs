//! Voxel volume readers and skeleton writers for skeltrace.
//!
//! Readers ([`read_volume`]) turn NumPy `.npy`, DGtal `.vol`, PINK 3D `.pgm`, NRRD `.nrrd`
//! and raw files into a [`skeltrace_skel::Volume`], the input S of the paper's pipeline
//! (Chaussard et al., DGCI 2013, Sec. 2). Coordinate `i` of a voxel is axis `i` of the
//! data; for formats stored x-fastest, x is the first coordinate (NOTES §6).
//!
//! Writers ([`write_skeleton`]) record a skeleton as JSON (a stable schema other tools
//! read), OBJ, PLY, VTK or a voxel `.npy`, always through a temporary file renamed into
//! place.
//!
//! ```no_run
//! use skeltrace_io::{read_volume, ReadOptions};
//! let volume = read_volume("bunny-64.vol", &ReadOptions::default())?;
//! println!("{:?}", volume.shape());
//! # Ok::<(), skeltrace_io::Error>(())
//! ```
#![deny(missing_docs)]

mod dtype;
mod error;
mod read;
mod write;

pub use dtype::{Dtype, Endian, Scalar};
pub use error::Error;
pub use read::{mem_available, read_volume, Order, RawSpec, ReadOptions};
pub use write::{write_skeleton, write_volume_npy, SkeletonFormat, SkeletonRecord};
