//! Smooth conductor (Mitsuba's `conductor`): a perfectly smooth metal.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `material` | string | `none` | A preset from [`CONDUCTOR_PRESETS`] (`Au`, `Cu`, `Al`, ...); `none` is a perfect mirror |
//! | `eta`, `k` | rgb, float or texture | 0, 1 | Real and imaginary parts of the complex IOR (instead of `material`) |
//! | `specular_reflectance` | rgb, float or texture | 1 | Multiplier of the reflectance; not physical, for artistic control |
//!
//! Reflects along the mirror direction with the conductor Fresnel reflectance of the complex
//! IOR `eta + i k`. One-sided: black below the surface. The presets are the RGB values Mitsuba 3
//! computes from its spectral data in its RGB modes.
//!
//! ```xml
//! <bsdf type="conductor">
//!     <string name="material" value="Au"/>
//! </bsdf>
//! ```

use super::fresnel::fresnel_conductor_rgb;
use super::{reflect, Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Spectrum, Vec2, Vec3};
use crate::textures::{ConstantTexture, Texture};
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// RGB complex IORs `(name, eta, k)` of Mitsuba 3's conductor presets (its RGB-mode values).
#[rustfmt::skip]
pub const CONDUCTOR_PRESETS: &[(&str, [f32; 3], [f32; 3])] = &[
    ("Ag", [0.155276, 0.116728, 0.138388], [4.82835, 3.12222, 2.1469]),
    ("Al", [1.6575, 0.880405, 0.521244], [9.22381, 6.2695, 4.837]),
    ("AlAs", [3.6053, 3.23294, 2.21632], [0.000679437, 0.0, 0.00751271]),
    ("AlAs_palik", [3.6053, 3.23294, 2.21632], [0.000679437, 0.0, 0.00751271]),
    ("AlSb", [0.0, 4.13937, 4.66925], [0.0, 0.0940091, 1.30057]),
    ("AlSb_palik", [0.0, 4.13937, 4.66925], [0.0, 0.0940091, 1.30057]),
    ("Au", [0.143036, 0.375307, 1.44205], [3.983, 2.38556, 1.60336]),
    ("Be", [4.18501, 3.18503, 2.78406], [3.83547, 3.01012, 2.86899]),
    ("Be_palik", [4.18501, 3.18503, 2.78406], [3.83547, 3.01012, 2.86899]),
    ("Cr", [4.36967, 2.91651, 1.6549], [5.20655, 4.23131, 3.7547]),
    ("CsI", [2.1449, 1.70232, 1.66243], [0.0, 0.0, 0.0]),
    ("CsI_palik", [2.1449, 1.70232, 1.66243], [0.0, 0.0, 0.0]),
    ("Cu", [0.201005, 0.92375, 1.10222], [3.91326, 2.45305, 2.14209]),
    ("Cu2O", [3.55177, 2.94987, 2.75188], [0.114207, 0.193897, 0.606134]),
    ("Cu2O_palik", [3.55177, 2.94987, 2.75188], [0.114207, 0.193897, 0.606134]),
    ("CuO", [3.24754, 2.44781, 2.21022], [0.52109, 0.570031, 0.722179]),
    ("CuO_palik", [3.24754, 2.44781, 2.21022], [0.52109, 0.570031, 0.722179]),
    ("Cu_palik", [0.213229, 0.919715, 1.10241], [3.92187, 2.45733, 2.13658]),
    ("Hg", [2.39894, 1.44003, 0.90957], [6.32759, 4.37192, 3.42176]),
    ("HgTe", [4.77904, 3.2312, 2.6599], [1.63161, 1.58081, 1.72929]),
    ("HgTe_palik", [4.77904, 3.2312, 2.6599], [1.63161, 1.58081, 1.72929]),
    ("Hg_palik", [2.39894, 1.44003, 0.90957], [6.32759, 4.37192, 3.42176]),
    ("Ir", [3.0863, 2.08219, 1.61791], [5.59215, 4.06709, 3.26731]),
    ("Ir_palik", [3.0863, 2.08219, 1.61791], [5.59215, 4.06709, 3.26731]),
    ("K", [0.0640432, 0.0464098, 0.0381849], [2.1042, 1.34894, 0.913126]),
    ("K_palik", [0.0640432, 0.0464098, 0.0381849], [2.1042, 1.34894, 0.913126]),
    ("Li", [0.265791, 0.195618, 0.220949], [3.54015, 2.31112, 1.66861]),
    ("Li_palik", [0.265791, 0.195618, 0.220949], [3.54015, 2.31112, 1.66861]),
    ("MgO", [2.08958, 1.65072, 1.59488], [4.3327e-12, 0.0, 2.49865e-11]),
    ("MgO_palik", [2.08958, 1.65072, 1.59488], [4.3327e-12, 0.0, 2.49865e-11]),
    ("Mo", [4.48397, 3.52513, 2.77631], [4.11144, 3.42083, 3.15061]),
    ("Mo_palik", [4.48397, 3.52513, 2.77631], [4.11144, 3.42083, 3.15061]),
    ("Na_palik", [0.0602694, 0.0561409, 0.0619884], [3.17927, 2.11249, 1.57904]),
    ("Nb", [3.42007, 2.79009, 2.39563], [3.44139, 2.73767, 2.57975]),
    ("Nb_palik", [3.42007, 2.79009, 2.39563], [3.44139, 2.73767, 2.57975]),
    ("Ni_palik", [2.3673, 1.66337, 1.46708], [4.49881, 3.05015, 2.34544]),
    ("Rh", [2.58579, 1.86022, 1.55426], [6.78226, 4.70299, 3.97607]),
    ("Rh_palik", [2.58579, 1.86022, 1.55426], [6.78226, 4.70299, 3.97607]),
    ("Se", [4.05831, 2.84294, 2.82085], [0.75405, 0.638444, 0.521808]),
    ("Se-e", [5.72285, 4.16574, 4.08134], [0.871136, 1.10516, 1.56532]),
    ("Se-e_palik", [5.72285, 4.16574, 4.08134], [0.871136, 1.10516, 1.56532]),
    ("Se_palik", [4.05831, 2.84294, 2.82085], [0.75405, 0.638444, 0.521808]),
    ("SiC", [3.17234, 2.52597, 2.47937], [7.53766e-07, 0.0, 1.01925e-05]),
    ("SiC_palik", [3.17234, 2.52597, 2.47937], [7.53766e-07, 0.0, 1.01925e-05]),
    ("SnTe", [4.52425, 1.98164, 1.28159], [0.0, 0.0, 0.0]),
    ("SnTe_palik", [4.52425, 1.98164, 1.28159], [0.0, 0.0, 0.0]),
    ("Ta", [2.06272, 2.39294, 2.62793], [2.40836, 1.74149, 1.94703]),
    ("Ta_palik", [2.06272, 2.39294, 2.62793], [2.40836, 1.74149, 1.94703]),
    ("Te", [7.39023, 4.4821, 2.63711], [3.25602, 3.52706, 3.29205]),
    ("Te-e", [7.50891, 4.29643, 2.36999], [5.58393, 4.94721, 3.99759]),
    ("Te-e_palik", [7.50891, 4.29643, 2.36999], [5.58393, 4.94721, 3.99759]),
    ("Te_palik", [7.39023, 4.4821, 2.63711], [3.25602, 3.52706, 3.29205]),
    ("ThF4", [1.83071, 1.44223, 1.38765], [0.0, 0.0, 0.0]),
    ("ThF4_palik", [1.83071, 1.44223, 1.38765], [0.0, 0.0, 0.0]),
    ("TiC", [3.70053, 2.83742, 2.58229], [3.26564, 2.35159, 2.17279]),
    ("TiC_palik", [3.70053, 2.83742, 2.58229], [3.26564, 2.35159, 2.17279]),
    ("TiN", [1.64845, 1.15052, 1.37982], [3.36833, 1.9435, 1.10207]),
    ("TiN_palik", [1.64845, 1.15052, 1.37982], [3.36833, 1.9435, 1.10207]),
    ("TiO2", [3.45661, 2.80174, 2.90517], [0.000105265, 0.0, 0.000652887]),
    ("TiO2-e", [3.10656, 2.51317, 2.58244], [2.97516e-05, 0.0, 0.000182698]),
    ("TiO2-e_palik", [3.10656, 2.51317, 2.58244], [2.97516e-05, 0.0, 0.000182698]),
    ("TiO2_palik", [3.45661, 2.80174, 2.90517], [0.000105265, 0.0, 0.000652887]),
    ("VC", [3.65757, 2.75274, 2.53267], [3.0683, 2.19869, 1.96319]),
    ("VC_palik", [3.65757, 2.75274, 2.53267], [3.0683, 2.19869, 1.96319]),
    ("VN", [2.8656, 2.11919, 1.94009], [3.03224, 2.05612, 1.61631]),
    ("VN_palik", [2.8656, 2.11919, 1.94009], [3.03224, 2.05612, 1.61631]),
    ("V_palik", [4.27758, 3.51295, 2.76107], [3.4913, 2.88945, 3.11152]),
    ("W", [4.37082, 3.30025, 2.99841], [3.50064, 2.60487, 2.27323]),
    ("a-C", [2.94405, 2.22714, 1.96816], [0.887465, 0.799299, 0.81529]),
    ("d-C", [2.70872, 2.31883, 2.2289], [0.0, 0.0, 0.0]),
    ("d-C_palik", [2.70872, 2.31883, 2.2289], [0.0, 0.0, 0.0]),
];

/// The complex IOR and reflectance scale of a conductor, shared by `conductor` and
/// `roughconductor`.
#[derive(Debug)]
pub(crate) struct ConductorIor {
    eta: Arc<dyn Texture>,
    k: Arc<dyn Texture>,
    specular_reflectance: Arc<dyn Texture>,
}

impl ConductorIor {
    /// The properties every conductor reads.
    pub(crate) const PROPERTIES: [&'static str; 4] =
        ["material", "eta", "k", "specular_reflectance"];

    /// Reads `material` or `eta`/`k`, and `specular_reflectance`.
    pub(crate) fn from_object(
        obj: &Object,
        loader: &mut MaterialLoader,
    ) -> Result<Self, SceneError> {
        let material = obj.string("material")?.unwrap_or("none");
        let explicit = obj.value("eta").is_some() || obj.value("k").is_some();
        let (eta, k) = if material == "none" {
            (
                loader.texture(obj, "eta", Vec3::ZERO)?,
                loader.texture(obj, "k", Vec3::ONE)?,
            )
        } else if explicit {
            return Err(obj.error("give either 'material' or 'eta'/'k', not both"));
        } else {
            let (_, eta, k) = CONDUCTOR_PRESETS
                .iter()
                .find(|(n, _, _)| n.eq_ignore_ascii_case(material))
                .ok_or_else(|| {
                    let names: Vec<_> = CONDUCTOR_PRESETS.iter().map(|(n, _, _)| *n).collect();
                    obj.error(format!(
                        "unknown conductor material '{material}' (none, {})",
                        names.join(", ")
                    ))
                })?;
            let constant = |c: [f32; 3]| -> Arc<dyn Texture> {
                Arc::new(ConstantTexture(Vec3::from_array(c)))
            };
            (constant(*eta), constant(*k))
        };
        let specular_reflectance = loader.texture(obj, "specular_reflectance", Vec3::ONE)?;
        Ok(Self {
            eta,
            k,
            specular_reflectance,
        })
    }

    /// `specular_reflectance` times the conductor Fresnel reflectance at `cos_theta_i`.
    pub(crate) fn reflectance(&self, si: &SurfaceInteraction, cos_theta_i: f32) -> Spectrum {
        let f = fresnel_conductor_rgb(cos_theta_i, self.eta.eval(si), self.k.eval(si));
        self.specular_reflectance.eval(si) * f
    }
}

/// A perfectly smooth conductor.
#[derive(Debug)]
pub struct Conductor {
    ior: ConductorIor,
}

impl Conductor {
    /// Builds the BSDF from its scene object.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        loader.check_properties(obj, &ConductorIor::PROPERTIES)?;
        Ok(Self {
            ior: ConductorIor::from_object(obj, loader)?,
        })
    }
}

impl Bsdf for Conductor {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, _u1: f32, _u2: Vec2) -> Option<BsdfSample> {
        if wo.z <= 0.0 {
            return None;
        }
        Some(BsdfSample::delta(
            reflect(wo),
            self.ior.reflectance(si, wo.z),
            1.0,
            1.0,
        ))
    }

    fn eval(&self, _si: &SurfaceInteraction, _wo: Vec3, _wi: Vec3) -> Spectrum {
        Spectrum::ZERO
    }

    fn pdf(&self, _si: &SurfaceInteraction, _wo: Vec3, _wi: Vec3) -> f32 {
        0.0
    }

    fn flags(&self) -> BsdfFlags {
        BsdfFlags {
            delta: true,
            smooth: false,
        }
    }
}
