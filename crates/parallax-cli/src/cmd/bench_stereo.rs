//! `parallax bench stereo` (not implemented yet).

/// Arguments of `parallax bench stereo`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax bench stereo` is not implemented yet")
}
