//! Emitter tests: each sampler against its own density (chi-square, with densities computed
//! from ray hits as the integrator does), and Monte Carlo irradiance against closed forms.

use super::*;
use crate::chi2::{assert_chi2, Chi2Test, Pcg32};
use crate::geometry::{Cylinder, Disk, Geometry, Mesh, Sphere};
use crate::math::Mat4;
use crate::sampler::Sampler;
use crate::scene::{AreaLight, Scene, SceneBuilder};
use crate::test_util::{Lambert, Stats};
use crate::textures::TextureParam;
use std::f32::consts::PI;
use std::sync::Arc;

const TESTS: usize = 8;

fn chi2() -> Chi2Test {
    Chi2Test {
        cos_bins: 24,
        phi_bins: 48,
        samples: 60_000,
        test_count: TESTS,
        ires: 12,
        ..Chi2Test::default()
    }
}

/// A scene holding one emitting shape, so that densities can be computed from ray hits.
fn lit_shape(geometry: Geometry, two_sided: bool) -> Scene {
    let mut b = SceneBuilder::new();
    let light = AreaLight {
        radiance: TextureParam::Constant(Spectrum::splat(2.0)),
        two_sided,
    };
    b.add_shape(geometry, Arc::new(Lambert(Spectrum::ZERO)), Some(light));
    b.build()
}

/// The density of direction `d` from `ref_p` for the scene's first emitter, found the way the
/// path integrator finds it: by tracing the ray and asking the emitter about the hit.
fn pdf_by_ray(scene: &Scene, ref_p: Vec3, d: Vec3) -> f64 {
    let emitter = scene.emitters()[0].as_ref();
    let ray = crate::math::Ray::new(ref_p, d);
    match scene.intersect(&ray) {
        Some(si) => {
            let ds = DirectionSample {
                p: si.p,
                n: si.sh_frame.n,
                d,
                dist: si.t,
                pdf: 0.0,
                delta: false,
            };
            emitter.pdf_direction(ref_p, &ds) as f64
        }
        None if emitter.flags().infinite => {
            let ds = DirectionSample::at_infinity(ref_p, d, 0.0);
            emitter.pdf_direction(ref_p, &ds) as f64
        }
        None => 0.0,
    }
}

fn check_area(what: &str, geometry: Geometry, two_sided: bool, ref_p: Vec3) {
    let scene = lit_shape(geometry, two_sided);
    let e = scene.emitters()[0].clone();
    assert_chi2(
        what,
        &chi2(),
        |rng: &mut Pcg32| e.sample_direction(ref_p, rng.next_2d()).map(|(ds, _)| ds.d),
        |d| pdf_by_ray(&scene, ref_p, d),
    );
}

#[test]
fn area_emitter_on_a_rectangle_samples_its_density() {
    // Large and close, so that most of the density is away from its discontinuous edge
    // (which the harness's per-bin integration resolves only approximately).
    let m = Mat4::from_rotation_x(0.4) * Mat4::from_scale(glam::Vec3::new(3.0, 2.0, 1.0));
    let rect = Geometry::Mesh(Mesh::rectangle(&m, false).unwrap());
    check_area("rectangle", rect, false, Vec3::new(0.3, -0.2, 0.6));
}

#[test]
fn area_emitter_on_a_sphere_samples_its_cone() {
    let s = Sphere::new(Vec3::new(0.0, 0.0, 1.3), 1.0, &Mat4::IDENTITY, false).unwrap();
    check_area(
        "sphere",
        Geometry::Sphere(s),
        false,
        Vec3::new(0.2, 0.1, 0.0),
    );
}

#[test]
fn area_emitter_inside_a_sphere_samples_by_area() {
    let s = Sphere::new(Vec3::new(0.0, 0.0, 0.3), 1.0, &Mat4::IDENTITY, true).unwrap();
    check_area(
        "inside sphere",
        Geometry::Sphere(s),
        false,
        Vec3::new(0.2, 0.1, 0.0),
    );
}

#[test]
fn area_emitter_on_a_cylinder_samples_by_area() {
    // Seen from outside, a one-sided (outward) tube shows only its near side: the far side
    // and the inside face away, so the area samples there carry no light.
    let (p0, p1) = (Vec3::new(-1.0, 0.0, 1.3), Vec3::new(1.2, 0.3, 1.0));
    let c = Cylinder::new(p0, p1, 0.6, &Mat4::IDENTITY, false).unwrap();
    check_area(
        "cylinder",
        Geometry::Cylinder(c),
        false,
        Vec3::new(0.2, 0.1, 0.0),
    );
}

#[test]
fn two_sided_area_emitter_on_a_disk_samples_its_density() {
    let m = Mat4::from_translation(glam::Vec3::new(0.0, 0.5, 0.0)) * Mat4::from_rotation_y(1.2);
    let d = Disk::new(&m, false).unwrap();
    // The reference point is behind the disk's normal: only a two-sided light reaches it.
    let behind = Vec3::new(-1.0, 0.3, 0.0);
    check_area("two-sided disk", Geometry::Disk(d), true, behind);
}

#[test]
fn one_sided_area_emitter_is_dark_from_behind() {
    let rect = Geometry::Mesh(Mesh::rectangle(&Mat4::IDENTITY, false).unwrap());
    let scene = lit_shape(rect, false);
    let e = scene.emitters()[0].as_ref();
    let mut rng = Pcg32::new(3);
    let behind = Vec3::new(0.1, 0.2, -1.0);
    for _ in 0..1000 {
        assert!(e.sample_direction(behind, rng.next_2d()).is_none());
        let d = (Vec3::new(rng.next_1d(), rng.next_1d(), 0.0) * 2.0
            - Vec3::new(1.0, 1.0, 0.0)
            - behind)
            .normalize();
        assert_eq!(pdf_by_ray(&scene, behind, d), 0.0);
    }
    assert_eq!(e.eval(Vec3::Z, Vec2::ZERO, -Vec3::Z), Spectrum::ZERO);
    assert_eq!(e.eval(Vec3::Z, Vec2::ZERO, Vec3::Z), Spectrum::splat(2.0));
}

#[test]
fn constant_emitter_samples_its_density() {
    let e = ConstantEmitter::new(Spectrum::ONE);
    let ref_p = Vec3::new(1.0, 2.0, 3.0);
    let dummy = DirectionSample {
        p: ref_p,
        n: Vec3::Z,
        d: Vec3::Z,
        dist: f32::INFINITY,
        pdf: 0.0,
        delta: false,
    };
    assert_chi2(
        "constant",
        &chi2(),
        |rng: &mut Pcg32| e.sample_direction(ref_p, rng.next_2d()).map(|(ds, _)| ds.d),
        |d| e.pdf_direction(ref_p, &DirectionSample { d, ..dummy }) as f64,
    );
}

/// A 16×8 map with a bright spot, a dark band and random texels.
fn test_map(to_world: &Mat4) -> EnvironmentMap {
    let (w, h) = (16, 8);
    let mut rng = Pcg32::new(11);
    let pixels: Vec<[f32; 3]> = (0..w * h)
        .map(|i| {
            let base = rng.next_1d() + 0.05;
            match (i % w, i / w) {
                (3, 2) => [40.0, 30.0, 20.0],
                (_, 6) => [0.0; 3],
                _ => [base, base * 0.5, base * 2.0],
            }
        })
        .collect();
    EnvironmentMap::new(w, h, &pixels, 1.5, to_world).unwrap()
}

#[test]
fn envmap_samples_its_density() {
    let m = Mat4::from_rotation_y(0.7) * Mat4::from_rotation_x(0.3);
    let e = test_map(&m);
    let ref_p = Vec3::ZERO;
    let dummy = DirectionSample {
        p: ref_p,
        n: Vec3::Z,
        d: Vec3::Z,
        dist: f32::INFINITY,
        pdf: 0.0,
        delta: false,
    };
    assert_chi2(
        "envmap",
        &chi2(),
        |rng: &mut Pcg32| e.sample_direction(ref_p, rng.next_2d()).map(|(ds, _)| ds.d),
        |d| e.pdf_direction(ref_p, &DirectionSample { d, ..dummy }) as f64,
    );
}

/// Texture coordinates `(u, v)` of Mitsuba's `envmap` for the direction `d` toward the
/// environment (identity `to_world`).
fn mitsuba_uv(d: Vec3) -> (f32, f32) {
    (
        (d.x.atan2(-d.z) / (2.0 * PI)).rem_euclid(1.0),
        d.y.acos() / PI,
    )
}

/// The direction toward the environment of Mitsuba's texture coordinates `(u, v)`:
/// θ = vπ, φ = 2πu, d = (sinθ sinφ, cosθ, −sinθ cosφ).
fn mitsuba_direction(u: f32, v: f32) -> Vec3 {
    let (theta, phi) = (v * PI, u * 2.0 * PI);
    Vec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    )
}

#[test]
fn envmap_follows_mitsuba_orientation() {
    // One bright texel at column 3 of 16, row 2 of 8: Mitsuba places it at u = 3.5/16,
    // v = 2/7 (rows span the poles).
    let (w, h) = (16usize, 8usize);
    let mut pixels = vec![[0.0f32; 3]; w * h];
    pixels[2 * w + 3] = [1.0, 2.0, 3.0];
    let e = EnvironmentMap::new(w, h, &pixels, 1.0, &Mat4::IDENTITY).unwrap();
    let d = mitsuba_direction(3.5 / 16.0, 2.0 / 7.0);
    // At a texel position the bilinear lookup returns the texel.
    assert!((e.eval(Vec3::ZERO, Vec2::ZERO, -d) - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-3);
    // Every sample lands where the lookup interpolates that texel: within a texel of it.
    let mut rng = Pcg32::new(5);
    for _ in 0..100 {
        let (ds, w) = e.sample_direction(Vec3::ZERO, rng.next_2d()).unwrap();
        let (u, v) = mitsuba_uv(ds.d);
        assert!((2.5 / 16.0..=4.5 / 16.0).contains(&u), "u = {u}");
        assert!((1.0 / 7.0..=3.0 / 7.0).contains(&v), "v = {v}");
        assert!(w.max_element() > 0.0);
    }
    // A rotation of the map rotates its directions.
    let r = Mat4::from_rotation_y(1.0);
    let rotated = EnvironmentMap::new(w, h, &pixels, 1.0, &r).unwrap();
    let rd = r.transform_vector3a(d);
    assert!((rotated.eval(Vec3::ZERO, Vec2::ZERO, -rd) - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-3);
}

/// Radiance of an 8 × 4 map whose texel `(i, j)` is `(i, j, 1)`, against Mitsuba 3.9.1's
/// `envmap.eval` (scalar_rgb) for the same bitmap at the same texture coordinates: the
/// interpolation in `v` runs between rows at `j / (h − 1)`, in `u` between columns at
/// `(i + ½) / w`, wrapping from the last column to the first.
#[test]
fn envmap_interpolates_as_mitsuba() {
    let (w, h) = (8usize, 4usize);
    let pixels: Vec<[f32; 3]> = (0..w * h)
        .map(|k| [(k % w) as f32, (k / w) as f32, 1.0])
        .collect();
    let e = EnvironmentMap::new(w, h, &pixels, 1.0, &Mat4::IDENTITY).unwrap();
    let mitsuba = [
        ((0.1, 0.1), [0.3, 0.3]),
        ((0.3, 0.5), [1.9, 1.5]),
        ((0.55, 0.8), [3.9, 2.4]),
        ((0.97, 0.3), [5.18, 0.9]),
        ((0.01, 0.99), [2.94, 2.97]),
    ];
    for ((u, v), [r, g]) in mitsuba {
        let got = e.eval(Vec3::ZERO, Vec2::ZERO, -mitsuba_direction(u, v));
        let want = Vec3::new(r, g, 1.0);
        assert!(
            (got - want).abs().max_element() < 2e-3,
            "({u}, {v}): {got} vs {want}"
        );
    }
}

/// Monte Carlo irradiance at `p` with normal `n` from next-event samples of `e`.
fn irradiance(e: &dyn Emitter, p: Vec3, n: Vec3, samples: usize) -> Stats {
    let mut rng = Pcg32::new(17);
    let mut st = Stats::default();
    for _ in 0..samples {
        let v = e
            .sample_direction(p, rng.next_2d())
            .map_or(0.0, |(ds, w)| (w.x * ds.d.dot(n).max(0.0)) as f64);
        st.add(v);
    }
    st
}

#[test]
fn irradiance_matches_closed_forms() {
    // Disk of radius R at height h facing the point: E = L π R² / (h² + R²).
    let (r, h, l) = (0.7f32, 1.3f32, 2.0f32);
    let m = Mat4::from_translation(glam::Vec3::new(0.0, 0.0, h))
        * Mat4::from_scale(glam::Vec3::splat(r))
        * Mat4::from_rotation_x(PI);
    let scene = lit_shape(Geometry::Disk(Disk::new(&m, false).unwrap()), false);
    let e = irradiance(scene.emitters()[0].as_ref(), Vec3::ZERO, Vec3::Z, 40_000);
    let want = l * PI * r * r / (h * h + r * r);
    assert!(
        e.agrees(want as f64, 4.0, 1e-4),
        "disk: {} ± {} vs {want}",
        e.mean(),
        e.std_error()
    );
    // A uniform environment: E = π L.
    let c = ConstantEmitter::new(Spectrum::splat(l));
    let e = irradiance(&c, Vec3::ZERO, Vec3::Z, 40_000);
    assert!(
        e.agrees((PI * l) as f64, 4.0, 1e-4),
        "constant: {}",
        e.mean()
    );
    // A point light: E = I cos θ / r².
    let p = PointEmitter::new(Vec3::new(0.0, 1.0, 2.0), Spectrum::splat(3.0));
    let e = irradiance(&p, Vec3::ZERO, Vec3::Z, 10);
    let want = 3.0 * (2.0 / 5f32.sqrt()) / 5.0;
    assert!((e.mean() - want as f64).abs() < 1e-5);
    assert!(p.flags().delta && p.eval(Vec3::Z, Vec2::ZERO, Vec3::Z) == Spectrum::ZERO);
}

#[test]
fn envmap_power_matches_its_integral() {
    // ∫ L dω over the sphere, by importance sampling vs by uniform sampling.
    let e = test_map(&Mat4::IDENTITY);
    let mut rng = Pcg32::new(23);
    let (mut is, mut uni) = (Stats::default(), Stats::default());
    for _ in 0..40_000 {
        let (_, w) = e.sample_direction(Vec3::ZERO, rng.next_2d()).unwrap();
        is.add(w.y as f64);
        let d = uniform_sphere(rng.next_2d());
        uni.add((e.eval(Vec3::ZERO, Vec2::ZERO, -d).y * 4.0 * PI) as f64);
    }
    let diff = (is.mean() - uni.mean()).abs();
    let se = (is.std_error().powi(2) + uni.std_error().powi(2)).sqrt();
    assert!(diff < 4.0 * se, "{} vs {} (se {se})", is.mean(), uni.mean());
}

#[test]
fn spot_falloff_is_mitsubas_curve() {
    let f = SpotFalloff::new(30.0, Some(10.0)).unwrap();
    let mut rng = Pcg32::new(11);
    let mut last = (0.0f32, 1.0f32);
    let mut angles: Vec<f32> = (0..2000).map(|_| rng.next_1d() * 40.0).collect();
    angles.sort_by(f32::total_cmp);
    for deg in angles {
        let got = f.eval(deg.to_radians().cos());
        // Mitsuba's `falloff_curve`, in degrees.
        let want = if deg < 10.0 {
            1.0
        } else if deg < 30.0 {
            (30.0 - deg) / 20.0
        } else {
            0.0
        };
        assert!((got - want).abs() < 2e-3, "{deg}°: {got} vs {want}");
        // Non-increasing away from the axis.
        assert!(got <= last.1 + 1e-6, "{deg}°: {got} after {:?}", last);
        last = (deg, got);
    }
    // Mitsuba's default beam width, 3/4 of the cutoff: full at 14.9°, falling at 15.1°.
    let d = SpotFalloff::new(20.0, None).unwrap();
    assert_eq!(d.eval(14.9f32.to_radians().cos()), 1.0);
    assert!(d.eval(15.1f32.to_radians().cos()) < 1.0);
    assert_eq!(d.eval(20.5f32.to_radians().cos()), 0.0);
    for (cutoff, beam) in [(0.0, None), (-5.0, None), (190.0, None), (20.0, Some(25.0))] {
        assert!(SpotFalloff::new(cutoff, beam).is_err(), "{cutoff} {beam:?}");
    }
}

#[test]
fn spot_light_shines_along_its_axis_with_the_inverse_square_law() {
    // At (0, 0, 2), aimed down −z by a rotation about x.
    let to_world =
        Mat4::from_translation(glam::Vec3::new(0.0, 0.0, 2.0)) * Mat4::from_rotation_x(PI);
    let falloff = SpotFalloff::new(30.0, Some(10.0)).unwrap();
    let e = SpotEmitter::new(&to_world, Spectrum::new(4.0, 2.0, 1.0), falloff).unwrap();
    let (ds, w) = e.sample_direction(Vec3::ZERO, Vec2::ZERO).unwrap();
    assert!(ds.delta && ds.pdf == 1.0 && (ds.d - Vec3::Z).length() < 1e-6);
    assert!((w - Spectrum::new(1.0, 0.5, 0.25)).abs().max_element() < 1e-6);
    // 20° off the axis, halfway down the ramp, at distance 2 / cos 20°.
    let theta = 20f32.to_radians();
    let p = Vec3::new(2.0 * theta.tan(), 0.0, 0.0);
    let (_, w) = e.sample_direction(p, Vec2::ZERO).unwrap();
    let want = 4.0 * 0.5 * (theta.cos() / 2.0).powi(2);
    assert!((w.x - want).abs() < 1e-3 * want, "{w} vs {want}");
    // Outside the cone, behind the light, and never hit.
    assert!(e
        .sample_direction(Vec3::new(3.0, 0.0, 0.0), Vec2::ZERO)
        .is_none());
    assert!(e
        .sample_direction(Vec3::new(0.0, 0.0, 3.0), Vec2::ZERO)
        .is_none());
    assert_eq!(e.eval(Vec3::Z, Vec2::ZERO, Vec3::Z), Spectrum::ZERO);
    assert!(e.flags().delta && !e.flags().infinite);
}

#[test]
fn directional_light_arrives_from_one_direction_at_full_irradiance() {
    let e =
        DirectionalEmitter::new(Vec3::new(0.0, -2.0, 0.0), Spectrum::new(3.0, 2.0, 1.0)).unwrap();
    let mut rng = Pcg32::new(5);
    for _ in 0..100 {
        let p = Vec3::new(rng.next_1d(), rng.next_1d(), rng.next_1d()) * 100.0;
        let (ds, w) = e.sample_direction(p, rng.next_2d()).unwrap();
        assert!(ds.delta && ds.pdf == 1.0 && ds.dist.is_infinite());
        assert!((ds.d - Vec3::Y).length() < 1e-6);
        assert_eq!(w, Spectrum::new(3.0, 2.0, 1.0));
        assert_eq!(e.pdf_direction(p, &ds), 0.0);
    }
    assert_eq!(e.eval(Vec3::Z, Vec2::ZERO, Vec3::Y), Spectrum::ZERO);
    assert!(e.flags().delta && !e.flags().infinite);
    assert!(DirectionalEmitter::new(Vec3::ZERO, Spectrum::ONE).is_err());
    assert!(DirectionalEmitter::new(Vec3::new(f32::NAN, 1.0, 0.0), Spectrum::ONE).is_err());
}
