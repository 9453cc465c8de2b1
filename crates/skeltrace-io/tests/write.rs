//! Round trips of every skeleton writer: random skeleton graphs are written, parsed back by
//! the simple parsers of this file (serde_json for JSON, the reader for `.npy`) and compared
//! with the graph; then the bad-output cases.

use proptest::prelude::*;
use skeltrace_io::{
    read_volume, write_skeleton, write_volume_npy, Error, ReadOptions, SkeletonRecord,
};
use skeltrace_skel::graph::SkeletonGraph;
use skeltrace_skel::{CubicalComplex, Volume};
use std::collections::BTreeSet;

mod common;
use common::{files_in, header_number, scratch};

/// A random complex: the closures of a few random faces (mostly edges and vertices, some
/// squares, rarely a cube) on a small grid.
fn complex() -> impl Strategy<Value = CubicalComplex> {
    let face = (
        any::<[u8; 3]>(),
        prop_oneof![8 => Just(1u8), 8 => Just(2), 8 => Just(4),
        2 => Just(0), 2 => Just(3), 2 => Just(5), 2 => Just(6), 1 => Just(7)],
    );
    (
        [1usize..5, 1usize..5, 1usize..5],
        prop::collection::vec(face, 1..14),
    )
        .prop_map(|(shape, faces)| {
            let c = CubicalComplex::empty(shape);
            for (r, mask) in faces {
                // Along a spanned axis the anchor is a voxel coordinate, else a corner coordinate.
                let corner: [i64; 3] = std::array::from_fn(|t| {
                    let range = shape[t] + usize::from(mask & (1 << t) == 0);
                    (r[t] as usize % range) as i64
                });
                c.insert_closure(c.face_at(corner, mask));
            }
            c
        })
}

fn record<'a>(
    graph: &'a SkeletonGraph,
    timings: &'a [(&'a str, f64)],
    decenterness: f64,
) -> SkeletonRecord<'a> {
    SkeletonRecord {
        graph,
        variant: "one-pass",
        components: 3,
        cycles: 2,
        mean_decenterness: decenterness,
        timings,
        spacing: [1.0; 3],
        volume: None,
    }
}

/// The corner set of the square normal to `axis` at `c`, computed independently.
fn square_set(c: [u32; 3], axis: usize) -> BTreeSet<[u32; 3]> {
    let others: Vec<usize> = (0..3).filter(|&t| t != axis).collect();
    (0..4)
        .map(|k| {
            let mut p = c;
            p[others[0]] += k & 1;
            p[others[1]] += k >> 1;
            p
        })
        .collect()
}

/// A polygonal file parsed back: points, segments and polygons (0-based).
#[derive(Debug, Default)]
struct Parsed {
    points: Vec<[u32; 3]>,
    edges: Vec<[usize; 2]>,
    quads: Vec<Vec<usize>>,
}

/// Checks a parsed polygonal file against the graph: the graph's vertices first, then its
/// edges and squares, by coordinates.
fn check_mesh(p: &Parsed, g: &SkeletonGraph) -> Result<(), TestCaseError> {
    prop_assert!(p.points.len() >= g.vertices.len());
    prop_assert_eq!(&p.points[..g.vertices.len()], &g.vertices[..]);
    let coords = |e: &[usize; 2]| [p.points[e[0]], p.points[e[1]]];
    let got: Vec<_> = p.edges.iter().map(coords).collect();
    let want: Vec<_> = g
        .edges
        .iter()
        .map(|e| [g.vertices[e[0] as usize], g.vertices[e[1] as usize]])
        .collect();
    prop_assert_eq!(got, want);
    prop_assert_eq!(p.quads.len(), g.squares.len());
    for (q, &(c, axis)) in p.quads.iter().zip(&g.squares) {
        prop_assert_eq!(q.len(), 4);
        let corners: Vec<[u32; 3]> = q.iter().map(|&i| p.points[i]).collect();
        prop_assert_eq!(
            corners.iter().copied().collect::<BTreeSet<_>>(),
            square_set(c, axis as usize)
        );
        for k in 0..4 {
            let (a, b) = (corners[k], corners[(k + 1) % 4]);
            let l1: u32 = (0..3).map(|t| a[t].abs_diff(b[t])).sum();
            prop_assert_eq!(l1, 1, "quad corners in cyclic order");
        }
    }
    Ok(())
}

fn nums<T: std::str::FromStr>(words: &[&str]) -> Vec<T>
where
    T::Err: std::fmt::Debug,
{
    words.iter().map(|w| w.parse().unwrap()).collect()
}

fn point(words: &[&str]) -> [u32; 3] {
    let v: Vec<f64> = nums(words);
    [v[0] as u32, v[1] as u32, v[2] as u32]
}

fn parse_obj(text: &str) -> Parsed {
    let mut p = Parsed::default();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let one_based = |w: &[&str]| {
            nums::<usize>(w)
                .into_iter()
                .map(|i| i - 1)
                .collect::<Vec<_>>()
        };
        match w.first() {
            Some(&"v") => p.points.push(point(&w[1..])),
            Some(&"l") => p.edges.push(one_based(&w[1..]).try_into().unwrap()),
            Some(&"f") => p.quads.push(one_based(&w[1..])),
            Some(&"#") | None => {}
            Some(other) => panic!("unexpected OBJ line {other}"),
        }
    }
    p
}

fn parse_ply(text: &str) -> Parsed {
    let (header, body) = text.split_once("end_header\n").unwrap();
    assert!(header.starts_with("ply\nformat ascii 1.0\n"));
    let count = |element: &str| header_number(header, &format!("element {element} "));
    let elements: Vec<&str> = header
        .lines()
        .filter_map(|l| l.strip_prefix("element "))
        .collect();
    assert_eq!(
        elements
            .iter()
            .map(|e| e.split(' ').next().unwrap())
            .collect::<Vec<_>>(),
        ["vertex", "edge", "face"]
    );
    let mut lines = body
        .lines()
        .map(|l| l.split_whitespace().collect::<Vec<_>>());
    let points = (0..count("vertex"))
        .map(|_| point(&lines.next().unwrap()))
        .collect();
    let edges = (0..count("edge"))
        .map(|_| nums::<usize>(&lines.next().unwrap()).try_into().unwrap())
        .collect();
    let quads = (0..count("face"))
        .map(|_| {
            let v: Vec<usize> = nums(&lines.next().unwrap());
            assert_eq!(v[0], v.len() - 1, "list length prefix");
            v[1..].to_vec()
        })
        .collect();
    assert!(lines.next().is_none());
    Parsed {
        points,
        edges,
        quads,
    }
}

fn parse_vtk(text: &str) -> Parsed {
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("# vtk DataFile Version 3.0"));
    lines.next();
    assert_eq!(
        (lines.next(), lines.next()),
        (Some("ASCII"), Some("DATASET POLYDATA"))
    );
    let mut p = Parsed::default();
    while let Some(line) = lines.next() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let n: usize = w[1].parse().unwrap();
        let mut cells = |size: usize| -> Vec<Vec<usize>> {
            assert_eq!(w[2].parse::<usize>().unwrap(), n * (size + 1), "{line}");
            (0..n)
                .map(|_| {
                    let v: Vec<usize> =
                        nums(&lines.next().unwrap().split_whitespace().collect::<Vec<_>>());
                    assert_eq!(v[0], size);
                    v[1..].to_vec()
                })
                .collect()
        };
        match w[0] {
            "POINTS" => {
                assert_eq!(w[2], "float");
                p.points = (0..n)
                    .map(|_| point(&lines.next().unwrap().split_whitespace().collect::<Vec<_>>()))
                    .collect();
            }
            "LINES" => {
                p.edges = cells(2)
                    .into_iter()
                    .map(|v| v.try_into().unwrap())
                    .collect()
            }
            "POLYGONS" => p.quads = cells(4),
            other => panic!("unexpected VTK section {other}"),
        }
    }
    p
}

/// Degrees computed here from the edge list.
fn degrees(g: &SkeletonGraph) -> Vec<usize> {
    let mut d = vec![0; g.vertices.len()];
    for e in &g.edges {
        d[e[0] as usize] += 1;
        d[e[1] as usize] += 1;
    }
    d
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn json_round_trips(c in complex(), decenterness in prop_oneof![Just(f64::NAN), 0.0f64..4.0]) {
        let g = SkeletonGraph::from_complex(&c);
        let timings = [("collapse", 0.25), ("opening", 1.5)];
        let dir = scratch("json");
        let path = dir.join("s.json");
        write_skeleton(&path, &record(&g, &timings, decenterness)).unwrap();
        let j: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        prop_assert_eq!(&j["format"], "skeltrace-skeleton");
        prop_assert_eq!(&j["version"], 1);
        prop_assert_eq!(&j["shape"], &serde_json::json!(g.shape));
        prop_assert_eq!(&j["vertices"], &serde_json::json!(g.vertices));
        prop_assert_eq!(&j["edges"], &serde_json::json!(g.edges));
        let squares: Vec<[u32; 4]> = g.squares.iter().map(|&(p, a)| [p[0], p[1], p[2], a as u32]).collect();
        prop_assert_eq!(&j["squares"], &serde_json::json!(squares));
        prop_assert_eq!(&j["cubes"], g.cubes);
        prop_assert_eq!((&j["components"], &j["cycles"], &j["variant"]), (&serde_json::json!(3), &serde_json::json!(2), &serde_json::json!("one-pass")));
        prop_assert_eq!(&j["timings_s"], &serde_json::json!({"collapse": 0.25, "opening": 1.5}));
        let d = degrees(&g);
        let s = &j["stats"];
        prop_assert_eq!(&s["endpoints"], d.iter().filter(|&&k| k == 1).count());
        prop_assert_eq!(&s["junctions"], d.iter().filter(|&&k| k >= 3).count());
        prop_assert_eq!(&s["branches"], g.branches().len());
        prop_assert_eq!(&s["squares"], g.squares.len());
        if decenterness.is_nan() {
            prop_assert!(s["mean_decenterness"].is_null());
        } else {
            prop_assert_eq!(s["mean_decenterness"].as_f64(), Some(decenterness));
        }
        prop_assert_eq!(files_in(&dir), ["s.json"]);
    }

    #[test]
    fn mesh_formats_round_trip(c in complex()) {
        let g = SkeletonGraph::from_complex(&c);
        let dir = scratch("mesh");
        for (name, parse) in [("s.obj", parse_obj as fn(&str) -> Parsed), ("s.ply", parse_ply), ("s.vtk", parse_vtk)] {
            let path = dir.join(name);
            write_skeleton(&path, &record(&g, &[], 0.0)).unwrap();
            check_mesh(&parse(&std::fs::read_to_string(&path).unwrap()), &g)?;
        }
        prop_assert_eq!(files_in(&dir), ["s.obj", "s.ply", "s.vtk"]);
    }

    #[test]
    fn voxel_npy_marks_the_voxels_whose_cube_contains_a_face(c in complex()) {
        let g = SkeletonGraph::from_complex(&c);
        let dir = scratch("npy");
        let path = dir.join("s.npy");
        write_skeleton(&path, &record(&g, &[], 0.0)).unwrap();
        let v = read_volume(&path, &ReadOptions::default()).unwrap();
        // Brute force over every face of the complex: the face lies in voxel v's cube iff
        // on each axis its interval is inside [v_t, v_t + 1].
        let faces: Vec<([i64; 3], u8)> = c.faces().map(|f| (c.corner(f), f.mask)).collect();
        let want = Volume::from_fn(g.shape, |x, y, z| {
            let v = [x as i64, y as i64, z as i64];
            faces.iter().any(|(p, m)| (0..3).all(|t| if m & (1 << t) != 0 { p[t] == v[t] } else { p[t] == v[t] || p[t] == v[t] + 1 }))
        }).unwrap();
        prop_assert_eq!(v, want);
    }

    #[test]
    fn volume_npy_round_trips(shape in [1usize..6, 1usize..6, 1usize..6], bits in prop::collection::vec(any::<bool>(), 125)) {
        let mut v = Volume::from_fn(shape, |x, y, z| bits[x + 5 * (y + 5 * z)]).unwrap();
        v.set(0, 0, 0, true);
        let path = scratch("vol").join("v.npy");
        write_volume_npy(&path, &v).unwrap();
        prop_assert_eq!(read_volume(&path, &ReadOptions::default()).unwrap(), v);
    }
}

#[test]
fn npy_output_is_c_order_of_x_y_z() {
    // A single voxel (1, 0, 2) in a 2×3×4 grid is byte 1·12 + 0·4 + 2 = 14 of the data.
    let v = Volume::from_fn([2, 3, 4], |x, y, z| (x, y, z) == (1, 0, 2)).unwrap();
    let path = scratch("order").join("v.npy");
    write_volume_npy(&path, &v).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    assert_eq!(bytes.len() % 64, 24, "64-byte aligned header then 24 bytes");
    let data = &bytes[bytes.len() - 24..];
    assert_eq!(data.iter().position(|&b| b == 1), Some(14));
    assert_eq!(data.iter().filter(|&&b| b != 0).count(), 1);
    assert!(std::str::from_utf8(&bytes[10..bytes.len() - 24])
        .unwrap()
        .contains("'shape': (2, 3, 4)"));
}

#[test]
fn bad_outputs_fail_naming_the_file_and_leave_nothing() {
    let c = CubicalComplex::empty([2, 2, 2]);
    c.insert_closure(c.face_at([0, 0, 0], 1));
    let g = SkeletonGraph::from_complex(&c);
    let rec = record(&g, &[], 0.0);
    let dir = scratch("bad");

    let unknown = dir.join("s.txt");
    let err = write_skeleton(&unknown, &rec).unwrap_err();
    assert!(
        matches!(err, Error::UnknownSkeletonFormat { .. }),
        "{err:?}"
    );
    assert!(err.to_string().starts_with(&unknown.display().to_string()));

    let missing_dir = dir.join("no/such/dir/s.json");
    let err = write_skeleton(&missing_dir, &rec).unwrap_err();
    assert!(matches!(err, Error::Write { .. }), "{err:?}");
    assert!(err.to_string().contains("cannot write"));

    // Renaming onto a non-empty directory fails after the data is written: the temporary
    // file must be removed.
    let occupied = dir.join("taken.json");
    std::fs::create_dir(&occupied).unwrap();
    std::fs::write(occupied.join("keep"), b"x").unwrap();
    let err = write_skeleton(&occupied, &rec).unwrap_err();
    assert!(matches!(err, Error::Write { .. }), "{err:?}");
    assert_eq!(files_in(&dir), ["taken.json"]);
    assert_eq!(files_in(&occupied), ["keep"]);

    // An existing file is replaced whole.
    let old = dir.join("old.obj");
    std::fs::write(&old, "x".repeat(100_000)).unwrap();
    write_skeleton(&old, &rec).unwrap();
    let text = std::fs::read_to_string(&old).unwrap();
    assert!(
        text.len() < 1000 && !text.contains("xxx"),
        "old content gone"
    );
    assert_eq!(parse_obj(&text).points, g.vertices);
}
