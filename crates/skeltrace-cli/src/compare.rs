//! `skeltrace compare`: error metrics of an image against a reference.

use crate::output::print_line;
use anyhow::bail;
use skeltrace_render::image_io::{read_rgb, RgbImage};
use skeltrace_render::metrics;
use std::path::{Path, PathBuf};

/// Arguments of `skeltrace compare`.
#[derive(clap::Args)]
pub struct Args {
    /// The image to evaluate (EXR, HDR, PNG, JPEG).
    image: PathBuf,
    /// The reference image, of the same size.
    reference: PathBuf,
}

/// Runs `skeltrace compare`: prints `mse`, `relmse` and `srgb8_mse` (the paper's metric,
/// NOTES §8), one `name value` line each.
pub fn run(args: Args) -> anyhow::Result<()> {
    let image = read(&args.image)?;
    let reference = read(&args.reference)?;
    if (image.width, image.height) != (reference.width, reference.height) {
        bail!(
            "images differ in size: {} is {}x{}, {} is {}x{}",
            args.image.display(),
            image.width,
            image.height,
            args.reference.display(),
            reference.width,
            reference.height
        );
    }
    let (a, b) = (&image.data, &reference.data);
    print_line(&format!("mse {:.9e}", metrics::mse(a, b)?))?;
    print_line(&format!("relmse {:.9e}", metrics::rel_mse(a, b)?))?;
    print_line(&format!("srgb8_mse {:.6}", metrics::srgb8_mse(a, b)?))?;
    Ok(())
}

fn read(path: &Path) -> anyhow::Result<RgbImage> {
    // The error names the file already.
    Ok(read_rgb(path)?)
}
