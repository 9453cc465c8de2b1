//! The film (Mitsuba 3's `hdrfilm`): filtered splatting of radiance samples into pixels.
//!
//! Film coordinates are continuous pixel units: `(0, 0)` is the top-left corner of the image,
//! pixel `(i, j)` covers `[i, i+1) × [j, j+1)` and its centre is `(i + ½, j + ½)`. A sample
//! at `p` adds `w·L` and `w` to every pixel whose centre is within the filter's radius, with
//! `w = f(cx − px)·f(cy − py)`; a pixel's value is `Σ w·L / Σ w` (Mitsuba normalises by the
//! sum of the filter weights, so the filter's scale does not matter).

mod filters;

pub use filters::Filter;

use crate::image_io::RgbImage;
use crate::math::{Spectrum, Vec2};
use skeltrace_scene::{Object, ObjectKind, SceneError};

/// What a scene's `<film>` asks for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilmDesc {
    /// Width in pixels (`width`, Mitsuba's default 768).
    pub width: u32,
    /// Height in pixels (`height`, default 576).
    pub height: u32,
    /// The reconstruction filter (nested `<rfilter>`, default gaussian).
    pub filter: Filter,
}

impl Default for FilmDesc {
    /// Mitsuba's default film: 768 × 576, gaussian filter.
    fn default() -> Self {
        Self {
            width: 768,
            height: 576,
            filter: Filter::default(),
        }
    }
}

impl FilmDesc {
    /// Reads a `<film type="hdrfilm">`. Output-format properties (`file_format`,
    /// `pixel_format`, `component_format`) are accepted and ignored: the command line chooses
    /// the output. Crop windows are not implemented and are an error.
    pub fn from_object(obj: &Object) -> Result<Self, SceneError> {
        if obj.plugin != "hdrfilm" {
            return Err(obj.error(format!(
                "unsupported film '{}' (supported: hdrfilm)",
                obj.plugin
            )));
        }
        for crop in [
            "crop_offset_x",
            "crop_offset_y",
            "crop_width",
            "crop_height",
        ] {
            if obj.value(crop).is_some() {
                return Err(obj.property_error(
                    crop,
                    "expected no crop window (crop windows are not supported)",
                ));
            }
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
        Ok(Self {
            width: size("width", defaults.width)?,
            height: size("height", defaults.height)?,
            filter,
        })
    }

    /// Width over height.
    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }
}

/// A rectangle of pixels: `x0 ≤ x < x0 + width`, `y0 ≤ y < y0 + height`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// Left column.
    pub x0: u32,
    /// Top row.
    pub y0: u32,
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
                    x0,
                    y0,
                    width: tile.min(width - x0),
                    height: tile.min(height - y0),
                });
            }
        }
        tiles
    }
}

/// Weighted radiance sums of one tile plus the border that its samples' filter reaches
/// (Mitsuba's `ImageBlock`); blocks are merged into a [`Film`].
#[derive(Clone, Debug)]
pub struct ImageBlock {
    rect: PixelRect,
    border: u32,
    filter: Filter,
    /// `(Σ w·r, Σ w·g, Σ w·b, Σ w)` per pixel of the bordered block, row-major.
    data: Vec<[f32; 4]>,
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
            data: vec![[0.0; 4]; (w * h) as usize],
        }
    }

    fn stride(&self) -> u32 {
        self.rect.width + 2 * self.border
    }

    /// Adds radiance `l` sampled at film position `p` (pixel units) to the pixels the filter
    /// reaches. A non-finite sample (NaN or infinite radiance from a degenerate path) counts
    /// as black, so that one bad path cannot poison a pixel.
    pub fn put(&mut self, p: Vec2, l: Spectrum) {
        let l = if l.is_finite() { l } else { Spectrum::ZERO };
        let r = self.filter.radius();
        // Position relative to the centre of the block's first (border) pixel.
        let px = p.x - (self.rect.x0 as f32 - self.border as f32) - 0.5;
        let py = p.y - (self.rect.y0 as f32 - self.border as f32) - 0.5;
        let stride = self.stride();
        let rows = self.rect.height + 2 * self.border;
        let x_lo = (px - r).ceil().max(0.0) as u32;
        let y_lo = (py - r).ceil().max(0.0) as u32;
        let x_hi = ((px + r).floor() as i64).min(stride as i64 - 1);
        let y_hi = ((py + r).floor() as i64).min(rows as i64 - 1);
        for y in y_lo as i64..=y_hi {
            let wy = self.filter.eval(y as f32 - py);
            if wy == 0.0 {
                continue;
            }
            for x in x_lo as i64..=x_hi {
                let w = wy * self.filter.eval(x as f32 - px);
                let cell = &mut self.data[(y as u32 * stride + x as u32) as usize];
                cell[0] += w * l.x;
                cell[1] += w * l.y;
                cell[2] += w * l.z;
                cell[3] += w;
            }
        }
    }
}

/// The accumulated image: per-pixel weighted sums over all the samples taken so far.
///
/// Sums are kept in `f64` so that long progressive renders do not lose precision.
#[derive(Clone, Debug)]
pub struct Film {
    desc: FilmDesc,
    data: Vec<[f64; 4]>,
}

impl Film {
    /// An empty film.
    pub fn new(desc: FilmDesc) -> Self {
        Self {
            desc,
            data: vec![[0.0; 4]; desc.width as usize * desc.height as usize],
        }
    }

    /// The film's size and filter.
    pub fn desc(&self) -> &FilmDesc {
        &self.desc
    }

    /// An empty block for the pixels of `rect`, with this film's filter.
    pub fn block(&self, rect: PixelRect) -> ImageBlock {
        ImageBlock::new(rect, self.desc.filter)
    }

    /// Adds a block's sums; the parts of its border outside the image are dropped (Mitsuba's
    /// `hdrfilm` without `sample_border`).
    pub fn merge(&mut self, block: &ImageBlock) {
        let stride = block.stride();
        let ox = block.rect.x0 as i64 - block.border as i64;
        let oy = block.rect.y0 as i64 - block.border as i64;
        for (i, cell) in block.data.iter().enumerate() {
            let x = ox + (i as u32 % stride) as i64;
            let y = oy + (i as u32 / stride) as i64;
            if x < 0 || y < 0 || x >= self.desc.width as i64 || y >= self.desc.height as i64 {
                continue;
            }
            let acc = &mut self.data[(y * self.desc.width as i64 + x) as usize];
            for c in 0..4 {
                acc[c] += f64::from(cell[c]);
            }
        }
    }

    /// The image: each pixel's weighted mean radiance (black where no sample reached).
    pub fn develop(&self) -> RgbImage {
        let data = self
            .data
            .iter()
            .map(|&[r, g, b, w]| {
                if w > 0.0 {
                    [(r / w) as f32, (g / w) as f32, (b / w) as f32]
                } else {
                    [0.0; 3]
                }
            })
            .collect();
        RgbImage {
            width: self.desc.width,
            height: self.desc.height,
            data,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::samplers::Pcg32;

    fn desc(width: u32, height: u32, filter: Filter) -> FilmDesc {
        FilmDesc {
            width,
            height,
            filter,
        }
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
    fn oracle(d: FilmDesc, splats: &[(Vec2, Spectrum)]) -> Vec<[f64; 4]> {
        let mut out = vec![[0.0f64; 4]; (d.width * d.height) as usize];
        for (j, row) in out.chunks_mut(d.width as usize).enumerate() {
            for (i, acc) in row.iter_mut().enumerate() {
                for (p, l) in splats {
                    let w =
                        d.filter.eval(i as f32 + 0.5 - p.x) * d.filter.eval(j as f32 + 0.5 - p.y);
                    acc[0] += f64::from(w * l.x);
                    acc[1] += f64::from(w * l.y);
                    acc[2] += f64::from(w * l.z);
                    acc[3] += f64::from(w);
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
        ] {
            for tile in [1, 3, 8, 32] {
                let d = desc(11, 7, filter);
                let splats = random_splats(300, d.width, d.height, tile.into());
                let mut film = Film::new(d);
                for rect in PixelRect::tiles(d.width, d.height, tile) {
                    let mut block = film.block(rect);
                    for (p, l) in &splats {
                        let (x, y) = (p.x as u32, p.y as u32);
                        if (rect.x0..rect.x0 + rect.width).contains(&x)
                            && (rect.y0..rect.y0 + rect.height).contains(&y)
                        {
                            block.put(*p, *l);
                        }
                    }
                    film.merge(&block);
                }
                for (got, want) in film.data.iter().zip(oracle(d, &splats)) {
                    for c in 0..4 {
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

    #[test]
    fn tiles_cover_the_image_once() {
        for (w, h, t) in [(1, 1, 16), (17, 5, 4), (64, 64, 16), (33, 31, 32)] {
            let mut seen = vec![0u8; (w * h) as usize];
            for r in PixelRect::tiles(w, h, t) {
                for y in r.y0..r.y0 + r.height {
                    for x in r.x0..r.x0 + r.width {
                        seen[(y * w + x) as usize] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&n| n == 1));
        }
    }
}
