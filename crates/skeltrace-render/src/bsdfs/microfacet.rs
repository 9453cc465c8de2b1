//! Microfacet distributions (Beckmann, GGX) with Smith shadowing and visible-normal sampling,
//! as defined in Mitsuba 3's `microfacet.h`.
//!
//! Directions are local (`z` = macro-surface normal). `D(m)` is the normal distribution,
//! normalised so that `∫ D(m) cos θm dm = 1`; `G1(v, m)` is Smith's masking function (the
//! exact form for GGX, Walter et al.'s rational approximation for Beckmann, as Mitsuba). With
//! `sample_visible`, normals are drawn from the distribution of normals visible from `v`,
//! `D_v(m) = G1(v, m) max(0, v·m) D(m) / cos θv` (Heitz and d'Eon 2014); otherwise from
//! `D(m) cos θm`. Both samplers work in slope space: the anisotropic distribution is the
//! isotropic one of roughness 1 stretched by `(alpha_u, alpha_v)`.

use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{sin_cos_turns, Vec2, Vec3};
use crate::textures::Texture;
use skeltrace_scene::{Object, SceneError, Value};
use std::f64::consts::PI;
use std::sync::Arc;

/// The shape of the microfacet normal distribution.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MicrofacetType {
    /// Beckmann: Gaussian random surface slopes.
    Beckmann,
    /// GGX (Trowbridge–Reitz): longer tails.
    Ggx,
}

/// A microfacet normal distribution with its roughness along the two tangents.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MicrofacetDistribution {
    /// Distribution shape.
    pub kind: MicrofacetType,
    /// Roughness along the first tangent (at least 1e-4).
    pub alpha_u: f32,
    /// Roughness along the second tangent (at least 1e-4).
    pub alpha_v: f32,
    /// Whether [`sample`](Self::sample) draws visible normals.
    pub sample_visible: bool,
}

impl MicrofacetDistribution {
    /// A distribution; roughness is clamped to at least 1e-4 as in Mitsuba.
    pub fn new(kind: MicrofacetType, alpha_u: f32, alpha_v: f32, sample_visible: bool) -> Self {
        Self {
            kind,
            alpha_u: alpha_u.max(1e-4),
            alpha_v: alpha_v.max(1e-4),
            sample_visible,
        }
    }

    /// Reads `distribution` (default `beckmann`), `alpha` or, when `anisotropic` is allowed,
    /// `alpha_u` and `alpha_v` (default 0.1), all floats, and `sample_visible` (default true).
    /// Plugins without anisotropy do not list `alpha_u`/`alpha_v` among their properties, so
    /// the loader reports them as unknown.
    pub fn from_object(obj: &Object, anisotropic: bool) -> Result<Self, SceneError> {
        let (kind, sample_visible) = shape_from_object(obj)?;
        let (alpha_u, alpha_v) = match roughness_properties(obj, anisotropic)? {
            None => (DEFAULT_ALPHA, DEFAULT_ALPHA),
            Some((u, v)) => (float_alpha(obj, u)?, float_alpha(obj, v)?),
        };
        Ok(Self::new(kind, alpha_u, alpha_v, sample_visible))
    }

    /// The same distribution with both roughnesses multiplied by `s` (Walter et al.'s trick
    /// for sampling all normals of a rough dielectric with lower weights).
    pub fn scaled(&self, s: f32) -> Self {
        Self::new(
            self.kind,
            self.alpha_u * s,
            self.alpha_v * s,
            self.sample_visible,
        )
    }

    /// The normal distribution `D(m)`.
    pub fn eval(&self, m: Vec3) -> f32 {
        let (au, av) = (self.alpha_u, self.alpha_v);
        let cos2 = m.z * m.z;
        let xy = (m.x / au).powi(2) + (m.y / av).powi(2);
        let d = match self.kind {
            MicrofacetType::Beckmann => {
                (-xy / cos2).exp() / (std::f32::consts::PI * au * av * cos2 * cos2)
            }
            MicrofacetType::Ggx => 1.0 / (std::f32::consts::PI * au * av * (xy + cos2).powi(2)),
        };
        // Also rejects normals below the surface and the NaN of m.z = 0.
        if d * m.z > 1e-20 {
            d
        } else {
            0.0
        }
    }

    /// Density of [`sample`](Self::sample) returning `m` given `w` (solid angle of normals).
    pub fn pdf(&self, w: Vec3, m: Vec3) -> f32 {
        let d = self.eval(m);
        if self.sample_visible {
            d * self.smith_g1(w, m) * w.dot(m).abs() / w.z
        } else {
            d * m.z
        }
    }

    /// Smith's masking function `G1(v, m)`.
    pub fn smith_g1(&self, v: Vec3, m: Vec3) -> f32 {
        // A microfacet's back is never visible, nor its front from below.
        if v.dot(m) * v.z <= 0.0 {
            return 0.0;
        }
        let xy_alpha2 = (self.alpha_u * v.x).powi(2) + (self.alpha_v * v.y).powi(2);
        if xy_alpha2 == 0.0 {
            return 1.0;
        }
        let tan_alpha2 = xy_alpha2 / (v.z * v.z);
        match self.kind {
            MicrofacetType::Beckmann => {
                let a = tan_alpha2.sqrt().recip();
                if a >= 1.6 {
                    1.0
                } else {
                    (3.535 * a + 2.181 * a * a) / (1.0 + 2.276 * a + 2.577 * a * a)
                }
            }
            MicrofacetType::Ggx => 2.0 / (1.0 + (1.0 + tan_alpha2).sqrt()),
        }
    }

    /// Separable shadowing-masking `G(wi, wo, m) = G1(wi, m) G1(wo, m)`.
    pub fn g(&self, wi: Vec3, wo: Vec3, m: Vec3) -> f32 {
        self.smith_g1(wi, m) * self.smith_g1(wo, m)
    }

    /// Samples a microfacet normal given the direction `w` (with `w.z > 0` for visible
    /// normals); returns the normal and its [`pdf`](Self::pdf).
    pub fn sample(&self, w: Vec3, u: Vec2) -> (Vec3, f32) {
        let m = if self.sample_visible {
            self.sample_visible_normal(w, u)
        } else {
            self.unstretch(self.sample_unit_slope(u))
        };
        (m, self.pdf(w, m))
    }

    /// The normal with slope `s` of the unit-roughness distribution, stretched to this one.
    fn unstretch(&self, s: Vec2) -> Vec3 {
        Vec3::new(-s.x * self.alpha_u, -s.y * self.alpha_v, 1.0).normalize()
    }

    /// A slope distributed as `P22` of the unit-roughness distribution (i.e. normals as
    /// `D(m) cos θm`): radially, `1 − e^{−r²}` (Beckmann) or `r² / (1 + r²)` (GGX).
    fn sample_unit_slope(&self, u: Vec2) -> Vec2 {
        let u1 = u.x.min(1.0 - 1e-7);
        let r = match self.kind {
            MicrofacetType::Beckmann => (-(1.0 - u1).ln()).sqrt(),
            MicrofacetType::Ggx => (u1 / (1.0 - u1)).sqrt(),
        };
        let (sin_phi, cos_phi) = sin_cos_turns(u.y);
        Vec2::new(r * cos_phi, r * sin_phi)
    }

    fn sample_visible_normal(&self, w: Vec3, u: Vec2) -> Vec3 {
        // Stretch to the unit-roughness configuration.
        let wh = Vec3::new(self.alpha_u * w.x, self.alpha_v * w.y, w.z).normalize();
        match self.kind {
            MicrofacetType::Ggx => {
                // Heitz 2018: visible normals of a unit GGX are uniform over the projected
                // hemisphere, itself a disk squeezed on the side facing away from wh.
                let len2 = wh.x * wh.x + wh.y * wh.y;
                let t1 = if len2 > 0.0 {
                    Vec3::new(-wh.y, wh.x, 0.0) / len2.sqrt()
                } else {
                    Vec3::X
                };
                let t2 = wh.cross(t1);
                let r = u.x.sqrt();
                let (sin_phi, cos_phi) = sin_cos_turns(u.y);
                let (p1, mut p2) = (r * cos_phi, r * sin_phi);
                let s = 0.5 * (1.0 + wh.z);
                p2 = (1.0 - s) * (1.0 - p1 * p1).max(0.0).sqrt() + s * p2;
                let n = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * wh;
                Vec3::new(self.alpha_u * n.x, self.alpha_v * n.y, n.z.max(0.0)).normalize()
            }
            MicrofacetType::Beckmann => {
                let sin_theta = (wh.x * wh.x + wh.y * wh.y).sqrt();
                let (cos_phi, sin_phi) = if sin_theta > 0.0 {
                    (wh.x / sin_theta, wh.y / sin_theta)
                } else {
                    (1.0, 0.0)
                };
                let s = beckmann_visible_slope(wh.z as f64, sin_theta as f64, u);
                let rotated =
                    Vec2::new(cos_phi * s.x - sin_phi * s.y, sin_phi * s.x + cos_phi * s.y);
                self.unstretch(rotated)
            }
        }
    }
}

/// Roughness when a plugin sets none (Mitsuba's default).
const DEFAULT_ALPHA: f32 = 0.1;

/// Reads `distribution` (default `beckmann`) and `sample_visible` (default true).
fn shape_from_object(obj: &Object) -> Result<(MicrofacetType, bool), SceneError> {
    let kind = crate::materials::choice(
        obj,
        "distribution",
        &[
            ("beckmann", MicrofacetType::Beckmann),
            ("ggx", MicrofacetType::Ggx),
        ],
        MicrofacetType::Beckmann,
    )?;
    Ok((kind, obj.bool_or("sample_visible", true)?))
}

/// The properties that give the roughness along the two tangents: `alpha` for both, or
/// `alpha_u` and `alpha_v` when `anisotropic` is allowed; `None` when none is set.
fn roughness_properties(
    obj: &Object,
    anisotropic: bool,
) -> Result<Option<(&'static str, &'static str)>, SceneError> {
    let set = |name: &str| obj.value(name).is_some();
    if !anisotropic {
        return Ok(set("alpha").then_some(("alpha", "alpha")));
    }
    match (set("alpha"), set("alpha_u"), set("alpha_v")) {
        (false, false, false) => Ok(None),
        (true, false, false) => Ok(Some(("alpha", "alpha"))),
        (false, true, true) => Ok(Some(("alpha_u", "alpha_v"))),
        (false, _, _) => Err(obj.error("'alpha_u' and 'alpha_v' must be given together")),
        _ => Err(obj.error("give either 'alpha' or 'alpha_u'/'alpha_v', not both")),
    }
}

/// Float property `name` (set) as a roughness: finite and non-negative.
fn float_alpha(obj: &Object, name: &str) -> Result<f32, SceneError> {
    let alpha = obj.float(name)?.unwrap_or(DEFAULT_ALPHA);
    if alpha.is_finite() && alpha >= 0.0 {
        Ok(alpha)
    } else {
        Err(obj.property_error(
            name,
            format!("a roughness must be finite and non-negative, found {alpha}"),
        ))
    }
}

/// The roughness of a microfacet BSDF that accepts textures for `alpha`, `alpha_u` and
/// `alpha_v` (Mitsuba's `roughconductor` and `roughdielectric`). A constant roughness, the
/// common case, is a ready distribution, so evaluating it costs no texture lookup.
#[derive(Clone, Debug)]
pub enum Roughness {
    /// The same distribution everywhere.
    Constant(MicrofacetDistribution),
    /// Roughness read from textures at each point, by their scalar value
    /// ([`Texture::eval_1`], as Mitsuba).
    Textured {
        /// Distribution shape.
        kind: MicrofacetType,
        /// Roughness along the first tangent, or along both when `alpha_v` is `None`.
        alpha_u: Arc<dyn Texture>,
        /// Roughness along the second tangent, when it is given separately.
        alpha_v: Option<Arc<dyn Texture>>,
        /// Whether visible normals are sampled.
        sample_visible: bool,
    },
}

impl Roughness {
    /// Reads the roughness as [`MicrofacetDistribution::from_object`] does (anisotropy
    /// allowed), except that `alpha`, `alpha_u` and `alpha_v` may also be textures.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        let textured = |name: &str| matches!(obj.value(name), Some(Value::Object(_)));
        let (u, v) = match roughness_properties(obj, true)? {
            Some((u, v)) if textured(u) || textured(v) => (u, v),
            _ => {
                let constant = MicrofacetDistribution::from_object(obj, true)?;
                return Ok(Self::Constant(constant));
            }
        };
        let (kind, sample_visible) = shape_from_object(obj)?;
        let default = Vec3::splat(DEFAULT_ALPHA);
        let alpha_u = loader.texture(obj, u, default)?;
        let alpha_v = if u == v {
            None
        } else {
            Some(loader.texture(obj, v, default)?)
        };
        Ok(Self::Textured {
            kind,
            alpha_u,
            alpha_v,
            sample_visible,
        })
    }

    /// The distribution at `si`; texture values below 1e-4 (or NaN) are clamped as in
    /// [`MicrofacetDistribution::new`].
    #[inline]
    pub fn at(&self, si: &SurfaceInteraction) -> MicrofacetDistribution {
        match self {
            Self::Constant(d) => *d,
            Self::Textured {
                kind,
                alpha_u,
                alpha_v,
                sample_visible,
            } => {
                let u = alpha_u.eval_1(si);
                let v = alpha_v.as_ref().map_or(u, |t| t.eval_1(si));
                MicrofacetDistribution::new(*kind, u, v, *sample_visible)
            }
        }
    }
}

/// A slope of the unit Beckmann distribution visible from the direction `(sin θ, 0, cos θ)`.
/// The normal of slope `(x, y)` is seen with weight `cos θ − x sin θ` where positive, so `y`
/// is Gaussian (variance ½) and `x` has density ∝ `e^{−x²} (cot θ − x)` for `x < cot θ`.
/// Following Jakob's numerical inversion (used by Mitsuba), the CDF of `x` is inverted by
/// Newton's method in the variable `e = erf(x)`, where it is smooth:
/// `(1 + e) + tan θ e^{−x²} / √π` rescaled, with derivative `1 − x tan θ > 0`.
fn beckmann_visible_slope(cos_theta: f64, sin_theta: f64, u: Vec2) -> Vec2 {
    let (ux, uy) = (
        (u.x as f64).clamp(1e-6, 1.0 - 1e-6),
        (u.y as f64).clamp(1e-6, 1.0 - 1e-6),
    );
    let y = erfinv(2.0 * uy - 1.0);
    if sin_theta < 1e-7 {
        // Normal incidence: every normal is equally visible, so x is Gaussian too.
        return Vec2::new(erfinv(2.0 * ux - 1.0) as f32, y as f32);
    }
    let tan = sin_theta / cos_theta;
    let cot = cos_theta / sin_theta;
    let inv_sqrt_pi = 1.0 / PI.sqrt();
    let maxval = 1.0 - erfc(cot);
    let target = ux * (1.0 + maxval + inv_sqrt_pi * tan * (-cot * cot).exp());
    // Initial guess: the exact solution at grazing incidence.
    let mut e = maxval - (maxval + 1.0) * (1.0 - erfc((-ux.ln()).sqrt()));
    for _ in 0..10 {
        let x = erfinv_giles(e);
        let value = 1.0 + e + inv_sqrt_pi * tan * (-x * x).exp() - target;
        let step = value / (1.0 - x * tan);
        e = (e - step).clamp(-1.0 + 1e-15, maxval);
        if step.abs() < 1e-8 {
            break;
        }
    }
    Vec2::new(erfinv(e) as f32, y as f32)
}

/// Inverse error function on `(-1, 1)`: [`erfinv_giles`] refined by a Newton step on [`erfc`].
pub(crate) fn erfinv(e: f64) -> f64 {
    let x = erfinv_giles(e);
    // d erf / dx = 2/√π e^{−x²}
    let err = (1.0 - erfc(x)) - e;
    x - err / (2.0 / PI.sqrt() * (-x * x).exp())
}

/// Giles' (2010) single-precision approximation of the inverse error function.
fn erfinv_giles(e: f64) -> f64 {
    let w = -((1.0 - e) * (1.0 + e)).ln();
    let p = if w < 5.0 {
        let w = w - 2.5;
        [
            2.810_226_36e-08,
            3.432_739_39e-07,
            -3.523_387_7e-06,
            -4.391_506_54e-06,
            0.000_218_580_87,
            -0.001_253_725_03,
            -0.004_177_681_64,
            0.246_640_727,
            1.501_409_41,
        ]
        .iter()
        .fold(0.0, |acc, &c| acc * w + c)
    } else {
        let w = w.sqrt() - 3.0;
        [
            -0.000_200_214_257,
            0.000_100_950_558,
            0.001_349_343_22,
            -0.003_673_428_44,
            0.005_739_507_73,
            -0.007_622_461_3,
            0.009_438_870_47,
            1.001_674_06,
            2.832_976_82,
        ]
        .iter()
        .fold(0.0, |acc, &c| acc * w + c)
    };
    p * e
}

/// Complementary error function with a relative error below 1.2e-7 (the Chebyshev-fitted
/// `erfcc` of Numerical Recipes): accurate enough for single-precision sampling, and cheap.
pub(crate) fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let c = [
        -1.265_512_23,
        1.000_023_68,
        0.374_091_96,
        0.096_784_18,
        -0.186_288_06,
        0.278_868_07,
        -1.135_203_98,
        1.488_515_87,
        -0.822_152_23,
        0.170_872_77,
    ];
    let poly = c.iter().rev().fold(0.0, |acc, &ci| acc * t + ci);
    let r = t * (-z * z + poly).exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// Nodes and weights of the `n`-point Gauss–Legendre rule on `[-1, 1]`.
pub(crate) fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    (0..n)
        .map(|i| {
            let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            let mut dp = 1.0;
            for _ in 0..100 {
                // Legendre recurrence for P_n(x) and its derivative.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let k = k as f64;
                    (p0, p1) = (p1, ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k);
                }
                let p = if n == 0 { p0 } else { p1 };
                let pm1 = if n == 0 { 0.0 } else { p0 };
                dp = n as f64 * (x * p - pm1) / (x * x - 1.0);
                let step = p / dp;
                x -= step;
                if step.abs() < 1e-15 {
                    break;
                }
            }
            (x, 2.0 / ((1.0 - x * x) * dp * dp))
        })
        .collect()
}

/// Integral over the normals visible from `w` of `integrand(m)`, by Gauss–Legendre quadrature
/// over the visible-normal sampler's unit square (32² nodes for `eta > 1`, 128² otherwise), as
/// Mitsuba's `eval_reflectance` and `eval_transmittance` do.
fn visible_normal_quadrature(
    distr: &MicrofacetDistribution,
    w: Vec3,
    eta: f32,
    integrand: impl Fn(&MicrofacetDistribution, Vec3) -> f32,
) -> f32 {
    let visible = MicrofacetDistribution {
        sample_visible: true,
        ..*distr
    };
    let rule = gauss_legendre(if eta > 1.0 { 32 } else { 128 });
    let mut sum = 0.0f64;
    for &(x, wx) in &rule {
        for &(y, wy) in &rule {
            let u = Vec2::new((0.5 * x + 0.5) as f32, (0.5 * y + 0.5) as f32);
            let (m, _) = visible.sample(w, u);
            sum += integrand(&visible, m) as f64 * wx * wy * 0.25;
        }
    }
    sum as f32
}

/// Fraction of light arriving along `w` (`w.z > 0`) that a rough dielectric interface of
/// relative IOR `eta` reflects after one scattering event, net of the masking of the
/// reflected ray: `∫ F(w·m) G1(r, m) D_w(m) dm` (Mitsuba's `eval_reflectance`).
pub(crate) fn eval_reflectance(distr: &MicrofacetDistribution, w: Vec3, eta: f32) -> f32 {
    visible_normal_quadrature(distr, w, eta, |d, m| {
        let r = super::reflect_about(w, m);
        if r.z <= 0.0 || w.z <= 0.0 {
            return 0.0;
        }
        super::fresnel::fresnel_dielectric(w.dot(m), eta).r * d.smith_g1(r, m)
    })
}

/// Fraction of light arriving along `w` that a rough dielectric interface of relative IOR
/// `eta` transmits after one scattering event, net of the masking of the refracted ray:
/// `∫ (1 − F(w·m)) G1(t, m) D_w(m) dm` (Mitsuba's `eval_transmittance`).
pub(crate) fn eval_transmittance(distr: &MicrofacetDistribution, w: Vec3, eta: f32) -> f32 {
    visible_normal_quadrature(distr, w, eta, |d, m| {
        let f = super::fresnel::fresnel_dielectric(w.dot(m), eta);
        let t = super::fresnel::refract_about(w, m, f.cos_theta_t, f.eta_ti);
        if t.z * w.z >= 0.0 {
            return 0.0;
        }
        (1.0 - f.r) * d.smith_g1(t, m)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::chi2::{assert_chi2, Chi2Test};
    use crate::sampler::Sampler;

    fn distributions() -> Vec<MicrofacetDistribution> {
        let mut out = Vec::new();
        for kind in [MicrofacetType::Beckmann, MicrofacetType::Ggx] {
            for (au, av) in [(0.1, 0.1), (0.5, 0.5), (0.05, 0.3)] {
                for visible in [true, false] {
                    out.push(MicrofacetDistribution::new(kind, au, av, visible));
                }
            }
        }
        out
    }

    #[test]
    fn erfc_matches_tables() {
        let table = [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_1),
            (2.0, 0.004_677_734_981_047_266),
            (3.0, 2.209_049_699_858_544e-5),
            (4.0, 1.541_725_790_028_002e-8),
            (-1.0, 1.842_700_792_949_715),
        ];
        for (x, want) in table {
            assert!((erfc(x) - want).abs() < 1.2e-7 * want, "erfc({x})");
        }
    }

    #[test]
    fn erfinv_inverts_erf() {
        for i in 1..2000 {
            let e = -1.0 + i as f64 / 1000.0;
            let x = erfinv(e);
            assert!(((1.0 - erfc(x)) - e).abs() < 1e-7, "erfinv({e}) = {x}");
        }
        assert!((erfinv(0.5) - 0.476_936_276_204_469_9).abs() < 1e-6);
    }

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        for n in [1usize, 2, 5, 32] {
            let rule = gauss_legendre(n);
            for degree in 0..(2 * n) {
                let got: f64 = rule.iter().map(|(x, w)| w * x.powi(degree as i32)).sum();
                let want = if degree % 2 == 0 {
                    2.0 / (degree as f64 + 1.0)
                } else {
                    0.0
                };
                assert!((got - want).abs() < 1e-12, "n {n} degree {degree}: {got}");
            }
        }
    }

    /// `∫ D(m) cos θm dm = 1` and, for any `v`, `∫ G1(v, m) max(0, v·m) D(m) dm = cos θv`.
    #[test]
    fn distributions_are_normalised_and_visible_areas_match() {
        for d in distributions() {
            for v in [Vec3::Z, Vec3::new(0.6, 0.0, 0.8), Vec3::new(-0.3, 0.9, 0.3)] {
                let v = v.normalize();
                let (mut area, mut projected) = (0.0f64, 0.0f64);
                let n = 400;
                // Quadrature in the slope-stretched polar angle, which follows the lobe.
                let alpha = d.alpha_u.min(d.alpha_v) as f64;
                for i in 0..n {
                    let tau = (i as f64 + 0.5) / n as f64 * std::f64::consts::FRAC_PI_2;
                    let theta = (alpha * tau.tan()).atan();
                    let dtheta = alpha / (tau.cos().powi(2) * (1.0 + (alpha * tau.tan()).powi(2)));
                    for j in 0..n {
                        let phi = (j as f64 + 0.5) / n as f64 * 2.0 * PI;
                        let m = Vec3::new(
                            (theta.sin() * phi.cos()) as f32,
                            (theta.sin() * phi.sin()) as f32,
                            theta.cos() as f32,
                        );
                        let dm =
                            theta.sin() * dtheta * (PI / 2.0 / n as f64) * (2.0 * PI / n as f64);
                        let dv = d.eval(m) as f64;
                        area += dv * m.z as f64 * dm;
                        projected += (d.smith_g1(v, m) * v.dot(m).max(0.0)) as f64 * dv * dm;
                    }
                }
                assert!((area - 1.0).abs() < 5e-3, "{d:?}: ∫D cos = {area}");
                // Beckmann's G1 is an approximation (< 0.35 % error in Mitsuba's words).
                let tol = if d.kind == MicrofacetType::Beckmann {
                    1e-2
                } else {
                    5e-3
                };
                assert!(
                    (projected - v.z as f64).abs() < tol * v.z as f64,
                    "{d:?}, v {v}: projected area {projected}"
                );
            }
        }
    }

    #[test]
    fn normal_samplers_match_their_pdfs() {
        let all = distributions();
        let count = all.len() * 2;
        for d in all {
            for w in [
                Vec3::new(0.0, 0.0, 1.0),
                Vec3::new(0.8, 0.3, 0.2).normalize(),
            ] {
                // Beckmann's pdf uses an approximate G1 (< 0.35 % off), the sampler is exact.
                let approximate = d.kind == MicrofacetType::Beckmann && d.sample_visible;
                let test = Chi2Test {
                    test_count: count,
                    samples: 100_000,
                    ires: 8,
                    mass_tolerance: approximate.then_some(0.005),
                    ..Default::default()
                };
                assert_chi2(
                    &format!("{d:?}, w = {w}"),
                    &test,
                    |rng| Some(d.sample(w, rng.next_2d()).0),
                    |m| d.pdf(w, m) as f64,
                );
            }
        }
    }

    #[test]
    fn smooth_limit_splits_light_by_fresnel() {
        let d = MicrofacetDistribution::new(MicrofacetType::Ggx, 1e-4, 1e-4, true);
        for cos in [1.0f32, 0.7, 0.3] {
            let w = Vec3::new((1.0 - cos * cos).sqrt(), 0.0, cos);
            let want = 1.0 - super::super::fresnel::fresnel_dielectric(cos, 1.5).r;
            let got = eval_transmittance(&d, w, 1.5);
            assert!((got - want).abs() < 2e-3, "cos {cos}: {got} vs {want}");
            let reflected = eval_reflectance(&d, w, 1.5);
            assert!(
                (reflected + got - 1.0).abs() < 2e-3,
                "cos {cos}: R {reflected}, T {got}"
            );
        }
    }
}
