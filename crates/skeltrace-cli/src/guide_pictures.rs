//! Pictures of the skeleton guide (paper Sec. 5), so that a person can see where guided rays
//! are sent: the three orthographic views of the void's skeleton in world space
//! (`scene-skeleton -o OUT.png`), and the skeleton drawn over a render in camera space
//! (`render --guiding skeleton --overlay OUT.png`). Both draw with `skeltrace_io::draw`, as
//! the skeleton preview of a volume does.

use anyhow::Context;
use skeltrace_guide::nearest::NO_NODE;
use skeltrace_guide::SkeletonGuide;
use skeltrace_io::draw::{Pen, Picture, Rgb, Spaced, Views, BACKGROUND, EDGE, OBJECT};
use skeltrace_render::image_io::{to_srgb8, RgbImage};
use skeltrace_render::math::{Vec2, Vec3};
use skeltrace_render::scene::Scene;
use skeltrace_render::sensors::Camera;

/// Orange: the light nodes n_L (NOTES §7), where the light trees start.
pub const LIGHT_NODE: Rgb = [255, 170, 0];
/// Blue: each guided node's importance direction, toward its importance point.
pub const IMPORTANCE: Rgb = [20, 90, 230];
/// The ring around a light node's marker.
const RING: Rgb = [40, 40, 40];
/// Half the side of a light node's marker, in pixels.
const MARKER: i64 = 3;
/// Longest importance arrow in the orthographic views, in pixels.
const VIEW_ARROW: f64 = 10.0;
/// One importance arrow per square of this many pixels (the first node's): a fine skeleton
/// has more nodes than a picture can show arrows.
const ARROW_SPACING: f64 = 8.0;
/// The colour of no mark on a layer (no pen draws black).
const CLEAR: Rgb = [0, 0, 0];
/// Bright red over a render: the skeleton's edges.
pub const OVERLAY_EDGE: Rgb = [255, 40, 30];
/// Cyan over a render: the importance directions.
pub const OVERLAY_IMPORTANCE: Rgb = [0, 230, 255];
/// How opaque the hidden parts (behind geometry, seen from the camera) are drawn.
const HIDDEN_OPACITY: f32 = 0.4;
/// Longest importance arrow over a render, in voxels of the guide's grid (world space).
const OVERLAY_ARROW_VOXELS: f32 = 4.0;
/// Edges over a render are cut into pieces about this long (pixels), each drawn visible or
/// hidden after one occlusion ray.
const PIECE: f32 = 3.0;
/// Pieces of an edge of which an end does not project (behind the camera), to find the
/// part that does.
const PIECES_OFF_SCREEN: usize = 64;

/// The three orthographic views of `guide`'s skeleton (world space, on the guide's grid):
/// the voxels outside the camera's void (solid, or shut away from the camera) in light grey
/// where no void voxel lies along the view's axis, the skeleton's edges in dark red, the
/// guided nodes' importance directions as short blue arrows toward their importance points
/// (the first node's of each [`ARROW_SPACING`] pixels), and the light nodes as orange
/// squares; each view inside the grid's outline with its two axes named.
pub fn views(guide: &SkeletonGuide) -> Picture {
    let views = Views::new(guide.grid.dims);
    let mut picture = views.picture();
    let void: Vec<bool> = guide.nearest.iter().map(|&n| n != NO_NODE).collect();
    let grid = |p: Vec3| ((p - guide.grid.origin) / guide.grid.voxel).to_array();
    let positions = &guide.graph.positions;
    for view in 0..3 {
        let at = |p: Vec3| {
            let (x, y) = views.project(view, grid(p).map(f64::from));
            (x as f64, y as f64)
        };
        let (lo, hi) = views.corners(view);
        picture.fill(lo, hi, OBJECT);
        views.columns(&mut picture, view, &void, BACKGROUND);
        views.frame(&mut picture, view);
        for [a, b] in guide.graph.edges() {
            let (p, q) = (grid(positions[a as usize]), grid(positions[b as usize]));
            let corner = |p: [f32; 3]| p.map(f64::from);
            views.segment(&mut picture, view, corner(p), corner(q), Pen::solid(EDGE));
        }
        let mut spaced = Spaced::new(ARROW_SPACING);
        for (p, imp) in positions.iter().zip(&guide.importance) {
            if let Some(imp) = imp.filter(|_| spaced.claim(at(*p))) {
                picture.arrow(at(*p), at(imp), VIEW_ARROW, thin(IMPORTANCE));
            }
        }
        for &(_, n) in &guide.report.light_nodes {
            picture.marker(at(positions[n as usize]), MARKER, LIGHT_NODE, RING);
        }
    }
    picture
}

/// An opaque pen one pixel wide.
fn thin(colour: Rgb) -> Pen {
    Pen {
        colour,
        width: 1,
        opacity: 1.0,
    }
}

/// `image` tonemapped as its PNG (`exposure` stops) with `guide`'s skeleton drawn over it
/// through `camera`: edges in red, importance directions as cyan arrows (at most
/// [`OVERLAY_ARROW_VOXELS`] voxels long in the world, one per [`ARROW_SPACING`] pixels),
/// light nodes as orange squares. What an occlusion ray from the camera finds behind
/// geometry is drawn thin and translucent. `image` is the render of `camera`'s crop window.
pub fn overlay(
    guide: &SkeletonGuide,
    scene: &Scene,
    camera: &Camera,
    image: &RgbImage,
    exposure: f32,
) -> anyhow::Result<Picture> {
    let (width, height) = (image.width as usize, image.height as usize);
    let mut picture =
        Picture::from_rgb8(width, height, to_srgb8(image, exposure)).with_context(|| {
            format!(
                "the render has {} pixels, expected {width}×{height}",
                image.data.len()
            )
        })?;
    let mut layers = Layers {
        scene,
        camera,
        visible: Picture::new(width, height, CLEAR),
        hidden: Picture::new(width, height, CLEAR),
    };
    let positions = &guide.graph.positions;
    for [a, b] in guide.graph.edges() {
        layers.segment(positions[a as usize], positions[b as usize]);
    }
    let longest = OVERLAY_ARROW_VOXELS * guide.grid.voxel;
    let mut spaced = Spaced::new(ARROW_SPACING);
    for (&p, imp) in positions.iter().zip(&guide.importance) {
        let (Some(imp), Some((from, visible))) = (imp, layers.point(p)) else {
            continue;
        };
        let d = *imp - p;
        let tip = p + d * (longest / d.length()).min(1.0);
        if let Some(to) = camera.project(tip).filter(|_| spaced.claim(pixel(from))) {
            let pen = thin(OVERLAY_IMPORTANCE);
            layers
                .layer(visible)
                .arrow(pixel(from), pixel(to), f64::INFINITY, pen);
        }
    }
    for &(_, n) in &guide.report.light_nodes {
        if let Some((at, visible)) = layers.point(positions[n as usize]) {
            layers
                .layer(visible)
                .marker(pixel(at), MARKER, LIGHT_NODE, RING);
        }
    }
    picture.composite(&layers.hidden, CLEAR, HIDDEN_OPACITY);
    picture.composite(&layers.visible, CLEAR, 1.0);
    Ok(picture)
}

/// The picture position of raster position `p`: pixel `(x, y)` covers `[x, x+1) × [y, y+1)`
/// of the raster, and [`Picture`] draws at pixel indices.
fn pixel(p: Vec2) -> (f64, f64) {
    (f64::from(p.x) - 0.5, f64::from(p.y) - 0.5)
}

/// What the camera of a scene sees of world points, and the two layers the marks go on:
/// visible ones, and hidden ones (drawn translucent in the end, once where they overlap).
struct Layers<'a> {
    scene: &'a Scene,
    camera: &'a Camera,
    visible: Picture,
    hidden: Picture,
}

impl Layers<'_> {
    /// The raster position of `p` and whether the camera sees it: nothing on the primary ray
    /// through `p` ([`Camera::project`]'s inverse) blocks it before `p`.
    fn point(&self, p: Vec3) -> Option<(Vec2, bool)> {
        let film = self.camera.sensor.project(p)?;
        let raster = self.camera.project(p)?;
        let mut ray = self.camera.sensor.sample_ray(film, Vec2::splat(0.5));
        ray.t_max = (p - ray.o).dot(ray.d) * (1.0 - 1e-3);
        Some((raster, ray.t_max <= 0.0 || !self.scene.occluded(&ray)))
    }

    /// The layer of visible or of hidden marks.
    fn layer(&mut self, visible: bool) -> &mut Picture {
        if visible {
            &mut self.visible
        } else {
            &mut self.hidden
        }
    }

    /// Draws the world segment `a`–`b` in pieces of about [`PIECE`] pixels, each visible or
    /// hidden as its middle (hidden ones one pixel wide); pieces of which an end is behind
    /// the camera are left out.
    fn segment(&mut self, a: Vec3, b: Vec3) {
        let pieces = match (self.camera.project(a), self.camera.project(b)) {
            (Some(p), Some(q)) => (((q - p).length() / PIECE).ceil() as usize).clamp(1, 1024),
            _ => PIECES_OFF_SCREEN,
        };
        let at = |k: usize| a.lerp(b, k as f32 / pieces as f32);
        for k in 0..pieces {
            let (p, q) = (self.camera.project(at(k)), self.camera.project(at(k + 1)));
            let middle = self.point(a.lerp(b, (k as f32 + 0.5) / pieces as f32));
            if let (Some(p), Some(q), Some((_, visible))) = (p, q, middle) {
                let pen = if visible {
                    Pen::solid(OVERLAY_EDGE)
                } else {
                    thin(OVERLAY_EDGE)
                };
                self.layer(visible).line(pixel(p), pixel(q), pen);
            }
        }
    }
}
