//! Bump mapping (Mitsuba's `bumpmap`): the shading normal tilted by the uv gradient of a
//! height field.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | (nested) | texture | — | The height field: a `bitmap` (its luminance, bilinear for a nonzero gradient) |
//! | `scale` | float | 1 | Multiplier of the height |
//! | (nested) | bsdf | — | The BSDF seen through the bumped frame |
//! | `flip_invalid_normals`, `use_shadowing_function` | boolean | true | See [`super::perturbed`] |
//!
//! With height `h`, the position derivatives become `dp_du + n (scale·∂h/∂u − n·dp_du)`
//! (and likewise in `v`, `n` the shading normal) and the bumped normal is their cross
//! product, turned to the side of the geometric normal (Mitsuba 3.9). The first tangent of
//! the bumped frame is Mitsuba 3.9's: its world-space `dp_du` made orthogonal to the bumped
//! normal given in shading coordinates (checked against its anisotropic BSDFs).
//!
//! Mitsuba's checkerboard has no gradient: Mitsuba 3.9.1 loads such a bump map and fails
//! when it is first evaluated; skeltrace refuses it when the scene is loaded.
//!
//! ```xml
//! <bsdf type="bumpmap">
//!     <texture type="bitmap">
//!         <boolean name="raw" value="true"/>
//!         <string name="filename" value="textures/height.png"/>
//!     </texture>
//!     <float name="scale" value="0.5"/>
//!     <bsdf type="roughplastic"/>
//! </bsdf>
//! ```

use super::perturbed::{Perturbation, Perturbed};
use crate::interaction::SurfaceInteraction;
use crate::materials::{nested_objects, MaterialLoader};
use crate::math::{Frame, Vec3};
use crate::textures::Texture;
use skeltrace_scene::{Object, ObjectKind, SceneError};
use std::sync::Arc;

/// The bump map's perturbation: a height field's gradient.
#[derive(Debug)]
pub struct HeightGradient {
    height: Arc<dyn Texture>,
    scale: f32,
}

/// Mitsuba's `bumpmap`.
pub type BumpMap = Perturbed<HeightGradient>;

impl HeightGradient {
    /// The height field `height` times `scale`; `None` if the texture has no gradient.
    pub fn new(height: Arc<dyn Texture>, scale: f32) -> Option<Self> {
        let probe = crate::math::Vec2::ZERO;
        let si = SurfaceInteraction::at_uv(probe);
        height.eval_1_grad(&si)?;
        Some(Self { height, scale })
    }
}

impl Perturbation for HeightGradient {
    fn normal(&self, si: &SurfaceInteraction, base: &Frame) -> Vec3 {
        let grad = self.scale * self.height.eval_1_grad(si).unwrap_or_default();
        let n = si.sh_frame.n;
        let dp_du = si.dp_du + n * (grad.x - n.dot(si.dp_du));
        let dp_dv = si.dp_dv + n * (grad.y - n.dot(si.dp_dv));
        let cr = dp_du.cross(dp_dv);
        let cr = if si.n.dot(cr) < 0.0 { -cr } else { cr };
        base.to_local(cr)
    }

    /// Mitsuba 3.9's bump map makes the world-space `dp_du` orthogonal to the normal given
    /// in shading coordinates (mixing the two frames); only the orientation of the tangents
    /// depends on it, which anisotropic BSDFs see.
    #[inline]
    fn tangent_seed(&self, si: &SurfaceInteraction) -> Vec3 {
        si.dp_du
    }
}

impl BumpMap {
    /// Builds the bump map from its scene object, its nested texture and nested BSDF.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        let textures = nested_objects(obj, ObjectKind::Texture);
        let [(name, tex)] = textures.as_slice() else {
            return Err(obj.error(format!(
                "expected exactly one nested texture (the height field), found {}",
                textures.len()
            )));
        };
        let (name, tex) = (name.map(str::to_owned), Arc::clone(tex));
        let height = loader.texture_object(&tex, Vec3::ZERO)?;
        let scale = obj.float_or("scale", 1.0)?;
        let perturbation = HeightGradient::new(height, scale).ok_or_else(|| {
            tex.error(
                "this texture has no uv gradient, so it cannot be a bump map's height field \
                 (use a bitmap)",
            )
        })?;
        let mut known = vec!["scale"];
        known.extend(name.as_deref());
        Perturbed::from_parts(perturbation, obj, loader, &known)
    }
}
