//! Normal mapping (Mitsuba's `normalmap`): the shading normal read from an RGB texture.
//!
//! | Parameter | Type | Default | Meaning |
//! |---|---|---|---|
//! | `normalmap` | texture | — | The normals, encoded as `rgb = (n + 1) / 2` in Mitsuba's shading frame (a `bitmap`, normally with `raw` set) |
//! | (nested) | bsdf | — | The BSDF seen through the perturbed frame |
//! | `flip_invalid_normals`, `use_shadowing_function` | boolean | true | See [`super::perturbed`] |
//!
//! The normal is `2·rgb − 1` in the frame whose `x` is `dp_du` made orthogonal to the
//! shading normal and whose `z` is the shading normal, as in Mitsuba 3.9.
//!
//! ```xml
//! <bsdf type="normalmap">
//!     <texture name="normalmap" type="bitmap">
//!         <boolean name="raw" value="true"/>
//!         <string name="filename" value="textures/normals.png"/>
//!     </texture>
//!     <bsdf type="roughplastic"/>
//! </bsdf>
//! ```

use super::perturbed::{Perturbation, Perturbed};
use crate::interaction::SurfaceInteraction;
use crate::materials::MaterialLoader;
use crate::math::{Frame, Vec3};
use crate::textures::Texture;
use skeltrace_scene::{Object, SceneError, Value};
use std::sync::Arc;

/// The normal map's perturbation: normals decoded from a texture.
#[derive(Debug)]
pub struct EncodedNormals(pub Arc<dyn Texture>);

/// Mitsuba's `normalmap`.
pub type NormalMap = Perturbed<EncodedNormals>;

impl Perturbation for EncodedNormals {
    fn normal(&self, si: &SurfaceInteraction, _base: &Frame) -> Vec3 {
        2.0 * self.0.eval(si) - Vec3::ONE
    }
}

impl NormalMap {
    /// Builds the normal map from its scene object, its `normalmap` texture and nested BSDF.
    pub fn from_object(obj: &Object, loader: &mut MaterialLoader) -> Result<Self, SceneError> {
        let normals = match obj.value("normalmap") {
            Some(Value::Object(tex)) if tex.kind == skeltrace_scene::ObjectKind::Texture => {
                loader.texture_object(&Arc::clone(tex), Vec3::Z)?
            }
            Some(_) => {
                return Err(obj.property_error("normalmap", "expected a nested <texture>"));
            }
            None => return Err(obj.error("missing required texture 'normalmap'")),
        };
        Perturbed::from_parts(EncodedNormals(normals), obj, loader, &["normalmap"])
    }
}
