//! The wide backend against the brute-force oracle, and the invariants of the built BVH.

use super::build::{build, build_with_depth, Aabb, MAX_LEAF};
use super::lanes::LANES;
use super::*;
use crate::accel::test_scenes::{self, brute_force, lcg, random_rays, random_scene};
use crate::accel::{AccelBackend, WatertightRay};
use crate::geometry::Sphere;
use crate::math::{Mat4, Vec2, Vec3};
use std::collections::HashMap;

fn wide(shapes: &[Arc<Geometry>]) -> WideAccel {
    WideAccel::new(shapes).unwrap()
}

#[test]
fn closest_hit_and_occlusion_match_brute_force() {
    test_scenes::assert_matches_brute_force(|shapes| Box::new(wide(shapes)));
}

/// Every SIMD level the CPU runs gives the same hits, bit for bit, on single rays and
/// packets (the padded packets of the render included), as the baseline level.
#[test]
fn every_simd_level_gives_the_same_bits() {
    let shapes = random_scene(17);
    let rays = random_rays(19, 2000);
    let bits = |h: Option<Hit>| {
        h.map(|h| {
            (
                h.shape,
                h.prim.prim,
                h.prim.t.to_bits(),
                h.prim.b.to_array().map(f32::to_bits),
            )
        })
    };
    let answers = |accel: &WideAccel| {
        let single: Vec<_> = rays
            .iter()
            .map(|r| (bits(accel.closest_hit(r)), accel.occluded(r)))
            .collect();
        let mut packets = Vec::new();
        for chunk in rays.chunks(PACKET - 3) {
            let mut hits = vec![None; chunk.len()];
            accel.closest_hits(chunk, &mut hits);
            packets.push((
                hits.into_iter().map(bits).collect::<Vec<_>>(),
                accel.occluded_rays(chunk),
            ));
        }
        (single, packets)
    };
    let levels: Vec<SimdLevel> = SimdLevel::ALL
        .into_iter()
        .filter(|l| l.is_supported())
        .collect();
    let baseline = answers(&WideAccel::with_level(&shapes, SimdLevel::Baseline).unwrap());
    assert!(baseline.0.iter().filter(|(h, _)| h.is_some()).count() > 1000);
    for &level in &levels[1..] {
        let accel = WideAccel::with_level(&shapes, level).unwrap();
        assert_eq!(accel.simd_level(), level);
        assert!(answers(&accel) == baseline, "{level} differs from baseline");
    }
    for level in SimdLevel::ALL.into_iter().filter(|l| !l.is_supported()) {
        assert!(matches!(
            WideAccel::with_level(&shapes, level),
            Err(AccelError::Simd(_))
        ));
    }
}

/// Trees of median splits only (what deep binary trees turn into) give the same hits.
#[test]
fn median_split_trees_match_brute_force() {
    test_scenes::assert_matches_brute_force(|shapes| {
        let (triangles, ids) = mesh_triangles(shapes);
        Box::new(WideAccel {
            bvh: build_with_depth(&triangles, &ids, 0),
            analytic: AnalyticList::new(shapes),
            simd: Dispatch::selected().unwrap(),
        })
    });
}

/// Where the hit is the oracle's triangle, `t` and the barycentrics are those of the scalar
/// [`WatertightRay`] bit for bit.
#[test]
fn triangle_hits_have_the_scalar_tests_bits() {
    let shapes = random_scene(3);
    let accel = wide(&shapes);
    let mut compared = 0;
    for ray in random_rays(5, 2000) {
        let (Some(got), Some(want)) = (accel.closest_hit(&ray), brute_force(&shapes, &ray)) else {
            continue;
        };
        let is_mesh = matches!(shapes[got.shape as usize].as_ref(), Geometry::Mesh(_));
        if is_mesh && (got.shape, got.prim.prim) == (want.shape, want.prim.prim) {
            assert_eq!(got.prim.t.to_bits(), want.prim.t.to_bits(), "{ray:?}");
            assert_eq!(got.prim.b.x.to_bits(), want.prim.b.x.to_bits(), "{ray:?}");
            assert_eq!(got.prim.b.y.to_bits(), want.prim.b.y.to_bits(), "{ray:?}");
            compared += 1;
        }
    }
    // Most rays end on a triangle (the cube encloses everything).
    assert!(compared > 1000, "only {compared} triangle hits compared");
}

/// `t_max` is exclusive; scenes with one triangle, none, or only analytic shapes work; rays
/// with NaN or infinite parts hit nothing.
#[test]
fn small_scenes_bounds_and_bad_rays() {
    let tri = test_scenes::UNIT_TRIANGLE;
    let accel = wide(&test_scenes::one_triangle_scene());
    let ray = Ray::new(Vec3::new(0.2, 0.3, 1.0), -Vec3::Z);
    let (t, _) = WatertightRay::new(&ray)
        .intersect(&tri, f32::INFINITY)
        .unwrap();
    for t_max in [t, f32::from_bits(t.to_bits() + 1), 0.0] {
        let bounded = Ray { t_max, ..ray };
        let want = t_max > t;
        assert_eq!(accel.closest_hit(&bounded).is_some(), want, "t_max {t_max}");
        assert_eq!(accel.occluded(&bounded), want, "t_max {t_max}");
    }
    let h = accel.closest_hit(&ray).unwrap();
    assert!((h.prim.b - Vec2::new(0.2, 0.3)).length() < 1e-6);
    for bad in [
        Ray::new(Vec3::new(f32::NAN, 0.25, -1.0), Vec3::Z),
        Ray::new(Vec3::new(0.25, 0.25, f32::NEG_INFINITY), Vec3::Z),
        Ray::new(Vec3::new(0.25, 0.25, -1.0), Vec3::new(0.0, f32::NAN, 1.0)),
    ] {
        assert!(accel.closest_hit(&bad).is_none() && !accel.occluded(&bad));
    }
    let empty = wide(&[]);
    assert!(empty.closest_hit(&ray).is_none() && !empty.occluded(&ray));
    let sphere = Sphere::new(Vec3::ZERO, 0.5, &Mat4::IDENTITY, false).unwrap();
    let only_analytic = wide(&[Arc::new(Geometry::Sphere(sphere))]);
    assert_eq!(only_analytic.closest_hit(&ray).unwrap().shape, 0);
    assert!(only_analytic.occluded(&ray));
}

/// `n` seeded small triangles, clustered in a few blobs of different sizes so that the tree
/// has several levels and uneven leaves, with ids `(0, i)`.
fn clustered_triangles(seed: u64, n: usize) -> (Vec<[Vec3; 3]>, Vec<(u32, u32)>) {
    let mut st = seed;
    let mut r = || lcg(&mut st) * 2.0 - 1.0;
    let centers: Vec<(Vec3, f32)> = (0..5)
        .map(|i| (Vec3::new(r(), r(), r()) * 10.0, 0.5 + i as f32))
        .collect();
    let triangles = (0..n)
        .map(|i| {
            let (c, size) = centers[i % centers.len()];
            let p = c + Vec3::new(r(), r(), r()) * size;
            [0; 3].map(|_| p + Vec3::new(r(), r(), r()) * 0.1)
        })
        .collect();
    (triangles, (0..n as u32).map(|i| (0, i)).collect())
}

/// Walks `bvh` and checks: each node is reached once, after its parent in memory; empty
/// slots have empty boxes; every child box contains its child's boxes or triangles; leaves
/// have at most `MAX_LEAF` triangles, in as few packs as they need; every triangle is in
/// exactly one leaf lane, with its vertices and id; the other lanes are NaN with no id, and
/// at least half of all lanes hold triangles. Returns the depth in wide nodes.
fn check_invariants(bvh: &WideBvh, triangles: &[[Vec3; 3]], ids: &[(u32, u32)]) -> usize {
    let index: HashMap<(u32, u32), usize> =
        ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let mut seen = vec![0; triangles.len()];
    let mut reached = vec![false; bvh.nodes.len()];
    let lane_box = |node: &traverse::Node, lane: usize| Aabb {
        lo: Vec3::from(std::array::from_fn(|a| node.bounds[a].0[lane])),
        hi: Vec3::from(std::array::from_fn(|a| node.bounds[3 + a].0[lane])),
    };
    let vertices = |lane: usize| [0, 1, 2].map(|k| bvh.packs[lane / LANES].vertex(lane % LANES, k));
    let mut depth = 0;
    let root = bvh.root.expect("a root");
    assert!(root.leaf_lanes().is_none(), "the root is a node");
    let mut todo = vec![(root, 1)];
    while let Some((r, d)) = todo.pop() {
        depth = depth.max(d);
        let n = r.0 as usize;
        assert!(!reached[n], "node {n} reached twice");
        reached[n] = true;
        let node = &bvh.nodes[n];
        for lane in 0..LANES {
            let (child, b) = (node.children[lane], lane_box(node, lane));
            if child == ChildRef::EMPTY {
                assert!(b.lo.cmpgt(b.hi).all(), "empty slot with a box {b:?}");
                continue;
            }
            match child.leaf_lanes() {
                Some((first, count)) => {
                    assert!(count <= MAX_LEAF);
                    let packs = (first % LANES + count).div_ceil(LANES);
                    assert_eq!(packs, count.div_ceil(LANES), "leaf spans {packs} packs");
                    for l in first..first + count {
                        let i = index[&bvh.ids[l]];
                        seen[i] += 1;
                        let v = vertices(l);
                        assert_eq!(v, triangles[i]);
                        assert!(
                            !b.intersect(Aabb::of_triangle(&v)).is_empty(),
                            "{b:?} {v:?}"
                        );
                    }
                }
                None => {
                    let c = child.0 as usize;
                    assert!(c > n, "child node {c} before its parent {n}");
                    let inner = &bvh.nodes[c];
                    for l in (0..LANES).filter(|&l| inner.children[l] != ChildRef::EMPTY) {
                        assert!(b.contains(lane_box(inner, l)));
                    }
                    todo.push((child, d + 1));
                }
            }
        }
    }
    assert!(reached.iter().all(|&r| r), "unreachable nodes");
    assert!(seen.iter().all(|&s| s >= 1), "triangles in no leaf");
    assert_eq!(bvh.ids.len(), LANES * bvh.packs.len());
    let padding: Vec<usize> = (0..bvh.ids.len())
        .filter(|&l| bvh.ids[l].0 == u32::MAX)
        .collect();
    assert!(padding
        .iter()
        .all(|&l| vertices(l).iter().all(|p| p.is_nan())));
    let references = bvh.ids.len() - padding.len();
    assert!(references >= triangles.len() && 2 * references <= 3 * triangles.len());
    assert!(
        2 * references + LANES >= bvh.ids.len(),
        "{} lanes",
        bvh.ids.len()
    );
    depth
}

#[test]
fn built_bvh_invariants_hold() {
    let (triangles, ids) = mesh_triangles(&random_scene(7));
    check_invariants(&build(&triangles, &ids), &triangles, &ids);
    let (triangles, ids) = clustered_triangles(11, 5000);
    let sah_depth = check_invariants(&build(&triangles, &ids), &triangles, &ids);
    assert!(sah_depth >= 3, "depth {sah_depth} for 5000 triangles");
    // Median splits halve the triangles at each binary level: the depth is logarithmic.
    let median = build_with_depth(&triangles, &ids, 0);
    let median_depth = check_invariants(&median, &triangles, &ids);
    let binary_levels = (triangles.len() / MAX_LEAF).ilog2() as usize + 1;
    assert!(median_depth <= binary_levels, "{median_depth} wide levels");
    // A single triangle still gets a root node.
    check_invariants(
        &build(&triangles[..1], &ids[..1]),
        &triangles[..1],
        &ids[..1],
    );
}

#[test]
fn cornell_box_renders_like_obvhs() {
    test_scenes::assert_renders_alike(AccelBackend::Obvhs, AccelBackend::Wide);
}

/// The traversal counts bound the work from below: a ray that hits a triangle visited the
/// root, met a box and tested a pack; a ray outside the scene's box stops at the root; the
/// SAH cost counts the root and at least one pack.
#[test]
fn stats_count_the_work_done() {
    let shapes = random_scene(11);
    let accel = wide(&shapes);
    for ray in random_rays(13, 300) {
        let hits_triangle = accel
            .bvh
            .closest_hit(&ray, &PreparedRay::new(lanes::Portable, &ray))
            .is_some_and(|h| accel.bvh.ids[h.index] != (u32::MAX, u32::MAX));
        for occlusion in [false, true] {
            let s = accel.stats(&[ray], occlusion);
            assert!(s.sah_cost >= 2.0, "SAH cost {}", s.sah_cost);
            assert!(s.nodes >= 1 && s.boxes_hit >= s.nodes - 1);
            if hits_triangle {
                assert!(s.boxes_hit >= 1 && s.packs >= 1, "{ray:?}: {s:?}");
            }
        }
    }
    let away = Ray::new(Vec3::splat(1e6), Vec3::X);
    let s = accel.stats(&[away], false);
    assert_eq!((s.nodes, s.boxes_hit, s.packs), (1, 0, 0));
}
