//! `parallax calib show FILE... [--json]`: what a calibration says (focal length,
//! baseline, principal points, size, distortion, rectified or not).

use std::path::PathBuf;

use anyhow::Context;
use parallax_stereo::{load_calibration_with_cameras, StereoCalibration};

#[derive(clap::Subcommand)]
pub enum CalibCommand {
    /// Print focal length, baseline, principal points, size, distortion model.
    Show(ShowArgs),
}

/// Arguments of `parallax calib show`.
#[derive(clap::Args)]
pub struct ShowArgs {
    /// One stereo calibration (OpenCV YAML, Middlebury/ETH3D calib.txt, KITTI calib or
    /// calib_cam_to_cam.txt, Parallax TOML), or two ROS camera_info YAML files (left, right),
    /// given as two arguments or as `LEFT.yaml,RIGHT.yaml` like every `--calib`.
    #[arg(required = true, num_args = 1..=2, value_delimiter = ',')]
    pub files: Vec<PathBuf>,
    /// Print JSON (keys fx_px, fy_px, cx_px, cy_px, baseline_m, width, height, rectified, …).
    #[arg(long)]
    pub json: bool,
    /// Cameras of a KITTI calibration file, LEFT,RIGHT (0,1 grey, the default; 2,3 colour).
    #[arg(long, value_parser = crate::args::pair::parse_cameras)]
    pub cameras: Option<(u8, u8)>,
    /// Describe the calibration for images of this size, WIDTHxHEIGHT (a raw KITTI
    /// cam_to_cam file met by its rectified size is taken as already rectified).
    #[arg(long, value_parser = parse_size)]
    pub image_size: Option<(usize, usize)>,
}

fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("expected WIDTHxHEIGHT such as 1242x375, got '{text}'");
    let (w, h) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if w == 0 || h == 0 {
        return Err(bad());
    }
    Ok((w, h))
}

pub fn run(command: CalibCommand) -> anyhow::Result<()> {
    match command {
        CalibCommand::Show(args) => show(args),
    }
}

/// The JSON description of a calibration (`calib show --json`).
pub fn calibration_json(c: &StereoCalibration) -> serde_json::Value {
    let size = c.image_size;
    serde_json::json!({
        "source": c.source,
        "format": c.format,
        "fx_px": c.left.fx_px(),
        "fy_px": c.left.fy_px(),
        "cx_px": c.left.cx_px(),
        "cy_px": c.left.cy_px(),
        "right_fx_px": c.right.fx_px(),
        "right_fy_px": c.right.fy_px(),
        "right_cx_px": c.right.cx_px(),
        "right_cy_px": c.right.cy_px(),
        "baseline_m": c.baseline_m,
        "width": size.map(|s| s.width),
        "height": size.map(|s| s.height),
        "rectified": c.rectified,
        "distortion_model": c.left.distortion.model.ros_name(),
        "right_distortion_model": c.right.distortion.model.ros_name(),
        "distortion_left": c.left.distortion.coeffs,
        "distortion_right": c.right.distortion.coeffs,
        "has_extrinsics": c.extrinsics.is_some(),
        "has_file_rectification": c.rectification.is_some(),
        // one convention for an unknown size: null, as at the top (the geometry's own 0)
        "rectified_geometry": c.geometry().map(|g| {
            let mut v = serde_json::to_value(g).unwrap_or(serde_json::Value::Null);
            if g.width == 0 || g.height == 0 {
                v["width"] = serde_json::Value::Null;
                v["height"] = serde_json::Value::Null;
            }
            v
        }),
        "notes": c.notes,
    })
}

fn show(args: ShowArgs) -> anyhow::Result<()> {
    let mut c = load_calibration_with_cameras(&args.files, args.cameras)
        .context("cannot load calibration")?;
    if let Some((w, h)) = args.image_size {
        c = c.for_image_size(w, h).with_image_size(w, h);
        c.check_image_size(w, h, "--image-size")?;
    }
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&calibration_json(&c))?);
        return Ok(());
    }
    let size = c
        .image_size
        .map(|s| format!("{}x{}", s.width, s.height))
        .unwrap_or_else(|| "unknown (not in the file)".into());
    outln!("calibration      {} ({:?})", c.source, c.format);
    outln!("image size       {size}");
    outln!(
        "rectified        {}",
        if c.rectified {
            "yes (no remap needed)"
        } else {
            "no"
        }
    );
    outln!("baseline         {:.4} m", c.baseline_m);
    for (name, cam) in [("left ", &c.left), ("right", &c.right)] {
        outln!(
            "{name} camera     fx {:.3} px  fy {:.3} px  cx {:.3} px  cy {:.3} px  distortion {} {:?}",
            cam.fx_px(),
            cam.fy_px(),
            cam.cx_px(),
            cam.cy_px(),
            cam.distortion.model.ros_name(),
            cam.distortion.coeffs
        );
    }
    if let Some(g) = c.geometry() {
        outln!(
            "rectified pair   f {:.3} px  cx {:.3} px  cy {:.3} px  doffs {:.3} px  baseline {:.4} m",
            g.f_px, g.cx_px, g.cy_px, g.doffs_px, g.baseline_m
        );
    }
    for n in &c.notes {
        outln!("note             {n}");
    }
    Ok(())
}
