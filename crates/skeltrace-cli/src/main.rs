//! `skeltrace`: skeletonize voxel volumes, render Mitsuba 3 scenes.
//!
//! A thin shell over the libraries: each subcommand parses its arguments, calls the library
//! and reports. Errors end the process with a one-line message and a non-zero status.

use clap::{Parser, Subcommand};

mod bench;
mod chart;
mod compare;
mod guide_pictures;
mod guiding;
mod output;
mod render;
mod scene_skeleton;
mod skeletonize;

/// Curvilinear skeletons of voxel volumes, and a path tracer for Mitsuba 3 scenes.
#[derive(Parser)]
#[command(name = "skeltrace", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Compute the parameter-free curvilinear skeleton of a voxel volume.
    Skeletonize(skeletonize::Args),
    /// Render a Mitsuba 3 scene file or a built-in scene.
    Render(render::Args),
    /// Export the skeleton of a scene's void, its light nodes and importance points.
    SceneSkeleton(scene_skeleton::Args),
    /// Compare two images: MSE, relative MSE and the paper's 8-bit sRGB MSE.
    Compare(compare::Args),
    /// Time each rendering method to given 8-bit MSEs against a reference (paper, Fig. 7).
    Bench(bench::Args),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Skeletonize(args) => skeletonize::run(args),
        Command::Render(args) => render::run(args),
        Command::Compare(args) => compare::run(args),
        Command::SceneSkeleton(args) => scene_skeleton::run(args),
        Command::Bench(args) => bench::run(args),
    };
    if let Err(err) = result {
        if output::is_broken_pipe(&err) {
            // The reader of our output has gone (`| head`): nothing left to tell anyone.
            std::process::exit(0);
        }
        eprintln!("skeltrace: error: {err:#}");
        std::process::exit(1);
    }
}
