//! `skeltrace render`: render a Mitsuba 3 scene (or a bare OBJ, or a built-in scene).

use crate::guiding::GuidingArgs;
use crate::output::{check_output_dir, extension, warn};
use anyhow::{bail, Context};
use indicatif::{ProgressBar, ProgressStyle};
use skeltrace_guide::methods;
use skeltrace_io::{mem_available, Bytes};
use skeltrace_render::accel::AccelBackend;
use skeltrace_render::image_io::{write_exr, write_png, RgbImage};
use skeltrace_render::job::{load, settle_budget, Loaded};
use skeltrace_render::render::{
    peak_memory_estimate, render, PassReport, RenderBudget, RenderSettings, Rendered, SceneRadiance,
};
use skeltrace_render::scene::SceneOptions;
use skeltrace_render::sensors::Camera;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Arguments of `skeltrace render`.
#[derive(clap::Args)]
pub struct Args {
    /// A Mitsuba 3 scene file (.xml), a bare .obj, or a built-in scene (cornell, corridor).
    scene: String,
    /// Output image; the format follows the extension (.exr linear, .png 8-bit sRGB).
    /// Default: `<scene-stem>.exr` in the current directory.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per pixel (default: the scene's `<sampler>` sample_count).
    #[arg(long, conflicts_with = "time")]
    spp: Option<u32>,
    /// Render for this many seconds instead (whole passes of one sample per pixel).
    #[arg(long)]
    time: Option<f64>,
    /// Set a scene `<default>`, as Mitsuba's `-D name=value`; an unused name is an error.
    #[arg(short = 'D', value_name = "NAME=VALUE", value_parser = parse_define)]
    define: Vec<(String, String)>,
    /// Seed of the sample streams (default: the scene's sampler seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Also write `OUT-<spp>.exr` every K samples per pixel (for convergence curves).
    #[arg(long, value_name = "K")]
    checkpoint_every: Option<u32>,
    /// Exposure in stops applied to PNG output.
    #[arg(long, default_value_t = 0.0)]
    exposure: f32,
    /// Replace unsupported plugins and ignore unknown properties, with a warning, instead of
    /// failing.
    #[arg(long)]
    lenient: bool,
    /// Acceleration structure: wide (skeltrace's own SIMD BVH, the default), obvhs, or embree
    /// in builds with the `embree` feature.
    #[arg(long, value_name = "BACKEND")]
    accel: Option<AccelBackend>,
    #[command(flatten)]
    guiding: GuidingArgs,
    /// Also write OUT.png: the render, tonemapped as its PNG, with the skeleton guide's edges
    /// and importance directions drawn over it (hidden parts thin and faint). Needs
    /// `--guiding skeleton`.
    #[arg(long, value_name = "OUT.png")]
    overlay: Option<PathBuf>,
}

pub(crate) fn parse_define(s: &str) -> Result<(String, String), String> {
    match s.split_once('=') {
        Some((name, value)) if !name.is_empty() => Ok((name.to_string(), value.to_string())),
        _ => Err(format!("expected NAME=VALUE, found '{s}'")),
    }
}

/// The output formats, by extension.
#[derive(Clone, Copy, PartialEq)]
enum Format {
    Exr,
    Png,
}

fn output_format(path: &Path) -> anyhow::Result<Format> {
    match extension(path).as_deref() {
        Some("exr") => Ok(Format::Exr),
        Some("png") => Ok(Format::Png),
        _ => bail!("{}: output must end in .exr or .png", path.display()),
    }
}

/// Runs `skeltrace render`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}.exr", scene_stem(&args.scene))));
    let format = output_format(&output)?;
    check_output_dir(&output)?;
    if args.checkpoint_every == Some(0) {
        bail!("--checkpoint-every must be at least 1");
    }
    args.guiding.skeleton.validate()?;
    if let Some(overlay) = &args.overlay {
        check_overlay(overlay, &args.guiding)?;
    }
    let budget = match (args.time, args.spp) {
        (Some(t), _) if !(t.is_finite() && t > 0.0) => {
            bail!("--time must be a positive number of seconds")
        }
        (Some(t), _) => Some(RenderBudget::Time(Duration::from_secs_f64(t))),
        (None, Some(0)) => bail!("--spp must be at least 1"),
        (None, Some(n)) => Some(RenderBudget::Spp(n)),
        (None, None) => None,
    };
    let options = SceneOptions {
        lenient: args.lenient,
        accel: args.accel,
    };
    let loaded = load(&args.scene, &args.define, options)?;
    loaded.scene.warnings.iter().for_each(warn);
    loaded.camera_warnings.iter().for_each(warn);
    let camera = loaded.camera;
    let kind = camera.sampler.kind;
    let requested = budget.unwrap_or(RenderBudget::Spp(camera.sampler.sample_count));
    let budget = settle_budget(requested, kind, warn).map_err(anyhow::Error::msg)?;
    let mut settings = RenderSettings::new(budget);
    settings.seed = args.seed.unwrap_or(camera.sampler.seed);
    let crop = camera.film.crop;
    let pixels = u64::from(crop.width) * u64::from(crop.height);
    settings.spp_per_pass = settings.pass_size(pixels, args.checkpoint_every);
    check_memory(&args.scene, &camera, &settings)?;

    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = args.threads {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        pool = pool.num_threads(n);
    }
    let pool = pool.build().context("cannot start the worker threads")?;

    let cancel = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&cancel);
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("cannot install the Ctrl-C handler")?;

    let progress = progress_bar(budget);
    let mut checkpoint_error = None;
    let mut on_pass = |report: &PassReport| {
        progress.set_position(match budget {
            RenderBudget::Spp(_) => u64::from(report.spp),
            RenderBudget::Time(_) => report.elapsed.as_millis() as u64,
        });
        progress.set_message(format!("{} spp", report.spp));
        match args.checkpoint_every {
            Some(k) if report.spp.is_multiple_of(k) => {
                let path = checkpoint_path(&output, report.spp);
                match write_exr(&path, &report.film.develop()) {
                    Ok(()) => ControlFlow::Continue(()),
                    Err(e) => {
                        checkpoint_error = Some(e);
                        ControlFlow::Break(())
                    }
                }
            }
            _ => ControlFlow::Continue(()),
        }
    };
    // The guide's preprocessing counts in a time budget (and in the sidecar's time).
    let (method, options) = (args.guiding.method(), args.guiding.skeleton.options());
    let prepared =
        pool.install(|| methods::build(method, &loaded.scene, &camera, &loaded.path, &options))?;
    prepared.warnings.iter().for_each(warn);
    if let RenderBudget::Time(t) = &mut settings.budget {
        *t = t.saturating_sub(prepared.seconds);
    }
    let radiance = SceneRadiance {
        scene: &loaded.scene,
        integrator: prepared.integrator.as_ref(),
    };
    let rendered = pool.install(|| render(&camera, &radiance, &settings, &cancel, &mut on_pass));
    progress.finish_and_clear();
    if let Some(e) = checkpoint_error {
        return Err(e).context("cannot write a checkpoint");
    }
    if rendered.spp == 0 {
        bail!("interrupted before the first pass: no image written");
    }
    let image = rendered.film.develop();
    write_image(&output, format, &image, args.exposure)?;
    if let Some(path) = &args.overlay {
        write_overlay(
            path,
            &prepared,
            &loaded.scene,
            &camera,
            &image,
            args.exposure,
        )?;
    }
    let sidecar = Sidecar {
        args: &args,
        loaded: &loaded,
        rendered: &rendered,
        seed: settings.seed,
        sampler: settings.sampling(kind).kind().name(),
        requested_spp: match requested {
            RenderBudget::Spp(n) if budget != requested => Some(n),
            _ => None,
        },
        threads: pool.current_num_threads(),
        guiding: &prepared.facts,
        preprocessing: prepared.seconds.as_secs_f64(),
    };
    write_sidecar(&sidecar_path(&output), &sidecar.to_json())?;
    let secs = (rendered.elapsed + prepared.seconds).as_secs_f64();
    eprintln!(
        "{}: {}x{}, {} spp in {secs:.2} s{}",
        output.display(),
        image.width,
        image.height,
        rendered.spp,
        if rendered.cancelled {
            " (interrupted)"
        } else {
            ""
        }
    );
    if rendered.cancelled {
        std::process::exit(130);
    }
    Ok(())
}

/// `--overlay` must name a PNG in an existing directory, and have a skeleton to draw.
fn check_overlay(path: &Path, guiding: &GuidingArgs) -> anyhow::Result<()> {
    if extension(path).as_deref() != Some("png") {
        bail!("{}: --overlay must end in .png", path.display());
    }
    check_output_dir(path)?;
    if guiding.method() != "skeleton" {
        bail!("--overlay draws the skeleton guide over the render: it needs --guiding skeleton");
    }
    Ok(())
}

/// Writes the overlay of [`crate::guide_pictures::overlay`] to `path`, or warns that there
/// is none when guiding fell back to plain path tracing.
fn write_overlay(
    path: &Path,
    prepared: &methods::Built,
    scene: &skeltrace_render::scene::Scene,
    camera: &Camera,
    image: &RgbImage,
    exposure: f32,
) -> anyhow::Result<()> {
    let Some(guide) = &prepared.guide else {
        warn(format_args!(
            "no overlay written to {}: the render fell back to plain path tracing, there is no \
             skeleton to draw",
            path.display()
        ));
        return Ok(());
    };
    let picture = crate::guide_pictures::overlay(guide, scene, camera, image, exposure)?;
    crate::output::write_atomically(path, |out| picture.write_png(out))
}

/// Refuses a render whose image buffers would not fit in the available memory, before they
/// are allocated (an allocation failure would abort the process).
fn check_memory(scene: &str, camera: &Camera, settings: &RenderSettings) -> anyhow::Result<()> {
    let needed = peak_memory_estimate(camera, settings);
    let (width, height) = camera.film.image_size();
    match mem_available() {
        Some(available) if needed > available => bail!(
            "{scene}: a {width}×{height} image needs about {} to render, but only {} is \
             available (MemAvailable in /proc/meminfo)",
            Bytes(needed),
            Bytes(available)
        ),
        _ => Ok(()),
    }
}

/// The stem of the default output name: the file's stem, or the built-in scene's name.
pub(crate) fn scene_stem(scene: &str) -> String {
    let path = Path::new(scene);
    let stem = path
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("render");
    // `cornell-box/scene.xml` is better named after its folder.
    if stem == "scene" {
        if let Some(dir) = path
            .parent()
            .and_then(|p| p.file_name())
            .and_then(|s| s.to_str())
        {
            return dir.to_string();
        }
    }
    stem.to_string()
}

fn progress_bar(budget: RenderBudget) -> ProgressBar {
    let (len, template) = match budget {
        RenderBudget::Spp(n) => (
            u64::from(n),
            "{bar:40} {pos}/{len} spp, {elapsed} (eta {eta})",
        ),
        RenderBudget::Time(t) => (t.as_millis() as u64, "{bar:40} {msg}, {elapsed}"),
    };
    let bar = ProgressBar::new(len);
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar
}

/// `out.exr` -> `out-<spp>.exr` beside it.
fn checkpoint_path(output: &Path, spp: u32) -> PathBuf {
    let stem = output
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("render");
    output.with_file_name(format!("{stem}-{spp}.exr"))
}

/// `out.exr` -> `out.json` beside it.
fn sidecar_path(output: &Path) -> PathBuf {
    output.with_extension("json")
}

fn write_image(path: &Path, format: Format, image: &RgbImage, exposure: f32) -> anyhow::Result<()> {
    match format {
        Format::Exr => write_exr(path, image),
        Format::Png => write_png(path, image, exposure),
    }
    .context("cannot write the image")
}

/// What the sidecar JSON records about a render.
struct Sidecar<'a> {
    args: &'a Args,
    loaded: &'a Loaded,
    rendered: &'a Rendered,
    seed: u64,
    /// The sampler the samples came from (`independent` for a timed stratified render).
    sampler: &'static str,
    /// The samples per pixel asked for, when the sampler rounded them up.
    requested_spp: Option<u32>,
    threads: usize,
    /// The direction strategy and what its preprocessing found.
    guiding: &'a serde_json::Map<String, serde_json::Value>,
    /// Seconds of preprocessing before the first pass (inside `time`).
    preprocessing: f64,
}

impl Sidecar<'_> {
    fn to_json(&self) -> serde_json::Value {
        let film = self.loaded.camera.film;
        let mut json = serde_json::json!({
            "scene": self.args.scene,
            "defines": self.args.define.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>(),
            "spp": self.rendered.spp,
            "time": self.rendered.elapsed.as_secs_f64() + self.preprocessing,
            "preprocessing_time": self.preprocessing,
            "guiding": self.guiding,
            "interrupted": self.rendered.cancelled,
            "seed": self.seed,
            "resolution": [film.width, film.height],
            // The part of the frame the image shows (the full frame without a crop window).
            "crop": {
                "offset_x": film.crop.x0,
                "offset_y": film.crop.y0,
                "width": film.crop.width,
                "height": film.crop.height,
            },
            "sample_border": film.sample_border,
            "integrator": self.loaded.integrator_name,
            "max_depth": self.loaded.max_depth,
            "threads": self.threads,
            "accel": self.loaded.scene.accel_backend().name(),
            "skeltrace": env!("CARGO_PKG_VERSION"),
            "sampler": self.sampler,
        });
        if let Some(n) = self.requested_spp {
            json["requested_spp"] = n.into();
        }
        json
    }
}

/// Writes `json` to `path` through a temporary file in the same directory.
fn write_sidecar(path: &Path, json: &serde_json::Value) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(json)? + "\n";
    crate::output::write_atomically(path, |out| out.write_all(text.as_bytes()))
}
