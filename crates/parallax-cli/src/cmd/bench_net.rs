//! `parallax bench net` (not implemented yet).

/// Arguments of `parallax bench net`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax bench net` is not implemented yet")
}
