//! `skeltrace render`.

/// Arguments of `skeltrace render`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `skeltrace render`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("'render' is being built")
}
