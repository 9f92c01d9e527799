//! `parallax fit` (not implemented yet).

/// Arguments of `parallax fit`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax fit` is not implemented yet")
}
