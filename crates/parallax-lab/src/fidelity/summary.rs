//! The study's summary: per image size × cell size, over all scenes, the mean known range,
//! the pooled recall and the mean false alarms (the `summary` of `parallax fidelity --json`).

use parallax_bench::stats::mean;
use serde::{Deserialize, Serialize};

use super::FidelityResult;

/// Cell sizes closer than this are the same cell.
const SAME_CELL_M: f64 = 1e-9;

/// One size × cell over all scenes.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SizeCellSummary {
    pub size: String,
    pub cell_m: f64,
    /// Results (scenes) in the group.
    pub scenes: usize,
    pub mean_known_range_m: f64,
    /// Detected / eligible rocks over all scenes (none when no rock is eligible).
    pub pooled_recall: Option<f64>,
    pub eligible_rocks: usize,
    /// Means over the scenes that have the value.
    pub mean_false_alarm_rate: Option<f64>,
    pub mean_measured_detection_range_m: Option<f64>,
    /// Eq. 12 and the acuity model, from the group's first result (they depend on the size
    /// and cell only, for scenes of one rig).
    pub predicted_detection_range_m: f64,
    pub acuity_detection_range_m: f64,
    pub acuity_known_range_m: f64,
    pub mean_disparity_noise_px: Option<f64>,
}

/// The mean of `values`; `None` when there are none.
fn mean_of_some(values: &[f64]) -> Option<f64> {
    (!values.is_empty()).then(|| mean(values))
}

/// Groups `results` by size and cell, widest size first, then smallest cell first.
pub fn summarize(results: &[FidelityResult]) -> Vec<SizeCellSummary> {
    let mut keys: Vec<(usize, String, f64)> = Vec::new();
    for r in results {
        if !keys
            .iter()
            .any(|(_, s, c)| s == &r.size && (c - r.cell_m).abs() < SAME_CELL_M)
        {
            keys.push((r.width, r.size.clone(), r.cell_m));
        }
    }
    keys.sort_by(|a, b| b.0.cmp(&a.0).then(a.2.total_cmp(&b.2)));
    keys.into_iter()
        .filter_map(|(_, size, cell)| {
            let group: Vec<&FidelityResult> = results
                .iter()
                .filter(|r| r.size == size && (r.cell_m - cell).abs() < SAME_CELL_M)
                .collect();
            let first = group.first()?;
            let known: Vec<f64> = group.iter().map(|r| r.score.known_range_m).collect();
            let (eligible, detected) = group.iter().fold((0, 0), |a, r| {
                (a.0 + r.score.eligible_rocks, a.1 + r.score.detected_rocks)
            });
            let fa: Vec<f64> = group
                .iter()
                .filter_map(|r| r.score.false_alarm_rate)
                .collect();
            let det: Vec<f64> = group
                .iter()
                .filter_map(|r| r.score.measured_detection_range_m)
                .collect();
            let sigmas: Vec<f64> = group.iter().filter_map(|r| r.disparity_noise_px).collect();
            Some(SizeCellSummary {
                size,
                cell_m: cell,
                scenes: group.len(),
                mean_known_range_m: mean(&known),
                pooled_recall: (eligible > 0).then(|| detected as f64 / eligible as f64),
                eligible_rocks: eligible,
                mean_false_alarm_rate: mean_of_some(&fa),
                mean_measured_detection_range_m: mean_of_some(&det),
                predicted_detection_range_m: first.predicted_detection_range_m,
                acuity_detection_range_m: first.acuity_detection_range_m,
                acuity_known_range_m: first.acuity_known_range_m,
                mean_disparity_noise_px: mean_of_some(&sigmas),
            })
        })
        .collect()
}
