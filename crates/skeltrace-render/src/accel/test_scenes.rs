//! What the backends' tests share: a seeded random scene of every shape kind, random rays
//! through it, a brute-force oracle that tests every primitive, and a render comparison.

use super::{Accel, AccelBackend, Hit, WatertightRay, PACKET};
use crate::builtin;
use crate::geometry::{Cylinder, Disk, Geometry, Mesh, PrimitiveHit, Sphere};
use crate::image_io::RgbImage;
use crate::integrators;
use crate::math::{Mat4, Ray, Vec2, Vec3};
use crate::render::{render, RenderBudget, RenderSettings, SceneRadiance};
use crate::scene::{Scene, SceneOptions};
use crate::sensors::Camera;
use skeltrace_scene::{load_str, TriangleMesh};
use std::ops::ControlFlow;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Deterministic pseudo-random numbers in `[0, 1)` for reproducible scenes.
pub(crate) fn lcg(state: &mut u64) -> f32 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 40) as f32 / (1u64 << 24) as f32
}

/// The triangle (0, x, y) of the unit square, and a scene holding it alone.
pub(crate) const UNIT_TRIANGLE: [Vec3; 3] = [Vec3::ZERO, Vec3::X, Vec3::Y];

/// A scene of one mesh, [`UNIT_TRIANGLE`].
pub(crate) fn one_triangle_scene() -> Vec<Arc<Geometry>> {
    let data = TriangleMesh {
        positions: UNIT_TRIANGLE.map(glam::Vec3::from).to_vec(),
        indices: vec![[0, 1, 2]],
        ..Default::default()
    };
    let mesh = Mesh::new(data, &Mat4::IDENTITY, false, false).unwrap();
    vec![Arc::new(Geometry::Mesh(mesh))]
}

/// 300 random small triangles in `[-2, 2]³`, a sphere, a disk, a slanted cylinder and a cube
/// around it all.
pub(crate) fn random_scene(seed: u64) -> Vec<Arc<Geometry>> {
    let mut st = seed;
    let mut r = || lcg(&mut st) * 4.0 - 2.0;
    let mut data = TriangleMesh::default();
    for i in 0..300u32 {
        let c = Vec3::new(r(), r(), r());
        for _ in 0..3 {
            data.positions
                .push((c + 0.3 * Vec3::new(r(), r(), r())).into());
        }
        data.indices.push([3 * i, 3 * i + 1, 3 * i + 2]);
    }
    let mesh = Mesh::new(data, &Mat4::IDENTITY, true, false).unwrap();
    let sphere = Sphere::new(Vec3::new(0.5, 0.2, -0.3), 0.4, &Mat4::IDENTITY, false).unwrap();
    let disk = Disk::new(
        &Mat4::from_translation(glam::Vec3::new(-1.0, 0.5, 0.0)),
        false,
    )
    .unwrap();
    let (p0, p1) = (Vec3::new(-0.5, -1.5, 0.8), Vec3::new(0.7, 1.2, -0.4));
    let cylinder = Cylinder::new(p0, p1, 0.35, &Mat4::IDENTITY, false).unwrap();
    vec![
        Arc::new(Geometry::Mesh(mesh)),
        Arc::new(Geometry::Sphere(sphere)),
        Arc::new(Geometry::Disk(disk)),
        Arc::new(Geometry::Cylinder(cylinder)),
        Arc::new(Geometry::Mesh(
            Mesh::cube(&Mat4::from_scale(glam::Vec3::splat(3.0)), false).unwrap(),
        )),
    ]
}

/// `n` seeded rays from points in `[-2, 2]³` in uniformly random directions, half of them
/// unbounded and half with `t_max` in `[0, 4)`.
pub(crate) fn random_rays(seed: u64, n: usize) -> Vec<Ray> {
    let mut st = seed;
    (0..n)
        .map(|_| {
            let mut r = || lcg(&mut st) * 2.0 - 1.0;
            let o = Vec3::new(r(), r(), r()) * 2.0;
            // One ray in four runs along an axis, its other components zeros of either sign
            // (`-Vec3::Z` is (-0, -0, -1)), which slab tests must not mistake for misses.
            let d = match (r() * 4.0).floor() as i32 {
                -4 => [Vec3::X, Vec3::Y, Vec3::Z][(r().abs() * 2.99) as usize] * r().signum(),
                _ => Vec3::new(r(), r(), r()).normalize(),
            };
            let t_max = if r() > 0.0 {
                f32::INFINITY
            } else {
                (r() + 1.0) * 2.0
            };
            Ray { o, d, t_max }
        })
        .collect()
}

/// The closest hit found by testing every primitive: triangles with [`WatertightRay`],
/// analytic shapes with their own intersection.
pub(crate) fn brute_force(shapes: &[Arc<Geometry>], ray: &Ray) -> Option<Hit> {
    let wr = WatertightRay::new(ray);
    let mut best: Option<Hit> = None;
    let mut t_max = ray.t_max;
    for (s, g) in shapes.iter().enumerate() {
        let bounded = Ray { t_max, ..*ray };
        let hits: Vec<(u32, f32, Vec2)> = match g.as_ref() {
            Geometry::Mesh(m) => (0..m.triangle_count())
                .filter_map(|i| {
                    wr.intersect(&m.triangle(i), t_max)
                        .map(|(t, b)| (i as u32, t, b))
                })
                .collect(),
            analytic => analytic
                .intersect_analytic(&bounded)
                .map(|t| (0, t, Vec2::ZERO))
                .into_iter()
                .collect(),
        };
        for (prim, t, b) in hits {
            if t < t_max {
                t_max = t;
                best = Some(Hit {
                    shape: s as u32,
                    prim: PrimitiveHit { t, prim, b },
                });
            }
        }
    }
    best
}

/// Checks `accel`'s closest hits and occlusion against [`brute_force`] on 2000 random rays
/// through [`random_scene`]: the same primitive at the same distance (within `1e-5`
/// relative; a different primitive only at a tie), and occlusion exactly when the oracle
/// finds a hit.
pub(crate) fn assert_matches_brute_force(build: impl Fn(&[Arc<Geometry>]) -> Box<dyn Accel>) {
    let shapes = random_scene(7);
    let accel = build(&shapes);
    for ray in random_rays(99, 2000) {
        let got = accel.closest_hit(&ray);
        let want = brute_force(&shapes, &ray);
        match (got, want) {
            (Some(g), Some(w)) => {
                let close = (g.prim.t - w.prim.t).abs() <= 1e-5 * (1.0 + w.prim.t);
                assert!(close, "{g:?} vs {w:?} for {ray:?}");
                // Equal t with different primitives is a tie, not an error.
                let same = g.shape == w.shape && g.prim.prim == w.prim.prim;
                assert!(same || (g.prim.t - w.prim.t).abs() < 1e-6, "{g:?} vs {w:?}");
            }
            (None, None) => {}
            other => panic!("mismatch {other:?} for {ray:?}"),
        }
        assert_eq!(accel.occluded(&ray), want.is_some(), "{ray:?}");
    }
    assert_packets_match_single_rays(accel.as_ref());
}

/// Checks that `accel`'s packet queries give its single-ray results ray by ray (a tie at the
/// same `t` may go to either primitive), on packets of every size from 1 to [`PACKET`] with
/// a few rays that have NaN or infinite parts among them.
fn assert_packets_match_single_rays(accel: &dyn Accel) {
    let mut rays = random_rays(17, 1500);
    for (i, ray) in rays.iter_mut().enumerate().filter(|(i, _)| i % 23 == 0) {
        match i % 3 {
            0 => ray.o.x = f32::NAN,
            1 => ray.d.y = f32::INFINITY,
            _ => ray.o.z = f32::NEG_INFINITY,
        }
    }
    let (mut start, mut size) = (0, 1);
    while start < rays.len() {
        let packet = &rays[start..(start + size).min(rays.len())];
        let mut hits = vec![None; packet.len()];
        accel.closest_hits(packet, &mut hits);
        let blocked = accel.occluded_rays(packet);
        for (i, (ray, got)) in packet.iter().zip(&hits).enumerate() {
            let want = accel.closest_hit(ray);
            let same = |g: &Hit, w: &Hit| {
                g.prim.t.to_bits() == w.prim.t.to_bits()
                    && ((g.shape, g.prim.prim) != (w.shape, w.prim.prim)
                        || (g.prim.b.x.to_bits(), g.prim.b.y.to_bits())
                            == (w.prim.b.x.to_bits(), w.prim.b.y.to_bits()))
            };
            match (got, &want) {
                (Some(g), Some(w)) => assert!(same(g, w), "{g:?} vs {w:?} for {ray:?}"),
                (None, None) => {}
                other => panic!("packet {other:?} for {ray:?}"),
            }
            assert_eq!(blocked >> i & 1 == 1, accel.occluded(ray), "{ray:?}");
        }
        start += size;
        size = size % PACKET + 1;
    }
}

/// The built-in Cornell box at 32², 8 spp, max_depth 8, with `backend`.
fn cornell(backend: AccelBackend) -> RgbImage {
    let (xml, source) = builtin::scene("cornell").unwrap();
    let defines: Vec<(String, String)> = [("resx", "32"), ("resy", "32"), ("max_depth", "8")]
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    let root = load_str(xml, Path::new(builtin::PATH), &defines, &source).unwrap();
    let options = SceneOptions {
        accel: Some(backend),
        ..Default::default()
    };
    let scene = Scene::from_object(&root, Path::new(""), &source, options).unwrap();
    assert_eq!(scene.accel_backend(), backend);
    let camera = Camera::from_object(scene.sensor.as_ref().unwrap()).unwrap();
    let integrator = integrators::from_scene(&scene).unwrap();
    let radiance = SceneRadiance {
        scene: &scene,
        integrator: integrator.as_ref(),
    };
    let settings = RenderSettings::new(RenderBudget::Spp(8));
    let cancel = AtomicBool::new(false);
    render(&camera, &radiance, &settings, &cancel, &mut |_| {
        ControlFlow::Continue(())
    })
    .film
    .develop()
}

/// Checks that the Cornell box renders the same with backends `a` and `b`: with the same
/// sample streams, paths that meet the same primitives give the same radiance up to
/// rounding; only the rare path that grazes an edge differently (a tie between the two
/// triangles of a shared edge) may diverge, and the image means agree.
pub(crate) fn assert_renders_alike(a: AccelBackend, b: AccelBackend) {
    let (a, b) = (cornell(a), cornell(b));
    let luminance = |p: [f32; 3]| f64::from(p[0] + p[1] + p[2]);
    let mut same = 0;
    for (pa, pb) in a.data.iter().zip(&b.data) {
        let (la, lb) = (luminance(*pa), luminance(*pb));
        if (la - lb).abs() <= 1e-3 * (la + lb).max(1e-3) {
            same += 1;
        }
    }
    let n = a.data.len();
    assert!(
        same as f64 >= 0.98 * n as f64,
        "only {same} of {n} pixels agree"
    );
    let mean = |img: &RgbImage| img.data.iter().map(|p| luminance(*p)).sum::<f64>() / n as f64;
    let (ma, mb) = (mean(&a), mean(&b));
    assert!((ma - mb).abs() <= 0.01 * ma, "image means {ma} vs {mb}");
}
