//! The distributed-stereo measurement (paper Figure 1, eq. 4): host 1's single-host
//! reference (T_stereo and the map every frame must equal), the network terms measured by
//! probes, eq. 4's prediction (from `parallax-design`) beside the measured T_response, and
//! an extended model with the terms eq. 4 leaves out, each measured on its own.

use std::time::{Duration, Instant};

use parallax_bench::stats::{median, min_of};
use parallax_design::equations::response_time_ms;
use parallax_image::{GrayImage, Image, INVALID_DISPARITY};
use parallax_matcher::{DisparityMatcher, Matcher, MatcherParams, SpeckleScratch};
use parallax_transport::wire::{self, DropCounts, PairRows};
use parallax_transport::{split_rows, BandReport, FrameOutcome, Host};
use serde::Serialize;

use crate::LabError;

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

fn same_bits(a: &Image<f32>, b: &Image<f32>) -> bool {
    a.width() == b.width()
        && a.height() == b.height()
        && a.data()
            .iter()
            .zip(b.data())
            .all(|(x, y)| x.to_bits() == y.to_bits())
}

/// Single-host measurements, ms (medians and minima of the runs).
pub struct SingleHost {
    pub t_stereo_ms: f64,
    pub t_stereo_min_ms: f64,
    /// The seam pass of the speckle filter over a map merged from `hosts` bands: the part
    /// of the stereo that host 1 runs alone after merging.
    pub t_serial_ms: f64,
    pub t_serial_min_ms: f64,
    /// The map every distributed frame must equal, bit for bit.
    pub reference: Image<f32>,
}

/// Measures T_stereo on one host and the serial seam pass of a `hosts`-band merge, `runs`
/// times after a warm-up.
pub fn measure_single_host(
    params: &MatcherParams,
    left: &GrayImage,
    right: &GrayImage,
    hosts: usize,
    runs: usize,
) -> Result<SingleHost, LabError> {
    let mut m = Matcher::new(params.clone())?;
    let mut times = Vec::new();
    let mut serial = Vec::new();
    // warm-up, also the reference
    let mut reference = m.compute(left, right)?;
    // the map as host 1 merges it from `hosts` bands, before the seam pass
    let bands = split_rows(left.height(), hosts);
    let starts: Vec<usize> = bands.iter().map(|b| b.start).collect();
    let mut merged = Image::new(left.width(), left.height(), INVALID_DISPARITY);
    for rows in bands {
        let band = m.compute_rows_speckled(left, right, rows.clone())?;
        let w = left.width();
        merged.data_mut()[rows.start * w..rows.end * w].copy_from_slice(band.data());
    }
    let mut scratch = SpeckleScratch::default();
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        reference = m.compute(left, right)?;
        times.push(ms(t.elapsed()));
        let mut unsettled = merged.clone();
        let t = Instant::now();
        parallax_transport::finish_merged(params, &mut unsettled, &starts, &mut scratch);
        serial.push(ms(t.elapsed()));
    }
    Ok(SingleHost {
        t_stereo_ms: median(&times),
        t_stereo_min_ms: min_of(&times),
        t_serial_ms: median(&serial),
        t_serial_min_ms: min_of(&serial),
        reference,
    })
}

/// Single-host T_stereo measured next to each distributed frame (the shared machine's speed
/// drifts by tens of percent over seconds, so each frame's prediction uses its own).
pub struct StereoTimer {
    matcher: Matcher,
    out: Image<f32>,
}

impl StereoTimer {
    /// A matcher for `left`/`right`, warmed up by one untimed run.
    pub fn new(
        params: &MatcherParams,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<Self, LabError> {
        let mut timer = Self {
            matcher: Matcher::new(params.clone())?,
            out: Image::new(left.width(), left.height(), INVALID_DISPARITY),
        };
        timer.matcher.compute_into(left, right, &mut timer.out)?;
        Ok(timer)
    }

    /// One single-host disparity map of the pair, ms.
    pub fn measure_ms(&mut self, left: &GrayImage, right: &GrayImage) -> Result<f64, LabError> {
        let t = Instant::now();
        self.matcher.compute_into(left, right, &mut self.out)?;
        Ok(ms(t.elapsed()))
    }
}

/// T_network for one host count: the one-way latency of one band message.
#[derive(Clone, Debug, Serialize)]
pub struct NetworkTerm {
    pub hosts: usize,
    pub band_message_bytes: usize,
    pub t_band_one_way_ms: f64,
    pub t_band_one_way_min_ms: f64,
    /// N × the one-way latency of one band: eq. 4's T_network for the whole map.
    pub t_network_ms: f64,
}

/// Probes the band message of every host count 2..=`workers` against `worker`.
pub fn measure_network(
    host: &mut Host,
    worker: u64,
    reference: &Image<f32>,
    workers: usize,
    probe_runs: usize,
) -> Result<Vec<NetworkTerm>, LabError> {
    let mut network = Vec::new();
    for hosts in 2..=workers {
        let rows = split_rows(reference.height(), hosts)[hosts - 1].clone();
        let band = reference.crop_rows(rows.start, rows.end);
        let bytes = wire::band_message_bytes(&band);
        let lat = host
            .probe(worker, bytes, probe_runs.max(1), Duration::from_secs(60))
            .map_err(|source| LabError::TransportAt {
                what: format!("probing the {bytes}-byte band message"),
                source,
            })?;
        let lat_ms: Vec<f64> = lat.into_iter().map(ms).collect();
        let t_band = median(&lat_ms);
        network.push(NetworkTerm {
            hosts,
            band_message_bytes: bytes,
            t_band_one_way_ms: t_band,
            t_band_one_way_min_ms: min_of(&lat_ms),
            t_network_ms: hosts as f64 * t_band,
        });
    }
    Ok(network)
}

/// The largest message host 1 sends a worker: the rows its band reads (or a trigger when
/// the workers hold the pair).
pub fn pair_message_bytes(
    params: &MatcherParams,
    left: &GrayImage,
    right: &GrayImage,
    workers: usize,
    pair_at_workers: bool,
) -> Result<usize, LabError> {
    let mut pair_bytes = 0;
    for rows in split_rows(left.height(), workers).into_iter().skip(1) {
        let what = if pair_at_workers {
            PairRows::Trigger { digest: 0 }
        } else {
            PairRows::Carried(params.input_rows(rows, left.height()))
        };
        let m = wire::encode_pair(0, params, &[], left, right, what)?;
        pair_bytes = pair_bytes.max(m.len());
    }
    Ok(pair_bytes)
}

/// Eq. 4, eq. 4 with at most `cores` hosts computing at once, and the extended model, ms.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    pub eq4_ms: f64,
    pub eq4_cpu_limited_ms: f64,
    pub model_ms: f64,
}

/// Everything measured before the frames that the predictions use.
pub struct Terms {
    pub t_serial_ms: f64,
    pub t_serial_min_ms: f64,
    pub t_pair_ms: f64,
    pub t_pair_min_ms: f64,
    pub network: Vec<NetworkTerm>,
    pub cores: usize,
}

impl Terms {
    /// The predictions for `hosts` hosts and a measured `t_stereo_ms`: eq. 4
    /// (`parallax_design::equations::response_time_ms`); eq. 4 with the compute divided by at
    /// most `cores`; and eq. 4 extended with the terms it leaves out — host 1 sends the
    /// pair to each worker in turn, and the speckle filter's seam pass runs on host 1 after
    /// merging. `best` uses the minima of every measurement (the paper's "100-best"), else
    /// the medians.
    pub fn predict(&self, hosts: usize, best: bool, t_stereo_ms: f64) -> Prediction {
        let (t_serial, t_pair) = if best {
            (self.t_serial_min_ms, self.t_pair_min_ms)
        } else {
            (self.t_serial_ms, self.t_pair_ms)
        };
        let t_net = self
            .network
            .iter()
            .find(|n| n.hosts == hosts)
            .map_or(0.0, |n| {
                let one_way = if best {
                    n.t_band_one_way_min_ms
                } else {
                    n.t_band_one_way_ms
                };
                hosts as f64 * one_way
            });
        let n = u32::try_from(hosts).unwrap_or(u32::MAX);
        // T_network (N − 1) / N: eq. 4 with no compute.
        let net = response_time_ms(0.0, t_net, n);
        let parallel = hosts.min(self.cores) as f64;
        let k = hosts as f64;
        Prediction {
            eq4_ms: response_time_ms(t_stereo_ms, t_net, n),
            eq4_cpu_limited_ms: t_stereo_ms / parallel + net,
            model_ms: (k - 1.0) * t_pair + t_serial + (t_stereo_ms - t_serial) / parallel + net,
        }
    }
}

/// A worker that refused its band (it was recovered), and why.
#[derive(Clone, Debug, Serialize)]
pub struct Refusal {
    pub worker_id: u64,
    pub reason: String,
}

/// One distributed frame (a `frames` entry of `parallax distributed --json`).
#[derive(Clone, Debug, Serialize)]
pub struct FrameReport {
    pub frame_id: u64,
    pub hosts: usize,
    pub workers_used: Vec<u64>,
    pub t_response_ms: f64,
    /// Single-host T_stereo measured right before this frame (the prediction's input).
    pub t_stereo_ms: f64,
    pub t_predicted_ms: f64,
    pub t_predicted_cpu_limited_ms: f64,
    /// Eq. 4 extended with measured terms it leaves out (see [`Terms::predict`]).
    pub t_model_ms: f64,
    pub publish_ms: f64,
    pub recovered_bands: usize,
    pub identical_to_single_host: bool,
    /// Fraction of pixels whose disparity differs from the single-host map by more than
    /// 1 px, or is valid in one map only (0 for block matching, whose bands are exact;
    /// semi-global bands start their paths in the overlap rows).
    pub differ_over_1px_fraction: f64,
    pub bands: Vec<BandReport>,
    /// Workers that refused their band (it was recovered), and why.
    pub refusals: Vec<Refusal>,
}

impl FrameReport {
    /// The report of one frame `outcome`, predicted from `terms` and the T_stereo measured
    /// next to it, checked against the single-host `reference`.
    pub fn new(
        outcome: FrameOutcome,
        terms: &Terms,
        t_stereo_ms: f64,
        reference: &Image<f32>,
    ) -> Self {
        let hosts = outcome.workers_used.len() + 1;
        let p = terms.predict(hosts, false, t_stereo_ms);
        Self {
            frame_id: outcome.frame_id,
            hosts,
            workers_used: outcome.workers_used.clone(),
            t_response_ms: ms(outcome.t_response),
            t_stereo_ms,
            t_predicted_ms: p.eq4_ms,
            t_predicted_cpu_limited_ms: p.eq4_cpu_limited_ms,
            t_model_ms: p.model_ms,
            publish_ms: outcome.publish_ms,
            recovered_bands: outcome.recovered_bands,
            identical_to_single_host: same_bits(&outcome.disparity, reference),
            differ_over_1px_fraction: differ_fraction(&outcome.disparity, reference, 1.0),
            bands: outcome.bands,
            refusals: outcome
                .refusals
                .into_iter()
                .map(|(worker_id, reason)| Refusal { worker_id, reason })
                .collect(),
        }
    }
}

/// The whole run (`parallax distributed --json`).
#[derive(Serialize)]
pub struct DistributedReport {
    pub workers: usize,
    /// The workers held the pair (triggers, no pixels over the network: eq. 4's assumption).
    pub pair_at_workers: bool,
    pub width: usize,
    pub height: usize,
    pub scene: String,
    pub cores: usize,
    pub frames: Vec<FrameReport>,
    pub min_t_response_ms: f64,
    pub median_t_response_ms: f64,
    pub median_t_predicted_ms: f64,
    pub median_t_predicted_cpu_limited_ms: f64,
    pub single_host_t_stereo_ms: f64,
    pub single_host_t_stereo_min_ms: f64,
    /// The seam pass of the speckle filter: host 1 runs it alone after merging.
    pub t_serial_ms: f64,
    /// One-way latency of a pair message: the rows one worker's band reads (host 1 sends one
    /// per worker; the largest of the split).
    pub t_pair_one_way_ms: f64,
    pub pair_message_bytes: usize,
    pub median_t_model_ms: f64,
    /// Predictions from the minima of the measurements, to compare with `min_t_response_ms`.
    pub best_t_predicted_ms: f64,
    pub best_t_predicted_cpu_limited_ms: f64,
    pub best_t_model_ms: f64,
    pub network: Vec<NetworkTerm>,
    pub recovered_bands_total: usize,
    pub identical_to_single_host: bool,
    /// The largest [`FrameReport::differ_over_1px_fraction`] of the frames.
    pub max_differ_over_1px_fraction: f64,
    pub dropped_messages: DropCounts,
    pub deadline_ms: f64,
}

/// What describes the run besides its frames.
pub struct RunInfo {
    pub workers: usize,
    pub pair_at_workers: bool,
    pub width: usize,
    pub height: usize,
    pub scene: String,
    pub pair_message_bytes: usize,
    pub deadline: Duration,
}

impl DistributedReport {
    /// Reduces the frames: medians and minima, the best-case predictions from the minima
    /// of T_stereo (the first single-host runs and the one before each frame).
    pub fn new(
        info: RunInfo,
        single: &SingleHost,
        terms: Terms,
        frames: Vec<FrameReport>,
        dropped_messages: DropCounts,
    ) -> Self {
        let col = |f: fn(&FrameReport) -> f64| frames.iter().map(f).collect::<Vec<f64>>();
        let t_resp = col(|f| f.t_response_ms);
        let t_stereo_all = col(|f| f.t_stereo_ms);
        let t_stereo_min_ms = t_stereo_all
            .iter()
            .copied()
            .fold(single.t_stereo_min_ms, f64::min);
        let t_stereo_ms = if t_stereo_all.is_empty() {
            single.t_stereo_ms
        } else {
            median(&t_stereo_all)
        };
        let best = terms.predict(info.workers, true, t_stereo_min_ms);
        Self {
            workers: info.workers,
            pair_at_workers: info.pair_at_workers,
            width: info.width,
            height: info.height,
            scene: info.scene,
            cores: terms.cores,
            min_t_response_ms: min_of(&t_resp),
            median_t_response_ms: median(&t_resp),
            median_t_predicted_ms: median(&col(|f| f.t_predicted_ms)),
            median_t_predicted_cpu_limited_ms: median(&col(|f| f.t_predicted_cpu_limited_ms)),
            single_host_t_stereo_ms: t_stereo_ms,
            single_host_t_stereo_min_ms: t_stereo_min_ms,
            t_serial_ms: terms.t_serial_ms,
            t_pair_one_way_ms: terms.t_pair_ms,
            pair_message_bytes: info.pair_message_bytes,
            median_t_model_ms: median(&col(|f| f.t_model_ms)),
            best_t_predicted_ms: best.eq4_ms,
            best_t_predicted_cpu_limited_ms: best.eq4_cpu_limited_ms,
            best_t_model_ms: best.model_ms,
            recovered_bands_total: frames.iter().map(|f| f.recovered_bands).sum(),
            identical_to_single_host: frames.iter().all(|f| f.identical_to_single_host),
            max_differ_over_1px_fraction: frames
                .iter()
                .map(|f| f.differ_over_1px_fraction)
                .fold(0.0, f64::max),
            network: terms.network,
            dropped_messages,
            deadline_ms: ms(info.deadline),
            frames,
        }
    }
}

/// What host 1 probes before the frames: the band message of every host count and the
/// pair message, against one joined worker.
pub struct Probe {
    /// The worker probed (`None` when host 1 is alone: nothing is probed).
    pub worker: Option<u64>,
    /// N, host 1 included.
    pub hosts: usize,
    pub pair_at_workers: bool,
    /// Round trips per band size (the pair message gets at most 5: it is large).
    pub runs: usize,
}

impl Probe {
    /// Measures the network terms and returns them with the single-host ones as the
    /// prediction's [`Terms`], and the pair message's size in bytes.
    pub fn measure(
        &self,
        host: &mut Host,
        single: &SingleHost,
        params: &MatcherParams,
        left: &GrayImage,
        right: &GrayImage,
        cores: usize,
    ) -> Result<(Terms, usize), LabError> {
        let network = match self.worker {
            Some(w) => measure_network(host, w, &single.reference, self.hosts, self.runs)?,
            None => Vec::new(),
        };
        let pair_bytes = pair_message_bytes(params, left, right, self.hosts, self.pair_at_workers)?;
        let (t_pair_ms, t_pair_min_ms) = match self.worker {
            Some(w) if self.hosts > 1 => probe_ms(
                host,
                w,
                pair_bytes,
                self.runs.clamp(1, 5),
                Duration::from_secs(120),
            )?,
            _ => (0.0, 0.0),
        };
        let terms = Terms {
            t_serial_ms: single.t_serial_ms,
            t_serial_min_ms: single.t_serial_min_ms,
            t_pair_ms,
            t_pair_min_ms,
            network,
            cores,
        };
        Ok((terms, pair_bytes))
    }
}

/// Measures a probe's one-way latencies, ms (median, minimum).
pub fn probe_ms(
    host: &mut Host,
    worker: u64,
    bytes: usize,
    runs: usize,
    timeout: Duration,
) -> Result<(f64, f64), LabError> {
    let lat = host
        .probe(worker, bytes, runs, timeout)
        .map_err(|source| LabError::TransportAt {
            what: format!("probing the {bytes}-byte pair message"),
            source,
        })?;
    let lat_ms: Vec<f64> = lat.into_iter().map(ms).collect();
    Ok((median(&lat_ms), min_of(&lat_ms)))
}

/// Fraction of pixels of `a` and `b` (same size) that differ by more than `tol_px` or are
/// valid in one only; 1 when the sizes differ.
pub fn differ_fraction(a: &Image<f32>, b: &Image<f32>, tol_px: f32) -> f64 {
    if a.width() != b.width() || a.height() != b.height() {
        return 1.0;
    }
    let n = a.data().len().max(1);
    let differ = a
        .data()
        .iter()
        .zip(b.data())
        .filter(|(x, y)| match (x.is_finite(), y.is_finite()) {
            (true, true) => (*x - *y).abs() > tol_px,
            (fa, fb) => fa != fb,
        })
        .count();
    differ as f64 / n as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn terms(cores: usize) -> Terms {
        Terms {
            t_serial_ms: 2.0,
            t_serial_min_ms: 1.0,
            t_pair_ms: 3.0,
            t_pair_min_ms: 2.5,
            network: vec![NetworkTerm {
                hosts: 3,
                band_message_bytes: 1000,
                t_band_one_way_ms: 4.0,
                t_band_one_way_min_ms: 3.0,
                t_network_ms: 12.0,
            }],
            cores,
        }
    }

    #[test]
    fn predictions_match_eq4_worked_by_hand() {
        // Three hosts, T_stereo 90 ms, T_network = 3 × 4 ms = 12 ms:
        // eq. 4: 90 / 3 + 12 · 2 / 3 = 30 + 8 = 38 ms.
        let p = terms(8).predict(3, false, 90.0);
        assert!((p.eq4_ms - 38.0).abs() < 1e-12, "{p:?}");
        assert!((p.eq4_cpu_limited_ms - 38.0).abs() < 1e-12, "{p:?}");
        // extended: 2 × 3 (pair) + 2 (seam) + 88 / 3 + 8
        assert!(
            (p.model_ms - (6.0 + 2.0 + 88.0 / 3.0 + 8.0)).abs() < 1e-12,
            "{p:?}"
        );
        // Two cores for three hosts: the compute is divided by 2, not 3: 45 + 8.
        let p = terms(2).predict(3, false, 90.0);
        assert!((p.eq4_cpu_limited_ms - 53.0).abs() < 1e-12, "{p:?}");
        // Best case from the minima: T_network = 3 × 3 ms: 30 + 6.
        let p = terms(8).predict(3, true, 90.0);
        assert!((p.eq4_ms - 36.0).abs() < 1e-12, "{p:?}");
        // One host: no network, no pair: eq. 4 is T_stereo.
        let p = terms(8).predict(1, false, 90.0);
        assert_eq!(p.eq4_ms, 90.0);
    }
}
