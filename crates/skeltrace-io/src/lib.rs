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
//! ```
//! use skeltrace_io::{read_volume, write_skeleton, write_volume_npy, ReadOptions, SkeletonRecord};
//! use skeltrace_skel::{graph::SkeletonGraph, CubicalComplex, Volume};
//!
//! // A volume round trip through `.npy`.
//! let dir = std::env::temp_dir().join(format!("skeltrace-io-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! let volume = Volume::from_fn([4, 3, 2], |x, y, _| x == y)?;
//! write_volume_npy(dir.join("v.npy"), &volume)?;
//! assert_eq!(read_volume(dir.join("v.npy"), &ReadOptions::default())?, volume);
//!
//! // A skeleton of one edge, as JSON.
//! let complex = CubicalComplex::empty([4, 3, 2]);
//! complex.insert_closure(complex.face_at([1, 1, 0], 1));
//! let graph = SkeletonGraph::from_complex(&complex);
//! let record = SkeletonRecord {
//!     graph: &graph,
//!     variant: "paper",
//!     components: 1,
//!     cycles: 0,
//!     mean_decenterness: 0.0,
//!     timings: &[("collapse", 0.01)],
//!     spacing: [1.0; 3],
//!     volume: None,
//! };
//! write_skeleton(dir.join("s.json"), &record)?;
//! let json = std::fs::read_to_string(dir.join("s.json"))?;
//! assert!(json.contains(r#""vertices":[[1,1,0],[2,1,0]],"edges":[[0,1]]"#));
//! std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod draw;
mod dtype;
mod error;
mod read;
mod write;

pub use dtype::{Cut, Dtype, Endian, Scalar};
pub use error::{Bytes, Error};
pub use read::{
    mem_available, read_volume, read_volume_file, Order, RawSpec, ReadOptions, VolumeFile,
};
pub use write::{
    skeleton_voxels, write_skeleton, write_volume_npy, SkeletonFormat, SkeletonRecord,
};
