//! `skeltrace bench`: how fast each rendering method converges to a reference, measured as
//! the paper measures (its Fig. 7; NOTES §8): the time to reach given 8-bit MSEs.
//!
//! For each method in turn: build its integrator (the preprocessing, timed), render in
//! passes of one sample per pixel, measure at checkpoints
//! ([`skeltrace_render::convergence`]), stop once the lowest threshold is reached or the
//! time is up. Then a table of the times to each threshold and their ratios to the first
//! method, and in the output folder `convergence.csv` (every checkpoint),
//! `convergence.svg` and `convergence.png` (the log-log chart) and `bench.json` (settings
//! and results). Checkpoints of methods measured elsewhere (Mitsuba, by
//! `scripts/bench-guiding`) join the table and the chart with `--add`.

use crate::chart::{self, Chart, Series};
use crate::guiding::SkeletonArgs;
use crate::output::{print_line, warn};
use crate::render::{parse_define, scene_stem};
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use skeltrace_guide::methods;
use skeltrace_render::accel::AccelBackend;
use skeltrace_render::convergence::{converge, first_reaching, Checkpoint, Plan, Reference};
use skeltrace_render::image_io::read_rgb;
use skeltrace_render::job::load;
use skeltrace_render::render::SceneRadiance;
use skeltrace_render::scene::SceneOptions;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Checkpoints come each time the sample count has grown by this factor: a crossing is
/// seen at most 5 % (in samples) after it happens, in a few hundred measurements.
const CHECKPOINT_GROWTH: f64 = 1.05;

/// The CSV header, for our files and the ones `--add` reads.
const CSV_HEADER: &str = "method,seconds,spp,mse8,relmse";

/// Arguments of `skeltrace bench`.
#[derive(clap::Args)]
pub struct Args {
    /// A Mitsuba 3 scene file (.xml), a bare .obj, or a built-in scene (cornell, corridor).
    scene: String,
    /// The reference image (EXR or HDR), of the scene's image size.
    #[arg(long)]
    reference: PathBuf,
    /// Methods to measure, comma-separated; the first is the one ratios are taken against.
    #[arg(long, value_delimiter = ',', default_value = "none")]
    methods: Vec<String>,
    /// 8-bit MSE thresholds, comma-separated (the paper's are 100 and 40).
    #[arg(long, value_delimiter = ',', default_value = "100,40")]
    mse8: Vec<f64>,
    /// Longest time per method in seconds, its preprocessing included (whole passes).
    #[arg(long, value_name = "SECONDS")]
    max_time: f64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Seed of the sample streams, the same for every method (default: the scene's).
    #[arg(long)]
    seed: Option<u64>,
    /// Set a scene `<default>`, as Mitsuba's `-D name=value`; an unused name is an error.
    #[arg(short = 'D', value_name = "NAME=VALUE", value_parser = parse_define)]
    define: Vec<(String, String)>,
    /// Output folder (created if missing; default: `bench-<scene-stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Checkpoints of other methods measured elsewhere, in this command's CSV format
    /// (`method,seconds,spp,mse8,relmse`): shown in the table and the chart as given.
    #[arg(long, value_name = "CSV")]
    add: Vec<PathBuf>,
    /// Replace unsupported plugins and ignore unknown properties, with a warning.
    #[arg(long)]
    lenient: bool,
    /// Acceleration structure: wide (the default), obvhs, or embree.
    #[arg(long, value_name = "BACKEND")]
    accel: Option<AccelBackend>,
    /// The skeleton method's settings.
    #[command(flatten)]
    skeleton: SkeletonArgs,
}

/// One method's curve and where it came from.
struct Curve {
    name: String,
    /// Preprocessing seconds, for measured methods.
    preprocessing: Option<f64>,
    /// Facts about the preprocessing (measured methods).
    facts: serde_json::Map<String, serde_json::Value>,
    /// `measured`, or the CSV file it was read from.
    source: String,
    checkpoints: Vec<Checkpoint>,
}

/// Runs `skeltrace bench`.
pub fn run(args: Args) -> anyhow::Result<()> {
    check_args(&args)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("bench-{}", scene_stem(&args.scene))));
    check_out_dir(&out)?;
    let reference = read_rgb(&args.reference).context("cannot read the reference")?;
    let mut added = Vec::new();
    for path in &args.add {
        for curve in read_csv(path)? {
            if args.methods.contains(&curve.name)
                || added.iter().any(|c: &Curve| c.name == curve.name)
            {
                bail!(
                    "{}: method '{}' is measured twice",
                    path.display(),
                    curve.name
                );
            }
            added.push(curve);
        }
    }
    let options = SceneOptions {
        lenient: args.lenient,
        accel: args.accel,
    };
    let loaded = load(&args.scene, &args.define, options)?;
    loaded
        .scene
        .warnings
        .iter()
        .chain(&loaded.camera_warnings)
        .for_each(warn);
    let camera = &loaded.camera;
    let image_size = camera.film.image_size();
    if image_size != (reference.width, reference.height) {
        bail!(
            "{}: the reference is {}x{} pixels, but {} renders {}x{} (set the resolution \
             with -D as for the reference)",
            args.reference.display(),
            reference.width,
            reference.height,
            args.scene,
            image_size.0,
            image_size.1
        );
    }
    let reference = Reference::new(reference);
    let base = loaded.path.clone();
    // The benchmark times the whole preprocessing, so it never loads a cached guide.
    let options = methods::MethodOptions {
        use_cache: false,
        ..args.skeleton.options()
    };
    let pool = thread_pool(args.threads)?;
    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;

    let max_time = Duration::from_secs_f64(args.max_time);
    let target = args.mse8.iter().copied().fold(f64::INFINITY, f64::min);
    let seed = args.seed.unwrap_or(camera.sampler.seed);
    let mut curves = Vec::new();
    for method in &args.methods {
        let built =
            pool.install(|| methods::build(method, &loaded.scene, camera, &base, &options))?;
        built.warnings.iter().for_each(warn);
        let plan = Plan {
            start_seconds: built.seconds.as_secs_f64(),
            max_time,
            target_mse8: target,
            growth: CHECKPOINT_GROWTH,
            seed,
        };
        let radiance = SceneRadiance {
            scene: &loaded.scene,
            integrator: built.integrator.as_ref(),
        };
        let progress = progress_bar(method, max_time);
        let mut on_checkpoint = |c: &Checkpoint| {
            progress.set_position((c.seconds * 1e3) as u64);
            progress.set_message(format!("{} spp, MSE {:.1}", c.spp, c.mse8));
        };
        let result = pool.install(|| {
            converge(
                camera,
                &radiance,
                &reference,
                &plan,
                &cancel,
                &mut on_checkpoint,
            )
        })?;
        progress.finish_and_clear();
        if result.cancelled {
            bail!("interrupted while measuring '{method}': nothing written");
        }
        let curve = Curve {
            name: method.clone(),
            preprocessing: Some(plan.start_seconds),
            facts: built.facts,
            source: "measured".to_string(),
            checkpoints: result.checkpoints,
        };
        eprintln!("{}", summary(&curve, &args.mse8));
        curves.push(curve);
    }
    curves.extend(added);

    std::fs::create_dir_all(&out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    let title = format!(
        "{} ({}x{})",
        scene_stem(&args.scene),
        image_size.0,
        image_size.1
    );
    let series: Vec<Series> = curves
        .iter()
        .map(|c| Series {
            name: &c.name,
            checkpoints: &c.checkpoints,
        })
        .collect();
    let plot = Chart {
        title: &title,
        series: &series,
        thresholds: &args.mse8,
    };
    let json = Record {
        args: &args,
        size: image_size,
        seed,
        threads: pool.current_num_threads(),
        accel: loaded.scene.accel_backend().name(),
        curves: &curves,
    }
    .to_json();
    let files = [
        ("convergence.csv", csv(&curves).into_bytes()),
        ("convergence.svg", chart::svg(&plot)?.into_bytes()),
        ("convergence.png", chart::png(&plot)?),
        (
            "bench.json",
            (serde_json::to_string_pretty(&json)? + "\n").into_bytes(),
        ),
    ];
    for (name, bytes) in &files {
        write_atomic(&out.join(name), bytes)?;
    }
    print_line(&table(&title, &curves, &args.mse8))?;
    eprintln!("{}: convergence.csv, .svg, .png, bench.json", out.display());
    Ok(())
}

/// Checks everything that can be checked before loading the scene.
fn check_args(args: &Args) -> anyhow::Result<()> {
    args.skeleton.validate()?;
    if args.mse8.is_empty() {
        bail!("--mse8 needs at least one threshold");
    }
    if let Some(t) = args.mse8.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        bail!("--mse8: thresholds must be positive numbers, found {t}");
    }
    if !(args.max_time.is_finite() && args.max_time > 0.0) {
        bail!("--max-time must be a positive number of seconds");
    }
    if args.methods.is_empty() {
        bail!("--methods needs at least one method");
    }
    for (i, m) in args.methods.iter().enumerate() {
        methods::check(m).context("--methods")?;
        if args.methods[..i].contains(m) {
            bail!("--methods: '{m}' is listed twice");
        }
    }
    if args.threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    Ok(())
}

/// The output folder may be new, but its parent must exist.
fn check_out_dir(out: &Path) -> anyhow::Result<()> {
    if out.is_dir() {
        return Ok(());
    }
    if out.exists() {
        bail!("--out {}: exists and is not a folder", out.display());
    }
    crate::output::check_output_dir(out)
}

fn thread_pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n);
    }
    pool.build().context("cannot start the worker threads")
}

fn progress_bar(method: &str, max_time: Duration) -> ProgressBar {
    let bar = ProgressBar::new(max_time.as_millis() as u64);
    let template = format!("{method}: {{bar:40}} {{msg}}, {{elapsed}}");
    if let Ok(style) = ProgressStyle::with_template(&template) {
        bar.set_style(style);
    }
    bar
}

/// Where a curve reaches `threshold`, or where it ended without reaching it.
enum Outcome<'a> {
    Reached(&'a Checkpoint),
    NotBy(&'a Checkpoint),
    Empty,
}

fn outcome(curve: &Curve, threshold: f64) -> Outcome<'_> {
    match (
        first_reaching(&curve.checkpoints, threshold),
        curve.checkpoints.last(),
    ) {
        (Some(c), _) => Outcome::Reached(c),
        (None, Some(last)) => Outcome::NotBy(last),
        (None, None) => Outcome::Empty,
    }
}

/// How many times faster than the base the method reached the threshold; a bound when
/// one of them did not reach it in its time.
fn speed_up(base: &Outcome, method: &Outcome) -> String {
    match (base, method) {
        (Outcome::Reached(b), Outcome::Reached(m)) => format!("{:.2}", b.seconds / m.seconds),
        (Outcome::Reached(b), Outcome::NotBy(m)) => format!("< {:.2}", b.seconds / m.seconds),
        (Outcome::NotBy(b), Outcome::Reached(m)) => format!("> {:.2}", b.seconds / m.seconds),
        _ => "—".to_string(),
    }
}

/// The table of the paper's Fig. 7, in Markdown: per method, the time (and samples per
/// pixel) to reach each threshold and the speed-up over the first method.
fn table(title: &str, curves: &[Curve], thresholds: &[f64]) -> String {
    let mut text = format!("{title}\n\n| method | preprocessing s |");
    for t in thresholds {
        let _ = write!(text, " MSE {t}: s | spp | speed-up |");
    }
    text += "\n|---|---|";
    text += &"---|---|---|".repeat(thresholds.len());
    for curve in curves {
        let pre = curve
            .preprocessing
            .map_or("—".to_string(), |s| format!("{s:.3}"));
        let _ = write!(text, "\n| {} | {pre} |", curve.name);
        for &t in thresholds {
            let (base, this) = (outcome(&curves[0], t), outcome(curve, t));
            let (secs, spp) = match this {
                Outcome::Reached(c) => (format!("{:.3}", c.seconds), c.spp.to_string()),
                Outcome::NotBy(c) => (format!("> {:.3}", c.seconds), format!("> {}", c.spp)),
                Outcome::Empty => ("—".to_string(), "—".to_string()),
            };
            let _ = write!(text, " {secs} | {spp} | {} |", speed_up(&base, &this));
        }
    }
    text
}

/// A curve's one-line summary for standard error.
fn summary(curve: &Curve, thresholds: &[f64]) -> String {
    let mut line = format!("{}:", curve.name);
    for &t in thresholds {
        let _ = match outcome(curve, t) {
            Outcome::Reached(c) => write!(line, " MSE {t} at {:.2} s ({} spp);", c.seconds, c.spp),
            _ => write!(line, " MSE {t} not reached;"),
        };
    }
    if let Some(last) = curve.checkpoints.last() {
        let _ = write!(
            line,
            " stopped at {:.2} s, {} spp, MSE {:.2}",
            last.seconds, last.spp, last.mse8
        );
    }
    line
}

/// Every checkpoint of every curve, one row each (numbers in full precision).
fn csv(curves: &[Curve]) -> String {
    let mut text = format!("{CSV_HEADER}\n");
    for curve in curves {
        for c in &curve.checkpoints {
            let _ = writeln!(
                text,
                "{},{},{},{},{}",
                curve.name, c.seconds, c.spp, c.mse8, c.relmse
            );
        }
    }
    text
}

/// Reads curves in the CSV format of [`csv`], one per method, rows in file order.
fn read_csv(path: &Path) -> anyhow::Result<Vec<Curve>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, header)) if header.trim() == CSV_HEADER => {}
        _ => bail!("{}:1: expected the header '{CSV_HEADER}'", path.display()),
    }
    let mut curves: Vec<Curve> = Vec::new();
    for (i, line) in lines.filter(|(_, l)| !l.trim().is_empty()) {
        let at = format!("{}:{}", path.display(), i + 1);
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let [name, seconds, spp, mse8, relmse] = fields[..] else {
            bail!(
                "{at}: expected 5 fields ({CSV_HEADER}), found {}",
                fields.len()
            );
        };
        let number = |field: &str, value: &str| -> anyhow::Result<f64> {
            match value.parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
                _ => bail!("{at}: {field}: expected a non-negative number, found '{value}'"),
            }
        };
        let checkpoint = Checkpoint {
            seconds: number("seconds", seconds)?,
            spp: spp
                .parse()
                .with_context(|| format!("{at}: spp: expected a whole number, found '{spp}'"))?,
            mse8: number("mse8", mse8)?,
            relmse: number("relmse", relmse)?,
        };
        match curves.iter_mut().find(|c| c.name == name) {
            Some(curve) => curve.checkpoints.push(checkpoint),
            None => curves.push(Curve {
                name: name.to_string(),
                preprocessing: None,
                facts: serde_json::Map::new(),
                source: path.display().to_string(),
                checkpoints: vec![checkpoint],
            }),
        }
    }
    if curves.is_empty() {
        bail!("{}: no checkpoints", path.display());
    }
    Ok(curves)
}

/// What `bench.json` records: the settings and, per method, its preprocessing and where it
/// reached each threshold.
struct Record<'a> {
    args: &'a Args,
    size: (u32, u32),
    seed: u64,
    threads: usize,
    accel: &'static str,
    curves: &'a [Curve],
}

impl Record<'_> {
    fn to_json(&self) -> serde_json::Value {
        let point = |c: &Checkpoint| serde_json::json!({"seconds": c.seconds, "spp": c.spp, "mse8": c.mse8});
        let methods: Vec<_> = self
            .curves
            .iter()
            .map(|curve| {
                let reached: Vec<_> = self
                    .args
                    .mse8
                    .iter()
                    .map(|&t| match outcome(curve, t) {
                        Outcome::Reached(c) => point(c),
                        _ => serde_json::Value::Null,
                    })
                    .collect();
                serde_json::json!({
                    "name": curve.name,
                    "source": curve.source,
                    "preprocessing_s": curve.preprocessing,
                    "facts": curve.facts,
                    "reached": reached,
                    "last": curve.checkpoints.last().map(point),
                })
            })
            .collect();
        serde_json::json!({
            "scene": self.args.scene,
            "defines": self.args.define.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>(),
            "reference": self.args.reference.display().to_string(),
            "resolution": [self.size.0, self.size.1],
            "mse8_thresholds": self.args.mse8,
            "max_time_s": self.args.max_time,
            "seed": self.seed,
            "sampler": "independent",
            "threads": self.threads,
            "accel": self.accel,
            "skeltrace": env!("CARGO_PKG_VERSION"),
            "methods": methods,
        })
    }
}

/// Writes `bytes` to `path` through a temporary name beside it.
fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes)
        .and_then(|()| std::fs::rename(&tmp, path))
        .with_context(|| format!("cannot write {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(name: &str, points: &[(f64, u32, f64)]) -> Curve {
        Curve {
            name: name.to_string(),
            preprocessing: Some(0.0),
            facts: serde_json::Map::new(),
            source: "measured".to_string(),
            checkpoints: points
                .iter()
                .map(|&(seconds, spp, mse8)| Checkpoint {
                    seconds,
                    spp,
                    mse8,
                    relmse: mse8 / 1e3,
                })
                .collect(),
        }
    }

    /// Speed-ups are base time over method time, bounds when one side did not get there.
    #[test]
    fn the_table_gives_times_and_speed_ups_or_their_bounds() {
        let curves = [
            curve("none", &[(1.0, 1, 300.0), (4.0, 4, 90.0), (10.0, 10, 50.0)]),
            curve("fast", &[(0.5, 1, 150.0), (1.0, 2, 80.0), (2.0, 4, 39.0)]),
        ];
        let text = table("t", &curves, &[100.0, 40.0]);
        let rows: Vec<&str> = text.lines().filter(|l| l.starts_with("| ")).collect();
        assert_eq!(rows.len(), 3, "{text}");
        assert_eq!(
            rows[1],
            "| none | 0.000 | 4.000 | 4 | 1.00 | > 10.000 | > 10 | — |"
        );
        assert_eq!(
            rows[2],
            "| fast | 0.000 | 1.000 | 2 | 4.00 | 2.000 | 4 | > 5.00 |"
        );
    }

    #[test]
    fn csv_round_trips_through_add() {
        let curves = [
            curve("a", &[(0.25, 1, 300.5), (1.0 / 3.0, 2, 90.0)]),
            curve("b", &[(7.0, 3, 1e-3)]),
        ];
        let dir = std::env::temp_dir().join(format!("skeltrace-bench-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.csv");
        std::fs::write(&path, csv(&curves)).unwrap();
        let back = read_csv(&path).unwrap();
        assert_eq!(back.len(), 2);
        for (a, b) in curves.iter().zip(&back) {
            assert_eq!((&a.name, &a.checkpoints), (&b.name, &b.checkpoints));
        }
        for (bad, expected) in [
            ("method,seconds\n", ":1: expected the header"),
            (
                "method,seconds,spp,mse8,relmse\na,1,2,3\n",
                ":2: expected 5 fields",
            ),
            (
                "method,seconds,spp,mse8,relmse\na,1,2,x,0\n",
                ":2: mse8: expected",
            ),
            (
                "method,seconds,spp,mse8,relmse\n\na,1,-2,3,0\n",
                ":3: spp: expected",
            ),
            ("method,seconds,spp,mse8,relmse\n", "no checkpoints"),
        ] {
            std::fs::write(&path, bad).unwrap();
            let msg = format!("{:#}", read_csv(&path).err().unwrap());
            assert!(msg.contains(expected) && msg.contains("c.csv"), "{msg}");
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
