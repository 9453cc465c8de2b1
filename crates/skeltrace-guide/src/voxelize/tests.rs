use super::*;
use proptest::prelude::*;
use skeltrace_render::geometry::{Cylinder, Disk, Sphere};
use skeltrace_render::math::Mat4;

/// Independent oracle: clips the triangle against the box's six planes (Sutherland-Hodgman,
/// in `f64`); they meet iff something is left.
fn clipped_nonempty(lo: DVec3, hi: DVec3, tri: [DVec3; 3]) -> bool {
    let mut poly: Vec<DVec3> = tri.to_vec();
    for axis in 0..3 {
        for (bound, keep_below) in [(lo[axis], false), (hi[axis], true)] {
            let inside = |p: &DVec3| {
                if keep_below {
                    p[axis] <= bound
                } else {
                    p[axis] >= bound
                }
            };
            let mut out = Vec::new();
            for i in 0..poly.len() {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                if inside(&a) {
                    out.push(a);
                }
                if inside(&a) != inside(&b) {
                    let t = (bound - a[axis]) / (b[axis] - a[axis]);
                    let mut p = a + (b - a) * t;
                    p[axis] = bound;
                    out.push(p);
                }
            }
            poly = out;
            if poly.is_empty() {
                return false;
            }
        }
    }
    true
}

fn grid() -> VoxelGrid {
    VoxelGrid::over(Vec3::new(-1.0, -0.5, 0.25), Vec3::new(1.0, 1.0, 1.5), 12).unwrap()
}

fn point() -> impl Strategy<Value = Vec3> {
    (-1.3f32..1.3, -0.8f32..1.3, 0.0f32..1.8).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// The voxels found are exactly those the clipping oracle finds, up to boxes the triangle
    /// only grazes (within 10⁻⁶ of a voxel).
    #[test]
    fn touched_voxels_are_those_the_triangle_meets(a in point(), b in point(), c in point()) {
        let grid = grid();
        let tri = [a, b, c];
        let mut found = vec![false; grid.len()];
        for_each_touched_voxel(&grid, &tri, 0.0, |i| found[i] = true);
        let h = grid.voxel as f64;
        for (i, &marked) in found.iter().enumerate() {
            let v = grid.coords(i);
            let lo = dvec(grid.origin) + DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64) * h;
            let hi = lo + DVec3::splat(h);
            let e = 1e-6 * h;
            let surely = clipped_nonempty(lo + e, hi - e, tri.map(dvec));
            let maybe = clipped_nonempty(lo - e, hi + e, tri.map(dvec));
            prop_assert!(!surely || marked, "voxel {v:?} meets the triangle but was missed");
            prop_assert!(!marked || maybe, "voxel {v:?} was marked but does not meet it");
        }
    }

    /// The SAT test agrees with the clipping oracle on random boxes.
    #[test]
    fn overlap_test_agrees_with_clipping(a in point(), b in point(), c in point(), p in point(), s in 0.01f64..0.8) {
        let tri = [a, b, c].map(dvec);
        let center = dvec(p);
        let half = DVec3::new(s, 0.7 * s, 1.3 * s);
        let shrunk = clipped_nonempty(center - half * 0.999_999, center + half * 0.999_999, tri);
        let grown = clipped_nonempty(center - half * 1.000_001, center + half * 1.000_001, tri);
        let sat = triangle_box_overlap(center, half, tri);
        prop_assert!(!shrunk || sat);
        prop_assert!(!sat || grown);
    }
}

/// A point of the shape at parameter `u`, which must lie in a solid voxel.
fn assert_covers(geometry: Geometry, what: &str) {
    let grid = VoxelGrid::over(Vec3::splat(-2.0), Vec3::splat(2.0), 24).unwrap();
    let soup = TriangleSoup::of(&geometry, grid.voxel);
    let mut solid = vec![false; grid.len()];
    for tri in &soup.triangles {
        for_each_touched_voxel(&grid, tri, soup.tolerance, |i| solid[i] = true);
    }
    assert!(
        soup.tolerance < 0.2 * grid.voxel as f64,
        "{what}: tolerance {}",
        soup.tolerance
    );
    let n = 400;
    for j in 0..n {
        for i in 0..n {
            let u = Vec2::new((i as f32 + 0.37) / n as f32, (j as f32 + 0.61) / n as f32);
            let p = geometry.sample_position(u).p;
            let v = grid.voxel_of(p).expect("inside the grid");
            assert!(
                solid[grid.index(v)],
                "{what}: the surface point {p} is in an empty voxel"
            );
        }
    }
    // Conservative but not much more: about the surface's area in voxels, times a small factor.
    let count = solid.iter().filter(|&&s| s).count() as f32;
    let area = geometry.surface_area() / (grid.voxel * grid.voxel);
    assert!(
        count < 6.0 * area + 50.0,
        "{what}: {count} voxels for area {area}"
    );
}

#[test]
fn analytic_shapes_are_voxelized_conservatively() {
    let m = Mat4::from_rotation_x(0.4) * Mat4::from_rotation_z(0.3);
    assert_covers(
        Geometry::Sphere(Sphere::new(Vec3::new(0.1, -0.2, 0.3), 1.3, &m, false).unwrap()),
        "sphere",
    );
    let disk = m * Mat4::from_scale(glam::Vec3::new(1.5, 0.9, 1.0));
    assert_covers(Geometry::Disk(Disk::new(&disk, false).unwrap()), "disk");
    let p0 = Vec3::new(-1.0, 0.2, -0.5);
    let p1 = Vec3::new(1.2, -0.4, 0.9);
    assert_covers(
        Geometry::Cylinder(Cylinder::new(p0, p1, 0.6, &m, false).unwrap()),
        "cylinder",
    );
}

#[test]
fn point_triangle_distance_matches_dense_sampling() {
    let tri = [
        DVec3::new(0.0, 0.0, 0.0),
        DVec3::new(1.0, 0.2, 0.0),
        DVec3::new(0.3, 0.9, 0.4),
    ];
    let mut rng = 7u64;
    let mut next = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (rng >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..200 {
        let p = DVec3::new(next() * 3.0 - 1.0, next() * 3.0 - 1.0, next() * 3.0 - 1.0);
        let n = 300;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            for j in 0..=n - i {
                let (u, v) = (i as f64 / n as f64, j as f64 / n as f64);
                let q = tri[0] + (tri[1] - tri[0]) * u + (tri[2] - tri[0]) * v;
                best = best.min((p - q).length());
            }
        }
        let d = point_triangle_distance(p, tri);
        assert!(
            d <= best + 1e-12 && best - d < 5e-3,
            "{d} vs sampled {best}"
        );
    }
}
