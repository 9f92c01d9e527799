//! `parallax worker` (not implemented yet).

/// Arguments of `parallax worker`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax worker` is not implemented yet")
}
