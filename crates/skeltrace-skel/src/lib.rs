//! Parameter-free curvilinear skeletons of 3D voxel volumes in the cubical complex framework.
//!
//! This crate implements the skeletonization of J. Chaussard, L. Noël, V. Biri and M. Couprie,
//! *A 3D curvilinear skeletonization algorithm with application to path tracing*, DGCI 2013
//! (`paper.txt` in the project's shared folder), with the choices recorded in its `NOTES.md`:
//!
//! 1. a [`Volume`] S becomes the cubical complex Ψ̂(S) ([`CubicalComplex`], Sec. 2);
//! 2. the directional parallel collapse ParDirCollapse (Alg. 1) thins it layer by layer,
//!    recording the birth, death and lifespan of faces (Def. 7-9) ([`par_dir_collapse`],
//!    [`Dates`]);
//! 3. the L1 distance map D1, the opening function Ω1 and the decenterness DC1 (Sec. 4.2)
//!    decide which edges are kept (Alg. 2), with no user parameter
//!    ([`curvilinear_skeleton`], two [`Variant`]s); [`betti`] checks, independently of the
//!    thinning, that the result has the topology of S;
//! 4. the result is read as a graph: vertices, edges, squares left, and branches (Sec. 6).
//!
//! The library knows nothing of files or rendering: it takes voxels and returns skeletons.
//!
//! # Example
//!
//! ```
//! use skeltrace_skel::{curvilinear_skeleton, shapes, SkeletonOptions};
//!
//! // A solid torus thins to one closed curve: one cycle, no endpoint, no square left.
//! let torus = shapes::solid_torus(40);
//! let skeleton = curvilinear_skeleton(&torus, &SkeletonOptions::default()).unwrap();
//! assert_eq!((skeleton.betti.components, skeleton.betti.cycles), (1, 1));
//! let graph = skeleton.graph();
//! assert!(graph.endpoints().is_empty() && graph.squares.is_empty());
//! ```
#![deny(missing_docs)]

pub mod collapse;
pub mod complex;
pub mod dates;
pub mod distance;
mod error;
mod filter;
pub mod graph;
mod memory;
pub mod shapes;
pub mod spurs;
pub mod topology;
mod volume;

pub use collapse::{par_dir_collapse, CollapseOptions, CollapseStats, EdgeGuard};
pub use complex::{CubicalComplex, Face};
pub use dates::{DateSelection, Dates};
pub use error::Error;
pub use filter::{
    curvilinear_skeleton, curvilinear_skeleton_experiment, curvilinear_skeleton_with_maps,
    peak_memory_estimate, Experiment, Maps, ParseVariantError, Progress, Skeleton, SkeletonOptions,
    Variant,
};
pub use topology::{betti, Betti};
pub use volume::Volume;
