//! Rays, frames and colours.
//!
//! Vectors are `glam`'s 16-byte `Vec3A` under the name `Vec3`. With the 12-byte `Vec3`, a
//! vector handed to a virtual call (an emitter's sample, a BSDF's value) was copied as
//! eight bytes and four and read back as four and eight, which store forwarding cannot
//! serve: the loads waited for the stores to retire at every such call. Whole 16-byte
//! copies forward, and the arithmetic runs in SSE lanes. Measured with one thread, CPU
//! time, best of 5: Cornell box 0.878 → 0.739 s, Veach Ajar (with loading) 2.54 → 2.32 s.
//! Mesh files keep `glam::Vec3` (`skeltrace_scene`) and are converted on construction.

pub use glam::{Mat4, Vec2, Vec3A as Vec3};

/// Linear RGB radiance, reflectance or throughput (Mitsuba's `rgb` variants).
pub type Spectrum = Vec3;

/// A ray `o + t·d` for `t` in `[0, t_max)`; `d` is normalised.
#[derive(Clone, Copy, Debug)]
pub struct Ray {
    /// Origin.
    pub o: Vec3,
    /// Unit direction.
    pub d: Vec3,
    /// Far end of the segment.
    pub t_max: f32,
}

impl Ray {
    /// A ray with an unbounded segment.
    pub fn new(o: Vec3, d: Vec3) -> Self {
        Self {
            o,
            d,
            t_max: f32::INFINITY,
        }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.o + t * self.d
    }
}

/// An orthonormal frame `(s, t, n)`; local coordinates have `n` as their z axis.
#[derive(Clone, Copy, Debug)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent.
    pub t: Vec3,
    /// Normal.
    pub n: Vec3,
}

impl Frame {
    /// A frame around unit normal `n`, with tangents chosen continuously (Duff et al. 2017).
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Self { s, t, n }
    }

    /// Mitsuba's shading frame around unit normal `n`: the first tangent is `dp_du` made
    /// orthogonal to `n` and normalised, the second `n × s` (`initialize_sh_frame`), so that
    /// anisotropic BSDFs line up with the texture coordinates; [`Frame::from_normal`] when
    /// `dp_du` is (nearly) parallel to `n` or zero, as at a sphere's poles.
    #[inline]
    pub fn from_normal_tangent(n: Vec3, dp_du: Vec3) -> Self {
        let s = dp_du - n * n.dot(dp_du);
        let len2 = s.length_squared();
        // Also false for a NaN `dp_du`.
        let usable = len2 > 1e-12 * dp_du.length_squared() && len2.is_normal();
        if !usable {
            return Self::from_normal(n);
        }
        let s = s / len2.sqrt();
        Self {
            s,
            t: n.cross(s),
            n,
        }
    }

    /// World direction to local coordinates.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local direction to world coordinates.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

/// Cosine of a local direction's angle to the normal.
#[inline]
pub fn cos_theta(w: Vec3) -> f32 {
    w.z
}

/// `(sin a, cos a)` for `|a| <= π/4`, by minimax polynomials (degree 7 for the sine, 8 for
/// the cosine, fitted to this interval for this crate): within 1.5 ulp of the exact values
/// (the test checks it on a dense sweep of the interval), without the range reduction and
/// the call of the C library's `sincosf`, at every diffuse sample.
#[inline]
pub fn sin_cos_quarter(a: f32) -> (f32, f32) {
    const S: [f32; 3] = [-0.166_666_55, 0.008_332_161, -0.000_195_152_96];
    const C: [f32; 3] = [0.041_666_646, -0.001_388_736_8, 2.443_846e-5];
    let a2 = a * a;
    let sin = a + a * a2 * (S[0] + a2 * (S[1] + a2 * S[2]));
    let cos = 1.0 - 0.5 * a2 + a2 * a2 * (C[0] + a2 * (C[1] + a2 * C[2]));
    (sin, cos)
}

/// `(sin 2πt, cos 2πt)`: `t` is reduced exactly to `t − q/4` within `[−⅛, ⅛]` for the
/// nearest integer `q`, that remainder's angle goes to [`sin_cos_quarter`], and the quarter
/// turns `q` swap and negate the pair. Within 2·10⁻⁷ of the exact values (tested), closer
/// than `(2π·t).sin_cos()` in `f32`, whose rounding of `2π·t` alone costs up to 2.4·10⁻⁷.
/// For `|t| < 2²²`.
#[inline]
pub fn sin_cos_turns(t: f32) -> (f32, f32) {
    let q = (4.0 * t).round();
    // Exact: `t` and `q/4` are within a factor of two of each other (Sterbenz) or `q = 0`.
    let rest = t - 0.25 * q;
    let (s, c) = sin_cos_quarter(std::f32::consts::TAU * rest);
    match (q as i32) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// Luminance of a linear sRGB colour (Rec. 709 weights).
#[inline]
pub fn luminance(c: Spectrum) -> f32 {
    c.dot(Vec3::new(0.212671, 0.715160, 0.072169))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The distance from `approx` to `exact` in units of the last place of `exact` (as
    /// `f32`; the spacing at the smallest normal number below it).
    fn ulps(approx: f32, exact: f64) -> f64 {
        let e = (exact.abs() as f32).max(f32::MIN_POSITIVE);
        let ulp = (f32::from_bits(e.to_bits() + 1) - e) as f64;
        (approx as f64 - exact).abs() / ulp
    }

    #[test]
    fn sin_cos_quarter_is_within_one_and_a_half_ulp() {
        // Every 256th float of (0, π/4], both signs: 8 million arguments.
        let end = std::f32::consts::FRAC_PI_4.to_bits();
        let (mut worst_sin, mut worst_cos) = (0f64, 0f64);
        for bits in (1..=end).step_by(256).chain([end]) {
            for a in [f32::from_bits(bits), -f32::from_bits(bits)] {
                let (s, c) = sin_cos_quarter(a);
                worst_sin = worst_sin.max(ulps(s, (a as f64).sin()));
                worst_cos = worst_cos.max(ulps(c, (a as f64).cos()));
            }
        }
        assert!(worst_sin <= 1.5, "sin is {worst_sin} ulp off");
        assert!(worst_cos <= 1.5, "cos is {worst_cos} ulp off");
        assert_eq!(sin_cos_quarter(0.0), (0.0, 1.0));
    }

    #[test]
    fn sin_cos_turns_is_within_two_tenths_of_a_millionth() {
        // A million turns over [-1, 2], and the quarter turns themselves.
        let n = 1 << 20;
        let quarters = (-4..=8).map(|q| q as f32 * 0.25);
        for t in (0..=n)
            .map(|i| -1.0 + 3.0 * i as f32 / n as f32)
            .chain(quarters)
        {
            let (s, c) = sin_cos_turns(t);
            let angle = std::f64::consts::TAU * t as f64;
            let err = (s as f64 - angle.sin())
                .abs()
                .max((c as f64 - angle.cos()).abs());
            assert!(err <= 2e-7, "t = {t}: ({s}, {c}) is {err} off");
        }
    }

    #[test]
    fn frames_are_orthonormal_and_invertible() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.81).normalize(),
        ] {
            let f = Frame::from_normal(n);
            assert!(
                f.s.dot(f.t).abs() < 1e-6 && f.s.dot(f.n).abs() < 1e-6 && f.t.dot(f.n).abs() < 1e-6
            );
            let v = Vec3::new(0.2, 0.7, -0.4);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
        }
    }
}
