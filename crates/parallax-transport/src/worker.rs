//! A distributed-stereo worker (hosts 2..N of the paper's Figure 1): waits for pairs,
//! computes the rows host 1 assigned it, publishes its band.

use std::sync::mpsc::{channel, Receiver, RecvTimeoutError};
use std::time::{Duration, Instant};

use parallax_image::GrayImage;
use parallax_matcher::{DisparityMatcher, Matcher};
use zenoh::bytes::ZBytes;
use zenoh::Wait;

use crate::error::{with_causes, TransportError};
use crate::keys::Keys;
use crate::session::express_put;
use crate::wire::{self, DropCounts, Message};

/// Deliberate faults, for tests of host 1's recovery (hidden CLI flags).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WorkerFault {
    /// Stop (return [`ServeOutcome::Faulted`]) on receiving the assigned pair after this many
    /// frames were served, without answering it.
    StopAfterFrames(u64),
}

/// Worker settings.
#[derive(Clone, Debug)]
pub struct WorkerOptions {
    /// Unique among the workers of one host.
    pub id: u64,
    /// Matcher threads (overrides the pair's parameters; results do not depend on it).
    pub threads: usize,
    pub keys: Keys,
    pub fault: Option<WorkerFault>,
    /// This host's own copy of the pair (left, right), for host 1's triggers (the paper's
    /// Figure 1: every host receives the pair from the cameras, not over the network).
    pub local_pair: Option<(GrayImage, GrayImage)>,
}

/// What the worker did so far.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct WorkerStats {
    pub frames_served: u64,
    pub probes_answered: u64,
    /// Pairs not assigned to this worker, or superseded by a newer pair before being served.
    pub pairs_skipped: u64,
    pub drops: DropCounts,
}

/// Why [`Worker::serve`] returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ServeOutcome {
    /// The stop condition became true.
    Stopped,
    /// The configured fault was reached (the pair of this frame was received, not answered).
    Faulted { frame_id: u64 },
}

enum Event {
    Pair(ZBytes),
    Probe(ZBytes),
}

/// A worker bound to a session: its liveliness token announces it to host 1.
pub struct Worker {
    session: zenoh::Session,
    options: WorkerOptions,
    rx: Receiver<Event>,
    band_key: String,
    probe_reply_key: String,
    matcher: Option<(Vec<u8>, Matcher)>,
    /// `WorkerOptions::local_pair` with its digest.
    local: Option<LocalPair>,
    stats: WorkerStats,
    _subscribers: Vec<zenoh::pubsub::Subscriber<()>>,
    _token: zenoh::liveliness::LivelinessToken,
}

/// A worker's own copy of the pair.
struct LocalPair {
    left: GrayImage,
    right: GrayImage,
    digest: u32,
}

/// Slice of time between checks of the stop condition.
const STOP_POLL: Duration = Duration::from_millis(50);

impl Worker {
    /// Subscribes to pairs and probes and declares the liveliness token.
    pub fn start(
        session: &zenoh::Session,
        mut options: WorkerOptions,
    ) -> Result<Self, TransportError> {
        let (tx, rx) = channel();
        let keys = &options.keys;
        let tx_pair = tx.clone();
        let pair_key = keys.pair(options.id);
        let pair_sub = session
            .declare_subscriber(&pair_key)
            .callback(move |s| {
                let _ = tx_pair.send(Event::Pair(s.payload().clone()));
            })
            .wait()
            .map_err(|e| TransportError::zenoh(format!("subscribing to {pair_key}"), e))?;
        let probe_sub = session
            .declare_subscriber(keys.probe(options.id))
            .callback(move |s| {
                let _ = tx.send(Event::Probe(s.payload().clone()));
            })
            .wait()
            .map_err(|e| TransportError::zenoh("subscribing to probes", e))?;
        let token = session
            .liveliness()
            .declare_token(keys.worker(options.id))
            .wait()
            .map_err(|e| TransportError::zenoh("declaring the worker's liveliness token", e))?;
        let local = options.local_pair.take().map(|(left, right)| LocalPair {
            digest: wire::pair_digest(&left, &right),
            left,
            right,
        });
        Ok(Self {
            session: session.clone(),
            band_key: keys.band(options.id),
            probe_reply_key: keys.probe_reply(options.id),
            options,
            rx,
            matcher: None,
            local,
            stats: WorkerStats::default(),
            _subscribers: vec![pair_sub, probe_sub],
            _token: token,
        })
    }

    pub fn id(&self) -> u64 {
        self.options.id
    }

    pub fn stats(&self) -> WorkerStats {
        self.stats
    }

    fn put(&self, key: &str, message: Vec<u8>) -> Result<(), TransportError> {
        express_put(&self.session, key, message)
    }

    /// Serves pairs and probes until `stop()` is true or the configured fault is reached.
    pub fn serve(&mut self, stop: impl Fn() -> bool) -> Result<ServeOutcome, TransportError> {
        loop {
            if stop() {
                return Ok(ServeOutcome::Stopped);
            }
            let first = match self.rx.recv_timeout(STOP_POLL) {
                Ok(e) => e,
                Err(RecvTimeoutError::Timeout) => continue,
                Err(RecvTimeoutError::Disconnected) => return Ok(ServeOutcome::Stopped),
            };
            // Answer every probe; of several queued pairs serve only the newest.
            let mut latest_pair = None;
            for event in std::iter::once(first).chain(self.rx.try_iter().collect::<Vec<_>>()) {
                match event {
                    Event::Probe(p) => self.answer_probe(&p)?,
                    Event::Pair(p) => {
                        if latest_pair.replace(p).is_some() {
                            self.stats.pairs_skipped += 1;
                        }
                    }
                }
            }
            if let Some(pair) = latest_pair {
                if let Some(outcome) = self.serve_pair(&pair)? {
                    return Ok(outcome);
                }
            }
        }
    }

    fn answer_probe(&mut self, payload: &ZBytes) -> Result<(), TransportError> {
        let bytes = payload.to_bytes();
        match wire::decode(&bytes) {
            Ok(Message::Probe(p)) if p.worker_id == self.options.id => {
                let reply = wire::encode_probe(p.sequence, self.options.id, p.payload, true);
                self.put(&self.probe_reply_key, reply)?;
                self.stats.probes_answered += 1;
            }
            Ok(_) => self.stats.drops.stale += 1,
            Err(e) => self.stats.drops.record(&e),
        }
        Ok(())
    }

    fn serve_pair(&mut self, payload: &ZBytes) -> Result<Option<ServeOutcome>, TransportError> {
        let bytes = payload.to_bytes();
        let pair = match wire::decode(&bytes) {
            Ok(Message::Pair(p)) => p,
            Ok(_) => {
                self.stats.drops.stale += 1;
                return Ok(None);
            }
            Err(e) => {
                self.stats.drops.record(&e);
                return Ok(None);
            }
        };
        let Some(rows) = pair.rows_for(self.options.id) else {
            self.stats.pairs_skipped += 1;
            return Ok(None);
        };
        if let Some(WorkerFault::StopAfterFrames(n)) = self.options.fault {
            if self.stats.frames_served >= n {
                return Ok(Some(ServeOutcome::Faulted {
                    frame_id: pair.frame_id,
                }));
            }
        }
        let mut params = match pair.params() {
            Ok(p) => p,
            Err(e) => {
                self.stats.drops.record(&e);
                return Ok(None);
            }
        };
        params.threads = self.options.threads;
        let carried;
        let (left, right, local) = if pair.is_trigger() {
            // our own copy of the pair, if it is the one host 1 means
            match &self.local {
                Some(l)
                    if l.digest == pair.digest
                        && l.left.width() == pair.width
                        && l.left.height() == pair.height =>
                {
                    (&l.left, &l.right, rows.clone())
                }
                held => {
                    let reason = format!(
                        "host 1 sends no pixels (pair digest {:08x}, {}x{}) and worker {} {}; \
                         start it with --local-pair and the same input as host 1",
                        pair.digest,
                        pair.width,
                        pair.height,
                        self.options.id,
                        match held {
                            Some(l) => format!(
                                "holds another pair (digest {:08x}, {}x{})",
                                l.digest,
                                l.left.width(),
                                l.left.height()
                            ),
                            None => "holds none".to_string(),
                        }
                    );
                    if self.stats.drops.not_held == 0 {
                        eprintln!(
                            "worker {}: frame {}: {reason}",
                            self.options.id, pair.frame_id
                        );
                    }
                    self.stats.drops.not_held += 1;
                    // tell host 1 now, so it recomputes the band without waiting for the deadline
                    let refusal = wire::encode_refusal(pair.frame_id, self.options.id, &reason);
                    self.put(&self.band_key, refusal)?;
                    return Ok(None);
                }
            }
        } else {
            carried = match pair.images() {
                Ok(imgs) => imgs,
                Err(e) => {
                    self.stats.drops.record(&e);
                    return Ok(None);
                }
            };
            // the message carries only the rows the band reads: match in their coordinates
            let first = pair.image_rows.start;
            (&carried.0, &carried.1, rows.start - first..rows.end - first)
        };
        let started = Instant::now();
        let band = match Self::matcher_for(&mut self.matcher, pair.params_json, params) {
            Ok(m) => m.compute_rows_speckled_fixed(left, right, local),
            Err(e) => Err(e),
        };
        let band = match band {
            Ok(b) => b,
            Err(e) => {
                // Bad parameters or sizes from the host: refuse this frame, keep serving.
                eprintln!(
                    "worker {}: frame {}: {}",
                    self.options.id,
                    pair.frame_id,
                    with_causes(&e)
                );
                self.stats.drops.malformed += 1;
                return Ok(None);
            }
        };
        let compute_us = u32::try_from(started.elapsed().as_micros()).unwrap_or(u32::MAX);
        let message = wire::encode_band_fixed(
            pair.frame_id,
            self.options.id,
            rows.start,
            &band,
            compute_us,
        );
        self.put(&self.band_key, message)?;
        self.stats.frames_served += 1;
        Ok(None)
    }

    /// The cached matcher if the parameters are the same, else a new one.
    fn matcher_for<'m>(
        cache: &'m mut Option<(Vec<u8>, Matcher)>,
        params_json: &[u8],
        params: parallax_matcher::MatcherParams,
    ) -> Result<&'m mut Matcher, parallax_matcher::MatchError> {
        let cached = match cache.take() {
            Some((json, m)) if json.as_slice() == params_json => (json, m),
            _ => (params_json.to_vec(), Matcher::new(params)?),
        };
        Ok(&mut cache.insert(cached).1)
    }
}
