//! `parallax calib …` (not implemented yet).

#[derive(clap::Subcommand)]
pub enum CalibCommand {
    /// Print focal length, baseline, principal points, size, distortion model.
    Show(ShowArgs),
}

#[derive(clap::Args)]
pub struct ShowArgs {}

pub fn run(_command: CalibCommand) -> anyhow::Result<()> {
    anyhow::bail!("`parallax calib show` is not implemented yet")
}
