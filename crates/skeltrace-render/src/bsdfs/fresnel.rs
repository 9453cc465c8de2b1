//! Fresnel equations for dielectrics and conductors, refraction, and named indices of
//! refraction, following Mitsuba 3's `fresnel.h` and `ior.h`.

use crate::math::{Spectrum, Vec3};
use skeltrace_scene::{Object, SceneError, Value};

/// Unpolarised Fresnel reflection at a dielectric interface, with the refraction it implies.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DielectricFresnel {
    /// Reflectance (1 under total internal reflection).
    pub r: f32,
    /// Cosine of the transmitted direction's angle, on the side opposite to the incident one.
    pub cos_theta_t: f32,
    /// Relative IOR, transmitted side over incident side: `eta` when arriving from outside
    /// (`cos θi ≥ 0`), `1 / eta` from inside.
    pub eta_it: f32,
    /// The inverse of `eta_it`.
    pub eta_ti: f32,
}

/// Fresnel reflectance of a dielectric interface with relative IOR `eta` (inside over
/// outside) for an incident direction with cosine `cos_theta_i` to the outward normal; a
/// negative cosine means the direction is inside.
pub fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> DielectricFresnel {
    let outside = cos_theta_i >= 0.0;
    let (eta_it, eta_ti) = if outside {
        (eta, 1.0 / eta)
    } else {
        (1.0 / eta, eta)
    };
    // Snell's law; a negative value means total internal reflection.
    let cos_t_sqr = 1.0 - eta_ti * eta_ti * (1.0 - cos_theta_i * cos_theta_i);
    let cos_i = cos_theta_i.abs();
    let cos_t = cos_t_sqr.max(0.0).sqrt();
    let r = if eta == 1.0 {
        0.0
    } else if cos_i == 0.0 {
        1.0
    } else {
        let a_s = (cos_i - eta_it * cos_t) / (cos_i + eta_it * cos_t);
        let a_p = (cos_t - eta_it * cos_i) / (cos_t + eta_it * cos_i);
        0.5 * (a_s * a_s + a_p * a_p)
    };
    DielectricFresnel {
        r,
        cos_theta_t: if outside { -cos_t } else { cos_t },
        eta_it,
        eta_ti,
    }
}

/// Fresnel reflectance of a conductor with complex IOR `eta + i·k` (relative to the outside
/// medium), for `cos_theta_i ≥ 0`. The closed form is from Moeller's "Optics" (1988), as in
/// Mitsuba; `eta = 0, k = 1` gives a perfect mirror.
pub fn fresnel_conductor(cos_theta_i: f32, eta: f32, k: f32) -> f32 {
    let cos2 = cos_theta_i * cos_theta_i;
    let sin2 = 1.0 - cos2;
    let sin4 = sin2 * sin2;
    let temp1 = eta * eta - k * k - sin2;
    let a2pb2 = (temp1 * temp1 + 4.0 * k * k * eta * eta).max(0.0).sqrt();
    let a = (0.5 * (a2pb2 + temp1)).max(0.0).sqrt();
    let term1 = a2pb2 + cos2;
    let term2 = 2.0 * cos_theta_i * a;
    let r_s = (term1 - term2) / (term1 + term2);
    let term3 = a2pb2 * cos2 + sin4;
    let term4 = term2 * sin2;
    let r_p = r_s * (term3 - term4) / (term3 + term4);
    0.5 * (r_s + r_p)
}

/// [`fresnel_conductor`] per colour channel.
pub fn fresnel_conductor_rgb(cos_theta_i: f32, eta: Spectrum, k: Spectrum) -> Spectrum {
    Vec3::new(
        fresnel_conductor(cos_theta_i, eta.x, k.x),
        fresnel_conductor(cos_theta_i, eta.y, k.y),
        fresnel_conductor(cos_theta_i, eta.z, k.z),
    )
}

/// Hemispherical average of the dielectric Fresnel reflectance, `2 ∫ F(μ) μ dμ`, from the fits
/// Mitsuba uses: Egan and Hilgeman (1973) for `eta < 1`, d'Eon and Irving (2011) otherwise.
pub fn fresnel_diffuse_reflectance(eta: f32) -> f32 {
    if eta < 1.0 {
        0.0636 / eta + eta * (eta * -1.4399 + 0.7099) + 0.6681
    } else {
        let x = 1.0 / eta;
        let c = [0.919317, -3.4793, 6.75335, -7.80989, 4.98554, -1.36881];
        c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
    }
}

/// Refraction of `wi` through the interface with unit normal `m` (on `wi`'s side or not),
/// given the [`DielectricFresnel`] terms computed for `dot(wi, m)`.
#[inline]
pub fn refract_about(wi: Vec3, m: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    m * (wi.dot(m) * eta_ti + cos_theta_t) - wi * eta_ti
}

/// Refraction of local direction `wi` through the shading plane.
#[inline]
pub fn refract(wi: Vec3, cos_theta_t: f32, eta_ti: f32) -> Vec3 {
    Vec3::new(-eta_ti * wi.x, -eta_ti * wi.y, cos_theta_t)
}

/// The named indices of refraction Mitsuba accepts for `int_ior` and `ext_ior`.
pub const IOR_TABLE: &[(&str, f32)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000036),
    ("hydrogen", 1.000132),
    ("air", 1.000277),
    ("carbon dioxide", 1.00045),
    ("water", 1.333),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.52045),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.47),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.575),
    ("diamond", 2.419),
];

/// The IOR called `name` (case-insensitive), if it is in [`IOR_TABLE`].
pub fn lookup_ior(name: &str) -> Option<f32> {
    IOR_TABLE
        .iter()
        .find(|(n, _)| n.eq_ignore_ascii_case(name))
        .map(|&(_, v)| v)
}

/// Property `name` of `obj` as an IOR: a positive number or a name from [`IOR_TABLE`];
/// `default` (a name from the table) when unset.
pub(crate) fn ior_property(obj: &Object, name: &str, default: &str) -> Result<f32, SceneError> {
    let bad = |message: String| obj.property_error(name, message);
    let value = match obj.value(name) {
        None => lookup_ior(default).ok_or_else(|| bad(format!("no IOR named '{default}'")))?,
        Some(Value::String(s)) => lookup_ior(s).ok_or_else(|| {
            let names: Vec<_> = IOR_TABLE.iter().map(|(n, _)| *n).collect();
            bad(format!(
                "unknown IOR '{s}' (a number or one of: {})",
                names.join(", ")
            ))
        })?,
        Some(_) => obj.float(name)?.unwrap_or(0.0),
    };
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(bad(format!("an IOR must be positive, found {value}")))
    }
}

/// The relative IOR `int_ior / ext_ior` of a dielectric plugin, from `int_ior` (default
/// `bk7`) and `ext_ior` (default `air`), as Mitsuba's dielectrics read them.
pub(crate) fn relative_ior(obj: &Object) -> Result<f32, SceneError> {
    Ok(ior_property(obj, "int_ior", "bk7")? / ior_property(obj, "ext_ior", "air")?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Reflectance from the textbook angle form of the Fresnel equations (independent of the
    /// cosine form above): `r_s = sin²(θt−θi)/sin²(θt+θi)`, `r_p = tan²(θi−θt)/tan²(θi+θt)`.
    fn fresnel_angles(theta_i: f64, eta: f64) -> f64 {
        let sin_t = theta_i.sin() / eta;
        if sin_t >= 1.0 {
            return 1.0;
        }
        let theta_t = sin_t.asin();
        let rs = ((theta_t - theta_i).sin() / (theta_t + theta_i).sin()).powi(2);
        let rp = ((theta_i - theta_t).tan() / (theta_i + theta_t).tan()).powi(2);
        0.5 * (rs + rp)
    }

    proptest! {
        #[test]
        fn dielectric_matches_the_angle_form(theta in 0.01f64..1.55, eta in 1.05f64..3.0) {
            let outside = fresnel_dielectric(theta.cos() as f32, eta as f32);
            prop_assert!((outside.r as f64 - fresnel_angles(theta, eta)).abs() < 1e-4);
            // From inside, relative IOR 1/eta (total internal reflection included).
            let inside = fresnel_dielectric(-theta.cos() as f32, eta as f32);
            prop_assert!((inside.r as f64 - fresnel_angles(theta, 1.0 / eta)).abs() < 1e-4);
        }

        #[test]
        fn refraction_obeys_snell(theta in 0.0f32..1.5, phi in 0.0f32..std::f32::consts::TAU, eta in 1.05f32..3.0,
                                  inside in any::<bool>()) {
            let s = if inside { -1.0 } else { 1.0 };
            let wi = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), s * theta.cos());
            let f = fresnel_dielectric(wi.z, eta);
            prop_assume!(f.r < 1.0);
            let wt = refract(wi, f.cos_theta_t, f.eta_ti);
            prop_assert!((wt.length() - 1.0).abs() < 1e-4);
            prop_assert!(wt.z * wi.z < 0.0);
            let (sin_i, sin_t) = (wi.truncate().length(), wt.truncate().length());
            let (eta_i, eta_t) = if inside { (eta, 1.0) } else { (1.0, eta) };
            prop_assert!((eta_i * sin_i - eta_t * sin_t).abs() < 1e-4);
            // The general form agrees with the shading-normal one.
            let w2 = refract_about(wi, Vec3::Z, f.cos_theta_t, f.eta_ti);
            prop_assert!((w2 - wt).length() < 1e-5);
        }

        #[test]
        fn conductor_reduces_to_dielectric_when_k_is_zero(theta in 0.0f64..1.5, eta in 1.05f32..3.0) {
            let c = fresnel_conductor(theta.cos() as f32, eta, 0.0);
            prop_assert!((c as f64 - fresnel_angles(theta, eta as f64)).abs() < 1e-4);
        }

        #[test]
        fn conductor_reflectance_is_a_probability(cos in 0.0f32..=1.0, eta in 0.0f32..5.0, k in 0.0f32..10.0) {
            let r = fresnel_conductor(cos, eta, k);
            prop_assert!((-1e-5..=1.0 + 1e-5).contains(&r), "{}", r);
        }
    }

    #[test]
    fn conductor_normal_incidence_and_mirror() {
        // At normal incidence: ((n−1)² + k²) / ((n+1)² + k²).
        let (n, k) = (0.2f32, 3.9f32);
        let want = ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
        assert!((fresnel_conductor(1.0, n, k) - want).abs() < 1e-5);
        for cos in [0.0, 0.3, 1.0] {
            assert!((fresnel_conductor(cos, 0.0, 1.0) - 1.0).abs() < 1e-6);
        }
    }

    #[test]
    fn diffuse_reflectance_fit_matches_quadrature() {
        for eta in [0.5f32, 0.7, 1.0 / 1.5, 1.2, 1.5, 2.0, 3.0] {
            let n = 20_000;
            let integral: f64 = (0..n)
                .map(|i| {
                    let mu = (i as f64 + 0.5) / n as f64;
                    2.0 * fresnel_dielectric(mu as f32, eta).r as f64 * mu / n as f64
                })
                .sum();
            let fit = fresnel_diffuse_reflectance(eta) as f64;
            assert!(
                (fit - integral).abs() < 0.01 * integral.max(0.05),
                "eta {eta}: fit {fit}, quadrature {integral}"
            );
        }
    }

    #[test]
    fn iors_by_name_or_number() {
        use skeltrace_scene::ObjectKind;
        let obj = crate::materials::tests::object(
            ObjectKind::Bsdf,
            "dielectric",
            vec![
                ("a", Value::String("BK7".into())),
                ("b", Value::Float(1.33)),
                ("c", Value::String("glass".into())),
                ("d", Value::Float(-1.0)),
            ],
        );
        assert_eq!(ior_property(&obj, "a", "air").unwrap(), 1.5046);
        assert_eq!(ior_property(&obj, "b", "air").unwrap(), 1.33);
        assert_eq!(ior_property(&obj, "unset", "air").unwrap(), 1.000277);
        let err = ior_property(&obj, "c", "air").unwrap_err().to_string();
        assert!(err.contains("'glass'") && err.contains("bk7"), "{err}");
        assert!(ior_property(&obj, "d", "air").is_err());
    }
}
