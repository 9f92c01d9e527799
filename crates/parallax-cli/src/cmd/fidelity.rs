//! `parallax fidelity` (not implemented yet).

/// Arguments of `parallax fidelity`.
#[derive(clap::Args)]
pub struct Args {}

pub fn run(_args: Args) -> anyhow::Result<()> {
    anyhow::bail!("`parallax fidelity` is not implemented yet")
}
