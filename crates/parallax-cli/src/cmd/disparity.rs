//! `parallax disparity` (not implemented yet).

/// Arguments of `parallax disparity`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax disparity` is not implemented yet")
}
