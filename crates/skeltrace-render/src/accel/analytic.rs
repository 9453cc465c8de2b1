//! The analytic shapes (spheres, disks, cylinders) of a scene in a plain list, tested after a backend's
//! triangle structure: scenes have few of them, so a second BVH would not pay off.

use super::Hit;
use crate::geometry::{Geometry, PrimitiveHit};
use crate::math::{Ray, Vec2};
use std::sync::Arc;

/// The scene's analytic shapes with their shape indices.
pub(crate) struct AnalyticList {
    shapes: Vec<(u32, Arc<Geometry>)>,
}

impl AnalyticList {
    /// The analytic shapes among `shapes` (meshes are skipped), indexed as in the scene.
    pub fn new(shapes: &[Arc<Geometry>]) -> Self {
        let shapes = shapes
            .iter()
            .enumerate()
            .filter(|(_, g)| !matches!(g.as_ref(), Geometry::Mesh(_)))
            .map(|(s, g)| (s as u32, g.clone()))
            .collect();
        Self { shapes }
    }

    /// The closest hit with `t` in `(0, ray.t_max)` among the listed shapes.
    pub fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let mut best = None;
        let mut ray = *ray;
        for (shape, g) in &self.shapes {
            if let Some(t) = g.intersect_analytic(&ray) {
                ray.t_max = t;
                best = Some(Hit {
                    shape: *shape,
                    prim: PrimitiveHit {
                        t,
                        prim: 0,
                        b: Vec2::ZERO,
                    },
                });
            }
        }
        best
    }

    /// The closer of `hit` (a backend's hit along `ray`, if any) and the listed shapes'
    /// closest hit in front of it. Inlined, with the loop called only when there are
    /// shapes: in the dispatched kernels of the wide BVH the call to an empty list took 2 %
    /// of the Cornell box's render (`perf`).
    #[inline(always)]
    pub fn closest_hit_before(&self, ray: &Ray, hit: Option<Hit>) -> Option<Hit> {
        if self.shapes.is_empty() {
            return hit;
        }
        let nearer = Ray {
            t_max: hit.map_or(ray.t_max, |h| h.prim.t),
            ..*ray
        };
        self.closest_hit(&nearer).or(hit)
    }

    /// Whether any listed shape is hit with `t` in `(0, ray.t_max)` (the loop called only
    /// when there are shapes, as for [`AnalyticList::closest_hit_before`]).
    #[inline(always)]
    pub fn occluded(&self, ray: &Ray) -> bool {
        !self.shapes.is_empty() && self.occluded_by_any(ray)
    }

    /// [`AnalyticList::occluded`]'s loop.
    fn occluded_by_any(&self, ray: &Ray) -> bool {
        self.shapes
            .iter()
            .any(|(_, g)| g.intersect_analytic(ray).is_some())
    }
}
