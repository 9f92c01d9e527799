//! `parallax rectify`: rectifies a raw pair from its calibration and writes
//! `DIR/left.png`, `DIR/right.png` and `DIR/calib.txt` (Middlebury 2014 format of the
//! rectified pair); `--maps` also writes the remap tables as PFM.

use std::path::PathBuf;

use anyhow::Context;
use parallax_image::{save_gray_png, write_pfm};
use parallax_stereo::calib::geometry_to_middlebury;
use parallax_stereo::Rectifier;

use crate::args::pair::PairArgs;
use crate::args::preprocess::AlphaArgs;

/// Arguments of `parallax rectify`.
#[derive(clap::Args)]
#[command(mut_arg("calib", |a| a.required(true).help(crate::args::pair::REQUIRED_CALIB_HELP)))]
pub struct Args {
    // The raw pair and its calibration (--calib required).
    #[command(flatten)]
    pub pair: PairArgs,
    #[command(flatten)]
    pub rectification: AlphaArgs,
    /// Also write the remap tables (left_map_x.pfm, left_map_y.pfm, right_map_*.pfm:
    /// raw-image coordinates sampled by each rectified pixel, inf = none).
    #[arg(long)]
    pub maps: bool,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let calib = args
        .pair
        .required_calibration("rectifying needs the calibration")?;
    let pair = args.pair.load(Some(&calib), 1)?;
    let calib = pair.calibration.as_ref().unwrap_or(&calib);
    let rectifier = Rectifier::new(calib, args.rectification.alpha)?;
    let out = rectifier.rectify(&pair.left, &pair.right)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    save_gray_png(args.out.join("left.png"), &out.left)?;
    save_gray_png(args.out.join("right.png"), &out.right)?;
    let g = rectifier.geometry();
    let calib_path = args.out.join("calib.txt");
    crate::out::write_file(&calib_path, geometry_to_middlebury(&g).as_bytes())?;
    if args.maps {
        if let Some((l, r)) = rectifier.maps() {
            for (name, map) in [
                ("left_map_x", &l.map_x),
                ("left_map_y", &l.map_y),
                ("right_map_x", &r.map_x),
                ("right_map_y", &r.map_y),
            ] {
                write_pfm(args.out.join(format!("{name}.pfm")), map)?;
            }
        }
    }
    outln!(
        "rectified {}x{}: f {:.3} px, cx {:.3} px, cy {:.3} px, baseline {:.4} m -> {}",
        g.width,
        g.height,
        g.f_px,
        g.cx_px,
        g.cy_px,
        g.baseline_m,
        args.out.display()
    );
    Ok(())
}
