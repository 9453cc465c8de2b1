//! `skeltrace skeletonize`.

/// Arguments of `skeltrace skeletonize`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `skeltrace skeletonize`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("'skeletonize' is being built")
}
