//! `parallax disparity`: rectify (when calibrated) and match a pair; writes PFM (float,
//! `inf` = none) or 16-bit PNG (d·256, 0 = none); `--timings` prints the stage times.

use parallax_matcher::Algorithm;
use std::path::{Path, PathBuf};

use anyhow::Context;
use parallax_image::colour::float_map_picture;
use parallax_image::{save_rgb_png, write_depth_png16_mm, write_disparity_png16, write_pfm};
use parallax_stereo::depth::depth_from_disparity;
use parallax_stereo::{EngineConfig, StageTiming, StereoEngine};

use crate::args::matcher::MatcherArgs;
use crate::args::pair::PairArgs;
use crate::args::preprocess::PreprocessArgs;

/// Arguments of `parallax disparity`.
#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub pair: PairArgs,
    #[command(flatten)]
    pub preprocess: PreprocessArgs,
    #[command(flatten)]
    pub matcher: MatcherArgs,
    /// Output: FILE.pfm (float, inf = none) or FILE.png (16-bit, d*256, 0 = none).
    #[arg(long)]
    pub out: PathBuf,
    /// Print each stage's wall time and CPU cycles.
    #[arg(long)]
    pub timings: bool,
    /// Also write the depth image (needs --calib): FILE.png as ROS 16UC1 (16-bit
    /// millimetres, 0 = none, depths past 65.5 m too) or FILE.pfm as ROS 32FC1 (float
    /// metres, inf = none).
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// Also write a colourised disparity picture for people (PNG: Turbo colours, black =
    /// no match, a colour bar in px and what made it).
    #[arg(long)]
    pub color: Option<PathBuf>,
}

/// Prints a stage table (ms and cycles).
pub fn print_timings(timings: &[StageTiming]) -> anyhow::Result<()> {
    outln!("{:<12} {:>10} {:>14}", "stage", "ms", "cycles");
    for t in timings {
        let cycles = t
            .cycles
            .map(|c| c.to_string())
            .unwrap_or_else(|| "-".into());
        outln!("{:<12} {:>10.3} {:>14}", t.stage, t.wall_ms(), cycles);
    }
    let total: u64 = timings.iter().map(|t| t.wall_ns).sum();
    outln!("{:<12} {:>10.3}", "total", total as f64 / 1e6);
    Ok(())
}

enum OutFormat {
    Pfm,
    Png,
}

fn out_format(path: &Path) -> anyhow::Result<OutFormat> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("pfm") => Ok(OutFormat::Pfm),
        Some("png") => Ok(OutFormat::Png),
        _ => anyhow::bail!(
            "--out {}: expected a .pfm or .png file name",
            path.display()
        ),
    }
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let format = out_format(&args.out)?;
    // the output's folder is made (or refused) before any work
    crate::out::prepare_output_file("--out", &args.out)?;
    let depth_format = match &args.depth {
        Some(path) => {
            anyhow::ensure!(
                !args.pair.calib.is_empty(),
                "--depth needs --calib (depth = focal length x baseline / disparity)"
            );
            let f = out_format(path).map_err(|_| {
                anyhow::anyhow!(
                    "--depth {}: expected FILE.png (16UC1 mm) or FILE.pfm (32FC1 m)",
                    path.display()
                )
            })?;
            crate::out::prepare_output_file("--depth", path)?;
            Some(f)
        }
        None => None,
    };
    if let Some(path) = &args.color {
        anyhow::ensure!(
            matches!(out_format(path), Ok(OutFormat::Png)),
            "--color {}: expected a .png file name",
            path.display()
        );
        crate::out::prepare_output_file("--color", path)?;
    }
    let calib = args.pair.calibration()?;
    let pair = args.pair.load(calib.as_ref(), args.preprocess.decimate)?;
    let config = EngineConfig {
        matcher: args.matcher.params(Algorithm::Sgm),
        alpha: args.preprocess.alpha(),
        cloud: false,
        ..EngineConfig::default()
    };
    let mut engine = StereoEngine::new(config)?;
    let frame = engine.process(&pair)?;
    crate::diagnose::warn_if_calibration_misfits(&pair);
    crate::diagnose::warn_if_sparse(&mut engine, &pair, &frame.disparity);
    match format {
        OutFormat::Pfm => write_pfm(&args.out, &frame.disparity)?,
        OutFormat::Png => write_disparity_png16(&args.out, &frame.disparity)?,
    }
    outln!(
        "disparity {}x{}: {:.1} % valid -> {}",
        frame.disparity.width(),
        frame.disparity.height(),
        100.0 * parallax_stereo::diagnose::valid_fraction(&frame.disparity),
        args.out.display()
    );
    if let (Some(path), Some(depth_format)) = (&args.depth, depth_format) {
        let geometry = frame
            .geometry
            .context("--depth: the calibration gives no rectified geometry")?;
        let depth = depth_from_disparity(&frame.disparity, &geometry);
        match depth_format {
            OutFormat::Pfm => {
                write_pfm(path, &depth)?;
                outln!("depth (32FC1, m, inf = none) -> {}", path.display());
            }
            OutFormat::Png => {
                let beyond = write_depth_png16_mm(path, &depth)?;
                outln!("depth (16UC1, mm, 0 = none) -> {}", path.display());
                if beyond > 0 {
                    eprintln!("warning: {beyond} pixels deeper than 65.535 m are 0 in the 16-bit depth (use .pfm to keep them)");
                }
            }
        }
    }
    if let Some(path) = &args.color {
        let caption = format!(
            "Parallax {} disparity of {}",
            args.matcher.params(Algorithm::Sgm).algorithm.display_name(),
            args.pair.left.display()
        );
        save_rgb_png(
            path,
            &float_map_picture(&frame.disparity, &caption, "px", true),
        )?;
        outln!("colour picture -> {}", path.display());
    }
    if args.timings {
        print_timings(&frame.timings)?;
    }
    Ok(())
}
