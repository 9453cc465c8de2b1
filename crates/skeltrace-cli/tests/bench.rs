//! End-to-end tests of `skeltrace bench` on the built-in Cornell box at 16×16, against a
//! reference rendered by skeltrace itself at 1024 spp: the table, the CSV and the JSON agree,
//! the error falls with the samples, the charts decode, and bad input fails with its
//! message and no output.

use std::path::{Path, PathBuf};
use std::process::Output;
use std::sync::OnceLock;

mod common;
use common::{scratch, skeltrace};

const SIZE: [&str; 4] = ["-D", "resx=16", "-D", "resy=16"];

/// The 16×16 reference (rendered once per test run), and an 8×8 image for size errors.
fn references() -> &'static (PathBuf, PathBuf) {
    static REFS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    REFS.get_or_init(|| {
        let dir = scratch("bench-references");
        let render = |args: &[&str]| {
            let out = skeltrace(args, &dir);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
        };
        let mut args = vec!["render", "cornell", "--spp", "1024", "--seed", "77"];
        args.extend(SIZE);
        render(&[&args[..], &["-o", "ref.exr"]].concat());
        render(&[
            "render",
            "cornell",
            "--spp",
            "1",
            "-D",
            "resx=8",
            "-D",
            "resy=8",
            "-o",
            "small.exr",
        ]);
        (dir.join("ref.exr"), dir.join("small.exr"))
    })
}

fn bench(dir: &Path, reference: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "bench",
        "cornell",
        "--reference",
        reference.to_str().unwrap(),
    ];
    args.extend(SIZE);
    args.extend(["--threads", "2", "--out", "out"]);
    args.extend(extra);
    skeltrace(&args, dir)
}

/// Checkpoint rows of the CSV: (method, seconds, spp, mse8, relmse).
fn rows(csv: &str) -> Vec<(String, f64, u32, f64, f64)> {
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("method,seconds,spp,mse8,relmse"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 5, "{l}");
            let n = |i: usize| f[i].parse::<f64>().unwrap();
            (f[0].to_string(), n(1), f[2].parse().unwrap(), n(3), n(4))
        })
        .collect()
}

#[test]
fn the_table_csv_json_and_charts_agree() {
    let dir = scratch("bench-run");
    let (reference, _) = references();
    let out = bench(&dir, reference, &["--mse8", "1000,20", "--max-time", "20"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let stdout = String::from_utf8(out.stdout).unwrap();
    let csv = std::fs::read_to_string(dir.join("out/convergence.csv")).unwrap();
    let rows = rows(&csv);
    assert!(
        rows.len() >= 5 && rows.iter().all(|r| r.0 == "none"),
        "{csv}"
    );

    // Samples and time grow; the error falls with the samples: every checkpoint with 8×
    // the samples of another has the lower error (the reference's own noise, at 1024
    // spp, is far below the errors measured here).
    for w in rows.windows(2) {
        assert!(w[1].2 > w[0].2 && w[1].1 >= w[0].1, "{w:?}");
    }
    for a in &rows {
        for b in rows.iter().filter(|b| b.2 >= 8 * a.2) {
            assert!(b.3 < a.3 && b.4 < a.4, "{a:?} then {b:?}");
        }
    }
    // The run stops at the first checkpoint under the lowest threshold.
    let last = rows.last().unwrap();
    assert!(last.3 <= 20.0 && rows[..rows.len() - 1].iter().all(|r| r.3 > 20.0));

    // The table's times and spp are those of the first CSV row under each threshold.
    let row: Vec<&str> = stdout
        .lines()
        .find(|l| l.starts_with("| none |"))
        .unwrap_or_else(|| panic!("no row in {stdout}"))
        .split('|')
        .map(str::trim)
        .collect();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("out/bench.json")).unwrap())
            .unwrap();
    let method = &json["methods"][0];
    assert_eq!(method["name"], "none");
    for (k, threshold) in [1000.0, 20.0].into_iter().enumerate() {
        let first = rows.iter().find(|r| r.3 <= threshold).unwrap();
        let (secs, spp, speed_up) = (row[3 + 3 * k], row[4 + 3 * k], row[5 + 3 * k]);
        assert!(
            (secs.parse::<f64>().unwrap() - first.1).abs() < 6e-4,
            "{secs} vs {first:?}"
        );
        assert_eq!(spp.parse::<u32>().unwrap(), first.2);
        assert_eq!(speed_up, "1.00");
        assert_eq!(method["reached"][k]["spp"], first.2);
        // serde_json parses to within an ulp, not always exactly.
        let json_secs = method["reached"][k]["seconds"].as_f64().unwrap();
        assert!(
            (json_secs - first.1).abs() <= 1e-12 * first.1,
            "{json_secs} vs {first:?}"
        );
    }
    assert_eq!(json["resolution"], serde_json::json!([16, 16]));
    // The preprocessing (building the integrator) counts in the first checkpoint's time.
    let pre = method["preprocessing_s"].as_f64().unwrap();
    assert!(pre >= 0.0 && pre <= rows[0].1);

    let png = image::open(dir.join("out/convergence.png"))
        .unwrap()
        .to_rgb8();
    assert!(png.width() >= 400 && png.height() >= 300);
    let svg = std::fs::read_to_string(dir.join("out/convergence.svg")).unwrap();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    assert_eq!(doc.root_element().tag_name().name(), "svg");
    assert!(doc
        .descendants()
        .any(|n| n.text().map(str::trim) == Some("none")));
    // Nothing else is left in the folder (no temporary files).
    let mut names: Vec<String> = std::fs::read_dir(dir.join("out"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let expected = [
        "bench.json",
        "convergence.csv",
        "convergence.png",
        "convergence.svg",
    ];
    assert_eq!(names, expected);
}

/// Checkpoints added with `--add` join the table (with their speed-up against the first
/// method) and the CSV.
#[test]
fn added_curves_join_the_table_and_the_csv() {
    let dir = scratch("bench-add");
    let (reference, _) = references();
    std::fs::write(
        dir.join("other.csv"),
        "method,seconds,spp,mse8,relmse\nmitsuba-path,0.001,1,2000,1\nmitsuba-path,0.002,2,900,0.5\n",
    )
    .unwrap();
    let out = bench(
        &dir,
        reference,
        &["--mse8", "1000", "--max-time", "20", "--add", "other.csv"],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8(out.stdout).unwrap();
    let row = stdout
        .lines()
        .find(|l| l.starts_with("| mitsuba-path |"))
        .unwrap_or_else(|| panic!("{stdout}"));
    let cells: Vec<&str> = row.split('|').map(str::trim).collect();
    assert_eq!(&cells[2..5], &["—", "0.002", "2"], "{row}");
    let csv = std::fs::read_to_string(dir.join("out/convergence.csv")).unwrap();
    assert!(csv.ends_with("mitsuba-path,0.001,1,2000,1\nmitsuba-path,0.002,2,900,0.5\n"));
    // The speed-up is the first method's time over this one's.
    let none = rows(&csv)
        .into_iter()
        .find(|r| r.0 == "none" && r.3 <= 1000.0)
        .unwrap();
    let speed_up: f64 = cells[5].parse().unwrap();
    assert!(
        (speed_up - none.1 / 0.002).abs() <= 0.006 * speed_up.max(1.0),
        "{row}"
    );
}

/// Runs a bench that must fail; checks its message and that no output folder appeared.
fn assert_fails(name: &str, reference: &Path, extra: &[&str], expected: &[&str]) {
    let dir = scratch(&format!("bench-{name}"));
    std::fs::write(dir.join("garbage.exr"), "not an image").unwrap();
    std::fs::write(
        dir.join("bad.csv"),
        "method,seconds,spp,mse8,relmse\nx,1,one,2,3\n",
    )
    .unwrap();
    let out = bench(&dir, reference, extra);
    let msg = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{name}: succeeded");
    for e in expected {
        assert!(msg.contains(e), "{name}: '{e}' not in: {msg}");
    }
    assert!(!msg.contains("panicked"), "{name}: {msg}");
    assert!(!dir.join("out").exists(), "{name}: wrote output");
}

#[test]
fn bad_input_fails_with_its_message_and_no_output() {
    let (reference, small) = references();
    let run = ["--max-time", "5"];
    fn with<'a>(extra: &[&'a str]) -> Vec<&'a str> {
        [&["--max-time", "5"][..], extra].concat()
    }
    assert_fails("size", small, &run, &["small.exr", "8x8", "16x16", "-D"]);
    assert_fails(
        "garbage",
        Path::new("garbage.exr"),
        &run,
        &["garbage.exr", "cannot"],
    );
    assert_fails("missing", Path::new("absent.exr"), &run, &["absent.exr"]);
    assert_fails(
        "method",
        reference,
        &with(&["--methods", "none,skeletn"]),
        &["unknown method 'skeletn'", "none"],
    );
    assert_fails(
        "twice",
        reference,
        &with(&["--methods", "none,none"]),
        &["twice"],
    );
    assert_fails(
        "zero",
        reference,
        &with(&["--mse8", "100,0"]),
        &["positive", "0"],
    );
    assert_fails(
        "negative",
        reference,
        &with(&["--mse8=-40"]),
        &["positive", "-40"],
    );
    assert_fails("nan", reference, &with(&["--mse8", "NaN"]), &["positive"]);
    assert_fails("time", reference, &["--max-time", "0"], &["--max-time"]);
    assert_fails(
        "csv",
        reference,
        &with(&["--add", "bad.csv"]),
        &["bad.csv:2", "spp"],
    );
    assert_fails("define", reference, &with(&["-D", "nosuch=1"]), &["nosuch"]);
}
