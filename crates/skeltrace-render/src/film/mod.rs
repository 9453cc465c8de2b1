//! The film (Mitsuba 3's `hdrfilm`): filtered splatting of radiance samples into pixels.
//!
//! Film coordinates are continuous pixel units: `(0, 0)` is the top-left corner of the image,
//! pixel `(i, j)` covers `[i, i+1) × [j, j+1)` and its centre is `(i + ½, j + ½)`. A sample
//! at `p` adds `w·L` and `w` to every pixel whose centre is within the filter's radius, with
//! `w = f(cx − px)·f(cy − py)`; a pixel's value is `Σ w·L / Σ w` (Mitsuba normalises by the
//! sum of the filter weights, so the filter's scale does not matter). Filters with negative
//! lobes can make `Σ w` nearly cancel; such a pixel is black rather than blown up (see
//! [`Film::develop`]), which needs `Σ |w|` too.
//!
//! A crop window ([`FilmDesc::crop`]) keeps these full-frame coordinates: the film holds
//! only the window's pixels, and only the samples taken in the window (and, with
//! `sample_border`, in the filter's border around it) reach them, as in Mitsuba.

mod filters;

pub use filters::Filter;

use crate::image_io::RgbImage;
use crate::math::{Spectrum, Vec2};
use glam::Vec4;
use skeltrace_scene::{Object, ObjectKind, SceneError};

/// What a scene's `<film>` asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmDesc {
    /// Width in pixels of the full frame (`width`, Mitsuba's default 768).
    pub width: u32,
    /// Height in pixels of the full frame (`height`, default 576).
    pub height: u32,
    /// The reconstruction filter (nested `<rfilter>`, default gaussian).
    pub filter: Filter,
    /// The crop window, in pixels of the full frame: the part of the frame the image shows
    /// (`crop_offset_x`, `crop_offset_y`, `crop_width`, `crop_height`; the full frame by
    /// default). The sensor still sees the full frame: a crop is a window onto it.
    pub crop: PixelRect,
    /// Whether samples are also taken in the filter's border around the crop window, so that
    /// pixels at its edges receive the same samples as inside (`sample_border`, default
    /// false: edge pixels then see only the samples inside the window, as in Mitsuba).
    pub sample_border: bool,
}

impl Default for FilmDesc {
    /// Mitsuba's default film: 768 × 576, gaussian filter, no crop.
    fn default() -> Self {
        Self::new(768, 576, Filter::default())
    }
}

impl FilmDesc {
    /// A `width × height` film showing the full frame, without `sample_border`.
    pub fn new(width: u32, height: u32, filter: Filter) -> Self {
        Self {
            width,
            height,
            filter,
            crop: PixelRect {
                x0: 0,
                y0: 0,
                width,
                height,
            },
            sample_border: false,
        }
    }

    /// Reads a `<film type="hdrfilm">`. Output-format properties (`file_format`,
    /// `pixel_format`, `component_format`) are accepted and ignored: the command line chooses
    /// the output. A crop window that leaves the frame is an error, as in Mitsuba.
    pub fn from_object(obj: &Object) -> Result<Self, SceneError> {
        if obj.plugin != "hdrfilm" {
            return Err(obj.error(format!(
                "unsupported film '{}' (supported: hdrfilm)",
                obj.plugin
            )));
        }
        let defaults = Self::default();
        let size = |name: &str, default: u32| -> Result<u32, SceneError> {
            u32::try_from(obj.int_or(name, default.into())?)
                .ok()
                .filter(|&n| (1..=1 << 16).contains(&n))
                .ok_or_else(|| obj.property_error(name, "expected an integer in 1..=65536"))
        };
        let rfilter = obj.children_of(ObjectKind::ReconstructionFilter).next();
        let filter = match rfilter.or_else(|| obj.object("rfilter")) {
            Some(f) => Filter::from_object(f)?,
            None => defaults.filter,
        };
        let mut film = Self::new(
            size("width", defaults.width)?,
            size("height", defaults.height)?,
            filter,
        );
        let (x0, width) = crop_axis(obj, ("crop_offset_x", "crop_width"), ("width", film.width))?;
        let (y0, height) = crop_axis(
            obj,
            ("crop_offset_y", "crop_height"),
            ("height", film.height),
        )?;
        film.crop = PixelRect {
            x0,
            y0,
            width,
            height,
        };
        film.sample_border = obj.bool_or("sample_border", false)?;
        Ok(film)
    }

    /// Width over height of the full frame.
    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }

    /// The size of the developed image: the crop window's.
    pub fn image_size(&self) -> (u32, u32) {
        (self.crop.width, self.crop.height)
    }

    /// How far beyond the crop window samples are taken: the filter's border with
    /// `sample_border`, else none.
    fn sample_margin(&self) -> u32 {
        if self.sample_border {
            self.filter.border_size()
        } else {
            0
        }
    }

    /// The pixels to sample, in tiles of at most `tile × tile` pixels in row-major order: the
    /// crop window (grown by the filter's border with `sample_border`), cut along the tile
    /// grid of the full frame. Because the grid is the full frame's, a crop renders the
    /// same blocks as the full frame restricted to the window, hence the same sums.
    pub fn sample_tiles(&self, tile: u32) -> Vec<PixelRect> {
        let m = self.sample_margin();
        let grow = |r: PixelRect| PixelRect {
            x0: r.x0 - m as i32,
            y0: r.y0 - m as i32,
            width: r.width + 2 * m,
            height: r.height + 2 * m,
        };
        let frame = grow(PixelRect {
            x0: 0,
            y0: 0,
            width: self.width,
            height: self.height,
        });
        let wanted = grow(self.crop);
        PixelRect::tiles(frame.width, frame.height, tile)
            .into_iter()
            .filter_map(|t| {
                let t = PixelRect {
                    x0: t.x0 + frame.x0,
                    y0: t.y0 + frame.y0,
                    ..t
                };
                t.intersection(&wanted)
            })
            .collect()
    }

    /// The key of pixel `(x, y)` of the full frame for the sample streams: `y · width + x`
    /// inside the frame, and distinct keys above `width · height` for the border pixels
    /// around it that `sample_border` samples. A pixel's key, hence its samples, does not
    /// depend on the crop window.
    #[inline]
    pub fn pixel_index(&self, x: i32, y: i32) -> u64 {
        let (w, h) = (i64::from(self.width), i64::from(self.height));
        let (x, y) = (i64::from(x), i64::from(y));
        if (0..w).contains(&x) && (0..h).contains(&y) {
            return (y * w + x) as u64;
        }
        let m = i64::from(self.filter.border_size());
        (w * h + (y + m) * (w + 2 * m) + (x + m)) as u64
    }
}

/// One axis of the crop window, `(offset, size)` from the properties
/// `(offset_name, size_name)`, checked against the frame's `extent` (property
/// `extent_name`).
fn crop_axis(
    obj: &Object,
    (offset_name, size_name): (&str, &str),
    (extent_name, extent): (&str, u32),
) -> Result<(i32, u32), SceneError> {
    let offset = obj.int_or(offset_name, 0)?;
    let size = obj.int_or(size_name, extent.into())?;
    if !(0..i64::from(extent)).contains(&offset) {
        return Err(obj.property_error(
            offset_name,
            format!("expected an integer in 0..{extent} (the film's {extent_name} is {extent})"),
        ));
    }
    if size < 1 {
        return Err(obj.property_error(size_name, "expected a positive integer"));
    }
    if offset + size > i64::from(extent) {
        let blame = if obj.value(size_name).is_some() {
            size_name
        } else {
            offset_name
        };
        return Err(obj.property_error(
            blame,
            format!(
                "the crop window leaves the film: {offset_name} + {size_name} = {offset} + \
                 {size} > {extent_name} = {extent}"
            ),
        ));
    }
    Ok((offset as i32, size as u32))
}

/// A rectangle of pixels: `x0 ≤ x < x0 + width`, `y0 ≤ y < y0 + height`. Corners may be
/// negative: with `sample_border`, samples are taken in pixels beyond the frame's edges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// Left column.
    pub x0: i32,
    /// Top row.
    pub y0: i32,
    /// Number of columns.
    pub width: u32,
    /// Number of rows.
    pub height: u32,
}

impl PixelRect {
    /// Splits a `width × height` image into tiles of at most `tile × tile` pixels, in
    /// row-major order.
    pub fn tiles(width: u32, height: u32, tile: u32) -> Vec<PixelRect> {
        let tile = tile.max(1);
        let mut tiles = Vec::new();
        for y0 in (0..height).step_by(tile as usize) {
            for x0 in (0..width).step_by(tile as usize) {
                tiles.push(PixelRect {
                    x0: x0 as i32,
                    y0: y0 as i32,
                    width: tile.min(width - x0),
                    height: tile.min(height - y0),
                });
            }
        }
        tiles
    }

    /// The pixels in both rectangles, if any.
    pub fn intersection(&self, other: &PixelRect) -> Option<PixelRect> {
        let (x0, y0) = (self.x0.max(other.x0), self.y0.max(other.y0));
        let x1 = self.x1().min(other.x1());
        let y1 = self.y1().min(other.y1());
        (x0 < x1 && y0 < y1).then(|| PixelRect {
            x0,
            y0,
            width: (x1 - x0) as u32,
            height: (y1 - y0) as u32,
        })
    }

    /// Whether pixel `(x, y)` is in the rectangle.
    pub fn contains(&self, x: i32, y: i32) -> bool {
        (self.x0..self.x1()).contains(&x) && (self.y0..self.y1()).contains(&y)
    }

    /// One past the right column.
    fn x1(&self) -> i32 {
        self.x0 + self.width as i32
    }

    /// One past the bottom row.
    fn y1(&self) -> i32 {
        self.y0 + self.height as i32
    }
}

/// Weighted radiance sums of one tile plus the border that its samples' filter reaches
/// (Mitsuba's `ImageBlock`); blocks are merged into a [`Film`].
#[derive(Clone, Debug)]
pub struct ImageBlock {
    rect: PixelRect,
    border: u32,
    filter: Filter,
    /// `(Σ w·r, Σ w·g, Σ w·b, Σ w)` per pixel of the bordered block, row-major: one
    /// four-lane add per pixel a sample reaches.
    sums: Vec<Vec4>,
    /// `Σ |w|` per pixel, kept only for filters with negative lobes (empty otherwise, where
    /// it is `Σ w`, bit for bit).
    abs_weights: Vec<f32>,
    /// Scratch for [`ImageBlock::put`]: one sample's filter weights along x.
    weights_x: Vec<f32>,
}

impl ImageBlock {
    /// An empty block for the pixels of `rect`.
    pub fn new(rect: PixelRect, filter: Filter) -> Self {
        let border = filter.border_size();
        let (w, h) = (rect.width + 2 * border, rect.height + 2 * border);
        Self {
            rect,
            border,
            filter,
            sums: vec![Vec4::ZERO; (w * h) as usize],
            abs_weights: if filter.has_negative_lobes() {
                vec![0.0; (w * h) as usize]
            } else {
                Vec::new()
            },
            weights_x: Vec::new(),
        }
    }

    /// The bytes a block takes per pixel with `filter`: four `f32` sums, and `Σ |w|` for a
    /// filter with negative lobes.
    pub fn bytes_per_pixel(filter: &Filter) -> u64 {
        let abs_weight = if filter.has_negative_lobes() { 4 } else { 0 };
        std::mem::size_of::<Vec4>() as u64 + abs_weight
    }

    fn stride(&self) -> u32 {
        self.rect.width + 2 * self.border
    }

    /// Adds radiance `l` sampled at film position `p` (pixel units) to the pixels the filter
    /// reaches. A non-finite sample (NaN or infinite radiance from a degenerate path) counts
    /// as black, so that one bad path cannot poison a pixel.
    pub fn put(&mut self, p: Vec2, l: Spectrum) {
        let l = if l.is_finite() { l } else { Spectrum::ZERO };
        let weighted = Vec4::new(l.x, l.y, l.z, 1.0);
        let r = self.filter.radius();
        let border = self.border as i32;
        // The block's first (border) pixel and its extent, in frame coordinates.
        let (bx, by) = (self.rect.x0 - border, self.rect.y0 - border);
        let stride = self.stride() as i32;
        let rows = (self.rect.height + 2 * self.border) as i32;
        // Pixels whose centre `c + ½` is within the radius. Offsets are taken in frame
        // coordinates, so a pixel's weights do not depend on which block it falls in: a crop
        // window's blocks give the bits of the full frame's.
        let x_lo = ((p.x - 0.5 - r).ceil() as i32).max(bx);
        let y_lo = ((p.y - 0.5 - r).ceil() as i32).max(by);
        let x_hi = ((p.x - 0.5 + r).floor() as i32).min(bx + stride - 1);
        let y_hi = ((p.y - 0.5 + r).floor() as i32).min(by + rows - 1);
        // The filter is separable: its weights along x are the same on every row.
        let filter = self.filter;
        self.weights_x.clear();
        let eval_x = |x: i32| filter.eval(x as f32 + 0.5 - p.x);
        self.weights_x.extend((x_lo..=x_hi).map(eval_x));
        for y in y_lo..=y_hi {
            let wy = self.filter.eval(y as f32 + 0.5 - p.y);
            if wy == 0.0 {
                continue;
            }
            let row = ((y - by) * stride - bx) as isize;
            let start = (row + x_lo as isize) as usize;
            let cells = &mut self.sums[start..start + self.weights_x.len()];
            for (cell, &wx) in cells.iter_mut().zip(&self.weights_x) {
                *cell += weighted * (wy * wx);
            }
            if let Some(abs) = self
                .abs_weights
                .get_mut(start..start + self.weights_x.len())
            {
                for (abs, &wx) in abs.iter_mut().zip(&self.weights_x) {
                    *abs += (wy * wx).abs();
                }
            }
        }
    }
}

/// The accumulated image: per-pixel weighted sums over all the samples taken so far, for the
/// pixels of the crop window.
///
/// Sums are kept in `f64` so that long progressive renders do not lose precision.
#[derive(Clone, Debug)]
pub struct Film {
    desc: FilmDesc,
    data: Vec<[f64; CHANNELS]>,
}

/// The sums kept per pixel: weighted RGB, the weight, and the weight's magnitude.
const CHANNELS: usize = 5;

/// The smallest `|Σ w| / Σ |w|` of a developed pixel: below it the weights nearly cancel
/// (a filter with negative lobes and few samples), and `Σ w·L / Σ w` would amplify the
/// radiance by more than a thousand, so the pixel is black instead. Nonnegative filters
/// have a ratio of 1 wherever a sample landed.
const MIN_WEIGHT_RATIO: f64 = 1e-3;

impl Film {
    /// An empty film.
    pub fn new(desc: FilmDesc) -> Self {
        let (w, h) = desc.image_size();
        Self {
            desc,
            data: vec![[0.0; CHANNELS]; w as usize * h as usize],
        }
    }

    /// The film's size, crop window and filter.
    pub fn desc(&self) -> &FilmDesc {
        &self.desc
    }

    /// An empty block for the pixels of `rect`, with this film's filter.
    pub fn block(&self, rect: PixelRect) -> ImageBlock {
        ImageBlock::new(rect, self.desc.filter)
    }

    /// Adds a block's sums; the parts of its border outside the crop window are dropped
    /// (Mitsuba's `hdrfilm`).
    pub fn merge(&mut self, block: &ImageBlock) {
        let stride = block.stride();
        let crop = self.desc.crop;
        let ox = block.rect.x0 - block.border as i32;
        let oy = block.rect.y0 - block.border as i32;
        for (i, cell) in block.sums.iter().enumerate() {
            let x = ox + (i as u32 % stride) as i32;
            let y = oy + (i as u32 / stride) as i32;
            if !crop.contains(x, y) {
                continue;
            }
            let index = (y - crop.y0) as usize * crop.width as usize + (x - crop.x0) as usize;
            let acc = &mut self.data[index];
            for (acc, &sum) in acc.iter_mut().zip(&cell.to_array()) {
                *acc += f64::from(sum);
            }
            acc[4] += f64::from(block.abs_weights.get(i).copied().unwrap_or(cell.w));
        }
    }

    /// The image of the crop window: each pixel's weighted mean radiance `Σ w·L / Σ w`;
    /// black where no sample reached, or where the weights nearly cancel or sum to a
    /// negative number (`Σ w ≤ 10⁻³ · Σ |w|`, possible only with negative lobes).
    pub fn develop(&self) -> RgbImage {
        let data = self
            .data
            .iter()
            .map(|&[r, g, b, w, abs_w]| {
                if w > MIN_WEIGHT_RATIO * abs_w && w > 0.0 {
                    [(r / w) as f32, (g / w) as f32, (b / w) as f32]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        let (width, height) = self.desc.image_size();
        RgbImage {
            width,
            height,
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samplers::Pcg32;

    fn desc(width: u32, height: u32, filter: Filter) -> FilmDesc {
        FilmDesc::new(width, height, filter)
    }

    fn random_splats(n: usize, w: u32, h: u32, seed: u64) -> Vec<(Vec2, Spectrum)> {
        let mut rng = Pcg32::new(seed, 1);
        (0..n)
            .map(|_| {
                let p = Vec2::new(rng.next_f32() * w as f32, rng.next_f32() * h as f32);
                let l = Spectrum::new(rng.next_f32(), rng.next_f32(), 2.0 * rng.next_f32());
                (p, l)
            })
            .collect()
    }

    /// Brute force: every pixel against every sample, with the filter's definition.
    fn oracle(d: FilmDesc, splats: &[(Vec2, Spectrum)]) -> Vec<[f64; CHANNELS]> {
        let mut out = vec![[0.0f64; CHANNELS]; (d.width * d.height) as usize];
        for (j, row) in out.chunks_mut(d.width as usize).enumerate() {
            for (i, acc) in row.iter_mut().enumerate() {
                for (p, l) in splats {
                    let w =
                        d.filter.eval(i as f32 + 0.5 - p.x) * d.filter.eval(j as f32 + 0.5 - p.y);
                    acc[0] += f64::from(w * l.x);
                    acc[1] += f64::from(w * l.y);
                    acc[2] += f64::from(w * l.z);
                    acc[3] += f64::from(w);
                    acc[4] += f64::from(w.abs());
                }
            }
        }
        out
    }

    /// Splatting tile by tile, each sample into the tile that holds it, then merging, equals
    /// the brute-force sums for every filter and tile size.
    #[test]
    fn tiled_splatting_matches_brute_force() {
        for filter in [
            Filter::default_box(),
            Filter::Tent { radius: 1.0 },
            Filter::Gaussian { stddev: 0.5 },
            Filter::Tent { radius: 2.7 },
            Filter::Mitchell {
                b: 1.0 / 3.0,
                c: 1.0 / 3.0,
            },
            Filter::Lanczos { lobes: 3 },
        ] {
            for tile in [1, 3, 8, 32] {
                let d = desc(11, 7, filter);
                let splats = random_splats(300, d.width, d.height, tile.into());
                let mut film = Film::new(d);
                for rect in PixelRect::tiles(d.width, d.height, tile) {
                    let mut block = film.block(rect);
                    for (p, l) in &splats {
                        if rect.contains(p.x as i32, p.y as i32) {
                            block.put(*p, *l);
                        }
                    }
                    film.merge(&block);
                }
                for (got, want) in film.data.iter().zip(oracle(d, &splats)) {
                    for c in 0..CHANNELS {
                        assert!((got[c] - want[c]).abs() < 1e-4, "{filter:?} tile {tile}");
                    }
                }
            }
        }
    }

    /// A constant radiance develops to that constant wherever samples landed, whatever the
    /// filter: the normalisation by the sum of weights.
    #[test]
    fn constant_radiance_develops_to_itself() {
        let d = desc(9, 5, Filter::Gaussian { stddev: 0.5 });
        let mut film = Film::new(d);
        let mut block = film.block(PixelRect {
            x0: 0,
            y0: 0,
            width: 9,
            height: 5,
        });
        let c = Spectrum::new(0.25, 1.5, 3.0);
        for (p, _) in random_splats(2000, 9, 5, 3) {
            block.put(p, c);
        }
        film.merge(&block);
        for px in film.develop().data {
            for (k, v) in px.iter().enumerate() {
                assert!((v - c[k]).abs() <= c[k] * 1e-4);
            }
        }
    }

    /// With negative lobes a pixel's weights can cancel: two samples whose Lanczos weights
    /// are `+w` and `−w(1 − 10⁻⁵)` would give `Σ w·L / Σ w` of order 10⁵·L. Such a pixel is
    /// black; the others stay bounded by the radiance times `1 / MIN_WEIGHT_RATIO`.
    #[test]
    fn cancelling_weights_do_not_blow_up() {
        let f = Filter::Lanczos { lobes: 3 };
        let negative = f.eval(1.5);
        assert!(negative < 0.0);
        // The offset in (0.5, 1) where the filter is -negative·(1 − 1e-5), by bisection.
        let target = -negative * (1.0 - 1e-5);
        let (mut lo, mut hi) = (0.5f32, 1.0f32);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f.eval(mid) > target {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let d = desc(6, 5, f);
        let mut film = Film::new(d);
        let mut block = film.block(PixelRect {
            x0: 0,
            y0: 0,
            width: 6,
            height: 5,
        });
        // Both samples on the row of pixel (2, 2), centre (2.5, 2.5).
        block.put(Vec2::new(2.5 + lo, 2.5), Spectrum::splat(1.0));
        block.put(Vec2::new(2.5 - 1.5, 2.5), Spectrum::splat(3.0));
        film.merge(&block);
        let [_, _, _, w, abs_w] = film.data[2 * 6 + 2];
        assert!(
            w.abs() < 1e-3 * abs_w,
            "the weights do not cancel: {w} of {abs_w}"
        );
        let img = film.develop();
        assert_eq!(img.pixel(2, 2), [0.0; 3]);
        for p in &img.data {
            assert!(
                p.iter().all(|v| v.abs() <= 3.0 / MIN_WEIGHT_RATIO as f32),
                "{p:?}"
            );
        }
    }

    /// A NaN or infinite sample develops exactly like a black one.
    #[test]
    fn non_finite_samples_count_as_black() {
        let d = desc(6, 4, Filter::Tent { radius: 1.0 });
        let rect = PixelRect {
            x0: 0,
            y0: 0,
            width: 6,
            height: 4,
        };
        let render = |bad: Spectrum| {
            let mut film = Film::new(d);
            let mut block = film.block(rect);
            for (p, l) in random_splats(100, 6, 4, 9) {
                block.put(p, l);
            }
            block.put(Vec2::new(2.3, 1.7), bad);
            film.merge(&block);
            film.develop()
        };
        let black = render(Spectrum::ZERO);
        assert_eq!(render(Spectrum::new(f32::NAN, 1.0, 1.0)), black);
        assert_eq!(render(Spectrum::splat(f32::INFINITY)), black);
    }

    /// The sampled tiles cover the crop window (grown by the filter's border with
    /// `sample_border`) exactly once, each inside one tile of the full frame's grid, for
    /// random windows; pixel keys are `y·width + x` in the frame and distinct over all the
    /// pixels `sample_border` can reach.
    #[test]
    fn sample_tiles_cut_the_window_along_the_frame_grid() {
        let mut rng = Pcg32::new(4, 4);
        for trial in 0..200 {
            let filter = [Filter::default_box(), Filter::Gaussian { stddev: 0.5 }][trial % 2];
            let (w, h) = (
                1 + (rng.next_f32() * 40.0) as u32,
                1 + (rng.next_f32() * 30.0) as u32,
            );
            let mut d = desc(w, h, filter);
            let x0 = (rng.next_f32() * w as f32) as u32;
            let y0 = (rng.next_f32() * h as f32) as u32;
            d.crop = PixelRect {
                x0: x0 as i32,
                y0: y0 as i32,
                width: 1 + (rng.next_f32() * (w - x0) as f32) as u32 % (w - x0),
                height: 1 + (rng.next_f32() * (h - y0) as f32) as u32 % (h - y0),
            };
            d.sample_border = trial % 4 < 2;
            let m = if d.sample_border {
                filter.border_size() as i32
            } else {
                0
            };
            let tile = 1 + (rng.next_f32() * 9.0) as u32;
            let mut seen = std::collections::HashMap::new();
            for t in d.sample_tiles(tile) {
                let cell = |v: i32| (v + m).div_euclid(tile as i32);
                let last = (t.x0 + t.width as i32 - 1, t.y0 + t.height as i32 - 1);
                assert_eq!(
                    (cell(t.x0), cell(t.y0)),
                    (cell(last.0), cell(last.1)),
                    "{t:?}"
                );
                for y in t.y0..=last.1 {
                    for x in t.x0..=last.0 {
                        *seen.entry((x, y)).or_insert(0) += 1;
                    }
                }
            }
            let c = d.crop;
            let (cw, ch) = (c.width as i32 + 2 * m, c.height as i32 + 2 * m);
            assert_eq!(seen.len() as i32, cw * ch);
            for y in c.y0 - m..c.y0 - m + ch {
                for x in c.x0 - m..c.x0 - m + cw {
                    assert_eq!(seen.get(&(x, y)), Some(&1), "{d:?} tile {tile}");
                }
            }
            let b = filter.border_size() as i32;
            let mut keys = std::collections::HashSet::new();
            for y in -b..h as i32 + b {
                for x in -b..w as i32 + b {
                    let k = d.pixel_index(x, y);
                    if (0..w as i32).contains(&x) && (0..h as i32).contains(&y) {
                        assert_eq!(k, (y * w as i32 + x) as u64);
                    }
                    assert!(keys.insert(k), "key {k} of ({x}, {y}) taken");
                }
            }
        }
    }

    #[test]
    fn tiles_cover_the_image_once() {
        for (w, h, t) in [(1, 1, 16), (17, 5, 4), (64, 64, 16), (33, 31, 32)] {
            let mut seen = vec![0u8; (w * h) as usize];
            for r in PixelRect::tiles(w, h, t) {
                for y in r.y0..r.y0 + r.height as i32 {
                    for x in r.x0..r.x0 + r.width as i32 {
                        seen[(y * w as i32 + x) as usize] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&n| n == 1));
        }
    }
}
