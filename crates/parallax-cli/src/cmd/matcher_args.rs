//! Matcher flags shared by `disparity`, `bench stereo` and the distributed commands.

use parallax_matcher::MatcherParams;

/// Block-matcher options (ROS `stereo_image_proc` names).
#[derive(clap::Args, Clone, Debug)]
pub struct MatcherArgs {
    /// Correlation window side, odd (alias of --correlation-window-size).
    #[arg(long = "window", visible_alias = "correlation-window-size", default_value_t = 9)]
    pub window: usize,
    /// Smallest disparity searched, in pixels.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    pub min_disparity: i32,
    /// Number of disparities searched (alias of --disparity-range).
    #[arg(long = "num-disparities", visible_alias = "disparity-range", default_value_t = 64)]
    pub num_disparities: usize,
    /// Worker threads for the matcher (0 = all cores).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
}

impl MatcherArgs {
    pub fn params(&self) -> MatcherParams {
        MatcherParams {
            correlation_window_size: self.window,
            min_disparity: self.min_disparity,
            disparity_range: self.num_disparities,
            threads: self.threads,
        }
    }
}
