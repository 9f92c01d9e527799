//! The options of a [`FusedTerrainMap`](crate::FusedTerrainMap) ([`FusionParams`]) and
//! what each frame did to it ([`FusionStats`]).

use crate::TerrainError;

/// Default gate: innovations beyond 3 σ of (P + R) are outliers.
pub const DEFAULT_GATE_SIGMA: f32 = 3.0;
/// Default floor of a cell measurement's variance, m² ((1 mm)²): keeps the update defined
/// for noise-free input without outweighing any real sensor.
pub const DEFAULT_MIN_VARIANCE_M2: f32 = 1e-6;
/// Default k of the fused map's uncertainty margin (see [`FusionParams::uncertainty_sigmas`]).
pub const DEFAULT_FUSED_UNCERTAINTY_SIGMAS: f32 = 2.0;
/// Default undecided fraction of the fused map (see [`FusionParams::undecided_fraction`]).
pub const DEFAULT_FUSED_UNDECIDED_FRACTION: f32 = 0.75;

/// Options of the fusion (the grid and the robot's limits are
/// [`TerrainParams`](crate::TerrainParams); its uncertainty margin here).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FusionParams {
    /// Mahalanobis gate on the innovation, in standard deviations.
    pub gate_sigma: f32,
    /// Floor of a cell measurement's height variance, m².
    pub min_variance_m2: f32,
    /// Cells whose centre lies farther than this from the robot (the latest frame's ground
    /// origin) are dropped after each frame, m; `None` keeps every cell.
    pub window_m: Option<f32>,
    /// k of the fused map's uncertainty margin, in place of
    /// `TerrainParams::uncertainty_sigmas` (a fused cell's σ is its Kalman variance). The
    /// single frame's default k 1.25 was chosen together with the position margin, the
    /// sparse cells and the edge smear, which a fused map does not apply; with it a
    /// fused drive at σ 6 / 12 grey levels doubled / quintupled its false alarms, so the
    /// fused map keeps k 2 (terrain README, *Robust defaults*, round 7).
    #[serde(default = "default_fused_k")]
    pub uncertainty_sigmas: f32,
    /// The fused map's undecided fraction, in place of `TerrainParams::undecided_fraction`.
    #[serde(default = "default_fused_undecided")]
    pub undecided_fraction: f32,
}

fn default_fused_k() -> f32 {
    DEFAULT_FUSED_UNCERTAINTY_SIGMAS
}

fn default_fused_undecided() -> f32 {
    DEFAULT_FUSED_UNDECIDED_FRACTION
}

impl Default for FusionParams {
    fn default() -> Self {
        Self {
            gate_sigma: DEFAULT_GATE_SIGMA,
            min_variance_m2: DEFAULT_MIN_VARIANCE_M2,
            window_m: None,
            uncertainty_sigmas: DEFAULT_FUSED_UNCERTAINTY_SIGMAS,
            undecided_fraction: DEFAULT_FUSED_UNDECIDED_FRACTION,
        }
    }
}

impl FusionParams {
    /// Errors unless every value is finite and > 0 (the margins are checked with the
    /// map's `TerrainParams`: k ≥ 0, the undecided fraction > 0).
    pub fn validate(&self) -> Result<(), TerrainError> {
        let fields = [
            ("gate_sigma", Some(self.gate_sigma)),
            ("min_variance_m2", Some(self.min_variance_m2)),
            ("window_m", self.window_m),
        ];
        for (name, value) in fields {
            if let Some(v) = value.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(TerrainError::InvalidParam {
                    name,
                    value: f64::from(v),
                    expected: "a finite value > 0",
                });
            }
        }
        Ok(())
    }
}

/// What one frame (or, summed, a drive) did to the map; cells are counted once a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FusionStats {
    /// Points that fell inside the map.
    pub points_binned: usize,
    /// Cells without an estimate that took one.
    pub cells_new: usize,
    /// Cells Kalman-fused with the frame.
    pub cells_fused: usize,
    /// Cells the frame replaced (beyond the gate, higher).
    pub cells_replaced: usize,
    /// Cells whose measurement was rejected (beyond the gate, lower).
    pub cells_rejected: usize,
    /// Cells dropped for lying outside the window.
    pub cells_dropped: usize,
    /// The frame's noise scale s (≥ 1: how much more its cells scatter than the model
    /// says; the points' variances were taken × s²). Summed: the last frame's.
    pub noise_scale: f64,
}

impl std::ops::AddAssign for FusionStats {
    fn add_assign(&mut self, o: Self) {
        self.points_binned += o.points_binned;
        self.cells_new += o.cells_new;
        self.cells_fused += o.cells_fused;
        self.cells_replaced += o.cells_replaced;
        self.cells_rejected += o.cells_rejected;
        self.cells_dropped += o.cells_dropped;
        self.noise_scale = o.noise_scale;
    }
}
