//! `skeltrace skeletonize` run as a process: outputs parsed back and checked for internal
//! consistency (Euler characteristic, degrees, connectivity computed here), determinism
//! across thread counts, and every bad input (non-zero exit, one-line message naming the
//! file, no output file).

use serde_json::Value;
use skeltrace_io::{read_volume, write_volume_npy, ReadOptions};
use skeltrace_skel::shapes;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::{AtomicUsize, Ordering};

fn scratch(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("cli-{name}-{n}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn skeltrace(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_skeltrace"))
        .arg("skeletonize")
        .args(args)
        .output()
        .expect("the skeltrace binary runs")
}

/// The names of the files in `dir`, sorted.
fn file_names(dir: &Path) -> Vec<std::ffi::OsString> {
    let mut names: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    names
}

fn path_str(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs to a JSON output and parses it; asserts success.
fn skeleton_json(input: &str, extra: &[&str]) -> Value {
    let out = scratch("json").join("s.json");
    let mut args = vec![input, "-o", path_str(&out), "--quiet"];
    args.extend(extra);
    let run = skeltrace(&args);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(run.stdout.is_empty(), "--quiet prints nothing");
    serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
}

fn array(v: &Value) -> &Vec<Value> {
    v.as_array().expect("a JSON array")
}

fn triple(v: &Value) -> [u64; 3] {
    let a = array(v);
    [0, 1, 2].map(|i| a[i].as_u64().unwrap())
}

/// Union-find root.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Checks a skeleton JSON against itself: edges join adjacent corners, squares' corners are
/// vertices, degrees give the endpoint/junction counts, union-find gives the components, and
/// V − E + S − C = components − cycles (none of the shapes used has a cavity).
fn check_consistent(j: &Value) {
    assert_eq!(j["format"], "skeltrace-skeleton");
    assert_eq!(j["version"], 1);
    let shape = triple(&j["shape"]);
    let vertices: Vec<[u64; 3]> = array(&j["vertices"]).iter().map(triple).collect();
    assert!(vertices.iter().all(|v| (0..3).all(|t| v[t] <= shape[t])));
    let index: std::collections::HashMap<[u64; 3], usize> =
        vertices.iter().enumerate().map(|(i, &v)| (v, i)).collect();
    let mut parent: Vec<usize> = (0..vertices.len()).collect();
    let mut degree = vec![0usize; vertices.len()];
    let edges = array(&j["edges"]);
    for e in edges {
        let [a, b] = [0, 1].map(|k| e[k].as_u64().unwrap() as usize);
        let l1: u64 = (0..3)
            .map(|t| vertices[a][t].abs_diff(vertices[b][t]))
            .sum();
        assert_eq!(l1, 1, "an edge joins adjacent corners");
        degree[a] += 1;
        degree[b] += 1;
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        parent[ra] = rb;
    }
    let squares = array(&j["squares"]);
    for s in squares {
        let c = triple(s);
        let axis = s[3].as_u64().unwrap() as usize;
        let others: Vec<usize> = (0..3).filter(|&t| t != axis).collect();
        let corners: Vec<usize> = (0..4u64)
            .map(|k| {
                let mut p = c;
                p[others[0]] += k & 1;
                p[others[1]] += k >> 1;
                index[&p]
            })
            .collect();
        for &k in &corners[1..] {
            let (ra, rb) = (root(&mut parent, corners[0]), root(&mut parent, k));
            parent[ra] = rb;
        }
    }
    let components = (0..vertices.len())
        .filter(|&i| root(&mut parent, i) == i)
        .count();
    let n = |key: &str| j[key].as_u64().unwrap() as i64;
    assert_eq!(n("components"), components as i64);
    let euler = vertices.len() as i64 - edges.len() as i64 + squares.len() as i64 - n("cubes");
    assert_eq!(
        euler,
        n("components") - n("cycles"),
        "Euler characteristic = b0 − b1"
    );
    let stats = &j["stats"];
    assert_eq!(
        stats["endpoints"],
        degree.iter().filter(|&&d| d == 1).count()
    );
    assert_eq!(
        stats["junctions"],
        degree.iter().filter(|&&d| d >= 3).count()
    );
    assert_eq!(stats["squares"], squares.len());
}

/// The JSON without the timings, which differ between runs.
fn without_timings(mut j: Value) -> Value {
    j.as_object_mut().unwrap().remove("timings_s");
    j
}

#[test]
fn builtin_shapes_give_consistent_skeletons_of_the_right_topology() {
    for (input, variant, b0, b1) in [
        ("builtin:solid_torus:32", "paper", 1, 1),
        ("builtin:solid_torus:32", "one-pass", 1, 1),
        ("builtin:tube:32", "paper", 1, 0),
        ("builtin:hand:32", "one-pass", 1, 0),
    ] {
        let j = skeleton_json(input, &["--variant", variant]);
        check_consistent(&j);
        assert_eq!(
            (&j["components"], &j["cycles"]),
            (&Value::from(b0), &Value::from(b1)),
            "{input}"
        );
        assert_eq!(j["variant"], variant);
        assert!(j["timings_s"].as_object().is_some_and(|t| !t.is_empty()));
    }
}

#[test]
fn the_summary_line_reports_the_written_counts() {
    let out = scratch("summary").join("s.json");
    let run = skeltrace(&["builtin:solid_torus:32", "-o", path_str(&out)]);
    assert!(run.status.success());
    assert!(
        run.stderr.is_empty(),
        "no progress bar when stderr is not a terminal"
    );
    let stdout = String::from_utf8(run.stdout).unwrap();
    assert_eq!(stdout.lines().count(), 1, "{stdout}");
    let j: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let count = |what: &str| {
        let words: Vec<&str> = stdout.split([' ', ',']).collect();
        let at = words
            .iter()
            .position(|w| *w == what)
            .unwrap_or_else(|| panic!("{what} in {stdout}"));
        words[at - 1].parse::<u64>().unwrap()
    };
    assert_eq!(count("vertices"), array(&j["vertices"]).len() as u64);
    assert_eq!(count("edges"), array(&j["edges"]).len() as u64);
    assert_eq!(count("squares"), array(&j["squares"]).len() as u64);
    assert_eq!(count("components"), j["components"].as_u64().unwrap());
    assert_eq!(count("cycles"), j["cycles"].as_u64().unwrap());
    assert_eq!(
        count("endpoints"),
        j["stats"]["endpoints"].as_u64().unwrap()
    );
    assert_eq!(
        count("junctions"),
        j["stats"]["junctions"].as_u64().unwrap()
    );
}

#[test]
fn results_do_not_depend_on_the_thread_count_or_the_input_route() {
    let one = without_timings(skeleton_json("builtin:solid_torus:32", &["--threads", "1"]));
    let two = without_timings(skeleton_json("builtin:solid_torus:32", &["--threads", "2"]));
    assert_eq!(one, two);
    // The same shape through a file, and through raw bytes.
    let dir = scratch("route");
    let volume = shapes::by_name("solid_torus", 32).unwrap();
    let npy = dir.join("torus.npy");
    write_volume_npy(&npy, &volume).unwrap();
    assert_eq!(
        without_timings(skeleton_json(path_str(&npy), &["--threads", "1"])),
        one
    );
    let raw = dir.join("torus.bin");
    let bytes: Vec<u8> = volume.data().iter().map(|&b| u8::from(b)).collect();
    std::fs::write(&raw, bytes).unwrap();
    let [x, y, z] = volume.shape();
    let shape = format!("{x},{y},{z}");
    let j = skeleton_json(path_str(&raw), &["--shape", &shape, "--dtype", "u1"]);
    assert_eq!(without_timings(j), one);
    // Raw 16-bit big-endian data stored z fastest, thresholded at 1 (values are 0 or 2).
    let mut bytes = Vec::new();
    for xi in 0..x {
        for yi in 0..y {
            for zi in 0..z {
                let inside = volume.get(xi as isize, yi as isize, zi as isize);
                bytes.extend((2 * u16::from(inside)).to_be_bytes());
            }
        }
    }
    std::fs::write(&raw, bytes).unwrap();
    let args = [
        "--shape",
        &shape,
        "--dtype",
        ">u2",
        "--order",
        "z-fastest",
        "--threshold",
        "1",
    ];
    assert_eq!(without_timings(skeleton_json(path_str(&raw), &args)), one);
}

#[test]
fn a_shared_volume_and_every_output_format() {
    let dir = scratch("formats");
    let input = &skeltrace_testdata::require_shared!("volumes/cat10.vol");
    let input = path_str(input);
    check_consistent(&skeleton_json(input, &[]));
    for name in ["s.obj", "s.ply", "s.vtk", "s.npy"] {
        let out = dir.join(name);
        // One-pass keeps one edge of the cat (pruned, the default, keeps one vertex), so
        // that every writer has an edge to write.
        let args = [
            input,
            "-o",
            path_str(&out),
            "--variant",
            "one-pass",
            "--quiet",
        ];
        let run = skeltrace(&args);
        assert!(
            run.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&run.stderr)
        );
        assert!(std::fs::metadata(&out).unwrap().len() > 0);
    }
    // The voxel output has the input's shape and marks voxels of a non-empty skeleton.
    let voxels = read_volume(dir.join("s.npy"), &ReadOptions::default()).unwrap();
    assert_eq!(voxels.shape(), [40, 40, 40]);
    let obj = std::fs::read_to_string(dir.join("s.obj")).unwrap();
    assert!(
        obj.lines().any(|l| l.starts_with("l ")),
        "the cat's skeleton has edges"
    );
    assert_eq!(
        file_names(&dir),
        ["s.npy", "s.obj", "s.ply", "s.vtk"],
        "no temporary file left"
    );
}

#[test]
fn every_bad_input_fails_with_a_message_naming_it_and_writes_nothing() {
    let dir = scratch("bad");
    let empty = dir.join("empty.npy");
    write_volume_npy(&empty, &skeltrace_skel::Volume::empty([3, 3, 3]).unwrap()).unwrap();
    let truncated = dir.join("truncated.npy");
    let full = std::fs::read(&empty).unwrap();
    std::fs::write(&truncated, &full[..full.len() - 5]).unwrap();
    let odd = dir.join("a.xyz");
    std::fs::write(&odd, b"?").unwrap();
    let out = dir.join("out.json");
    let (o, e, t, x) = (
        path_str(&out),
        path_str(&empty),
        path_str(&truncated),
        path_str(&odd),
    );
    let missing = dir.join("nope.npy");
    let m = path_str(&missing);
    let (txt, deep) = (dir.join("out.txt"), dir.join("no/dir/out.json"));
    let cases: Vec<(Vec<&str>, &str, &str)> = vec![
        (vec![m, "-o", o], m, "cannot read"),
        (vec![x, "-o", o], x, "unknown volume format"),
        (vec![t, "-o", o], t, "truncated data"),
        (vec![e, "-o", o], e, "no object voxel"),
        (vec![e, "-o", o, "--threshold", "nan"], e, "threshold"),
        (vec![e, "-o", o, "--memory-limit", "1000"], e, "needs about"),
        (
            vec!["builtin:blob", "-o", o],
            "builtin:blob",
            "unknown built-in shape",
        ),
        (vec!["builtin:tube:8", "-o", o], "builtin:tube:8", "outside"),
        (
            vec!["builtin:tube:x", "-o", o],
            "builtin:tube:x",
            "not an integer",
        ),
        (
            vec!["builtin:tube:32", "-o", o, "--threshold", "1"],
            "builtin:tube:32",
            "files only",
        ),
        (
            vec!["builtin:tube:32", "-o", o, "--memory-limit", "1000"],
            "builtin:tube:32",
            "cannot skeletonize",
        ),
        (
            vec!["builtin:tube:32", "-o", path_str(&txt)],
            "out.txt",
            "unknown skeleton format",
        ),
        (
            vec!["builtin:tube:32", "-o", path_str(&deep)],
            "out.json",
            "does not exist",
        ),
    ];
    for (args, names, problem) in cases {
        let run = skeltrace(&args);
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{args:?} must fail");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: one line: {stderr}");
        assert!(
            stderr.contains(names) && stderr.contains(problem),
            "{args:?}: {stderr}"
        );
        assert_eq!(
            file_names(&dir),
            ["a.xyz", "empty.npy", "truncated.npy"],
            "{args:?}: nothing written"
        );
    }
    // Usage errors, reported by clap.
    for (args, word) in [
        (
            vec!["builtin:tube:32", "-o", o, "--shape", "2,2,2"],
            "--dtype",
        ),
        (
            vec!["builtin:tube:32", "-o", o, "--variant", "best"],
            "one-pass",
        ),
        (
            vec!["builtin:tube:32", "-o", o, "--threads", "0"],
            "--threads",
        ),
        (vec![x, "-o", o, "--shape", "2,2", "--dtype", "u1"], "X,Y,Z"),
    ] {
        let run = skeltrace(&args);
        assert!(!run.status.success());
        assert!(
            String::from_utf8_lossy(&run.stderr).contains(word),
            "{args:?}"
        );
        assert!(!out.exists());
    }
}
