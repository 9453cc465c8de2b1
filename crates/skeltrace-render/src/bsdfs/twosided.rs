//! Two-sided adapter (Mitsuba's `twosided`).
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | (nested) | bsdf | — | The BSDF of the front face; a second nested BSDF, if given, is used for the back face |
//!
//! One-sided BSDFs are black below the surface. This adapter mirrors `wo` and `wi` to the upper
//! side when `wo` is below it, so that both faces of a surface scatter; directions on
//! opposite sides still give zero, as for the wrapped reflection-only BSDF.
//!
//! ```xml
//! <bsdf type="twosided">
//!     <bsdf type="diffuse"/>
//! </bsdf>
//! ```

use super::{Bsdf, BsdfFlags, BsdfSample, Diffuse};
use crate::interaction::SurfaceInteraction;
use crate::materials::{nested_bsdf_objects, MaterialLoader};
use crate::math::{Spectrum, Vec2, Vec3};
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// Plugins that transmit light (a mask lets light through its holes), which Mitsuba's
/// `twosided` refuses to wrap.
const TRANSMISSIVE: &[&str] = &["dielectric", "thindielectric", "roughdielectric", "mask"];

/// Whether the BSDF `obj` describes transmits light: a transmissive plugin, or a blend of
/// one.
fn transmits(obj: &Object) -> bool {
    TRANSMISSIVE.contains(&obj.plugin.as_str())
        || (obj.plugin == "blendbsdf" && nested_bsdf_objects(obj).iter().any(|(_, o)| transmits(o)))
}

/// Mirrors a one-sided BSDF to both faces. Generic over the wrapped BSDF's type: the
/// loader gives a lone nested `diffuse` (what most scenes wrap) a `TwoSided<Diffuse>`, whose
/// calls into it are static and inlined rather than a second virtual call per sample,
/// evaluation and density.
#[derive(Debug)]
pub struct TwoSided<B: Bsdf + ?Sized = dyn Bsdf> {
    front: Arc<B>,
    back: Arc<B>,
    /// The lobes of both sides, gathered once: the integrator asks at every bounce.
    flags: BsdfFlags,
}

/// `w` reflected through the tangent plane.
#[inline]
fn flip(w: Vec3) -> Vec3 {
    Vec3::new(w.x, w.y, -w.z)
}

impl<B: Bsdf + ?Sized> TwoSided<B> {
    /// Uses `front` above the surface and `back` (mirrored) below it.
    pub fn new(front: Arc<B>, back: Arc<B>) -> Self {
        let (f, b) = (front.flags(), back.flags());
        let flags = BsdfFlags {
            delta: f.delta || b.delta,
            smooth: f.smooth || b.smooth,
        };
        Self { front, back, flags }
    }

    /// The BSDF facing `wo`, and whether directions must be mirrored for it.
    #[inline]
    fn side(&self, wo: Vec3) -> (&B, bool) {
        if wo.z < 0.0 {
            (&*self.back, true)
        } else {
            (&*self.front, false)
        }
    }
}

impl TwoSided {
    /// Builds the adapter from its scene object and its one or two nested BSDFs.
    pub fn from_object(
        obj: &Object,
        loader: &mut MaterialLoader,
    ) -> Result<Arc<dyn Bsdf>, SceneError> {
        // Nested BSDFs may be named (`<bsdf type="diffuse" name="material">`, as exporters
        // write them): Mitsuba takes them in file order whatever their names.
        let named = nested_bsdf_objects(obj);
        let names: Vec<&str> = named.iter().filter_map(|(name, _)| *name).collect();
        loader.check_properties(obj, &names)?;
        let nested: Vec<Arc<Object>> = named.into_iter().map(|(_, o)| o.clone()).collect();
        if let Some(t) = nested.iter().find(|b| transmits(b)) {
            return Err(obj.error(format!(
                "cannot wrap '{}': only BSDFs without transmission can be made two-sided",
                t.plugin
            )));
        }
        let (front, back) = match nested.as_slice() {
            [one] if one.plugin == "diffuse" => {
                let diffuse = Arc::new(Diffuse::from_object(one, loader)?);
                return Ok(Arc::new(TwoSided::new(diffuse.clone(), diffuse)));
            }
            [one] => {
                let b = loader.bsdf(one)?;
                (b.clone(), b)
            }
            [front, back] => (loader.bsdf(front)?, loader.bsdf(back)?),
            _ => {
                return Err(obj.error(format!(
                    "expected one or two nested BSDFs, found {}",
                    nested.len()
                )))
            }
        };
        Ok(Arc::new(Self::new(front, back)))
    }
}

impl<B: Bsdf + ?Sized> Bsdf for TwoSided<B> {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        let (bsdf, mirrored) = self.side(wo);
        if !mirrored {
            return bsdf.sample(si, wo, u1, u2);
        }
        let mut s = bsdf.sample(si, flip(wo), u1, u2)?;
        s.wi = flip(s.wi);
        Some(s)
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        match self.side(wo) {
            (bsdf, false) => bsdf.eval(si, wo, wi),
            (bsdf, true) => bsdf.eval(si, flip(wo), flip(wi)),
        }
    }

    fn pdf(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        match self.side(wo) {
            (bsdf, false) => bsdf.pdf(si, wo, wi),
            (bsdf, true) => bsdf.pdf(si, flip(wo), flip(wi)),
        }
    }

    fn flags(&self) -> BsdfFlags {
        self.flags
    }
}
