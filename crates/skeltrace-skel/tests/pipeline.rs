//! Alg. 2 and the public pipeline: literal references for both variants, topology, shapes,
//! errors, determinism and progress reports.

mod common;

use common::*;
use skeltrace_skel::graph::SkeletonGraph;
use skeltrace_skel::shapes;
use skeltrace_skel::{
    betti, curvilinear_skeleton, curvilinear_skeleton_with_maps, CubicalComplex, Error, Face, Maps,
    Progress, SkeletonOptions, Variant, Volume,
};
use std::collections::HashMap;
use std::sync::Mutex;

/// (D^cc, DC^cc) of a face: the largest D1 and Ω1 − D1 over the voxels whose cube contains
/// it, by testing every voxel of the volume.
fn face_values(v: &Volume, d1: &[u16], omega: &[u16], x: &CubicalComplex, f: Face) -> (i64, i64) {
    let c = x.corner(f);
    let [sx, sy, sz] = v.shape();
    let mut best = (0, 0);
    for z in 0..sz {
        for y in 0..sy {
            for xx in 0..sx {
                let p = [xx as i64, y as i64, z as i64];
                // The cube of p contains f iff on every axis f's extent lies in [p, p + 1].
                let contains = (0..3).all(|t| {
                    let hi = c[t] + ((f.mask >> t) & 1) as i64;
                    c[t] >= p[t] && hi <= p[t] + 1
                });
                if contains && v.get(xx as isize, y as isize, z as isize) {
                    let i = v.index(xx, y, z);
                    let d = d1[i] as i64;
                    best = (best.0.max(d), best.1.max(omega[i] as i64 - d));
                }
            }
        }
    }
    best
}

/// Alg. 2 as printed, from the literal dates and the literal Alg. 1.
fn literal_paper(v: &Volume, d1: &[u16], omega: &[u16]) -> CubicalComplex {
    let x = CubicalComplex::from_volume(v);
    let dates = literal_dates(&x);
    let w = CubicalComplex::empty(v.shape());
    for e in x.faces().filter(|f| f.dim() == 1) {
        let (birth, death) = dates[&e];
        let keep = match death {
            None => true,
            Some(death) => {
                let birth = birth.unwrap() as i64;
                let (d, dc) = face_values(v, d1, omega, &x, e);
                death as i64 - birth > dc + birth - d
            }
        };
        if keep {
            w.insert_closure(e);
        }
    }
    naive_par_dir_collapse(&x, &w, None);
    x
}

/// The one-pass variant with the literal Alg. 1: births noted after each layer; a pair
/// whose edge passes (δ − 1) − Birth > DC + Birth − D puts the edge into W instead.
fn literal_one_pass(v: &Volume, d1: &[u16], omega: &[u16]) -> CubicalComplex {
    let x = CubicalComplex::from_volume(v);
    let w = CubicalComplex::empty(v.shape());
    let mut birth: HashMap<Face, i64> = HashMap::new();
    let note_births = |birth: &mut HashMap<Face, i64>, layer: i64| {
        for e in x.faces().filter(|f| f.dim() == 1 && x.is_facet(*f)) {
            birth.entry(e).or_insert(layer);
        }
    };
    note_births(&mut birth, 0);
    let mut layer = 0;
    loop {
        let free: Vec<(Face, Face)> = x
            .faces()
            .filter_map(|g| x.free_coface(g).map(|(f, _, _)| (f, g)))
            .collect();
        if free.iter().all(|&(_, g)| w.contains(g)) {
            return x;
        }
        layer += 1;
        let l = CubicalComplex::empty(v.shape());
        for &(f, _) in &free {
            l.insert_closure(f);
        }
        for t in 0..3 {
            for upper in [false, true] {
                for d in [3, 2, 1] {
                    let pairs: Vec<(Face, Face)> = x
                        .faces()
                        .filter(|g| !w.contains(*g))
                        .filter_map(|g| match x.free_coface(g) {
                            Some((f, dir, orient))
                                if dir == t && orient == upper && f.dim() == d && l.contains(f) =>
                            {
                                Some((f, g))
                            }
                            _ => None,
                        })
                        .collect();
                    for (f, g) in pairs {
                        let edge = [g, f].into_iter().find(|h| h.dim() == 1);
                        if let Some(e) = edge {
                            let b = *birth.get(&e).unwrap_or(&layer);
                            let (dd, dc) = face_values(v, d1, omega, &x, e);
                            if (layer - 1) - b > dc + b - dd {
                                w.insert_closure(e);
                                continue;
                            }
                        }
                        x.remove(f);
                        x.remove(g);
                    }
                }
            }
        }
        note_births(&mut birth, layer);
    }
}

fn options(variant: Variant) -> SkeletonOptions<'static> {
    SkeletonOptions {
        variant,
        ..Default::default()
    }
}

#[test]
fn both_variants_equal_their_literal_reference() {
    let mut rng = Rng::new(31);
    for i in 0..16 {
        let shape = [5 + rng.below(4), 5 + rng.below(4), 4 + rng.below(4)];
        let v = match i % 2 {
            0 => blobby_volume(shape, 1 + rng.below(2), &mut rng),
            _ => random_volume(shape, 0.5 + 0.4 * rng.uniform(), &mut rng),
        };
        let (d1, omega) = {
            let d1 = brute_distance(&v);
            let omega = brute_opening(&v, &d1);
            (d1, omega)
        };
        assert_eq!(skeltrace_skel::distance::distance_map(&v), d1);
        let maps = Maps {
            distance: &d1,
            opening: &omega,
        };
        for (variant, reference) in [
            (Variant::Paper, literal_paper(&v, &d1, &omega)),
            (Variant::OnePass, literal_one_pass(&v, &d1, &omega)),
        ] {
            let s = curvilinear_skeleton_with_maps(&v, maps, &options(variant)).unwrap();
            let (got, want) = (face_set(&s.complex), face_set(&reference));
            assert!(
                got == want,
                "{variant}, volume {i}: {} faces, reference {}",
                got.len(),
                want.len()
            );
        }
    }
}

#[test]
fn the_skeleton_has_the_topology_of_the_volume() {
    let mut rng = Rng::new(37);
    for i in 0..24 {
        let shape = [16 + rng.below(12), 16 + rng.below(12), 12 + rng.below(12)];
        let v = match i % 3 {
            0 => random_volume(shape, 0.15 + 0.8 * rng.uniform(), &mut rng),
            _ => blobby_volume(shape, 1 + rng.below(3), &mut rng),
        };
        let expected = betti(&CubicalComplex::from_volume(&v));
        for variant in Variant::ALL {
            let s = curvilinear_skeleton(&v, &options(variant)).unwrap();
            assert_eq!(betti(&s.complex), expected, "{variant}, volume {i}");
            assert_eq!(s.betti, expected);
            assert_eq!(s.variant, variant);
            // A subcomplex of the input.
            let x = CubicalComplex::from_volume(&v);
            assert!(s.complex.faces().all(|f| x.contains(f)));
            assert!(s.mean_decenterness >= 0.0);
        }
    }
}

#[test]
fn shapes_give_the_expected_graphs() {
    for variant in Variant::ALL {
        let graph = |v: &Volume| -> SkeletonGraph {
            let s = curvilinear_skeleton(v, &options(variant)).unwrap();
            assert_eq!(s.complex.face_counts()[2], 0, "{variant}: squares left");
            s.graph()
        };
        let t = graph(&shapes::tube(32));
        assert_eq!(t.components().len(), 1, "{variant}: tube");
        assert_eq!(t.independent_cycles(), 0);
        assert_eq!(t.endpoints().len(), 2, "{variant}: tube endpoints");
        assert_eq!(t.junctions().len(), 0, "{variant}: tube is one path");
        let torus = graph(&shapes::solid_torus(32));
        assert_eq!(torus.independent_cycles(), 1, "{variant}: torus");
        assert_eq!(torus.endpoints().len(), 0, "{variant}: torus endpoints");
        let h = graph(&shapes::hand(48));
        let ends = h.endpoints().len();
        assert!(
            (5..=7).contains(&ends),
            "{variant}: hand has {ends} endpoints"
        );
    }
}

#[test]
fn threads_do_not_change_the_result() {
    let v = blobby_volume([30, 26, 22], 2, &mut Rng::new(41));
    for variant in Variant::ALL {
        let run = |threads| {
            let o = SkeletonOptions {
                variant,
                threads: Some(threads),
                ..Default::default()
            };
            let s = curvilinear_skeleton(&v, &o).unwrap();
            (face_set(&s.complex), s.mean_decenterness.to_bits())
        };
        assert_eq!(run(1), run(4), "{variant}");
    }
}

#[test]
fn bad_inputs_are_errors() {
    let empty = Volume::empty([4, 5, 6]).unwrap();
    assert_eq!(
        curvilinear_skeleton(&empty, &SkeletonOptions::default()).unwrap_err(),
        Error::EmptyVolume
    );
    let v = shapes::tube(32);
    let needed = skeltrace_skel::peak_memory_estimate(v.shape());
    let limited = SkeletonOptions {
        memory_limit: Some(needed - 1),
        ..Default::default()
    };
    assert!(matches!(
        curvilinear_skeleton(&v, &limited),
        Err(Error::TooLarge { needed_bytes, .. }) if needed_bytes == needed
    ));
    let enough = SkeletonOptions {
        memory_limit: Some(needed),
        ..Default::default()
    };
    assert!(curvilinear_skeleton(&v, &enough).is_ok());
    let short = [0u16; 3];
    let maps = Maps {
        distance: &short,
        opening: &short,
    };
    assert!(matches!(
        curvilinear_skeleton_with_maps(&v, maps, &SkeletonOptions::default()),
        Err(Error::DataLength { got: 3, .. })
    ));
}

#[test]
fn variant_names_round_trip() {
    for variant in Variant::ALL {
        assert_eq!(variant.to_string().parse::<Variant>(), Ok(variant));
    }
    assert_eq!(Variant::default(), Variant::OnePass);
    assert_eq!(Variant::ALL[0], Variant::default());
    let err = "onepass".parse::<Variant>().unwrap_err();
    assert!(err.to_string().contains("\"onepass\""));
}

#[test]
fn progress_is_reported_in_order_and_sparingly() {
    let v = blobby_volume([28, 28, 28], 2, &mut Rng::new(43));
    let reports: Mutex<Vec<Progress>> = Mutex::new(Vec::new());
    let record = |p: Progress| reports.lock().unwrap().push(p);
    let o = SkeletonOptions {
        progress: Some(&record),
        ..Default::default()
    };
    let s = curvilinear_skeleton(&v, &o).unwrap();
    let reports = reports.into_inner().unwrap();
    assert!(reports.len() <= 400, "{} reports", reports.len());
    // Every stage reports, in the order of the timings, ending at 1.
    let mut stages: Vec<&str> = reports.iter().map(|p| p.stage).collect();
    stages.dedup();
    let timed: Vec<&str> = s.timings.iter().map(|t| t.0).collect();
    assert_eq!(stages, timed);
    assert!(reports.iter().all(|p| (0.0..=1.0).contains(&p.fraction)));
    for stage in &timed {
        let last = reports.iter().rev().find(|p| p.stage == *stage).unwrap();
        assert_eq!(last.fraction, 1.0);
    }
}
