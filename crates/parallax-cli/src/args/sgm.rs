//! Semi-global matching flags, named as OpenCV StereoSGBM's parameters where one exists;
//! defaults are those of `parallax_matcher::SgmParams::default()`.

use parallax_matcher::{SgmParams, SgmPaths};

static DEFAULTS: std::sync::LazyLock<SgmParams> = std::sync::LazyLock::new(SgmParams::default);

/// The matcher on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AlgorithmArg {
    /// SVS-style block matching: fastest, sparse on weak texture, bit-identical bands.
    Bm,
    /// Semi-global matching (census cost, 8 or 5 paths): dense and the most accurate.
    Sgm,
}

/// The path set on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModeArg {
    /// Eight paths, two passes (OpenCV MODE_HH's set).
    #[value(alias = "hh")]
    Paths8,
    /// Five paths in one pass (OpenCV MODE_SGBM's set): faster, no cost volume.
    #[value(alias = "sgbm")]
    Paths5,
}

/// SGM-only options (ignored by `--algorithm bm`).
#[derive(clap::Args, Clone, Debug)]
pub struct SgmArgs {
    /// SGM penalty of a 1-px disparity step between neighbours, in census bits.
    #[arg(long, default_value_t = DEFAULTS.p1)]
    pub p1: u16,
    /// SGM penalty of a larger disparity jump, in census bits (p1 < p2 <= 190).
    #[arg(long, default_value_t = DEFAULTS.p2)]
    pub p2: u16,
    /// SGM P2 adapted to the image: along each path P2 falls with the grey-level step from
    /// the pixel's predecessor (3x3 box mean), P2(ΔI) = P1 + (P2 − P1)·γ/(γ + ΔI); this is γ,
    /// 0 = constant P2 (as StereoSGBM). Default 8: with P1 24 / P2 120 and uniqueness 4, 50 of
    /// the 53 ground-truth pairs no worse than StereoSGBM, against 46 with 0 (docs/sgm.md).
    #[arg(long, value_name = "GREY", default_value_t = DEFAULTS.p2_gamma)]
    pub p2_gamma: u16,
    /// SGM path set (`--sgm-mode` too; on `distributed`, whose `--mode` is Zenoh's, only
    /// `--sgm-mode`).
    #[arg(id = "sgm_mode", long = "mode", visible_alias = "sgm-mode", value_name = "MODE", value_enum, default_value_t = ModeArg::Paths8)]
    pub mode: ModeArg,
    /// SGM census window, WxH (odd sides, W*H - 1 <= 64), e.g. 9x7, 7x7, 5x5.
    #[arg(long, default_value = "9x7", value_parser = parse_census)]
    pub census: (usize, usize),
    /// SGM rows of context above and below each band (threads, distributed hosts).
    #[arg(long, default_value_t = DEFAULTS.band_overlap_rows)]
    pub band_overlap_rows: usize,
    /// SGM 3x3 median of the map before the speckle filter (as StereoSGBM).
    #[arg(long, default_value_t = DEFAULTS.median_filter, action = clap::ArgAction::Set)]
    pub median_filter: bool,
    /// SGM depth edges aligned to intensity edges: at a disparity jump of more than 2 px,
    /// foreground pixels up to this many pixels from the jump that lie beyond a clearly
    /// stronger grey-level step (the true edge) become invalid; 0 = off (docs/sgm.md).
    #[arg(long, value_name = "PX", default_value_t = DEFAULTS.edge_cleanup_radius,
          value_parser = clap::value_parser!(u8).range(0..=i64::from(parallax_matcher::EDGE_CLEANUP_RADIUS_MAX)))]
    pub edge_cleanup_radius: u8,
    /// SGM smallest grey-level step that `--edge-cleanup-radius` takes as an intensity edge.
    #[arg(long, value_name = "GREY", default_value_t = DEFAULTS.edge_cleanup_step)]
    pub edge_cleanup_step: u8,
}

fn parse_census(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("{s:?}: expected WxH, e.g. 9x7");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    Ok((
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    ))
}

impl SgmArgs {
    pub fn params(&self) -> SgmParams {
        SgmParams {
            p1: self.p1,
            p2: self.p2,
            p2_gamma: self.p2_gamma,
            paths: match self.mode {
                ModeArg::Paths8 => SgmPaths::Paths8,
                ModeArg::Paths5 => SgmPaths::Paths5,
            },
            census_width: self.census.0,
            census_height: self.census.1,
            band_overlap_rows: self.band_overlap_rows,
            median_filter: self.median_filter,
            edge_cleanup_radius: self.edge_cleanup_radius,
            edge_cleanup_step: self.edge_cleanup_step,
            ..SgmParams::default()
        }
    }
}
