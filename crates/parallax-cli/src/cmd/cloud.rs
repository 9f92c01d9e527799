//! `parallax cloud` (not implemented yet).

/// Arguments of `parallax cloud`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax cloud` is not implemented yet")
}
