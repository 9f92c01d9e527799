//! Matcher flags shared by every command that matches (`disparity`, `cloud`, `terrain`,
//! `bench stereo`, `distributed`, `demo`). Names follow ROS `stereo_image_proc`, with
//! OpenCV's names as aliases; defaults are those of `parallax_matcher::MatcherParams::default()`
//! (block matching) and `MatcherParams::sgm()`; each command picks its default algorithm.

use parallax_matcher::{Algorithm, LrCheck, MatcherParams, Prefilter, Subpixel};

pub use crate::args::sgm::AlgorithmArg;
use crate::args::sgm::SgmArgs;

/// The matcher's own defaults, so the flags cannot drift from the library.
static DEFAULTS: std::sync::LazyLock<MatcherParams> =
    std::sync::LazyLock::new(MatcherParams::default);

/// Prefilter choice on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PrefilterArg {
    /// Laplacian of Gaussian (SVS): binomial 5x5 Gaussian (sigma 1 px) then a 4-neighbour Laplacian.
    Log,
    /// OpenCV normalised response: 3x3 centre cross minus the --prefilter-size box mean.
    Normalized,
    /// OpenCV x-Sobel (OpenCV's default): horizontal 3x3 Sobel derivative.
    Xsobel,
}

/// Sub-pixel interpolation on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SubpixelArg {
    /// Parabola through the minimum and its two neighbours.
    Parabola,
    /// Two lines of opposite slope (a V): fits SAD costs, least biased on our ground truth.
    Equiangular,
}

/// Left-right check kind on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum LrCheckArg {
    /// OpenCV disp12MaxDiff only: the cheapest left pixel claiming a right pixel decides.
    Claims,
    /// SVS: the right image's own best match must also agree (fewer occlusion errors).
    Full,
}

/// Matcher options (ROS `stereo_image_proc` names, OpenCV's as aliases).
#[derive(clap::Args, Clone, Debug)]
pub struct MatcherArgs {
    /// Disparity algorithm: `sgm` (semi-global, dense) or `bm` (block matching, fastest).
    /// The default depends on the command (see its help and the README).
    #[arg(long, value_enum)]
    pub algorithm: Option<AlgorithmArg>,
    #[command(flatten)]
    pub sgm: SgmArgs,
    /// Correlation window side in pixels, odd, 5..=21. Larger windows match more
    /// pixels in weak texture but blur depth edges. Speed does not depend on it.
    #[arg(
        long = "window",
        visible_alias = "correlation-window-size",
        default_value_t = DEFAULTS.correlation_window_size,
        value_parser = odd_window
    )]
    pub window: usize,
    /// Smallest disparity searched, in pixels (may be negative).
    #[arg(long, default_value_t = DEFAULTS.min_disparity, allow_negative_numbers = true)]
    pub min_disparity: i32,
    /// Number of disparities searched: [min, min + N). Time grows linearly with N;
    /// any N >= 1 works (multiples of 16 use the SIMD lanes fully).
    #[arg(
        long = "num-disparities",
        visible_alias = "disparity-range",
        default_value_t = DEFAULTS.disparity_range
    )]
    pub num_disparities: usize,
    /// Worker threads for the matcher (0 = all cores); rows are split into one band per thread.
    #[arg(long, default_value_t = DEFAULTS.threads)]
    pub threads: usize,
    /// Prefilter applied to both images before matching; it removes brightness
    /// offsets between the cameras and is what the SAD compares.
    #[arg(long, value_enum, default_value_t = PrefilterArg::Xsobel)]
    pub prefilter: PrefilterArg,
    /// Window of the normalised-response prefilter (odd, 5..=255); unused by xsobel and log.
    #[arg(long, default_value_t = DEFAULTS.prefilter_size, value_parser = odd_prefilter_size)]
    pub prefilter_size: usize,
    /// Prefilter responses are clamped to [-cap, cap] (1..=63); a smaller cap limits
    /// the weight of strong edges and saturated pixels.
    #[arg(
        long,
        visible_alias = "pre-filter-cap",
        default_value_t = DEFAULTS.prefilter_cap,
        value_parser = clap::value_parser!(u8).range(1..=i64::from(parallax_matcher::PREFILTER_CAP_MAX))
    )]
    pub prefilter_cap: u8,
    /// Texture (confidence) filter: a pixel is invalid when the sum over its window
    /// of |prefiltered - cap| is below this (0 = off). Flat or saturated areas fail it.
    #[arg(long, default_value_t = DEFAULTS.texture_threshold)]
    pub texture_threshold: u32,
    /// Uniqueness ratio in percent: a pixel is invalid when some disparity other than
    /// the winner and its two neighbours costs at most (1 + ratio/100) x the winner
    /// (OpenCV semantics; 0 = only exact ties are rejected). Typical 5..=15.
    /// Default 15 for bm; 4 for sgm, 7 where the command makes single-frame terrain maps
    /// (terrain, demo: a wrong match there is a phantom obstacle).
    #[arg(long)]
    pub uniqueness_ratio: Option<u32>,
    /// Speckle filter: connected regions of similar disparity of at most this many
    /// pixels become invalid (0 = off).
    #[arg(long, visible_alias = "speckle-window-size", default_value_t = DEFAULTS.speckle_size)]
    pub speckle_size: usize,
    /// Speckle filter: neighbours whose disparities differ by at most this many
    /// pixels belong to one region (pixels, not OpenCV's 1/16 units).
    #[arg(long, default_value_t = DEFAULTS.speckle_range_px)]
    pub speckle_range: f32,
    /// Left-right consistency: a pixel is invalid when the right image's best match
    /// differs from it by more than this many whole pixels (negative = off).
    #[arg(
        long,
        visible_alias = "disp12-max-diff",
        default_value_t = DEFAULTS.lr_max_diff,
        allow_negative_numbers = true
    )]
    pub lr_max_diff: i32,
    /// Left-right check kind: `full` (default) also asks the right image's own best
    /// match; `claims` is OpenCV's cheaper test (denser, more occlusion errors).
    #[arg(long, value_enum, default_value_t = LrCheckArg::Full)]
    pub lr_check: LrCheckArg,
    /// Sub-pixel interpolation of the cost minimum (output in 1/8 px).
    #[arg(long, value_enum, default_value_t = SubpixelArg::Equiangular)]
    pub subpixel: SubpixelArg,
    /// Edge refinement against foreground fattening: pixels next to a depth edge
    /// (a step of 4+ px) or at the end of a run that their own columns do not
    /// support become invalid (`false` = the plain SVS / StereoBM filters).
    #[arg(long, default_value_t = DEFAULTS.refine_edges, action = clap::ArgAction::Set)]
    pub refine_edges: bool,
}

/// An odd number in `min..=max`, so the error names the flag the user typed.
fn odd_in(s: &str, min: usize, max: usize) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(v) if (min..=max).contains(&v) && v % 2 == 1 => Ok(v),
        _ => Err(format!(
            "expected an odd number of pixels in {min}..={max}, got {s:?}"
        )),
    }
}

fn odd_window(s: &str) -> Result<usize, String> {
    odd_in(
        s,
        parallax_matcher::WINDOW_MIN,
        parallax_matcher::WINDOW_MAX,
    )
}

fn odd_prefilter_size(s: &str) -> Result<usize, String> {
    odd_in(
        s,
        parallax_matcher::PREFILTER_SIZE_MIN,
        parallax_matcher::PREFILTER_SIZE_MAX,
    )
}

impl MatcherArgs {
    /// The algorithm of `--algorithm`, or the command's `default`.
    pub fn algorithm(&self, default: Algorithm) -> Algorithm {
        match self.algorithm {
            Some(AlgorithmArg::Bm) => Algorithm::Bm,
            Some(AlgorithmArg::Sgm) => Algorithm::Sgm,
            None => default,
        }
    }

    /// The parameters, with `default` the command's algorithm when `--algorithm` is not given.
    pub fn params(&self, default: Algorithm) -> MatcherParams {
        self.params_from(default, MatcherParams::sgm())
    }

    /// The parameters of a command that makes terrain maps: SGM's mapping defaults
    /// ([`MatcherParams::sgm_for_maps`]) where a flag is not given.
    pub fn params_for_maps(&self, default: Algorithm) -> MatcherParams {
        self.params_from(default, MatcherParams::sgm_for_maps())
    }

    fn params_from(&self, default: Algorithm, sgm: MatcherParams) -> MatcherParams {
        let algorithm = self.algorithm(default);
        let base = match algorithm {
            Algorithm::Bm => MatcherParams::default(),
            Algorithm::Sgm => sgm,
        };
        MatcherParams {
            algorithm,
            sgm: self.sgm.params(),
            correlation_window_size: self.window,
            min_disparity: self.min_disparity,
            disparity_range: self.num_disparities,
            threads: self.threads,
            prefilter: match self.prefilter {
                PrefilterArg::Log => Prefilter::Log,
                PrefilterArg::Normalized => Prefilter::Normalized,
                PrefilterArg::Xsobel => Prefilter::Xsobel,
            },
            prefilter_size: self.prefilter_size,
            prefilter_cap: self.prefilter_cap,
            texture_threshold: self.texture_threshold,
            uniqueness_ratio: self.uniqueness_ratio.unwrap_or(base.uniqueness_ratio),
            speckle_size: self.speckle_size,
            speckle_range_px: self.speckle_range,
            lr_max_diff: self.lr_max_diff,
            lr_check: match self.lr_check {
                LrCheckArg::Claims => LrCheck::Claims,
                LrCheckArg::Full => LrCheck::Full,
            },
            subpixel: match self.subpixel {
                SubpixelArg::Parabola => Subpixel::Parabola,
                SubpixelArg::Equiangular => Subpixel::Equiangular,
            },
            refine_edges: self.refine_edges,
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        matcher: MatcherArgs,
    }

    #[test]
    fn no_flags_give_the_library_defaults() {
        let cli = Cli::try_parse_from(["parallax"]).unwrap();
        let got = serde_json::to_value(cli.matcher.params(Algorithm::Bm)).unwrap();
        let want = serde_json::to_value(MatcherParams::default()).unwrap();
        assert_eq!(got, want);
        let got = serde_json::to_value(cli.matcher.params(Algorithm::Sgm)).unwrap();
        let want = serde_json::to_value(MatcherParams::sgm()).unwrap();
        assert_eq!(got, want);
        let got = serde_json::to_value(cli.matcher.params_for_maps(Algorithm::Sgm)).unwrap();
        let want = serde_json::to_value(MatcherParams::sgm_for_maps()).unwrap();
        assert_eq!(got, want);
        let p = Cli::try_parse_from(["parallax", "--uniqueness-ratio", "12"]).unwrap();
        assert_eq!(
            p.matcher.params_for_maps(Algorithm::Sgm).uniqueness_ratio,
            12
        );
    }

    #[test]
    fn algorithm_flag_overrides_the_command_default() {
        let cli = Cli::try_parse_from(["parallax", "--algorithm", "bm", "--disp12-max-diff", "2"])
            .unwrap();
        let p = cli.matcher.params(Algorithm::Sgm);
        assert_eq!(
            (p.algorithm, p.uniqueness_ratio, p.lr_max_diff),
            (Algorithm::Bm, 15, 2)
        );
        let cli = Cli::try_parse_from([
            "parallax", "--mode", "sgbm", "--p2", "200", "--census", "7x7",
        ])
        .unwrap();
        let p = cli.matcher.params(Algorithm::Sgm);
        assert_eq!(
            (p.sgm.p2, p.sgm.census_width, p.uniqueness_ratio),
            (200, 7, parallax_matcher::SGM_UNIQUENESS_RATIO)
        );
        assert!(Cli::try_parse_from(["parallax", "--census", "9by7"]).is_err());
        let cli = Cli::try_parse_from([
            "parallax",
            "--edge-cleanup-radius",
            "4",
            "--edge-cleanup-step",
            "16",
        ])
        .unwrap();
        let p = cli.matcher.params(Algorithm::Sgm);
        assert_eq!(
            (p.sgm.edge_cleanup_radius, p.sgm.edge_cleanup_step),
            (4, 16)
        );
        assert!(Cli::try_parse_from(["parallax", "--edge-cleanup-radius", "17"]).is_err());
    }

    #[test]
    fn a_bad_window_names_the_flag_the_user_typed() {
        let e = Cli::try_parse_from(["parallax", "--window", "8"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("--window") && e.contains("odd number"), "{e}");
        let e = Cli::try_parse_from(["parallax", "--pre-filter-cap", "64"])
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("--prefilter-cap"), "{e}");
    }

    #[test]
    fn refine_edges_can_be_turned_off() {
        let cli = Cli::try_parse_from(["parallax", "--refine-edges", "false"]).unwrap();
        assert!(!cli.matcher.params(Algorithm::Bm).refine_edges);
        assert!(Cli::try_parse_from(["parallax", "--refine-edges", "maybe"]).is_err());
    }
}
