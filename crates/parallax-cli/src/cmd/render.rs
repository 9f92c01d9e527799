//! `parallax render` (not implemented yet).

/// Arguments of `parallax render`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax render` is not implemented yet")
}
