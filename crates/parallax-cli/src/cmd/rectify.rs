//! `parallax rectify` (not implemented yet).

/// Arguments of `parallax rectify`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax rectify` is not implemented yet")
}
