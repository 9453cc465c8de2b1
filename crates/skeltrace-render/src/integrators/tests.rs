//! Integrator tests: furnaces with closed-form answers at several depths, and next-event
//! estimation against pure BSDF sampling.

use super::*;
use crate::accel::PACKET;
use crate::chi2::Pcg32;
use crate::emitters::ConstantEmitter;
use crate::geometry::{Geometry, Mesh, Sphere};
use crate::math::{Mat4, Vec3};
use crate::scene::{AreaLight, SceneBuilder};
use crate::test_util::{Lambert, Stats};
use crate::textures::TextureParam;
use std::sync::Arc;

fn path(max_depth: u32, nee: bool) -> PathIntegrator {
    PathIntegrator {
        max_depth,
        nee,
        ..PathIntegrator::default()
    }
}

/// Mean and error of the green channel of `n` estimates along rays from `make_ray`.
fn estimate(
    scene: &Scene,
    integrator: &dyn Integrator,
    n: usize,
    seed: u64,
    mut make_ray: impl FnMut(&mut Pcg32) -> Ray,
) -> Stats {
    let mut rng = Pcg32::new(seed);
    let mut st = Stats::default();
    for _ in 0..n {
        let ray = make_ray(&mut rng);
        st.add(integrator.li(scene, ray, &mut rng).y as f64);
    }
    st
}

#[test]
fn white_furnace_returns_the_environment() {
    // An albedo-1 diffuse sphere in a uniform environment: every path ends in the
    // environment after any number of bounces, so L = L_env at every depth ≥ 2.
    let l_env = 0.8;
    let mut b = SceneBuilder::new();
    let s = Sphere::new(Vec3::ZERO, 1.0, &Mat4::IDENTITY, false).unwrap();
    b.add_shape(Geometry::Sphere(s), Arc::new(Lambert(Vec3::ONE)), None);
    b.add_emitter(Arc::new(ConstantEmitter::new(Vec3::splat(l_env))))
        .unwrap();
    let scene = b.build();
    let toward_sphere = |rng: &mut Pcg32| {
        let o = Vec3::new(0.0, 0.0, -3.0);
        let target = Vec3::new(rng.next_1d() - 0.5, rng.next_1d() - 0.5, 0.0) * 1.2;
        Ray::new(o, (target - o).normalize())
    };
    for (depth, nee) in [
        (2, true),
        (3, false),
        (5, true),
        (u32::MAX, true),
        (u32::MAX, false),
    ] {
        let st = estimate(&scene, &path(depth, nee), 20_000, 1, toward_sphere);
        eprintln!(
            "white furnace, depth {depth}, nee {nee}: {} ± {}",
            st.mean(),
            st.std_error()
        );
        assert!(
            st.agrees(l_env as f64, 4.0, 1e-4),
            "depth {depth}, nee {nee}: {} ± {}",
            st.mean(),
            st.std_error()
        );
    }
    // Depth 1 sees only emitters: the sphere is black, the background is L_env.
    let hit = path(1, true).li(
        &scene,
        Ray::new(Vec3::new(0.0, 0.0, -3.0), Vec3::Z),
        &mut Pcg32::new(2),
    );
    let miss = path(1, true).li(
        &scene,
        Ray::new(Vec3::new(0.0, 0.0, -3.0), Vec3::Y),
        &mut Pcg32::new(2),
    );
    assert_eq!((hit.y, miss.y), (0.0, l_env));
}

#[test]
fn emitting_enclosure_sums_the_geometric_series() {
    // Inside a closed diffuse sphere of albedo ρ that emits L_e inward everywhere, the
    // radiance of paths of at most d segments is L_e (1 + ρ + … + ρ^(d−1)).
    let (rho, le) = (0.6f32, 1.0f32);
    let mut b = SceneBuilder::new();
    let s = Sphere::new(Vec3::ZERO, 1.0, &Mat4::IDENTITY, true).unwrap();
    let light = AreaLight {
        radiance: TextureParam::Constant(Vec3::splat(le)),
        two_sided: false,
    };
    b.add_shape(
        Geometry::Sphere(s),
        Arc::new(Lambert(Vec3::splat(rho))),
        Some(light),
    );
    let scene = b.build();
    let from_inside = |rng: &mut Pcg32| {
        let o = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 0.8 - 0.4;
        let d = crate::emitters::uniform_sphere(rng.next_2d());
        Ray::new(o, d)
    };
    for depth in [1u32, 2, 4, 9, u32::MAX] {
        let want = if depth == u32::MAX {
            le / (1.0 - rho)
        } else {
            le * (1.0 - rho.powi(depth as i32)) / (1.0 - rho)
        };
        for nee in [true, false] {
            let st = estimate(&scene, &path(depth, nee), 20_000, 3, from_inside);
            eprintln!(
                "enclosure, depth {depth}, nee {nee}: {} ± {} vs {want}",
                st.mean(),
                st.std_error()
            );
            // The estimator is nearly deterministic here, so the tolerance also allows the
            // ~1e-4 relative bias of ray-origin offsets (shadow rays between nearby points).
            assert!(
                st.agrees(want as f64, 4.0, 5e-4),
                "depth {depth}, nee {nee}: {} ± {} vs {want}",
                st.mean(),
                st.std_error()
            );
        }
    }
}

#[test]
fn next_event_estimation_converges_to_bsdf_sampling() {
    // A closed room (inward-facing cube) with a small ceiling light and a sphere, seen from
    // inside; per-region means with and without NEE agree within 4 combined errors.
    let mut b = SceneBuilder::new();
    let room = Mesh::cube(&Mat4::IDENTITY, true).unwrap();
    b.add_shape(
        Geometry::Mesh(room),
        Arc::new(Lambert(Vec3::splat(0.7))),
        None,
    );
    let ball = Sphere::new(Vec3::new(0.3, -0.6, 0.2), 0.35, &Mat4::IDENTITY, false).unwrap();
    b.add_shape(
        Geometry::Sphere(ball),
        Arc::new(Lambert(Vec3::splat(0.5))),
        None,
    );
    let lamp = Mat4::from_translation(glam::Vec3::new(0.0, 0.99, 0.0))
        * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2)
        * Mat4::from_scale(glam::Vec3::splat(0.3));
    let light = AreaLight {
        radiance: TextureParam::Constant(Vec3::splat(5.0)),
        two_sided: false,
    };
    b.add_shape(
        Geometry::Mesh(Mesh::rectangle(&lamp, false).unwrap()),
        Arc::new(Lambert(Vec3::ZERO)),
        Some(light),
    );
    let scene = b.build();
    let o = Vec3::new(0.0, 0.0, -0.9);
    for region in 0..4 {
        let ray_in_region = |rng: &mut Pcg32| {
            let (x, y) = ((region % 2) as f32, (region / 2) as f32);
            let t = Vec3::new(x + rng.next_1d() - 1.0, y + rng.next_1d() - 1.0, 1.0);
            Ray::new(o, (Vec3::new(t.x * 1.8, t.y * 1.8, 1.0) - o).normalize())
        };
        let on = estimate(&scene, &path(6, true), 20_000, 10 + region, ray_in_region);
        let off = estimate(&scene, &path(6, false), 40_000, 20 + region, ray_in_region);
        let se = (on.std_error().powi(2) + off.std_error().powi(2)).sqrt();
        assert!(
            (on.mean() - off.mean()).abs() < 4.0 * se,
            "region {region}: NEE {} ± {}, BSDF only {} ± {}",
            on.mean(),
            on.std_error(),
            off.mean(),
            off.std_error()
        );
        // The lower regions do not see the lamp: there NEE must cut the per-sample spread.
        if region < 2 {
            let ratio = on.std_error() * 20_000f64.sqrt() / (off.std_error() * 40_000f64.sqrt());
            assert!(ratio < 0.5, "region {region}: NEE spread ratio {ratio}");
        }
    }
}

#[test]
fn rough_conductor_furnace_matches_the_bsdf_albedo() {
    // A rough-conductor sphere in a uniform environment: paths leave the convex sphere
    // after one bounce, so L(wo) = L_env · albedo(wo), with the albedo estimated separately
    // from the BSDF's own samples.
    let xml = r#"<scene version="3.0.0">
        <shape type="sphere">
            <bsdf type="roughconductor">
                <string name="distribution" value="ggx"/>
                <float name="alpha" value="0.3"/>
                <string name="material" value="Au"/>
            </bsdf>
        </shape>
        <emitter type="constant"><rgb name="radiance" value="0.5"/></emitter>
    </scene>"#;
    let source = skeltrace_scene::MemorySource::new();
    let root =
        skeltrace_scene::load_str(xml, std::path::Path::new("furnace.xml"), &[], &source).unwrap();
    let scene =
        Scene::from_object(&root, std::path::Path::new(""), &source, Default::default()).unwrap();
    let bsdf = scene.shapes()[0].bsdf.clone();
    for x in [0.0f32, 0.5, 0.85] {
        let ray = Ray::new(Vec3::new(x, 0.0, -3.0), Vec3::Z);
        let si = scene.intersect(&ray).unwrap();
        let mut rng = Pcg32::new(40);
        let mut albedo = Stats::default();
        for _ in 0..40_000 {
            let (u1, u2) = (rng.next_1d(), rng.next_2d());
            let w = bsdf.sample(&si, si.wi, u1, u2).map_or(0.0, |s| s.weight.y);
            albedo.add((0.5 * w) as f64);
        }
        for (depth, nee) in [(2, true), (u32::MAX, true), (u32::MAX, false)] {
            let st = estimate(&scene, &path(depth, nee), 40_000, 41, |_| ray);
            let se = (st.std_error().powi(2) + albedo.std_error().powi(2)).sqrt();
            eprintln!(
                "rough conductor furnace x {x}, depth {depth}, nee {nee}: {} ± {} (albedo {} ± {})",
                st.mean(),
                st.std_error(),
                albedo.mean(),
                albedo.std_error()
            );
            assert!(
                (st.mean() - albedo.mean()).abs() < 4.0 * se + 1e-5,
                "x {x}, depth {depth}, nee {nee}: {} ± {} vs albedo {} ± {}",
                st.mean(),
                st.std_error(),
                albedo.mean(),
                albedo.std_error()
            );
        }
        assert!(
            albedo.mean() > 0.2 && albedo.mean() < 0.5,
            "gold reflects most: {}",
            albedo.mean()
        );
    }
}

#[test]
fn integrator_objects_are_read_with_mitsuba_defaults_and_checked() {
    let parse = |xml: &str| {
        let source = skeltrace_scene::MemorySource::new();
        let path = std::path::Path::new("i.xml");
        let root = skeltrace_scene::load_str(xml, path, &[], &source).unwrap();
        root.children[0].clone()
    };
    let obj = parse(r#"<scene version="3.0.0"><integrator type="path"/></scene>"#);
    let p = PathIntegrator::from_object(&obj).unwrap();
    assert_eq!(
        (p.max_depth, p.rr_depth, p.hide_emitters, p.nee),
        (u32::MAX, 5, false, true)
    );
    let obj = parse(
        r#"<scene version="3.0.0"><integrator type="path">
        <integer name="max_depth" value="7"/><integer name="rr_depth" value="3"/>
        <boolean name="hide_emitters" value="true"/></integrator></scene>"#,
    );
    let p = PathIntegrator::from_object(&obj).unwrap();
    assert_eq!((p.max_depth, p.rr_depth, p.hide_emitters), (7, 3, true));
    let bad = parse(
        r#"<scene version="3.0.0"><integrator type="path"><integer name="max_depth" value="-2"/></integrator></scene>"#,
    );
    assert!(PathIntegrator::from_object(&bad)
        .unwrap_err()
        .to_string()
        .contains("i.xml:1"));
    let other = parse(r#"<scene version="3.0.0"><integrator type="bdpt"/></scene>"#);
    let err = from_object(&other).err().unwrap().to_string();
    assert!(
        err.contains("bdpt") && err.contains("supported: path"),
        "{err}"
    );
}

#[test]
fn hidden_emitters_are_black_to_the_camera_but_still_light_the_scene() {
    let mut b = SceneBuilder::new();
    let s = Sphere::new(Vec3::ZERO, 1.0, &Mat4::IDENTITY, false).unwrap();
    b.add_shape(
        Geometry::Sphere(s),
        Arc::new(Lambert(Vec3::splat(0.5))),
        None,
    );
    b.add_emitter(Arc::new(ConstantEmitter::new(Vec3::ONE)))
        .unwrap();
    let scene = b.build();
    let hidden = PathIntegrator {
        hide_emitters: true,
        ..PathIntegrator::default()
    };
    let o = Vec3::new(0.0, 0.0, -3.0);
    let mut rng = Pcg32::new(8);
    assert_eq!(
        hidden.li(&scene, Ray::new(o, Vec3::Y), &mut rng),
        Vec3::ZERO
    );
    // The sphere still reflects the environment: L = albedo · L_env for a convex shape.
    let st = estimate(&scene, &hidden, 5_000, 9, |_| Ray::new(o, Vec3::Z));
    assert!(
        st.agrees(0.5, 4.0, 1e-4),
        "{} ± {}",
        st.mean(),
        st.std_error()
    );
}

/// An open scene lit by two emitters at once: a one-sided area light above a ground square
/// and a sphere, under a constant sky.
fn lamp_and_sky_scene() -> Scene {
    let mut b = SceneBuilder::new();
    let ground = Mat4::from_rotation_x(-std::f32::consts::FRAC_PI_2)
        * Mat4::from_scale(glam::Vec3::splat(2.0));
    b.add_shape(
        Geometry::Mesh(Mesh::rectangle(&ground, false).unwrap()),
        Arc::new(Lambert(Vec3::splat(0.6))),
        None,
    );
    let ball = Sphere::new(Vec3::new(0.2, 0.4, 0.1), 0.4, &Mat4::IDENTITY, false).unwrap();
    b.add_shape(
        Geometry::Sphere(ball),
        Arc::new(Lambert(Vec3::splat(0.8))),
        None,
    );
    let lamp = Mat4::from_translation(glam::Vec3::new(-0.3, 1.5, 0.0))
        * Mat4::from_rotation_x(std::f32::consts::FRAC_PI_2)
        * Mat4::from_scale(glam::Vec3::splat(0.4));
    let light = AreaLight {
        radiance: TextureParam::Constant(Vec3::splat(4.0)),
        two_sided: false,
    };
    b.add_shape(
        Geometry::Mesh(Mesh::rectangle(&lamp, false).unwrap()),
        Arc::new(Lambert(Vec3::splat(0.3))),
        Some(light),
    );
    b.add_emitter(Arc::new(ConstantEmitter::new(Vec3::splat(0.5))))
        .unwrap();
    b.build()
}

#[test]
fn next_event_estimation_with_an_area_light_and_a_sky_converges_to_bsdf_sampling() {
    // The emitter choice and both densities enter the MIS weights; NEE on and off must
    // agree.
    let scene = lamp_and_sky_scene();
    let o = Vec3::new(0.0, 1.0, 3.0);
    let toward_ground = |rng: &mut Pcg32| {
        let t = Vec3::new(rng.next_1d() * 1.6 - 0.8, 0.0, rng.next_1d() * 1.6 - 0.8);
        Ray::new(o, (t - o).normalize())
    };
    // 4 M samples (release) agreed to 0.05 % (z = −0.01); 100 k keeps the test fast.
    let on = estimate(&scene, &path(5, true), 100_000, 31, toward_ground);
    let off = estimate(&scene, &path(5, false), 200_000, 32, toward_ground);
    let se = (on.std_error().powi(2) + off.std_error().powi(2)).sqrt();
    assert!(
        (on.mean() - off.mean()).abs() < 4.0 * se,
        "NEE {} ± {}, BSDF only {} ± {}",
        on.mean(),
        on.std_error(),
        off.mean(),
        off.std_error()
    );
}

/// Paths traced together in a packet give, each, the estimate of the path traced alone, bit
/// for bit: every path draws from its own sampler in its own order and sees no other path's
/// state, whatever the packet's length, the paths' lengths (rays toward the ground bounce,
/// rays toward the sky escape at once) and the integrator's settings.
#[test]
fn a_packet_estimates_each_path_as_if_alone() {
    let scene = lamp_and_sky_scene();
    let o = Vec3::new(0.0, 1.0, 3.0);
    let mut rng = Pcg32::new(77);
    let rays: Vec<Ray> = (0..PACKET)
        .map(|_| {
            let t = Vec3::new(rng.next_1d() * 4.0 - 2.0, rng.next_1d() * 2.0 - 1.0, 0.0);
            Ray::new(o, (t - o).normalize())
        })
        .collect();
    let sampling = crate::samplers::PixelSampling::independent();
    for (max_depth, nee, hide_emitters) in [
        (u32::MAX, true, false),
        (6, false, false),
        (2, true, true),
        (1, true, false),
        (0, true, false),
    ] {
        let integrator = PathIntegrator {
            max_depth,
            nee,
            hide_emitters,
            rr_depth: 2,
            ..PathIntegrator::default()
        };
        for len in [1, 3, PACKET - 1, PACKET] {
            let mut samplers: Vec<_> = (0..len as u64)
                .map(|i| sampling.for_sample(5, i, max_depth.min(9)))
                .collect();
            let mut alone = samplers.clone();
            let mut out = vec![Spectrum::splat(f32::NAN); len];
            integrator.li_packet(&scene, &rays[..len], &mut samplers, &mut out);
            for (i, l) in out.iter().enumerate() {
                let expected = integrator.li(&scene, rays[i], &mut alone[i]);
                assert_eq!(
                    l.to_array().map(f32::to_bits),
                    expected.to_array().map(f32::to_bits),
                    "path {i} of {len}, max_depth {max_depth}, nee {nee}"
                );
            }
        }
    }
}
