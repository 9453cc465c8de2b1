//! `skeltrace scene-skeleton`: the skeleton of a scene's void, its light nodes and
//! importance points, in world space, for a look at what the guiding will do.

use crate::guiding::check_voxels;
use crate::output::{check_output_dir, extension, warn};
use crate::render::scene_stem;
use anyhow::{bail, Context};
use skeltrace_guide::methods::build_guide;
use skeltrace_guide::{GuideOptions, SkeletonGuide};
use skeltrace_render::job::load;
use skeltrace_render::scene::SceneOptions;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Arguments of `skeltrace scene-skeleton`.
#[derive(clap::Args)]
pub struct Args {
    /// A Mitsuba 3 scene file (.xml), a bare .obj, or a built-in scene (cornell, corridor).
    scene: String,
    /// Output: .json (graph, light nodes, importance points), .obj (the graph as lines, and
    /// a line from each node to its importance point in a second object), .ply, or .png
    /// (three orthographic views: the skeleton over the void, importance directions, light
    /// nodes).
    /// Default: `<scene-stem>-skeleton.json`.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Set a scene `<default>`, as Mitsuba's `-D name=value`.
    #[arg(short = 'D', value_name = "NAME=VALUE", value_parser = crate::render::parse_define)]
    define: Vec<(String, String)>,
    /// Voxels along the scene's longest side (default: 128, fewer when the grid would
    /// exceed 2^19 voxels).
    #[arg(long, value_name = "N")]
    voxels: Option<usize>,
    /// Build the guide without reading or writing the guide cache (as `render --no-cache`).
    #[arg(long)]
    no_cache: bool,
    /// Replace unsupported plugins with a warning instead of failing.
    #[arg(long)]
    lenient: bool,
}

#[derive(Clone, Copy)]
enum Format {
    Json,
    Obj,
    Ply,
    Png,
}

fn format(path: &Path) -> anyhow::Result<Format> {
    match extension(path).as_deref() {
        Some("json") => Ok(Format::Json),
        Some("obj") => Ok(Format::Obj),
        Some("ply") => Ok(Format::Ply),
        Some("png") => Ok(Format::Png),
        _ => bail!(
            "{}: output must end in .json, .obj, .ply or .png",
            path.display()
        ),
    }
}

/// Runs `skeltrace scene-skeleton`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("{}-skeleton.json", scene_stem(&args.scene))));
    let format = format(&output)?;
    check_output_dir(&output)?;
    check_voxels(args.voxels)?;
    let options = SceneOptions {
        lenient: args.lenient,
        accel: None,
    };
    let loaded = load(&args.scene, &args.define, options)?;
    let guide_options = GuideOptions {
        voxels: args.voxels,
        ..Default::default()
    };
    let sensor = &loaded.camera.sensor;
    let (built, warnings) = build_guide(&loaded.scene, sensor, &guide_options, !args.no_cache);
    warnings.iter().for_each(warn);
    let (guide, _) =
        built.with_context(|| format!("{}: cannot build the skeleton guide", args.scene))?;
    let write = |out: &mut dyn Write| match format {
        Format::Json => write_json(out, &guide),
        Format::Obj => write_obj(out, &guide),
        Format::Ply => write_ply(out, &guide),
        Format::Png => crate::guide_pictures::views(&guide).write_png(out),
    };
    crate::output::write_atomically(&output, write)?;
    let r = &guide.report;
    crate::output::print_line(&format!(
        "{}: {} nodes, {} edges, {} squares, {} light node(s), grid {:?}, {:.2} s",
        output.display(),
        r.nodes,
        r.edges,
        r.squares,
        r.light_nodes.len(),
        r.grid,
        r.seconds()
    ))?;
    Ok(())
}

fn xyz(p: skeltrace_render::math::Vec3) -> [f32; 3] {
    [p.x, p.y, p.z]
}

fn write_json(out: &mut dyn Write, guide: &SkeletonGuide) -> std::io::Result<()> {
    let r = &guide.report;
    let json = serde_json::json!({
        "format": "skeltrace-scene-skeleton",
        "version": 1,
        "grid": { "origin": xyz(guide.grid.origin), "voxel": guide.grid.voxel, "dims": guide.grid.dims },
        "nodes": guide.graph.positions.iter().map(|&p| xyz(p)).collect::<Vec<_>>(),
        "edges": guide.graph.edges().collect::<Vec<_>>(),
        "importance": guide.importance.iter().map(|p| p.map(xyz)).collect::<Vec<_>>(),
        "light_nodes": r.light_nodes.iter().map(|&(e, n)| serde_json::json!({"emitter": e, "node": n})).collect::<Vec<_>>(),
        "squares": r.squares,
        "cycles": r.cycles,
        "timings_s": r.timings.iter().map(|(k, v)| ((*k).to_string(), serde_json::json!(v))).collect::<serde_json::Map<_, _>>(),
    });
    serde_json::to_writer(&mut *out, &json)?;
    writeln!(out)
}

fn write_obj(out: &mut dyn Write, guide: &SkeletonGuide) -> std::io::Result<()> {
    writeln!(
        out,
        "# skeltrace scene-skeleton: the void's skeleton, then each node's importance direction"
    )?;
    writeln!(out, "o skeleton")?;
    for p in &guide.graph.positions {
        writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
    }
    for [a, b] in guide.graph.edges() {
        writeln!(out, "l {} {}", a + 1, b + 1)?;
    }
    writeln!(out, "o importance")?;
    let n = guide.graph.len();
    let mut k = 0;
    for (i, imp) in guide.importance.iter().enumerate() {
        if let Some(p) = imp {
            writeln!(out, "v {} {} {}", p.x, p.y, p.z)?;
            writeln!(out, "l {} {}", i + 1, n + k + 1)?;
            k += 1;
        }
    }
    Ok(())
}

fn write_ply(out: &mut dyn Write, guide: &SkeletonGuide) -> std::io::Result<()> {
    let n = guide.graph.len();
    let edges: Vec<[u32; 2]> = guide.graph.edges().collect();
    writeln!(
        out,
        "ply\nformat ascii 1.0\ncomment skeltrace scene-skeleton"
    )?;
    writeln!(
        out,
        "element vertex {n}\nproperty float x\nproperty float y\nproperty float z"
    )?;
    writeln!(out, "property float imp_x\nproperty float imp_y\nproperty float imp_z\nproperty uchar light_node")?;
    writeln!(
        out,
        "element edge {}\nproperty int vertex1\nproperty int vertex2\nend_header",
        edges.len()
    )?;
    let light: Vec<u32> = guide.report.light_nodes.iter().map(|l| l.1).collect();
    for (i, p) in guide.graph.positions.iter().enumerate() {
        let imp = guide.importance[i].unwrap_or(*p);
        let is_light = u8::from(light.contains(&(i as u32)));
        writeln!(
            out,
            "{} {} {} {} {} {} {is_light}",
            p.x, p.y, p.z, imp.x, imp.y, imp.z
        )?;
    }
    for [a, b] in edges {
        writeln!(out, "{a} {b}")?;
    }
    Ok(())
}
