//! `parallax demo` (not implemented yet).

/// Arguments of `parallax demo`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax demo` is not implemented yet")
}
