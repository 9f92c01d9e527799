//! One scene × size × cell result of the study, as the JSON `results` entries hold it. Its
//! own file, below the study and its summary, so both can use it.

use serde::{Deserialize, Serialize};

use super::score::MapScore;

/// One scene × size × cell result (the JSON `results` entries).
///
/// The map's scores are [`MapScore`], flattened: the JSON object has its keys beside the
/// others. (`serde_json` writes the keys of the `parallax fidelity` document sorted, so the
/// position of `score` among the fields does not change the file.)
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct FidelityResult {
    pub scene: String,
    pub size: String,
    pub width: usize,
    pub height: usize,
    pub cell_m: f64,
    /// "heightGT" (true height field) or "gt-disparity" (map from the GT disparity).
    pub reference: String,
    /// Known range, recall, false alarms, detection range, per-range bins and rocks seen.
    #[serde(flatten)]
    pub score: MapScore,
    /// Eq. 12 on the ground: sqrt(d_max² − H²) with h = h_obs/2, Δdisp = 1/8.
    pub predicted_detection_range_m: f64,
    /// The fitted acuity model's known range and detection range (ground y).
    pub acuity_known_range_m: f64,
    pub acuity_detection_range_m: f64,
    /// Matcher disparity against the decimated GT: robust σ (1.4826·MAD, px), and density
    /// (fraction of GT-valid pixels with an estimate).
    pub disparity_noise_px: Option<f64>,
    pub density: Option<f64>,
    pub focal_px: f64,
    pub fov_deg: f64,
    pub camera_height_m: f64,
    pub baseline_m: f64,
}
