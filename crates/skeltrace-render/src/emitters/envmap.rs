//! Mitsuba's `envmap` emitter: an equirectangular (latitude–longitude) image at infinity.
//!
//! Orientation as Mitsuba 3: a local direction `v = to_worldᵀ d` has texture coordinates
//! `u = atan2(v.x, −v.z) / 2π`, `v = acos(v.y) / π` (row 0 of the image is the `+y` pole).
//! Radiance is `scale` times the bilinearly interpolated image; directions are sampled from
//! a piecewise-constant density over the pixels proportional to luminance × sin θ, so the
//! density per solid angle is `p(u, v) / (2π² sin θ)`.

use super::{DirectionSample, Distribution2D, Emitter, EmitterFlags};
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
        let weights: Vec<f32> = pixels
            .iter()
            .enumerate()
            .map(|(i, &p)| {
                let theta = ((i / width) as f32 + 0.5) / height as f32 * PI;
                luminance(p).max(0.0) * theta.sin()
            })
            .collect();
        let distribution = Distribution2D::new(&weights, width, height);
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

    /// Bilinear lookup with texel centres at `(i + ½) / width`, wrapping in `u` and clamping
    /// in `v`.
    fn lookup(&self, uv: Vec2) -> Spectrum {
        let x = uv.x * self.width as f32 - 0.5;
        let y = (uv.y * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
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

impl Emitter for EnvironmentMap {
    fn sample_direction(&self, ref_p: Vec3, u: Vec2) -> Option<(DirectionSample, Spectrum)> {
        let (uv, uv_pdf) = self.distribution.sample([u.x, u.y]);
        let uv = Vec2::from(uv);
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
        self.solid_angle_pdf(self.distribution.pdf([uv.x, uv.y]), sin_theta)
    }

    fn eval(&self, _n: Vec3, wo: Vec3) -> Spectrum {
        self.lookup(self.uv_of(-wo))
    }

    fn flags(&self) -> EmitterFlags {
        EmitterFlags {
            delta: false,
            infinite: true,
        }
    }
}
