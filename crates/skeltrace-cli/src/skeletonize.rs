//! `skeltrace skeletonize INPUT -o OUTPUT`: the curvilinear skeleton of a volume (Alg. 2).
//!
//! Reads the volume (a file, or `builtin:NAME[:SIZE]` for a generated shape), runs the
//! pipeline, writes the skeleton in the format of OUTPUT's extension and prints a one-line
//! summary. Nothing is written when anything fails.

use crate::output::{check_output_dir, print_line};
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use skeltrace_io::{Dtype, Order, RawSpec, ReadOptions, SkeletonFormat, SkeletonRecord};
use skeltrace_skel::graph::SkeletonGraph;
use skeltrace_skel::{shapes, Progress, Skeleton, SkeletonOptions, Variant, Volume};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Size of a `builtin:NAME` shape when none is given.
const DEFAULT_BUILTIN_SIZE: usize = 64;

/// Runs longer than this show a progress bar on stderr.
const PROGRESS_DELAY: Duration = Duration::from_secs(1);

/// Arguments of `skeltrace skeletonize`.
#[derive(clap::Args)]
pub struct Args {
    /// Input volume: .npy, .vol (DGtal), .pgm (PINK 3D), .nrrd, .nii/.nii.gz (NIfTI-1),
    /// .tif/.tiff (a multi-page stack), raw data with --shape and --dtype, or
    /// builtin:NAME or builtin:NAME:SIZE for a generated shape.
    input: String,
    /// Output skeleton: .json, .obj, .ply, .vtk, .swc, .npy (voxels) or .png (a picture).
    #[arg(short, long)]
    output: PathBuf,
    /// Form of Alg. 2: pruned (one-pass without its spurs), one-pass (the authors' code) or
    /// paper (as printed).
    #[arg(long, default_value_t = Variant::default())]
    variant: Variant,
    /// Object voxels are those strictly above T (default: non-zero).
    #[arg(long, value_name = "T")]
    threshold: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    threads: Option<u16>,
    /// Shape of raw input data.
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_shape, requires = "dtype")]
    shape: Option<[usize; 3]>,
    /// Element type of raw input data: u1, i2, <u2, >f4, uint16, float32, bool, ...
    #[arg(long, value_name = "D", requires = "shape")]
    dtype: Option<Dtype>,
    /// Storage order of raw input data: x-fastest (default) or z-fastest.
    #[arg(long, requires = "shape")]
    order: Option<Order>,
    /// Size of a voxel along x, y, z for the output's coordinates (default: what the input
    /// file records, NIfTI, TIFF or NRRD, else 1,1,1).
    #[arg(long, value_name = "SX,SY,SZ", value_parser = parse_spacing)]
    spacing: Option<[f64; 3]>,
    /// Memory the pipeline may use, in bytes (default: MemAvailable).
    #[arg(long, value_name = "BYTES")]
    memory_limit: Option<u64>,
    /// Print nothing on success.
    #[arg(short, long)]
    quiet: bool,
}

/// Runs `skeltrace skeletonize`.
pub fn run(args: Args) -> anyhow::Result<()> {
    // Refuse a bad output before the (possibly long) computation.
    SkeletonFormat::from_path(&args.output)?;
    check_output_dir(&args.output)?;
    let started = Instant::now();
    let memory_limit = args.memory_limit.or_else(skeltrace_io::mem_available);
    let (volume, file_spacing) = load(&args, memory_limit)?;
    let spacing = args.spacing.or(file_spacing).unwrap_or([1.0; 3]);
    let skeleton = skeletonize(&args, &volume, memory_limit)
        .with_context(|| format!("{}: cannot skeletonize", args.input))?;
    let graph = SkeletonGraph::from_complex(&skeleton.complex);
    skeltrace_io::write_skeleton(
        &args.output,
        &SkeletonRecord {
            graph: &graph,
            variant: skeleton.variant.name(),
            components: skeleton.betti.components,
            cycles: skeleton.betti.cycles,
            mean_decenterness: skeleton.mean_decenterness,
            timings: &skeleton.timings,
            spacing,
            volume: Some(&volume),
        },
    )?;
    if !args.quiet {
        print_line(&summary(&graph, &skeleton, started.elapsed(), &args.output))?;
    }
    Ok(())
}

/// `--shape X,Y,Z`.
fn parse_shape(s: &str) -> Result<[usize; 3], String> {
    let dims: Vec<usize> = s
        .split(',')
        .map(|d| d.trim().parse::<usize>().ok().filter(|&n| n > 0))
        .collect::<Option<_>>()
        .ok_or_else(|| format!("{s:?}: expected three positive integers X,Y,Z"))?;
    dims.try_into()
        .map_err(|_| format!("{s:?}: expected three positive integers X,Y,Z"))
}

/// `--spacing SX,SY,SZ`.
fn parse_spacing(s: &str) -> Result<[f64; 3], String> {
    let error = || format!("{s:?}: expected three positive numbers SX,SY,SZ");
    let values: Vec<f64> = s
        .split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && *v > 0.0)
        })
        .collect::<Option<_>>()
        .ok_or_else(error)?;
    values.try_into().map_err(|_| error())
}

/// The input volume, with the spacing its file records: a file through skeltrace-io, or a
/// generated shape.
fn load(args: &Args, memory_limit: Option<u64>) -> anyhow::Result<(Volume, Option<[f64; 3]>)> {
    if let Some(spec) = args.input.strip_prefix("builtin:") {
        if args.shape.is_some() || args.threshold.is_some() {
            bail!(
                "{}: --shape, --dtype and --threshold apply to volume files only",
                args.input
            );
        }
        return Ok((builtin(spec).with_context(|| args.input.clone())?, None));
    }
    let raw = match (args.shape, args.dtype) {
        (Some(shape), Some(dtype)) => Some(RawSpec {
            shape,
            dtype,
            order: args.order,
        }),
        _ => None,
    };
    let options = ReadOptions {
        threshold: args.threshold,
        raw,
        memory_limit,
    };
    let file = skeltrace_io::read_volume_file(&args.input, &options)?;
    Ok((file.volume, file.spacing))
}

/// `NAME[:SIZE]` of a `builtin:` input.
fn builtin(spec: &str) -> anyhow::Result<Volume> {
    let (name, size) = match spec.split_once(':') {
        Some((name, size)) => {
            let size = size
                .parse::<usize>()
                .with_context(|| format!("size {size:?} is not an integer"))?;
            (name, size)
        }
        None => (spec, DEFAULT_BUILTIN_SIZE),
    };
    if !shapes::NAMES.contains(&name) {
        bail!(
            "unknown built-in shape {name:?}; expected one of {}",
            shapes::NAMES.join(", ")
        );
    }
    shapes::by_name(name, size).with_context(|| {
        format!(
            "size {size} is outside {}..={}",
            shapes::MIN_SIZE,
            shapes::MAX_SIZE
        )
    })
}

/// Runs Alg. 2, with a progress bar on stderr that appears once the run passes a second.
fn skeletonize(
    args: &Args,
    volume: &Volume,
    memory_limit: Option<u64>,
) -> Result<Skeleton, skeltrace_skel::Error> {
    let started = Instant::now();
    let bar = ProgressBar::with_draw_target(Some(1000), ProgressDrawTarget::hidden());
    bar.set_style(
        ProgressStyle::with_template("{msg:>14} [{bar:40}] {percent:>3}% {elapsed}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    let report = |p: Progress| {
        if bar.is_hidden() && started.elapsed() > PROGRESS_DELAY {
            bar.set_draw_target(ProgressDrawTarget::stderr());
        }
        bar.set_message(p.stage);
        bar.set_position((p.fraction.clamp(0.0, 1.0) * 1000.0) as u64);
    };
    let options = SkeletonOptions {
        variant: args.variant,
        threads: args.threads.map(usize::from),
        progress: if args.quiet { None } else { Some(&report) },
        memory_limit,
    };
    let result = skeltrace_skel::curvilinear_skeleton(volume, &options);
    bar.finish_and_clear();
    result
}

/// The one-line summary printed on stdout.
fn summary(graph: &SkeletonGraph, skeleton: &Skeleton, elapsed: Duration, output: &Path) -> String {
    format!(
        "{}: {} vertices, {} edges, {} squares, {} components, {} cycles, {} endpoints, \
         {} junctions, {:.2} s ({} variant)",
        output.display(),
        graph.vertices.len(),
        graph.edges.len(),
        graph.squares.len(),
        skeleton.betti.components,
        skeleton.betti.cycles,
        graph.endpoints().len(),
        graph.junctions().len(),
        elapsed.as_secs_f64(),
        skeleton.variant
    )
}
