//! `parallax distributed` (not implemented yet).

/// Arguments of `parallax distributed`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax distributed` is not implemented yet")
}
