//! Mitsuba's `area` emitter: `radiance` (a colour, or a texture over the shape's uv)
//! leaving a shape's surface.

use super::{DirectionSample, Emitter, EmitterFlags};
use crate::digest::ContentHasher;
use crate::geometry::Geometry;
use crate::math::{Spectrum, Vec2, Vec3};
use crate::textures::TextureParam;
use std::sync::Arc;

/// Radiance on a shape, sampled uniformly by area (as Mitsuba does for meshes), or
/// by the cone a sphere subtends (see [`Geometry::sample_direction`]).
///
/// One-sided as in Mitsuba (light leaves the side the normal points to) unless `two_sided`,
/// which skeltrace uses for OBJ materials with `Ke`, whose file gives no orientation.
#[derive(Debug)]
pub struct AreaEmitter {
    shape: Arc<Geometry>,
    radiance: TextureParam,
    two_sided: bool,
}

impl AreaEmitter {
    /// An emitter of `radiance` (a texture over the shape's uv) on `shape`. Points are
    /// sampled by area whatever the texture, as Mitsuba's `area` samples them.
    pub fn new(shape: Arc<Geometry>, radiance: TextureParam, two_sided: bool) -> Self {
        Self {
            shape,
            radiance,
            two_sided,
        }
    }

    /// Whether light leaves a point with normal `n` toward `wo`.
    #[inline]
    fn emits_toward(&self, n: Vec3, wo: Vec3) -> bool {
        self.two_sided || n.dot(wo) > 0.0
    }
}

impl Emitter for AreaEmitter {
    /// The shape's geometry raw, the radiance and the sidedness.
    fn hash_content(&self, h: &mut ContentHasher) {
        h.str("area");
        self.shape.hash_content(h);
        h.debug(&self.radiance);
        h.u64(self.two_sided as u64);
    }

    fn sample_direction(&self, ref_p: Vec3, u: Vec2) -> Option<(DirectionSample, Spectrum)> {
        let ps = self.shape.sample_direction(ref_p, u)?;
        let to = ps.p - ref_p;
        let dist = to.length();
        // Reciprocals, then products: two divisions where `to / dist` and
        // `radiance / pdf` take six, on the path from the sample to the shadow ray.
        let d = to * dist.recip();
        if !self.emits_toward(ps.n, -d) {
            return None;
        }
        let ds = DirectionSample {
            p: ps.p,
            n: ps.n,
            d,
            dist,
            pdf: ps.pdf,
            delta: false,
        };
        Some((ds, self.radiance.eval_uv(ps.uv) * ps.pdf.recip()))
    }

    fn pdf_direction(&self, ref_p: Vec3, ds: &DirectionSample) -> f32 {
        if !self.emits_toward(ds.n, -ds.d) {
            return 0.0;
        }
        self.shape.pdf_direction(ref_p, ds.p, ds.n)
    }

    fn eval(&self, n: Vec3, uv: Vec2, wo: Vec3) -> Spectrum {
        if self.emits_toward(n, wo) {
            self.radiance.eval_uv(uv)
        } else {
            Spectrum::ZERO
        }
    }

    fn flags(&self) -> EmitterFlags {
        EmitterFlags::default()
    }
}
