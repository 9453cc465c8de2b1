//! Skeleton-guided path tracing: the curvilinear skeleton of a scene's void tells a path
//! tracer where the light is (J. Chaussard, L. Noël, V. Biri, M. Couprie, DGCI 2013, Sec. 5,
//! with the choices of the project's `NOTES.md` §7).
//!
//! [`SkeletonGuide::build`] runs the preprocessing:
//! 1. the scene's surfaces are voxelized conservatively on a grid over its bounds
//!    ([`voxelize`]); the void is the voxels no surface touches that the camera's rays reach
//!    through the void ([`void`]);
//! 2. the void is skeletonized by `skeltrace-skel` (one-pass variant of Alg. 2 by default)
//!    and its graph placed in world space;
//! 3. each light gets a light node, a visibility-weighted shortest-path tree, and every
//!    node an importance point ([`importance`]);
//! 4. every void voxel learns its nearest node through the void ([`nearest`]).
//!
//! The guide then answers, for a surface point, the importance point of the node nearest to
//! it on the side its ray came from ([`ImportanceGuide`]); the renderer's
//! [`GuidedSampling`](skeltrace_render::integrators::GuidedSampling) mixes a power-cosine lobe
//! toward it with BSDF sampling, which keeps the estimate unbiased.
#![deny(missing_docs)]

pub mod cache;
pub mod grid;
pub mod importance;
pub mod methods;
pub mod nearest;
pub mod void;
pub mod voxelize;

use grid::VoxelGrid;
use importance::{LightTree, WorldGraph};
use skeltrace_render::integrators::ImportanceGuide;
use skeltrace_render::interaction::SurfaceInteraction;
use skeltrace_render::math::Vec3;
use skeltrace_render::scene::Scene;
use skeltrace_render::sensors::Sensor;
use skeltrace_skel::{curvilinear_skeleton, SkeletonOptions, Variant, Volume};
use std::time::Instant;

/// Voxels along the scene's longest side by default: the paper's 128 (NOTES §7), unless
/// the grid would then exceed [`AUTO_GRID_BUDGET`].
pub const DEFAULT_VOXELS: usize = 128;

/// Most voxels an automatic grid may have (2¹⁹): the skeleton's cost grows with the voxels,
/// and a room-sized void at 128³ (the Cornell box: 2 M voxels) took seconds to skeletonize,
/// more than the whole time to a usable image, while its skeleton had one node. Measured on
/// the shared scenes, `docs/guiding.md`.
pub const AUTO_GRID_BUDGET: usize = 1 << 19;

/// How far, in voxels, a hit point is moved off its surface (toward the side its ray came
/// from) to find its void voxel: conservative voxelization makes the voxels a surface
/// touches solid, one or two voxels thick (up to √3 on a slanted surface). Each probe is a
/// likely cache miss on a large grid, so there are few.
const LOOKUP_STEPS: [f32; 3] = [1.0, 2.0, 3.0];

/// Settings of the preprocessing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GuideOptions {
    /// Voxels along the longest side of the scene's bounds; `None` chooses them
    /// ([`DEFAULT_VOXELS`], fewer when the grid would exceed [`AUTO_GRID_BUDGET`]).
    pub voxels: Option<usize>,
    /// The variant of Alg. 2 that skeletonizes the void: one-pass by default (the authors'
    /// code, as the guide was specified; the skeleton library's default, pruned, only removes
    /// spurs, and gives the very same skeletons on the five benchmark scenes'
    /// voids).
    pub variant: Variant,
    /// No importance point at nodes that see a light: next-event estimation already samples
    /// the direct light there, and a lobe toward the light only takes samples from the BSDF.
    pub unguided_where_lit: bool,
}

impl Default for GuideOptions {
    fn default() -> Self {
        Self {
            voxels: None,
            variant: Variant::OnePass,
            unguided_where_lit: true,
        }
    }
}

impl GuideOptions {
    /// The grid over the box `(lo, hi)` these options ask for.
    pub fn grid(&self, lo: Vec3, hi: Vec3) -> Option<VoxelGrid> {
        if let Some(n) = self.voxels {
            return VoxelGrid::over(lo, hi, n);
        }
        let mut n = DEFAULT_VOXELS;
        loop {
            let grid = VoxelGrid::over(lo, hi, n)?;
            if grid.len() <= AUTO_GRID_BUDGET || n <= 16 {
                return Some(grid);
            }
            n = n * 15 / 16;
        }
    }
}

/// Why a scene cannot be guided; the renderer then traces plain paths.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GuideError {
    /// The scene has no emitter to guide toward.
    #[error("the scene has no emitter to guide paths toward")]
    NoEmitter,
    /// The scene has no shape, so no bounds to voxelize.
    #[error("the scene has no shape to voxelize")]
    EmptyScene,
    /// No camera ray crosses a void voxel before its first hit.
    #[error(
        "the camera sees no empty voxel of the {0:?} grid: it is inside geometry, or the grid \
         is too coarse for its room (try more voxels: --voxels, or voxels= in Python)"
    )]
    NoVoidAtCamera([usize; 3]),
    /// The void's skeleton has no node.
    #[error("the skeleton of the camera's void is empty")]
    EmptySkeleton,
    /// No node of the skeleton sees any emitter.
    #[error("no node of the void's skeleton sees an emitter (an emitter behind geometry, or in a part of the void the camera does not reach)")]
    NoNodeSeesLight,
    /// The skeletonization failed (e.g. not enough memory).
    #[error("skeletonizing the void: {0}")]
    Skeleton(#[from] skeltrace_skel::Error),
}

/// What the preprocessing found and how long it took.
#[derive(Clone, Debug, Default)]
pub struct GuideReport {
    /// Voxels along each axis.
    pub grid: [usize; 3],
    /// Edge length of a voxel (world units).
    pub voxel_size: f32,
    /// Voxels some surface touches.
    pub solid_voxels: usize,
    /// Void voxels the camera reaches.
    pub void_voxels: usize,
    /// Nodes and edges of the void's skeleton.
    pub nodes: usize,
    /// Edges of the skeleton.
    pub edges: usize,
    /// Connected components and independent cycles of the skeleton (those of the void).
    pub components: usize,
    /// Independent cycles (b1).
    pub cycles: usize,
    /// Squares (2-faces) left in the skeleton: surface patches (NOTES §5).
    pub squares: usize,
    /// Nodes that have an importance point.
    pub guided_nodes: usize,
    /// Per light with a light node: the emitter's index and its light node.
    pub light_nodes: Vec<(usize, u32)>,
    /// Emitters that no node sees (not guided toward).
    pub unseen_emitters: Vec<usize>,
    /// Seconds spent in each stage, in order.
    pub timings: Vec<(&'static str, f64)>,
}

impl GuideReport {
    /// Total preprocessing time in seconds.
    pub fn seconds(&self) -> f64 {
        self.timings.iter().map(|t| t.1).sum()
    }
}

/// The skeleton of a scene's void with the importance point of each node and the nearest
/// node of each void voxel: an [`ImportanceGuide`].
pub struct SkeletonGuide {
    /// The grid the void was voxelized on.
    pub grid: VoxelGrid,
    /// The skeleton in world space.
    pub graph: WorldGraph,
    /// The importance point of each node (`None`: no light tree reaches it).
    pub importance: Vec<Option<Vec3>>,
    /// Per voxel, the nearest node through the void ([`nearest::NO_NODE`] for none).
    pub nearest: Vec<u32>,
    /// What the preprocessing found.
    pub report: GuideReport,
}

impl std::fmt::Debug for SkeletonGuide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SkeletonGuide")
            .field("grid", &self.grid)
            .field("nodes", &self.graph.len())
            .field("report", &self.report)
            .finish()
    }
}

/// Records the seconds since `*t` under `stage` and restarts the clock.
fn lap(timings: &mut Vec<(&'static str, f64)>, t: &mut Instant, stage: &'static str) {
    timings.push((stage, t.elapsed().as_secs_f64()));
    *t = Instant::now();
}

impl SkeletonGuide {
    /// Runs the preprocessing for `scene` seen from `sensor`.
    pub fn build(
        scene: &Scene,
        sensor: &Sensor,
        options: &GuideOptions,
    ) -> Result<Self, GuideError> {
        if scene.emitters().is_empty() {
            return Err(GuideError::NoEmitter);
        }
        let (lo, hi) = scene.bounds();
        let grid = options.grid(lo, hi).ok_or(GuideError::EmptyScene)?;
        let mut report = GuideReport {
            grid: grid.dims,
            voxel_size: grid.voxel,
            ..Default::default()
        };
        let mut t = Instant::now();
        let solid = voxelize::voxelize(scene, &grid);
        lap(&mut report.timings, &mut t, "voxelize");
        let seeds = void::camera_seeds(scene, sensor, &grid, &solid);
        if seeds.is_empty() {
            return Err(GuideError::NoVoidAtCamera(grid.dims));
        }
        let void = void::reachable_void(&grid, &solid, &seeds);
        report.solid_voxels = solid.iter().filter(|&&s| s).count();
        report.void_voxels = void.iter().filter(|&&v| v).count();
        lap(&mut report.timings, &mut t, "void");
        let volume = Volume::new(grid.dims, void.clone())?;
        let skeleton_options = SkeletonOptions {
            variant: options.variant,
            ..Default::default()
        };
        let skeleton = curvilinear_skeleton(&volume, &skeleton_options)?;
        drop(volume);
        let cells = skeleton.graph();
        if cells.vertices.is_empty() {
            return Err(GuideError::EmptySkeleton);
        }
        (report.components, report.cycles) = (skeleton.betti.components, skeleton.betti.cycles);
        let positions = cells.vertices.iter().map(|&c| grid.corner(c)).collect();
        let graph = WorldGraph::new(positions, &cells.edges);
        (report.nodes, report.edges) = (graph.len(), cells.edges.len());
        report.squares = cells.squares.len();
        lap(&mut report.timings, &mut t, "skeleton");
        let mut trees: Vec<LightTree> = Vec::new();
        let mut lit = vec![false; graph.len()];
        for (e, emitter) in scene.emitters().iter().enumerate() {
            let distances = importance::light_distances(scene, &graph, emitter.as_ref());
            for (l, d) in lit.iter_mut().zip(&distances) {
                *l |= d.is_some();
            }
            match importance::light_node(&distances) {
                Some(n) => {
                    report.light_nodes.push((e, n));
                    trees.push(importance::light_tree(scene, &graph, e, n));
                }
                None => report.unseen_emitters.push(e),
            }
        }
        if trees.is_empty() {
            return Err(GuideError::NoNodeSeesLight);
        }
        let in_void = |p: Vec3| grid.voxel_of(p).is_some_and(|v| void[grid.index(v)]);
        let mut importance = importance::importance_points(scene, &graph, &trees, &in_void);
        if options.unguided_where_lit {
            for (imp, &l) in importance.iter_mut().zip(&lit) {
                if l {
                    *imp = None;
                }
            }
        }
        report.guided_nodes = importance.iter().filter(|p| p.is_some()).count();
        lap(&mut report.timings, &mut t, "importance");
        let nearest = nearest::nearest_nodes(&grid, &void, &cells.vertices);
        lap(&mut report.timings, &mut t, "nearest");
        Ok(Self {
            grid,
            graph,
            importance,
            nearest,
            report,
        })
    }

    /// The node nearest to surface point `p` through the void, looked up a little off the
    /// surface along `side` (unit: the normal on the side the ray came from).
    pub fn node_near(&self, p: Vec3, side: Vec3) -> Option<u32> {
        LOOKUP_STEPS.iter().find_map(|&k| {
            let v = self.grid.voxel_of(p + side * (k * self.grid.voxel))?;
            let n = self.nearest[self.grid.index(v)];
            (n != nearest::NO_NODE).then_some(n)
        })
    }
}

impl ImportanceGuide for SkeletonGuide {
    fn importance_point(&self, si: &SurfaceInteraction) -> Option<Vec3> {
        let toward_viewer = si.to_world(si.wi);
        let side = if si.n.dot(toward_viewer) >= 0.0 {
            si.n
        } else {
            -si.n
        };
        self.importance[self.node_near(si.p, side)? as usize]
    }
}
