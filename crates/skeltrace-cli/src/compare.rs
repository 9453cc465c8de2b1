//! `skeltrace compare`.

/// Arguments of `skeltrace compare`.
#[derive(clap::Args)]
pub struct Args {}

/// Runs `skeltrace compare`.
pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("'compare' is being built")
}
