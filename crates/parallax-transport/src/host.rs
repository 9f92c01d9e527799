//! Host 1 of the paper's Figure 1: sends each worker the rows of the pair its band reads (or
//! a trigger, when the workers hold the pair), computes its own band, merges the workers'
//! bands, settles the speckle regions across the seams, and recomputes any band that misses
//! its deadline.

use std::collections::{BTreeMap, BTreeSet};
use std::ops::Range;
use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use parallax_image::{GrayImage, Image, INVALID_DISPARITY};
use parallax_matcher::{DisparityMatcher, Matcher, MatcherParams, SpeckleScratch};
use zenoh::bytes::ZBytes;
use zenoh::sample::SampleKind;
use zenoh::Wait;

use crate::bands::{finish_merged, split_rows};
use crate::error::TransportError;
use crate::keys::{id_of_key, Keys};
use crate::session::{express_publisher, express_put};
use crate::wire::{self, Assignment, DropCounts, Message, PairRows};

/// Host 1's settings.
#[derive(Clone, Debug)]
pub struct HostOptions {
    pub keys: Keys,
    /// At most this many workers are used per frame (N − 1).
    pub max_workers: usize,
    /// A band not received this long after the frame started is recomputed by host 1.
    pub deadline: Duration,
    pub params: MatcherParams,
    /// The workers hold the pair themselves (the paper's Figure 1: every host receives it
    /// from the cameras): host 1 sends triggers with the pair's digest instead of pixels.
    pub pair_at_workers: bool,
}

/// One band of one frame.
#[derive(Clone, Debug, serde::Serialize)]
pub struct BandReport {
    /// `None`: host 1's own band.
    pub worker_id: Option<u64>,
    pub rows: Range<usize>,
    /// The band's compute time where it was computed, ms.
    pub compute_ms: f64,
    /// When the band was merged, ms after the frame started.
    pub merged_at_ms: f64,
    /// The worker missed the deadline (or left) and host 1 computed the band itself.
    pub recovered: bool,
}

/// One distributed frame.
#[derive(Clone, Debug)]
pub struct FrameOutcome {
    pub frame_id: u64,
    /// The merged, finished disparity map.
    pub disparity: Image<f32>,
    /// From the start of the frame (before the pair is published) to the finished map.
    pub t_response: Duration,
    /// Time to encode and publish the pair, ms.
    pub publish_ms: f64,
    /// Bands host 1 had to recompute.
    pub recovered_bands: usize,
    /// Workers the frame was split over (host 1 not included).
    pub workers_used: Vec<u64>,
    pub bands: Vec<BandReport>,
    /// Workers that refused their band this frame, and why (their bands were recovered).
    pub refusals: Vec<(u64, String)>,
}

/// The frame being merged.
struct FrameState {
    id: u64,
    assigned: BTreeMap<u64, Range<usize>>,
    merged: Image<f32>,
    /// Worker → (its compute time ms, when its band was merged).
    received: BTreeMap<u64, (f64, Instant)>,
    /// Worker → why it refused this frame.
    refused: BTreeMap<u64, String>,
}

/// A message and the worker id of the key it came on (`None`: the key names no id).
enum Event {
    Band(Option<u64>, ZBytes),
    ProbeReply(Option<u64>, ZBytes),
    Joined(u64),
    Left(u64),
}

/// Host 1, bound to a session.
pub struct Host {
    session: zenoh::Session,
    options: HostOptions,
    rx: Receiver<Event>,
    /// One publisher per worker: each gets only the rows of the pair its band reads.
    pair_publishers: BTreeMap<u64, zenoh::pubsub::Publisher<'static>>,
    matcher: Matcher,
    /// Buffers of the seam pass of the speckle filter over the merged map.
    speckle: SpeckleScratch,
    live: BTreeSet<u64>,
    /// Workers that missed a deadline and have not been heard from since.
    suspects: BTreeSet<u64>,
    drops: DropCounts,
    current_frame: Option<FrameState>,
    probe_replies: Vec<(u64, u64, Instant)>,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
}

impl Host {
    /// Subscribes to bands, probe replies and the workers' liveliness.
    pub fn new(session: &zenoh::Session, options: HostOptions) -> Result<Self, TransportError> {
        let keys = options.keys.clone();
        let (tx, rx) = channel();
        let tx_band = tx.clone();
        let bands = session
            .declare_subscriber(keys.bands())
            .callback(move |s| {
                let key_id = id_of_key(s.key_expr().as_str());
                let _ = tx_band.send(Event::Band(key_id, s.payload().clone()));
            })
            .wait()
            .map_err(|e| TransportError::zenoh("subscribing to bands", e))?;
        let tx_probe = tx.clone();
        let probes = session
            .declare_subscriber(keys.probe_replies())
            .callback(move |s| {
                let key_id = id_of_key(s.key_expr().as_str());
                let _ = tx_probe.send(Event::ProbeReply(key_id, s.payload().clone()));
            })
            .wait()
            .map_err(|e| TransportError::zenoh("subscribing to probe replies", e))?;
        let workers = session
            .liveliness()
            .declare_subscriber(keys.workers())
            .history(true)
            .callback(move |s| {
                if let Some(id) = id_of_key(s.key_expr().as_str()) {
                    let _ = tx.send(match s.kind() {
                        SampleKind::Put => Event::Joined(id),
                        SampleKind::Delete => Event::Left(id),
                    });
                }
            })
            .wait()
            .map_err(|e| TransportError::zenoh("subscribing to worker liveliness", e))?;
        let matcher = Matcher::new(options.params.clone())?;
        Ok(Self {
            session: session.clone(),
            options,
            rx,
            pair_publishers: BTreeMap::new(),
            matcher,
            speckle: SpeckleScratch::default(),
            live: BTreeSet::new(),
            suspects: BTreeSet::new(),
            drops: DropCounts::default(),
            current_frame: None,
            probe_replies: Vec::new(),
            _subscribers: vec![bands, probes, workers],
        })
    }

    /// Messages dropped so far (malformed, wrong version or checksum, stale).
    pub fn drops(&self) -> DropCounts {
        self.drops
    }

    /// Workers whose liveliness token is present.
    pub fn live_workers(&self) -> Vec<u64> {
        self.live.iter().copied().collect()
    }

    /// Handles every event already queued.
    pub fn poll(&mut self) {
        while let Ok(e) = self.rx.try_recv() {
            self.handle(e);
        }
    }

    fn handle(&mut self, event: Event) {
        match event {
            Event::Joined(id) => {
                self.live.insert(id);
            }
            Event::Left(id) => {
                self.live.remove(&id);
                self.suspects.remove(&id);
            }
            Event::Band(key_id, payload) => self.handle_band(key_id, &payload),
            Event::ProbeReply(key_id, payload) => {
                let bytes = payload.to_bytes();
                match wire::decode(&bytes) {
                    Ok(Message::ProbeReply(p)) if key_id != Some(p.worker_id) => {
                        self.drops.wrong_key += 1
                    }
                    Ok(Message::ProbeReply(p)) => {
                        self.suspects.remove(&p.worker_id);
                        self.probe_replies
                            .push((p.worker_id, p.sequence, Instant::now()));
                    }
                    Ok(_) => self.drops.stale += 1,
                    Err(e) => self.drops.record(&e),
                }
            }
        }
    }

    /// A band (or refusal) is taken only from the key of the worker its body names, and
    /// only if that worker was assigned exactly these rows of this frame: no worker can
    /// answer for another, whatever its message claims.
    fn handle_band(&mut self, key_id: Option<u64>, payload: &ZBytes) {
        let bytes = payload.to_bytes();
        let band = match wire::decode(&bytes) {
            Ok(Message::Band(b)) if key_id != Some(b.worker_id) => {
                self.drops.wrong_key += 1;
                return;
            }
            Ok(Message::Refusal(r)) if key_id != Some(r.worker_id) => {
                self.drops.wrong_key += 1;
                return;
            }
            Ok(Message::Band(b)) => b,
            Ok(Message::Refusal(r)) => {
                // no sign of life for the suspects list: the worker cannot serve
                match self.current_frame.as_mut() {
                    Some(f) if f.id == r.frame_id && f.assigned.contains_key(&r.worker_id) => {
                        f.refused.insert(r.worker_id, r.reason);
                    }
                    _ => self.drops.stale += 1,
                }
                return;
            }
            Ok(_) => {
                self.drops.stale += 1;
                return;
            }
            Err(e) => {
                self.drops.record(&e);
                return;
            }
        };
        // Any well-formed band is a sign of life.
        self.suspects.remove(&band.worker_id);
        let Some(frame) = self.current_frame.as_mut() else {
            self.drops.stale += 1;
            return;
        };
        let expected = (frame.id == band.frame_id)
            .then(|| frame.assigned.get(&band.worker_id))
            .flatten();
        if expected != Some(&band.rows) || frame.received.contains_key(&band.worker_id) {
            self.drops.stale += 1;
            return;
        }
        // The one copy: from the received buffer into the merged map.
        match band.write_into(&mut frame.merged) {
            Ok(()) => {
                frame.received.insert(
                    band.worker_id,
                    (f64::from(band.compute_us) / 1e3, Instant::now()),
                );
            }
            Err(e) => self.drops.record(&e),
        }
    }

    /// Waits until at least `n` workers are live (or `timeout` passes); returns the live ones.
    pub fn wait_for_workers(
        &mut self,
        n: usize,
        timeout: Duration,
    ) -> Result<Vec<u64>, TransportError> {
        let until = Instant::now() + timeout;
        self.poll();
        while self.live.len() < n {
            let now = Instant::now();
            if now >= until {
                return Err(TransportError::Timeout {
                    what: format!("{n} workers (have {})", self.live.len()),
                    waited_ms: timeout.as_millis() as u64,
                });
            }
            match self.rx.recv_timeout(until - now) {
                Ok(e) => self.handle(e),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }
        Ok(self.live_workers())
    }

    /// One-way latencies (round trip / 2) of `runs` probes of `message_bytes` to `worker`.
    pub fn probe(
        &mut self,
        worker: u64,
        message_bytes: usize,
        runs: usize,
        timeout: Duration,
    ) -> Result<Vec<Duration>, TransportError> {
        let payload = vec![
            0xA5u8;
            message_bytes
                .saturating_sub(wire::HEADER_BYTES + wire::TRAILER_BYTES + 8)
        ];
        let key = self.options.keys.probe(worker);
        let mut out = Vec::with_capacity(runs);
        for seq in 0..runs as u64 {
            let message = wire::encode_probe(seq, worker, &payload, false);
            self.probe_replies.clear();
            let sent = Instant::now();
            express_put(&self.session, &key, message)?;
            let until = sent + timeout;
            loop {
                if let Some(&(_, _, at)) = self
                    .probe_replies
                    .iter()
                    .find(|(w, s, _)| *w == worker && *s == seq)
                {
                    out.push((at - sent) / 2);
                    break;
                }
                let now = Instant::now();
                if now >= until {
                    return Err(TransportError::Timeout {
                        what: format!("probe reply {seq} from worker {worker}"),
                        waited_ms: timeout.as_millis() as u64,
                    });
                }
                match self.rx.recv_timeout(until - now) {
                    Ok(e) => self.handle(e),
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(TransportError::Invalid("host event channel closed".into()))
                    }
                }
            }
        }
        Ok(out)
    }

    /// Runs one frame over host 1 and up to `max_workers` live, responsive workers.
    pub fn run_frame(
        &mut self,
        frame_id: u64,
        left: &GrayImage,
        right: &GrayImage,
    ) -> Result<FrameOutcome, TransportError> {
        let started = Instant::now();
        self.poll();
        let workers: Vec<u64> = self
            .live
            .iter()
            .filter(|w| !self.suspects.contains(w))
            .take(self.options.max_workers)
            .copied()
            .collect();
        let bands = split_rows(left.height(), workers.len() + 1);
        let own_rows = bands[0].clone();
        let assigned: BTreeMap<u64, Range<usize>> = workers
            .iter()
            .copied()
            .zip(bands[1..].iter().cloned())
            .collect();
        let assignments: Vec<Assignment> = assigned
            .iter()
            .map(|(&worker_id, rows)| Assignment {
                worker_id,
                rows: rows.clone(),
            })
            .collect();
        self.current_frame = Some(FrameState {
            id: frame_id,
            assigned: assigned.clone(),
            merged: Image::new(left.width(), left.height(), INVALID_DISPARITY),
            received: BTreeMap::new(),
            refused: BTreeMap::new(),
        });
        let t_publish = Instant::now();
        let digest = (self.options.pair_at_workers && !assignments.is_empty())
            .then(|| wire::pair_digest(left, right));
        for a in &assignments {
            let rows = match digest {
                Some(digest) => PairRows::Trigger { digest },
                None => {
                    let carried = self
                        .options
                        .params
                        .input_rows(a.rows.clone(), left.height());
                    PairRows::Carried(carried)
                }
            };
            let message = wire::encode_pair(
                frame_id,
                &self.options.params,
                std::slice::from_ref(a),
                left,
                right,
                rows,
            )?;
            self.pair_publisher(a.worker_id)?
                .put(message)
                .wait()
                .map_err(|e| TransportError::zenoh("publishing the pair", e))?;
        }

        let publish_ms = ms_since(t_publish);
        let t_own = Instant::now();
        let own = self
            .matcher
            .compute_rows_speckled(left, right, own_rows.clone())?;
        let own_ms = t_own.elapsed().as_secs_f64() * 1e3;
        let mut reports = vec![BandReport {
            worker_id: None,
            rows: own_rows,
            compute_ms: own_ms,
            merged_at_ms: ms_since(started),
            recovered: false,
        }];

        // Wait for the workers' bands until the deadline, or until a worker leaves.
        let deadline_at = started + self.options.deadline;
        loop {
            self.poll();
            let outstanding = match &self.current_frame {
                Some(f) => assigned
                    .keys()
                    .filter(|w| {
                        !f.received.contains_key(w)
                            && !f.refused.contains_key(w)
                            && self.live.contains(w)
                    })
                    .count(),
                None => 0,
            };
            let now = Instant::now();
            if outstanding == 0 || now >= deadline_at {
                break;
            }
            match self.rx.recv_timeout(deadline_at - now) {
                Ok(e) => self.handle(e),
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
        }

        let Some(FrameState {
            mut merged,
            received,
            refused,
            ..
        }) = self.current_frame.take()
        else {
            return Err(TransportError::Invalid("frame state lost".into()));
        };
        paste_rows(&mut merged, reports[0].rows.start, &own);
        let mut recovered = 0;
        for (&worker, rows) in &assigned {
            match received.get(&worker) {
                Some(&(compute_ms, at)) => {
                    reports.push(BandReport {
                        worker_id: Some(worker),
                        rows: rows.clone(),
                        compute_ms,
                        merged_at_ms: (at - started).as_secs_f64() * 1e3,
                        recovered: false,
                    });
                }
                None => {
                    self.suspects.insert(worker);
                    let t = Instant::now();
                    let band = self
                        .matcher
                        .compute_rows_speckled(left, right, rows.clone())?;
                    let compute_ms = t.elapsed().as_secs_f64() * 1e3;
                    paste_rows(&mut merged, rows.start, &band);
                    recovered += 1;
                    reports.push(BandReport {
                        worker_id: Some(worker),
                        rows: rows.clone(),
                        compute_ms,
                        merged_at_ms: ms_since(started),
                        recovered: true,
                    });
                }
            }
        }
        let starts: Vec<usize> = bands.iter().map(|b| b.start).collect();
        finish_merged(
            &self.options.params,
            &mut merged,
            &starts,
            &mut self.speckle,
        );
        Ok(FrameOutcome {
            frame_id,
            disparity: merged,
            t_response: started.elapsed(),
            publish_ms,
            recovered_bands: recovered,
            workers_used: workers,
            bands: reports,
            refusals: refused.into_iter().collect(),
        })
    }
}

impl Host {
    /// The publisher of worker `id`'s pair messages, declared on first use.
    fn pair_publisher(
        &mut self,
        id: u64,
    ) -> Result<&zenoh::pubsub::Publisher<'static>, TransportError> {
        if !self.pair_publishers.contains_key(&id) {
            let key = self.options.keys.pair(id);
            let publisher = express_publisher(&self.session, key, "a pair publisher")?;
            self.pair_publishers.insert(id, publisher);
        }
        self.pair_publishers
            .get(&id)
            .ok_or_else(|| TransportError::Invalid(format!("no pair publisher for worker {id}")))
    }
}

fn ms_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// Copies `band` into `merged` starting at row `first_row`.
fn paste_rows(merged: &mut Image<f32>, first_row: usize, band: &Image<f32>) {
    let w = merged.width();
    let start = first_row * w;
    let n = band.len().min(merged.len().saturating_sub(start));
    merged.data_mut()[start..start + n].copy_from_slice(&band.data()[..n]);
}
