//! Image texture (Mitsuba's `bitmap`).
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `filename` | string | — | Image file (PNG, JPEG, TGA, BMP, PPM/PGM, OpenEXR, Radiance HDR, PFM), relative to the scene |
//! | `filter_type` | string | `bilinear` | `bilinear` interpolation or `nearest` texel |
//! | `wrap_mode` | string | `repeat` | Outside `[0, 1]²`: `repeat`, `mirror` or `clamp` |
//! | `raw` | boolean | false | Use 8/16-bit values as they are instead of sRGB-decoding them |
//! | `to_uv` | transform | identity | Map applied to the texture coordinates first |
//!
//! As in Mitsuba 3, `v = 0` is the image's top row and texel `(i, j)` has its centre at
//! `((i + ½) / width, (j + ½) / height)`; 8- and 16-bit images are converted to linear RGB when
//! loaded, so interpolation happens in linear space. 8-bit images keep a byte per channel,
//! indexing the linear values of the 256 codes: lookups land at random places of large images,
//! so their cost is cache misses, which a quarter of the memory of floats cuts.
//!
//! ```xml
//! <texture type="bitmap" name="reflectance">
//!     <string name="filename" value="textures/wood.jpg"/>
//!     <string name="filter_type" value="bilinear"/>
//! </texture>
//! ```

use super::{Texture, UvTransform};
use crate::image_io::TexelImage;
use crate::interaction::SurfaceInteraction;
use crate::materials::{choice, MaterialLoader};
use crate::math::{luminance, Spectrum, Vec2, Vec3};
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// How texels are combined at a lookup.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FilterType {
    /// Bilinear interpolation of the four nearest texel centres.
    Bilinear,
    /// The texel containing the point.
    Nearest,
}

/// How texel indices outside the image are mapped back into it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WrapMode {
    /// Periodic tiling.
    Repeat,
    /// Tiling with every other copy mirrored.
    Mirror,
    /// The nearest edge texel.
    Clamp,
}

impl WrapMode {
    /// Maps texel index `i` into `0..n`.
    fn wrap(self, i: i64, n: i64) -> usize {
        self.wrap_pair(i, n).0
    }

    /// Maps the neighbouring texel indices `i` and `i + 1` into `0..n`, with at most one
    /// integer division (none inside the image), where wrapping each would take one apiece:
    /// bilinear lookups need four texels, and the divisions were most of their cost.
    fn wrap_pair(self, i: i64, n: i64) -> (usize, usize) {
        /// `j` and `j + 1` for `j` in `0..period`, the latter wrapped to 0 at `period`.
        fn periodic(i: i64, period: i64) -> (i64, i64) {
            let j = if (0..period).contains(&i) {
                i
            } else {
                i.rem_euclid(period)
            };
            (j, if j + 1 == period { 0 } else { j + 1 })
        }
        let (a, b) = match self {
            WrapMode::Repeat => periodic(i, n),
            WrapMode::Mirror => {
                let fold = |j: i64| if j >= n { 2 * n - j - 1 } else { j };
                let (j0, j1) = periodic(i, 2 * n);
                (fold(j0), fold(j1))
            }
            WrapMode::Clamp => (i.clamp(0, n - 1), (i + 1).clamp(0, n - 1)),
        };
        (a as usize, b as usize)
    }
}

/// A texture looked up in an RGB image.
#[derive(Debug)]
pub struct BitmapTexture {
    /// Shared with the loader's cache, so an image used by several textures is held once.
    texels: Arc<TexelImage>,
    width: u32,
    height: u32,
    filter: FilterType,
    wrap: WrapMode,
    to_uv: UvTransform,
    mean: Spectrum,
}

impl BitmapTexture {
    /// A texture over `image` (which must have at least one pixel).
    pub fn new(
        image: Arc<TexelImage>,
        filter: FilterType,
        wrap: WrapMode,
        to_uv: UvTransform,
    ) -> Self {
        let sum = (0..image.len()).fold(Vec3::ZERO, |acc, i| acc + Vec3::from_array(image.get(i)));
        let mean = sum / image.len().max(1) as f32;
        Self {
            width: image.width(),
            height: image.height(),
            texels: image,
            filter,
            wrap,
            to_uv,
            mean,
        }
    }

    /// Builds the texture from its scene object; the image is loaded through `loader`'s cache.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        loader.check_properties(
            obj,
            &["filename", "filter_type", "wrap_mode", "raw", "to_uv"],
        )?;
        let filename = obj
            .string("filename")?
            .ok_or_else(|| obj.error("missing required property 'filename'"))?;
        let filter = choice(
            obj,
            "filter_type",
            &[
                ("bilinear", FilterType::Bilinear),
                ("nearest", FilterType::Nearest),
            ],
            FilterType::Bilinear,
        )?;
        let wrap = choice(
            obj,
            "wrap_mode",
            &[
                ("repeat", WrapMode::Repeat),
                ("mirror", WrapMode::Mirror),
                ("clamp", WrapMode::Clamp),
            ],
            WrapMode::Repeat,
        )?;
        let raw = obj.bool_or("raw", false)?;
        let image = loader.bitmap(obj, filename, raw)?;
        if image.is_empty() {
            return Err(obj.error(format!("'{filename}' has no pixels")));
        }
        let to_uv = UvTransform::new(obj.transform("to_uv")?);
        Ok(Self::new(image, filter, wrap, to_uv))
    }

    fn texel(&self, x: i64, y: i64) -> Vec3 {
        let (w, h) = (self.width as i64, self.height as i64);
        let x = self.wrap.wrap(x, w);
        let y = self.wrap.wrap(y, h);
        Vec3::from_array(self.texels.get(y * self.width as usize + x))
    }

    /// The texels at `(x, y)`, `(x + 1, y)`, `(x, y + 1)` and `(x + 1, y + 1)`, wrapped.
    fn texel_quad(&self, x: i64, y: i64) -> [Vec3; 4] {
        let (w, h) = (self.width as i64, self.height as i64);
        let (x0, x1) = self.wrap.wrap_pair(x, w);
        let (y0, y1) = self.wrap.wrap_pair(y, h);
        let (row0, row1) = (y0 * self.width as usize, y1 * self.width as usize);
        let t = |i: usize| Vec3::from_array(self.texels.get(i));
        [t(row0 + x0), t(row0 + x1), t(row1 + x0), t(row1 + x1)]
    }

    /// The filtered value at texture coordinates `uv` (after `to_uv`).
    fn lookup(&self, uv: Vec2) -> Vec3 {
        let res = Vec2::new(self.width as f32, self.height as f32);
        match self.filter {
            FilterType::Nearest => {
                let p = (uv * res).floor();
                self.texel(p.x as i64, p.y as i64)
            }
            FilterType::Bilinear => {
                // Texel centres sit at half-integer positions.
                let p = uv * res - 0.5;
                let p0 = p.floor();
                let f = p - p0;
                let [t00, t10, t01, t11] = self.texel_quad(p0.x as i64, p0.y as i64);
                let top = t00.lerp(t10, f.x);
                let bottom = t01.lerp(t11, f.x);
                top.lerp(bottom, f.y)
            }
        }
    }
}

impl Texture for BitmapTexture {
    fn eval(&self, si: &SurfaceInteraction) -> Spectrum {
        self.lookup(self.to_uv.apply(si.uv))
    }

    /// The derivative of the bilinear interpolation of the texels' luminances, as in
    /// Mitsuba; zero for `nearest`, which is constant almost everywhere.
    fn eval_1_grad(&self, si: &SurfaceInteraction) -> Option<Vec2> {
        if self.filter == FilterType::Nearest {
            return Some(Vec2::ZERO);
        }
        let res = Vec2::new(self.width as f32, self.height as f32);
        let p = self.to_uv.apply(si.uv) * res - 0.5;
        let p0 = p.floor();
        let (w1, w0) = (p - p0, Vec2::ONE - (p - p0));
        let [f00, f10, f01, f11] = self.texel_quad(p0.x as i64, p0.y as i64).map(luminance);
        let df_xy = Vec2::new(
            w0.y * (f10 - f00) + w1.y * (f11 - f01),
            w0.x * (f01 - f00) + w1.x * (f11 - f10),
        );
        Some(self.to_uv.pull_back(res * df_xy))
    }

    fn mean(&self) -> Spectrum {
        self.mean
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::image_io::{PalettedImage, RgbImage};
    use proptest::prelude::*;

    fn image(w: u32, h: u32) -> RgbImage {
        let data = (0..w * h)
            .map(|i| [i as f32, (i * i) as f32 * 0.1, 1.0 - i as f32])
            .collect();
        RgbImage {
            width: w,
            height: h,
            data,
        }
    }

    fn texture(img: TexelImage, filter: FilterType, wrap: WrapMode) -> BitmapTexture {
        BitmapTexture::new(Arc::new(img), filter, wrap, UvTransform::IDENTITY)
    }

    proptest! {
        #[test]
        fn wrap_modes_stay_in_range_and_fix_the_inside(i in -50i64..50, n in 1i64..7) {
            for mode in [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp] {
                let j = mode.wrap(i, n);
                prop_assert!((j as i64) < n);
                if (0..n).contains(&i) {
                    prop_assert_eq!(j as i64, i);
                }
            }
            prop_assert_eq!(WrapMode::Repeat.wrap(i, n), WrapMode::Repeat.wrap(i + n, n));
            prop_assert_eq!(WrapMode::Mirror.wrap(i, n), WrapMode::Mirror.wrap(-1 - i, n));
        }

        /// Both indices of a pair wrap as the direct formulas (one `rem_euclid` each) do.
        #[test]
        fn wrap_pairs_wrap_each_index(i in -60i64..60, n in 1i64..9) {
            let direct = |mode, i: i64| match mode {
                WrapMode::Repeat => i.rem_euclid(n),
                WrapMode::Mirror => {
                    let j = i.rem_euclid(2 * n);
                    if j >= n { 2 * n - j - 1 } else { j }
                }
                WrapMode::Clamp => i.clamp(0, n - 1),
            } as usize;
            for mode in [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp] {
                prop_assert_eq!(mode.wrap_pair(i, n), (direct(mode, i), direct(mode, i + 1)));
            }
        }

        #[test]
        fn bilinear_hits_texel_centres_and_stays_in_their_hull(
            x in 0u32..4, y in 0u32..3, fu in 0.0f32..1.0, fv in 0.0f32..1.0
        ) {
            let img = image(4, 3);
            let tex = texture(img.clone().into(), FilterType::Bilinear, WrapMode::Clamp);
            let centre = Vec2::new((x as f32 + 0.5) / 4.0, (y as f32 + 0.5) / 3.0);
            let want = Vec3::from_array(img.pixel(x, y));
            prop_assert!((tex.lookup(centre) - want).abs().max_element() < 1e-4);
            let v = tex.lookup(Vec2::new(fu, fv));
            let lo = img.data.iter().fold(Vec3::INFINITY, |a, p| a.min(Vec3::from_array(*p)));
            let hi = img.data.iter().fold(Vec3::NEG_INFINITY, |a, p| a.max(Vec3::from_array(*p)));
            prop_assert!(v.cmpge(lo - 1e-4).all() && v.cmple(hi + 1e-4).all());
        }

        /// A texture over an 8-bit image's codes evaluates, bit for bit, as one over the
        /// float pixels those codes stand for: value, luminance gradient and mean.
        #[test]
        fn paletted_and_float_texels_give_the_same_bits(
            w in 1u32..7, h in 1u32..7, seed: u64, uvs in prop::collection::vec((-2.0f32..3.0, -2.0f32..3.0), 8),
        ) {
            let mut state = seed;
            let mut next = move || {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                (state >> 33) as u32
            };
            let table: Box<[f32; 256]> = Box::new(std::array::from_fn(|_| next() as f32 / 3e9));
            let codes: Vec<[u8; 3]> = (0..w * h).map(|_| [0; 3].map(|_: u8| next() as u8)).collect();
            let floats = RgbImage {
                width: w,
                height: h,
                data: codes.iter().map(|c| c.map(|c| table[usize::from(c)])).collect(),
            };
            let paletted = TexelImage::Paletted(PalettedImage { width: w, height: h, table, codes });
            let bits = |v: Vec3| v.to_array().map(f32::to_bits);
            for filter in [FilterType::Bilinear, FilterType::Nearest] {
                for wrap in [WrapMode::Repeat, WrapMode::Mirror, WrapMode::Clamp] {
                    let a = texture(paletted.clone(), filter, wrap);
                    let b = texture(floats.clone().into(), filter, wrap);
                    prop_assert_eq!(bits(a.mean()), bits(b.mean()));
                    for &(u, v) in &uvs {
                        let si = SurfaceInteraction::at_uv(Vec2::new(u, v));
                        prop_assert_eq!(bits(a.eval(&si)), bits(b.eval(&si)));
                        let grad = |t: &BitmapTexture| t.eval_1_grad(&si).map(|g| g.to_array().map(f32::to_bits));
                        prop_assert_eq!(grad(&a), grad(&b));
                    }
                }
            }
        }
    }

    #[test]
    fn v_zero_is_the_top_row() {
        let img = image(2, 2);
        let tex = texture(img.clone().into(), FilterType::Nearest, WrapMode::Repeat);
        assert_eq!(
            tex.lookup(Vec2::new(0.1, 0.1)),
            Vec3::from_array(img.pixel(0, 0))
        );
        assert_eq!(
            tex.lookup(Vec2::new(0.9, 0.9)),
            Vec3::from_array(img.pixel(1, 1))
        );
        let mean = img.data.iter().map(|p| Vec3::from_array(*p)).sum::<Vec3>() / 4.0;
        assert!((tex.mean() - mean).abs().max_element() < 1e-6);
    }
}
