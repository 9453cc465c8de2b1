//! Voxel volume readers and skeleton writers for skeltrace.
#![deny(missing_docs)]
