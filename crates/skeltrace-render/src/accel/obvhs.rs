//! The default backend: every triangle of every mesh in one compressed wide BVH (obvhs's
//! CWBVH, built with its PLOC builder), and the analytic shapes (spheres, disks) in a plain
//! list tested after it — scenes have few of them, so a second BVH would not pay off. A
//! scene with a single triangle keeps it in that list too (obvhs needs two primitives).

use super::analytic::AnalyticList;
use super::triangle::WatertightRay;
use super::{mesh_triangles, Accel, Hit};
use crate::geometry::{Geometry, PrimitiveHit};
use crate::math::{Ray, Vec2, Vec3};
use obvhs::cwbvh::{builder::build_cwbvh_from_tris, CwBvh};
use obvhs::triangle::Triangle;
use obvhs::BvhBuildParams;
use std::sync::Arc;
use std::time::Duration;

/// CWBVH over all triangles plus a list of analytic shapes.
pub struct ObvhsAccel {
    /// `None` when the scene has no triangles.
    bvh: Option<CwBvh>,
    /// Triangles in the BVH's primitive order, so leaves index them directly.
    triangles: Vec<[Vec3; 3]>,
    /// `(shape, triangle within shape)` of each entry of `triangles`.
    ids: Vec<(u32, u32)>,
    /// The spheres and disks, tested after the BVH.
    analytic: AnalyticList,
}

impl ObvhsAccel {
    /// Builds the structure over `shapes`, indexed as in the scene.
    pub fn new(shapes: &[Arc<Geometry>]) -> Self {
        let (tris, ids) = mesh_triangles(shapes);
        let analytic = AnalyticList::new(shapes);
        if tris.len() < 2 {
            return Self {
                bvh: None,
                triangles: tris,
                ids,
                analytic,
            };
        }
        let obvhs_tris: Vec<Triangle> = tris
            .iter()
            .map(|t| Triangle {
                v0: t[0],
                v1: t[1],
                v2: t[2],
            })
            .collect();
        let bvh = build_cwbvh_from_tris(
            &obvhs_tris,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        let order = &bvh.primitive_indices;
        Self {
            triangles: order.iter().map(|&i| tris[i as usize]).collect(),
            ids: order.iter().map(|&i| ids[i as usize]).collect(),
            bvh: Some(bvh),
            analytic,
        }
    }

    /// The hit on the scene's only triangle, when it has one and so no BVH.
    #[inline]
    fn lone_triangle_hit(&self, ray: &Ray) -> Option<Hit> {
        match (&self.bvh, self.triangles.first()) {
            (None, Some(tri)) => WatertightRay::new(ray)
                .intersect(tri, ray.t_max)
                .map(|(t, b)| {
                    let (shape, prim) = self.ids[0];
                    Hit {
                        shape,
                        prim: PrimitiveHit { t, prim, b },
                    }
                }),
            _ => None,
        }
    }

    /// The closest triangle hit through the BVH.
    #[inline]
    fn bvh_hit(&self, bvh: &CwBvh, ray: &Ray) -> Option<Hit> {
        let wr = WatertightRay::new(ray);
        let mut found = (f32::INFINITY, 0usize, Vec2::ZERO);
        let mut rh = obvhs::ray::RayHit::none();
        let hit = bvh.ray_traverse(Self::obvhs_ray(ray), &mut rh, |r, id| {
            match wr.intersect(&self.triangles[id], r.tmax) {
                Some((t, b)) => {
                    found = (t, id, b);
                    t
                }
                None => f32::INFINITY,
            }
        });
        // The closure's last accepted hit is the closest one (t only decreases).
        hit.then(|| {
            let (t, id, b) = found;
            let (shape, prim) = self.ids[id];
            Hit {
                shape,
                prim: PrimitiveHit { t, prim, b },
            }
        })
    }

    /// obvhs's ray for `ray`. Negative zeros in the direction become positive: obvhs's
    /// traversal misses boxes along such rays (an axis-aligned `-Vec3::Z` is (-0, -0, -1));
    /// adding +0 turns -0 into +0 and leaves every other value unchanged.
    fn obvhs_ray(ray: &Ray) -> obvhs::ray::Ray {
        let d = ray.d + Vec3::ZERO;
        obvhs::ray::Ray::new(ray.o, d, 0.0, ray.t_max)
    }
}

impl Accel for ObvhsAccel {
    fn closest_hit(&self, ray: &Ray) -> Option<Hit> {
        let triangle = match &self.bvh {
            Some(bvh) => self.bvh_hit(bvh, ray),
            None => self.lone_triangle_hit(ray),
        };
        self.analytic.closest_hit_before(ray, triangle)
    }

    fn occluded(&self, ray: &Ray) -> bool {
        if let Some(bvh) = &self.bvh {
            let wr = WatertightRay::new(ray);
            let miss = bvh.ray_traverse_miss(Self::obvhs_ray(ray), |r, id| {
                wr.intersect(&self.triangles[id], r.tmax)
                    .map_or(f32::INFINITY, |(t, _)| t)
            });
            if !miss {
                return true;
            }
        }
        self.lone_triangle_hit(ray).is_some() || self.analytic.occluded(ray)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::test_scenes;

    #[test]
    fn closest_hit_and_occlusion_match_brute_force() {
        test_scenes::assert_matches_brute_force(|shapes| Box::new(ObvhsAccel::new(shapes)));
    }

    #[test]
    fn a_single_triangle_and_no_triangles_work() {
        let accel = ObvhsAccel::new(&test_scenes::one_triangle_scene());
        let ray = Ray::new(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
        let h = accel.closest_hit(&ray).unwrap();
        assert!((h.prim.t - 1.0).abs() < 1e-6 && (h.prim.b - Vec2::new(0.2, 0.2)).length() < 1e-6);
        assert!(ObvhsAccel::new(&[]).closest_hit(&ray).is_none());
    }
}
