//! `parallax terrain` (not implemented yet).

/// Arguments of `parallax terrain`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax terrain` is not implemented yet")
}
