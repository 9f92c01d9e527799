//! `parallax design` and `parallax sweep` (not implemented yet).

/// Arguments of `parallax design`.
#[derive(clap::Args)]
pub struct DesignArgs {}

/// Arguments of `parallax sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {}

pub fn run_design(_args: DesignArgs) -> anyhow::Result<()> {
    anyhow::bail!("`parallax design` is not implemented yet")
}

pub fn run_sweep(_args: SweepArgs) -> anyhow::Result<()> {
    anyhow::bail!("`parallax sweep` is not implemented yet")
}
