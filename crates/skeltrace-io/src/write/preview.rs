//! `.png`: a picture of the skeleton, for a look without a 3D viewer.
//!
//! Three orthographic views side by side, each inside the outline of the volume's grid:
//! looking down z (x to the right, y up), looking down x (z to the right, y up) and looking
//! down y (x to the right, z up), each with its two axes named. Edges are drawn in dark red
//! over squares in light blue, over the projection of the object (the voxels of S seen
//! along the view's axis) in light grey, so that one can see whether the skeleton is
//! centred.

use super::SkeletonRecord;
use skeltrace_skel::Volume;
use std::io::{self, Write};

/// Pixels along the longest axis of the grid, in each view.
const VIEW: usize = 256;
/// Pixels around each view.
const MARGIN: usize = 12;
const BACKGROUND: [u8; 3] = [255, 255, 255];
const OUTLINE: [u8; 3] = [190, 190, 190];
const SQUARE: [u8; 3] = [150, 190, 240];
pub(crate) const OBJECT: [u8; 3] = [222, 222, 222];
const LABEL: [u8; 3] = [90, 90, 90];
/// 5×7 glyphs of the axis names x, y, z, one row per byte (bit 4 is the left column).
const GLYPHS: [[u8; 7]; 3] = [
    [
        0b00000, 0b00000, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001,
    ],
    [
        0b00000, 0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100,
    ],
    [
        0b00000, 0b00000, 0b11111, 0b00010, 0b00100, 0b01000, 0b11111,
    ],
];
pub(crate) const EDGE: [u8; 3] = [170, 20, 20];
/// (horizontal axis, vertical axis) of each view.
pub(crate) const VIEWS: [(usize, usize); 3] = [(0, 1), (2, 1), (0, 2)];

/// An RGB picture with the geometry of the three views.
pub(crate) struct Canvas {
    pub(crate) width: usize,
    pub(crate) height: usize,
    pixels: Vec<u8>,
    shape: [usize; 3],
    scale: f64,
}

impl Canvas {
    pub(crate) fn new(shape: [usize; 3]) -> Self {
        let longest = shape.iter().copied().max().unwrap_or(1).max(1);
        let scale = VIEW as f64 / longest as f64;
        let (width, height) = (3 * (VIEW + 2 * MARGIN), VIEW + 2 * MARGIN);
        let pixels = BACKGROUND.repeat(width * height);
        Self {
            width,
            height,
            pixels,
            shape,
            scale,
        }
    }

    /// The pixel of point `p` (voxel-corner coordinates) in view `view`.
    pub(crate) fn project(&self, view: usize, p: [f64; 3]) -> (usize, usize) {
        let (h, v) = VIEWS[view];
        let x = MARGIN + view * (VIEW + 2 * MARGIN) + (p[h] * self.scale).round() as usize;
        let y = MARGIN + VIEW - (p[v] * self.scale).round() as usize;
        (x.min(self.width - 1), y.min(self.height - 1))
    }

    fn fill(&mut self, (x0, y0): (usize, usize), (x1, y1): (usize, usize), colour: [u8; 3]) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                let i = 3 * (y * self.width + x);
                self.pixels[i..i + 3].copy_from_slice(&colour);
            }
        }
    }

    /// Fills the projection, in view `view`, of every voxel of `volume` in light grey.
    fn object(&mut self, view: usize, volume: &Volume) {
        let (h, v) = VIEWS[view];
        let [sx, sy, sz] = volume.shape();
        let mut seen = vec![false; self.shape[h] * self.shape[v]];
        for z in 0..sz {
            for y in 0..sy {
                for x in 0..sx {
                    if volume.data()[volume.index(x, y, z)] {
                        let p = [x, y, z];
                        seen[p[h] + self.shape[h] * p[v]] = true;
                    }
                }
            }
        }
        for (i, _) in seen.iter().enumerate().filter(|(_, &s)| s) {
            let (a, b) = (i % self.shape[h], i / self.shape[h]);
            let mut lo = [0.0; 3];
            lo[h] = a as f64;
            lo[v] = b as f64;
            let mut hi = lo;
            hi[h] += 1.0;
            hi[v] += 1.0;
            let (p, q) = (self.project(view, lo), self.project(view, hi));
            // The far edges belong to the next voxel: fill up to one pixel before them.
            let q = (q.0.saturating_sub(1).max(p.0), (q.1 + 1).min(p.1));
            self.fill(p, q, OBJECT);
        }
    }

    /// Names the view's axes: the horizontal one below the view's middle, the vertical one
    /// left of it.
    fn labels(&mut self, view: usize) {
        let (h, v) = VIEWS[view];
        let mut mid = [0.0; 3];
        mid[h] = self.shape[h] as f64 / 2.0;
        let (x, _) = self.project(view, mid);
        self.glyph(h, (x.saturating_sub(2), MARGIN + VIEW + 3));
        let mut mid = [0.0; 3];
        mid[v] = self.shape[v] as f64 / 2.0;
        let (x0, y) = self.project(view, mid);
        self.glyph(v, (x0.saturating_sub(9), y.saturating_sub(3)));
    }

    /// Draws the name of `axis` with its top left corner at `at`.
    fn glyph(&mut self, axis: usize, (x0, y0): (usize, usize)) {
        for (dy, row) in GLYPHS[axis].iter().enumerate() {
            for dx in 0..5 {
                if row >> (4 - dx) & 1 != 0 {
                    let (x, y) = (x0 + dx, y0 + dy);
                    if x < self.width && y < self.height {
                        let i = 3 * (y * self.width + x);
                        self.pixels[i..i + 3].copy_from_slice(&LABEL);
                    }
                }
            }
        }
    }

    fn outline(&mut self, view: usize) {
        let (h, v) = VIEWS[view];
        let mut far = [0.0; 3];
        far[h] = self.shape[h] as f64;
        far[v] = self.shape[v] as f64;
        let (a, b) = (self.project(view, [0.0; 3]), self.project(view, far));
        for (p, q) in [((a.0, a.1), (b.0, a.1)), ((a.0, b.1), (b.0, b.1))] {
            self.fill(p, q, OUTLINE);
        }
        for (p, q) in [((a.0, a.1), (a.0, b.1)), ((b.0, a.1), (b.0, b.1))] {
            self.fill(p, q, OUTLINE);
        }
    }

    /// Draws the segment `p`–`q` (an axis-aligned unit edge projects to a horizontal or a
    /// vertical segment, or to a point) two pixels wide.
    fn segment(&mut self, view: usize, p: [f64; 3], q: [f64; 3], colour: [u8; 3]) {
        let (a, b) = (self.project(view, p), self.project(view, q));
        self.fill(a, b, colour);
        self.fill((a.0 + 1, a.1), (b.0 + 1, b.1), colour);
    }

    fn encode(&self, out: &mut dyn Write) -> io::Result<()> {
        let mut encoder = png::Encoder::new(out, self.width as u32, self.height as u32);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder.write_header().map_err(io::Error::other)?;
        writer
            .write_image_data(&self.pixels)
            .map_err(io::Error::other)?;
        writer.finish().map_err(io::Error::other)
    }
}

/// Writes the three views of the skeleton as a PNG.
pub(super) fn write_png(out: &mut dyn Write, record: &SkeletonRecord) -> io::Result<()> {
    let graph = record.graph;
    let mut canvas = Canvas::new(graph.shape);
    let corner = |p: [u32; 3]| p.map(f64::from);
    for view in 0..3 {
        if let Some(volume) = record.volume.filter(|v| v.shape() == graph.shape) {
            canvas.object(view, volume);
        }
        canvas.outline(view);
        canvas.labels(view);
        for &(anchor, axis) in &graph.squares {
            let lo = corner(anchor);
            let mut hi = lo;
            (0..3)
                .filter(|&t| t != usize::from(axis))
                .for_each(|t| hi[t] += 1.0);
            let (a, b) = (canvas.project(view, lo), canvas.project(view, hi));
            canvas.fill(a, b, SQUARE);
        }
        for &[i, j] in &graph.edges {
            let (p, q) = (graph.vertices[i as usize], graph.vertices[j as usize]);
            canvas.segment(view, corner(p), corner(q), EDGE);
        }
    }
    canvas.encode(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use skeltrace_skel::graph::SkeletonGraph;
    use skeltrace_skel::CubicalComplex;

    /// Decodes a PNG written by `write_png`.
    fn decode(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
        let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        let mut reader = decoder.read_info().unwrap();
        let mut pixels = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut pixels).unwrap();
        (info.width as usize, info.height as usize, pixels)
    }

    #[test]
    fn every_edge_is_drawn_in_every_view_and_nothing_else_is_red() {
        // An L of edges: along x from (2,3,4), then along z.
        let complex = CubicalComplex::empty([10, 8, 9]);
        for x in 2..7 {
            complex.insert_closure(complex.face_at([x, 3, 4], 1));
        }
        for z in 4..8 {
            complex.insert_closure(complex.face_at([7, 3, z], 4));
        }
        let graph = SkeletonGraph::from_complex(&complex);
        let record = SkeletonRecord {
            graph: &graph,
            variant: "one-pass",
            components: 1,
            cycles: 0,
            mean_decenterness: 0.0,
            timings: &[],
            spacing: [1.0; 3],
            volume: None,
        };
        let mut bytes = Vec::new();
        write_png(&mut bytes, &record).unwrap();
        let (width, height, pixels) = decode(&bytes);
        let canvas = Canvas::new(graph.shape);
        assert_eq!((width, height), (canvas.width, canvas.height));
        let at = |(x, y): (usize, usize)| {
            let i = 3 * (y * width + x);
            [pixels[i], pixels[i + 1], pixels[i + 2]]
        };
        let mut expected_red = std::collections::HashSet::new();
        for &[i, j] in &graph.edges {
            let (p, q) = (graph.vertices[i as usize], graph.vertices[j as usize]);
            let mid = [0, 1, 2].map(|t| (p[t] + q[t]) as f64 / 2.0);
            for view in 0..3 {
                assert_eq!(
                    at(canvas.project(view, mid)),
                    EDGE,
                    "edge {p:?}-{q:?}, view {view}"
                );
                for end in [p, q] {
                    let (x, y) = canvas.project(view, end.map(f64::from));
                    expected_red.extend([(x, y), (x + 1, y)]);
                }
            }
        }
        // Red pixels lie on the projected segments only: on the rows or columns of the
        // projected end points.
        for y in 0..height {
            for x in 0..width {
                if at((x, y)) == EDGE {
                    assert!(
                        expected_red.iter().any(|&(ex, ey)| ex == x || ey == y),
                        "stray red pixel at ({x}, {y})"
                    );
                }
            }
        }
        assert_eq!(at((0, 0)), BACKGROUND);
    }
}
