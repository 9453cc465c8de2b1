//! What `bumpmap` and `normalmap` share (Mitsuba's `PerturbedBSDF`): a nested BSDF
//! evaluated, sampled and given pdfs in a shading frame tilted to a perturbed normal.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | (nested) | bsdf | — | The BSDF whose shading frame is perturbed |
//! | `flip_invalid_normals` | boolean | true | Mirror the perturbed normal's tangential part when `wo` would be behind it (Schüssler et al. 2017) |
//! | `use_shadowing_function` | boolean | true | Attenuate by Estévez et al.'s (2019) microfacet shadowing term, which softens the bump terminator |
//!
//! As in Mitsuba 3.9, the perturbation is expressed in Mitsuba's shading frame (normal
//! `sh_frame.n`, first tangent `dp_du` made orthogonal to it), which fixes how a normal map's
//! `x` and `y` are read; a direction `wi` on the other side of the unperturbed and the
//! perturbed surface gives zero.

use super::{Bsdf, BsdfFlags, BsdfSample};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Frame, Spectrum, Vec2, Vec3};
use skeltrace_scene::{Object, SceneError};
use std::sync::Arc;

/// How a wrapper tilts the normal.
pub trait Perturbation: Send + Sync + std::fmt::Debug {
    /// The perturbed normal (not necessarily unit) in Mitsuba's shading frame `base` at `si`.
    fn normal(&self, si: &SurfaceInteraction, base: &Frame) -> Vec3;

    /// The vector made orthogonal to the perturbed normal to give the perturbed frame's
    /// first tangent, in `base` coordinates: `x` unless the wrapper says otherwise.
    #[inline]
    fn tangent_seed(&self, _si: &SurfaceInteraction) -> Vec3 {
        Vec3::X
    }
}

/// A nested BSDF seen through a perturbed shading frame.
#[derive(Debug)]
pub struct Perturbed<P> {
    perturbation: P,
    nested: Arc<dyn Bsdf>,
    flip_invalid_normals: bool,
    use_shadowing_function: bool,
}

/// The frames of one evaluation: Mitsuba's shading frame and, relative to it, the perturbed
/// one; directions are carried between our shading frame, `base` and `perturbed`.
struct Frames {
    base: Frame,
    /// The perturbed frame in `base`'s coordinates.
    perturbed: Frame,
}

impl Frames {
    /// Our shading-frame direction `w` in `base` coordinates.
    fn to_base(&self, si: &SurfaceInteraction, w: Vec3) -> Vec3 {
        self.base.to_local(si.to_world(w))
    }

    /// A `base` direction in our shading frame.
    fn base_to_shading(&self, si: &SurfaceInteraction, w: Vec3) -> Vec3 {
        si.to_local(self.base.to_world(w))
    }
}

/// `tan² θ` of a local direction (infinite at grazing angles).
#[inline]
fn tan_theta_2(w: Vec3) -> f32 {
    (1.0 - w.z * w.z).max(0.0) / (w.z * w.z)
}

/// Estévez et al.'s shadowing term for a perturbed normal `n` and light direction `wi`, both
/// in the unperturbed frame.
#[inline]
fn shadow_terminator(n: Vec3, wi: Vec3) -> f32 {
    let alpha2 = (0.125 * tan_theta_2(n)).min(1.0);
    2.0 / (1.0 + (1.0 + alpha2 * tan_theta_2(wi)).sqrt())
}

impl<P: Perturbation> Perturbed<P> {
    /// Wraps `nested`; the two switches are Mitsuba's `flip_invalid_normals` and
    /// `use_shadowing_function`.
    pub fn new(
        perturbation: P,
        nested: Arc<dyn Bsdf>,
        flip_invalid_normals: bool,
        use_shadowing_function: bool,
    ) -> Self {
        Self {
            perturbation,
            nested,
            flip_invalid_normals,
            use_shadowing_function,
        }
    }

    /// Reads the nested BSDF and the two switches of `obj`, whose other properties are
    /// `known`.
    pub(crate) fn from_parts(
        perturbation: P,
        obj: &Object,
        loader: &mut MaterialLoader,
        known: &[&str],
    ) -> Result<Self, SceneError> {
        let mut names = vec!["flip_invalid_normals", "use_shadowing_function"];
        names.extend_from_slice(known);
        let nested = loader.nested_bsdfs(obj, &names, 1)?;
        Ok(Self::new(
            perturbation,
            nested[0].clone(),
            obj.bool_or("flip_invalid_normals", true)?,
            obj.bool_or("use_shadowing_function", true)?,
        ))
    }

    /// The frames at `si` for the viewer direction `wo_base` (in `base` coordinates).
    fn frames(&self, si: &SurfaceInteraction, wo: Vec3) -> (Frames, Vec3) {
        // Mitsuba's frame, rebuilt so that the perturbation does not depend on how the
        // interaction's tangents were chosen (shapes give this one already).
        let base = Frame::from_normal_tangent(si.sh_frame.n, si.dp_du);
        let wo_base = base.to_local(si.to_world(wo));
        let mut n = self.perturbation.normal(si, &base);
        if self.flip_invalid_normals && wo_base.z * wo_base.dot(n) <= 0.0 {
            n = Vec3::new(-n.x, -n.y, n.z);
        }
        // Robust to under- and overflow, as Mitsuba.
        let n = match n.try_normalize() {
            Some(n) => n,
            None => Vec3::Z,
        };
        let seed = self.perturbation.tangent_seed(si);
        let s = (seed - n * n.dot(seed)).try_normalize().unwrap_or(Vec3::Y);
        let perturbed = Frame {
            s,
            t: n.cross(s),
            n,
        };
        (Frames { base, perturbed }, wo_base)
    }

    /// The interaction handed to the nested BSDF: the perturbed frame and `wo` in it.
    fn perturbed_si(si: &SurfaceInteraction, f: &Frames, wo_p: Vec3) -> SurfaceInteraction {
        let p = &f.perturbed;
        SurfaceInteraction {
            sh_frame: Frame {
                s: f.base.to_world(p.s),
                t: f.base.to_world(p.t),
                n: f.base.to_world(p.n),
            },
            wi: wo_p,
            ..*si
        }
    }

    /// The nested BSDF's view of `(wo, wi)`: its interaction and both directions, or `None`
    /// when `wi` is on opposite sides of the unperturbed and perturbed surfaces; plus the
    /// shadowing factor.
    fn perturb(
        &self,
        si: &SurfaceInteraction,
        wo: Vec3,
        wi: Vec3,
    ) -> Option<(SurfaceInteraction, Vec3, Vec3, f32)> {
        let (f, wo_base) = self.frames(si, wo);
        let wi_base = f.to_base(si, wi);
        let (wo_p, wi_p) = (f.perturbed.to_local(wo_base), f.perturbed.to_local(wi_base));
        if wi_base.z * wi_p.z <= 0.0 {
            return None;
        }
        let shadow = self.shadow(&f, wi_base);
        Some((Self::perturbed_si(si, &f, wo_p), wo_p, wi_p, shadow))
    }

    fn shadow(&self, f: &Frames, wi_base: Vec3) -> f32 {
        if self.use_shadowing_function {
            shadow_terminator(f.perturbed.n, wi_base)
        } else {
            1.0
        }
    }
}

impl<P: Perturbation> Bsdf for Perturbed<P> {
    fn sample(&self, si: &SurfaceInteraction, wo: Vec3, u1: f32, u2: Vec2) -> Option<BsdfSample> {
        let (f, wo_base) = self.frames(si, wo);
        let wo_p = f.perturbed.to_local(wo_base);
        let psi = Self::perturbed_si(si, &f, wo_p);
        let mut s = self.nested.sample(&psi, wo_p, u1, u2)?;
        let wi_base = f.perturbed.to_world(s.wi);
        if s.wi.z * wi_base.z <= 0.0 || s.weight == Spectrum::ZERO {
            return None;
        }
        s.weight *= self.shadow(&f, wi_base);
        s.wi = f.base_to_shading(si, wi_base);
        Some(s)
    }

    fn eval(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> Spectrum {
        match self.perturb(si, wo, wi) {
            Some((psi, wo_p, wi_p, shadow)) => self.nested.eval(&psi, wo_p, wi_p) * shadow,
            None => Spectrum::ZERO,
        }
    }

    fn pdf(&self, si: &SurfaceInteraction, wo: Vec3, wi: Vec3) -> f32 {
        match self.perturb(si, wo, wi) {
            Some((psi, wo_p, wi_p, _)) => self.nested.pdf(&psi, wo_p, wi_p),
            None => 0.0,
        }
    }

    fn flags(&self) -> BsdfFlags {
        self.nested.flags()
    }
}
