//! Stand-in for `skeltrace_skel::graph::SkeletonGraph` until it lands on main: the same
//! public fields, which are all the writers use. Deleted when the real type is merged.

/// A skeleton read as a graph, in voxel-corner coordinates (NOTES §6).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SkeletonGraph {
    /// Shape `[X, Y, Z]` of the volume the skeleton comes from.
    pub shape: [usize; 3],
    /// The 0-faces.
    pub vertices: Vec<[u32; 3]>,
    /// The 1-faces, as pairs of indices into `vertices`.
    pub edges: Vec<[u32; 2]>,
    /// The 2-faces left: lowest corner and normal axis.
    pub squares: Vec<([u32; 3], u8)>,
    /// Number of 3-faces left.
    pub cubes: usize,
}
