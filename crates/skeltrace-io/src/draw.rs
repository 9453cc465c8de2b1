//! Drawing on 8-bit RGB pictures: the one home of skeltrace's pictures of skeletons.
//!
//! [`Views`] lays out the three orthographic views of a voxel grid side by side that the
//! skeleton `.png` preview and `skeltrace scene-skeleton -o OUT.png` draw; [`Picture`] draws
//! segments, arrows and markers on them, or over a rendered image (`skeltrace render
//! --overlay`), and writes the PNG.

use std::io::{self, Write};

/// An sRGB colour, 8 bits a channel.
pub type Rgb = [u8; 3];

/// White: around and between the views.
pub const BACKGROUND: Rgb = [255, 255, 255];
/// The outline of each view's grid.
pub const OUTLINE: Rgb = [190, 190, 190];
/// Light grey: the projection of the object under its skeleton.
pub const OBJECT: Rgb = [222, 222, 222];
/// Dark red: the skeleton's edges.
pub const EDGE: Rgb = [170, 20, 20];
/// Light blue: the skeleton's squares (2-faces).
pub const SQUARE: Rgb = [150, 190, 240];
/// The axis names.
pub const LABEL: Rgb = [90, 90, 90];

/// Pixels along the longest axis of the grid, in each view.
const VIEW: usize = 256;
/// Pixels around each view.
const MARGIN: usize = 12;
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
/// (horizontal axis, vertical axis) of each view: looking down z (x to the right, y up),
/// down x (z to the right, y up) and down y (x to the right, z up).
pub const VIEWS: [(usize, usize); 3] = [(0, 1), (2, 1), (0, 2)];

/// How a segment is drawn: its colour, its width (1, or 2 with the pixel to the right of
/// each), and its opacity over what is below (1: opaque).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pen {
    /// The colour.
    pub colour: Rgb,
    /// Pixels across: 1, or 2 (each pixel and the one to its right).
    pub width: usize,
    /// Weight of the colour over the pixel below, in `[0, 1]`.
    pub opacity: f32,
}

impl Pen {
    /// An opaque pen two pixels wide.
    pub const fn solid(colour: Rgb) -> Self {
        Self {
            colour,
            width: 2,
            opacity: 1.0,
        }
    }
}

/// An 8-bit RGB picture, row 0 at the top.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Picture {
    width: usize,
    height: usize,
    pixels: Vec<u8>,
}

impl Picture {
    /// A `width × height` picture filled with `background`.
    pub fn new(width: usize, height: usize, background: Rgb) -> Self {
        Self {
            width,
            height,
            pixels: background.repeat(width * height),
        }
    }

    /// The picture of `pixels` (RGB, row by row from the top); `None` unless there are
    /// `3 · width · height` bytes.
    pub fn from_rgb8(width: usize, height: usize, pixels: Vec<u8>) -> Option<Self> {
        (pixels.len() == 3 * width * height).then_some(Self {
            width,
            height,
            pixels,
        })
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// The colour of pixel `(x, y)`.
    pub fn pixel(&self, x: usize, y: usize) -> Rgb {
        let i = 3 * (y * self.width + x);
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Paints pixel `(x, y)` with `colour` at `opacity`; pixels outside are ignored.
    fn put(&mut self, x: i64, y: i64, colour: Rgb, opacity: f32) {
        if !(0..self.width as i64).contains(&x) || !(0..self.height as i64).contains(&y) {
            return;
        }
        let i = 3 * (y as usize * self.width + x as usize);
        for (c, &new) in self.pixels[i..i + 3].iter_mut().zip(&colour) {
            let mixed = opacity * f32::from(new) + (1.0 - opacity) * f32::from(*c);
            *c = mixed.round().clamp(0.0, 255.0) as u8;
        }
    }

    /// Fills the rectangle with corners `(x0, y0)` and `(x1, y1)` (both included).
    pub fn fill(&mut self, (x0, y0): (usize, usize), (x1, y1): (usize, usize), colour: Rgb) {
        for y in y0.min(y1)..=y0.max(y1).min(self.height.saturating_sub(1)) {
            for x in x0.min(x1)..=x0.max(x1).min(self.width.saturating_sub(1)) {
                let i = 3 * (y * self.width + x);
                self.pixels[i..i + 3].copy_from_slice(&colour);
            }
        }
    }

    /// Draws the segment from `a` to `b` (pixel positions, possibly far outside the
    /// picture: the part inside is drawn) with `pen`: the pixels of the line between the
    /// rounded end points (Bresenham), each widened to the right to `pen.width`.
    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), pen: Pen) {
        let Some((a, b)) = self.clip(a, b) else {
            return;
        };
        let round = |p: (f64, f64)| (p.0.round() as i64, p.1.round() as i64);
        let ((mut x, mut y), (x1, y1)) = (round(a), round(b));
        let (dx, dy) = ((x1 - x).abs(), -(y1 - y).abs());
        let (sx, sy) = ((x1 - x).signum(), (y1 - y).signum());
        let mut err = dx + dy;
        loop {
            for w in 0..pen.width as i64 {
                self.put(x + w, y, pen.colour, pen.opacity);
            }
            if (x, y) == (x1, y1) {
                break;
            }
            let e2 = 2 * err;
            if e2 >= dy {
                err += dy;
                x += sx;
            }
            if e2 <= dx {
                err += dx;
                y += sy;
            }
        }
    }

    /// The part of segment `a`–`b` inside the picture and a few pixels around it
    /// (Liang–Barsky), or `None` if none is.
    fn clip(&self, a: (f64, f64), b: (f64, f64)) -> Option<((f64, f64), (f64, f64))> {
        if ![a.0, a.1, b.0, b.1].iter().all(|c| c.is_finite()) {
            return None;
        }
        let (lo, hi) = (-4.0, [self.width as f64 + 4.0, self.height as f64 + 4.0]);
        let d = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        for (p, q) in [
            (-d.0, a.0 - lo),
            (d.0, hi[0] - a.0),
            (-d.1, a.1 - lo),
            (d.1, hi[1] - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    return None;
                }
            } else if p < 0.0 {
                t0 = t0.max(q / p);
            } else {
                t1 = t1.min(q / p);
            }
        }
        let at = |t: f64| (a.0 + t * d.0, a.1 + t * d.1);
        (t0 <= t1).then(|| (at(t0), at(t1)))
    }

    /// Draws an arrow from `from` toward `toward`, at most `length` pixels long, with a head
    /// of two strokes at its tip.
    pub fn arrow(&mut self, from: (f64, f64), toward: (f64, f64), length: f64, pen: Pen) {
        let d = (toward.0 - from.0, toward.1 - from.1);
        let norm = d.0.hypot(d.1);
        if norm.is_nan() || norm <= 0.5 {
            return;
        }
        let k = norm.min(length) / norm;
        let tip = (from.0 + k * d.0, from.1 + k * d.1);
        self.line(from, tip, pen);
        let (ux, uy) = (d.0 / norm, d.1 / norm);
        let head = (0.35 * norm.min(length)).clamp(2.0, 5.0);
        for side in [-1.0, 1.0] {
            // Back along the shaft, turned by ±30°.
            let (c, s) = (0.866, 0.5 * side);
            let back = (-(c * ux - s * uy), -(s * ux + c * uy));
            self.line(tip, (tip.0 + head * back.0, tip.1 + head * back.1), pen);
        }
    }

    /// Draws a square marker of side `2·radius + 1` around `at`: `inside` within a one-pixel
    /// `ring`.
    pub fn marker(&mut self, at: (f64, f64), radius: i64, inside: Rgb, ring: Rgb) {
        let (cx, cy) = (at.0.round() as i64, at.1.round() as i64);
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                let edge = dx.abs() == radius || dy.abs() == radius;
                self.put(cx + dx, cy + dy, if edge { ring } else { inside }, 1.0);
            }
        }
    }

    /// Draws the name of `axis` (0: x, 1: y, 2: z) with its top left corner at `at`.
    pub fn glyph(&mut self, axis: usize, (x0, y0): (usize, usize)) {
        for (dy, row) in GLYPHS[axis].iter().enumerate() {
            for dx in 0..5 {
                if row >> (4 - dx) & 1 != 0 {
                    self.put((x0 + dx) as i64, (y0 + dy) as i64, LABEL, 1.0);
                }
            }
        }
    }

    /// Paints the pixels of `layer` (of this picture's size) that are not `clear` over this
    /// picture at `opacity`: what is drawn on a layer overlaps without darkening. Panics if
    /// the sizes differ.
    pub fn composite(&mut self, layer: &Picture, clear: Rgb, opacity: f32) {
        assert_eq!((layer.width, layer.height), (self.width, self.height));
        for y in 0..self.height {
            for x in 0..self.width {
                let colour = layer.pixel(x, y);
                if colour != clear {
                    self.put(x as i64, y as i64, colour, opacity);
                }
            }
        }
    }

    /// Writes the picture as an 8-bit RGB PNG.
    pub fn write_png(&self, out: &mut dyn Write) -> io::Result<()> {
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

/// Positions at least a cell apart, to keep one mark of many close ones: the first position
/// to [`claim`](Spaced::claim) a square cell of the plane gets it.
#[derive(Clone, Debug, Default)]
pub struct Spaced {
    cell: f64,
    taken: std::collections::HashSet<(i64, i64)>,
}

impl Spaced {
    /// No cell taken yet, cells of `cell` pixels.
    pub fn new(cell: f64) -> Self {
        Self {
            cell,
            taken: Default::default(),
        }
    }

    /// Whether `p`'s cell was free (it is taken now).
    pub fn claim(&mut self, p: (f64, f64)) -> bool {
        let key = (
            (p.0 / self.cell).floor() as i64,
            (p.1 / self.cell).floor() as i64,
        );
        self.taken.insert(key)
    }
}

/// Three orthographic views of a grid of `shape` voxels side by side ([`VIEWS`]), each
/// `256` pixels along the grid's longest axis inside a margin of 12. Points are given in
/// voxel-corner coordinates: voxel `(x, y, z)` spans `[x, x+1] × [y, y+1] × [z, z+1]`.
#[derive(Clone, Copy, Debug)]
pub struct Views {
    shape: [usize; 3],
    /// Pixels per voxel.
    scale: f64,
}

impl Views {
    /// The views of a grid of `shape` voxels.
    pub fn new(shape: [usize; 3]) -> Self {
        let longest = shape.iter().copied().max().unwrap_or(1).max(1);
        Self {
            shape,
            scale: VIEW as f64 / longest as f64,
        }
    }

    /// Width and height of the picture of the three views.
    pub fn size(&self) -> (usize, usize) {
        (3 * (VIEW + 2 * MARGIN), VIEW + 2 * MARGIN)
    }

    /// A blank picture of the three views.
    pub fn picture(&self) -> Picture {
        let (width, height) = self.size();
        Picture::new(width, height, BACKGROUND)
    }

    /// The pixel of point `p` (voxel-corner coordinates) in view `view` (0, 1, 2 as
    /// [`VIEWS`]), clamped to the picture.
    pub fn project(&self, view: usize, p: [f64; 3]) -> (usize, usize) {
        let (width, height) = self.size();
        let (h, v) = VIEWS[view];
        let at = |c: f64| (c * self.scale).round().max(0.0) as usize;
        let x = MARGIN + view * (VIEW + 2 * MARGIN) + at(p[h]);
        let y = (MARGIN + VIEW).saturating_sub(at(p[v]));
        (x.min(width - 1), y.min(height - 1))
    }

    /// Draws the segment `p`–`q` (voxel-corner coordinates) in view `view`.
    pub fn segment(&self, picture: &mut Picture, view: usize, p: [f64; 3], q: [f64; 3], pen: Pen) {
        let pixel = |p| {
            let (x, y) = self.project(view, p);
            (x as f64, y as f64)
        };
        picture.line(pixel(p), pixel(q), pen);
    }

    /// Fills the projection, in view `view`, of the voxels `voxels` (one flag per voxel of
    /// the grid, x fastest) with `colour`.
    pub fn columns(&self, picture: &mut Picture, view: usize, voxels: &[bool], colour: Rgb) {
        let (h, v) = VIEWS[view];
        let [sx, sy, _] = self.shape;
        let mut seen = vec![false; self.shape[h] * self.shape[v]];
        for (i, _) in voxels.iter().enumerate().filter(|(_, &s)| s) {
            let p = [i % sx, (i / sx) % sy, i / (sx * sy)];
            seen[p[h] + self.shape[h] * p[v]] = true;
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
            picture.fill(p, q, colour);
        }
    }

    /// The pixels of the grid's two corners (lowest, highest) in view `view`.
    pub fn corners(&self, view: usize) -> ((usize, usize), (usize, usize)) {
        let far = self.shape.map(|n| n as f64);
        (self.project(view, [0.0; 3]), self.project(view, far))
    }

    /// Draws the outline of the grid in view `view` and names its two axes: the horizontal
    /// one below the view's middle, the vertical one left of it.
    pub fn frame(&self, picture: &mut Picture, view: usize) {
        let (a, b) = self.corners(view);
        for (p, q) in [
            ((a.0, a.1), (b.0, a.1)),
            ((a.0, b.1), (b.0, b.1)),
            ((a.0, a.1), (a.0, b.1)),
            ((b.0, a.1), (b.0, b.1)),
        ] {
            picture.fill(p, q, OUTLINE);
        }
        let (h, v) = VIEWS[view];
        let mut mid = [0.0; 3];
        mid[h] = self.shape[h] as f64 / 2.0;
        let (x, _) = self.project(view, mid);
        picture.glyph(h, (x.saturating_sub(2), MARGIN + VIEW + 3));
        let mut mid = [0.0; 3];
        mid[v] = self.shape[v] as f64 / 2.0;
        let (x0, y) = self.project(view, mid);
        picture.glyph(v, (x0.saturating_sub(9), y.saturating_sub(3)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force: the pixels within `pen.width` of the ideal segment, for random segments
    /// inside and across the picture's border.
    #[test]
    fn lines_cover_their_segment_and_nothing_far_from_it() {
        let mut rng = 7u64;
        let mut next = |m: f64| {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64 * m
        };
        for _ in 0..200 {
            let a = (next(120.0) - 30.0, next(100.0) - 30.0);
            let b = (next(120.0) - 30.0, next(100.0) - 30.0);
            let mut picture = Picture::new(60, 40, BACKGROUND);
            picture.line(a, b, Pen::solid(EDGE));
            let distance = |x: f64, y: f64| {
                let d = (b.0 - a.0, b.1 - a.1);
                let len2 = d.0 * d.0 + d.1 * d.1;
                let t = if len2 > 0.0 {
                    (((x - a.0) * d.0 + (y - a.1) * d.1) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (x - a.0 - t * d.0).hypot(y - a.1 - t * d.1)
            };
            for y in 0..40 {
                for x in 0..60 {
                    let (fx, fy) = (x as f64, y as f64);
                    let near = distance(fx, fy).min(distance(fx - 1.0, fy));
                    if picture.pixel(x, y) == EDGE {
                        assert!(near < 1.5, "{a:?}-{b:?}: ({x}, {y}) is {near} away");
                    }
                }
            }
            // Every point of the segment inside the picture has a drawn pixel next to it
            // (the end points are rounded, and the line steps by whole pixels).
            for k in 0..=100 {
                let t = k as f64 / 100.0;
                let (px, py) = (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
                if !(0.0..59.0).contains(&px) || !(0.0..39.0).contains(&py) {
                    continue;
                }
                let drawn = (0..40).any(|y| {
                    (0..60).any(|x| {
                        picture.pixel(x, y) == EDGE
                            && (x as f64 - px).abs() <= 1.5
                            && (y as f64 - py).abs() <= 1.5
                    })
                });
                assert!(drawn, "{a:?}-{b:?}: nothing drawn near ({px}, {py})");
            }
        }
    }

    #[test]
    fn translucent_pens_mix_and_pixels_outside_are_ignored() {
        let mut picture = Picture::new(4, 3, [0, 100, 200]);
        let pen = Pen {
            colour: [200, 100, 0],
            width: 1,
            opacity: 0.5,
        };
        picture.line((-10.0, 1.0), (10.0, 1.0), pen);
        assert_eq!(picture.pixel(2, 1), [100, 100, 100]);
        assert_eq!(picture.pixel(2, 0), [0, 100, 200]);
        assert!(Picture::from_rgb8(2, 2, vec![0; 11]).is_none());
        // A layer is mixed in once where its marks overlap.
        let mut layer = Picture::new(4, 3, [0; 3]);
        let opaque = Pen {
            opacity: 1.0,
            ..pen
        };
        layer.line((0.0, 1.0), (3.0, 1.0), opaque);
        layer.line((0.0, 1.0), (3.0, 1.0), opaque);
        let mut below = Picture::new(4, 3, [0, 100, 200]);
        below.composite(&layer, [0; 3], 0.5);
        assert_eq!(below.pixel(2, 1), [100, 100, 100]);
        assert_eq!(below.pixel(2, 2), [0, 100, 200]);
    }

    #[test]
    fn spaced_positions_keep_the_first_of_each_cell() {
        let mut spaced = Spaced::new(8.0);
        assert!(spaced.claim((1.0, 1.0)));
        assert!(!spaced.claim((7.9, 0.0)));
        assert!(spaced.claim((8.0, 0.0)));
        assert!(spaced.claim((-0.5, 1.0)));
    }
}
