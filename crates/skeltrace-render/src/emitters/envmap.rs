//! Mitsuba's `envmap` emitter: an equirectangular (latitude–longitude) image at infinity.
//!
//! Orientation as Mitsuba 3: a local direction `v = to_worldᵀ d` has texture coordinates
//! `u = atan2(v.x, −v.z) / 2π`, `v = acos(v.y) / π` (row 0 of the image is the `+y` pole).
//! Radiance is `scale` times the bilinearly interpolated image, with Mitsuba 3's texel
//! positions: texel `(i, j)` of a `w × h` image sits at `u = (i + ½) / w` (wrapping around)
//! but at `v = j / (h − 1)`, so that the first and last rows lie on the poles. Directions are
//! sampled from a piecewise-constant density over the cells between texel positions (the
//! cells the bilinear lookup interpolates across), proportional to the mean luminance of a
//! cell's four corner texels × sin θ, so the density per solid angle is
//! `p(u, v) / (2π² sin θ)` and it is positive wherever the radiance is.

use super::{DirectionSample, Distribution2D, Emitter, EmitterFlags};
use crate::digest::ContentHasher;
use crate::math::{luminance, Mat4, Spectrum, Vec2, Vec3};
use glam::Mat3;
use std::f32::consts::{PI, TAU};

/// An environment map.
#[derive(Debug)]
pub struct EnvironmentMap {
    width: usize,
    height: usize,
    /// Row-major linear RGB, already multiplied by `scale`.
    pixels: Vec<Spectrum>,
    to_world: Mat3,
    /// Over the `width × (height − 1)` cells between texel positions, in cell coordinates
    /// (see [`Self::cell_of`]).
    distribution: Distribution2D,
}

impl EnvironmentMap {
    /// A map of `width × height` linear RGB pixels (row 0 at the top), scaled by `scale` and
    /// rotated by `to_world` (its linear part; it must be a rotation).
    pub fn new(
        width: usize,
        height: usize,
        pixels: &[[f32; 3]],
        scale: f32,
        to_world: &Mat4,
    ) -> Result<Self, String> {
        if width < 2 || height < 2 || pixels.len() != width * height {
            return Err(format!(
                "expected at least 2×2 pixels, found {width}×{height} with {} values",
                pixels.len()
            ));
        }
        if let Some(i) = pixels.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(format!("pixel {i} is not finite"));
        }
        let pixels: Vec<Spectrum> = pixels.iter().map(|&p| Vec3::from(p) * scale).collect();
        let weights = cell_weights(&pixels, width, height);
        let distribution = Distribution2D::new(&weights, width, height - 1);
        Ok(Self {
            width,
            height,
            pixels,
            to_world: Mat3::from_mat4(*to_world),
            distribution,
        })
    }

    /// Texture coordinates of a world direction `d` toward the environment.
    fn uv_of(&self, d: Vec3) -> Vec2 {
        let v = self.to_world.transpose() * d;
        let mut u = v.x.atan2(-v.z) / TAU;
        if u < 0.0 {
            u += 1.0;
        }
        Vec2::new(u, v.y.clamp(-1.0, 1.0).acos() / PI)
    }

    /// World direction of texture coordinates `uv`, and `sin θ`.
    fn direction_of(&self, uv: Vec2) -> (Vec3, f32) {
        let (st, ct) = (uv.y * PI).sin_cos();
        let (sp, cp) = (uv.x * TAU).sin_cos();
        (self.to_world * Vec3::new(st * sp, ct, -st * cp), st)
    }

    /// Coordinates in `[0, 1)²` of the sampling cells (whose corners are texel positions) of
    /// texture coordinates `uv`: `u` shifted by half a texel, `v` as is.
    fn cell_of(&self, uv: Vec2) -> [f32; 2] {
        [(uv.x - 0.5 / self.width as f32).rem_euclid(1.0), uv.y]
    }

    /// Texture coordinates of cell coordinates `c`, the inverse of [`Self::cell_of`].
    fn uv_of_cell(&self, c: [f32; 2]) -> Vec2 {
        Vec2::new((c[0] + 0.5 / self.width as f32).rem_euclid(1.0), c[1])
    }

    /// Bilinear lookup with texel `(i, j)` at `((i + ½) / width, j / (height − 1))`, wrapping
    /// in `u` and clamping in `v`, as Mitsuba 3's `envmap`.
    fn lookup(&self, uv: Vec2) -> Spectrum {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (uv.y * (self.height - 1) as f32).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let col = |c: f32| (c as i64).rem_euclid(self.width as i64) as usize;
        let row = |r: f32| (r as usize).min(self.height - 1);
        let px = |c: f32, r: f32| self.pixels[row(r) * self.width + col(c)];
        let top = px(x0, y0) * (1.0 - fx) + px(x0 + 1.0, y0) * fx;
        let bottom = px(x0, y0 + 1.0) * (1.0 - fx) + px(x0 + 1.0, y0 + 1.0) * fx;
        top * (1.0 - fy) + bottom * fy
    }

    fn solid_angle_pdf(&self, uv_pdf: f32, sin_theta: f32) -> f32 {
        if sin_theta <= 0.0 {
            return 0.0;
        }
        uv_pdf / (2.0 * PI * PI * sin_theta)
    }
}

/// Sampling weights of the `width × (height − 1)` cells between texel positions (row-major):
/// cell `(i, j)` has corners the texels `(i, j)`, `(i + 1, j)`, `(i, j + 1)`, `(i + 1, j + 1)`
/// (columns wrapping around), and weight their mean luminance × sin θ at the cell's centre,
/// so that it is positive wherever the bilinear lookup is.
fn cell_weights(pixels: &[Spectrum], width: usize, height: usize) -> Vec<f32> {
    let lum = |i: usize, j: usize| luminance(pixels[j * width + i % width]).max(0.0);
    (0..height - 1)
        .flat_map(|j| {
            let sin_theta = ((j as f32 + 0.5) / (height - 1) as f32 * PI).sin();
            (0..width).map(move |i| {
                let corners = lum(i, j) + lum(i + 1, j) + lum(i, j + 1) + lum(i + 1, j + 1);
                0.25 * corners * sin_theta
            })
        })
        .collect()
}

impl Emitter for EnvironmentMap {
    fn sample_direction(&self, ref_p: Vec3, u: Vec2) -> Option<(DirectionSample, Spectrum)> {
        let (cell, uv_pdf) = self.distribution.sample([u.x, u.y]);
        let uv = self.uv_of_cell(cell);
        let (d, sin_theta) = self.direction_of(uv);
        let pdf = self.solid_angle_pdf(uv_pdf, sin_theta);
        if pdf <= 0.0 {
            return None;
        }
        let ds = DirectionSample::at_infinity(ref_p, d, pdf);
        Some((ds, self.lookup(uv) / pdf))
    }

    fn pdf_direction(&self, _ref_p: Vec3, ds: &DirectionSample) -> f32 {
        let uv = self.uv_of(ds.d);
        let sin_theta = (uv.y * PI).sin();
        self.solid_angle_pdf(self.distribution.pdf(self.cell_of(uv)), sin_theta)
    }

    fn eval(&self, _n: Vec3, _uv: Vec2, wo: Vec3) -> Spectrum {
        self.lookup(self.uv_of(-wo))
    }

    fn flags(&self) -> EmitterFlags {
        EmitterFlags {
            delta: false,
            infinite: true,
        }
    }

    /// The image raw and the rotation; the sampling distribution follows from them.
    fn hash_content(&self, h: &mut ContentHasher) {
        h.str("envmap");
        h.u64(self.width as u64);
        h.u64(self.height as u64);
        h.f32s(self.pixels.iter().flat_map(|p| p.to_array()));
        h.f32s(self.to_world.to_cols_array());
    }
}
