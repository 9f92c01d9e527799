//! Real Zenoh sessions on loopback (explicit ports, no scouting): host 1 and workers in
//! threads of this process.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use parallax_image::{GrayImage, Image};
use parallax_matcher::{BlockMatcher, DisparityMatcher, MatcherParams};
use parallax_transport::{
    Host, HostOptions, Keys, ServeOutcome, SessionOptions, Worker, WorkerFault, WorkerOptions,
};
use zenoh::Wait;

const JOIN_TIMEOUT: Duration = Duration::from_secs(15);

fn params() -> MatcherParams {
    MatcherParams {
        correlation_window_size: 5,
        min_disparity: 0,
        disparity_range: 16,
        threads: 1,
        ..MatcherParams::default()
    }
}

/// The textured test pair of `width` x `height`.
fn builtin_pair(width: usize, height: usize) -> (GrayImage, GrayImage) {
    parallax_scene::texture::texture_pair(width, height).unwrap()
}

/// The textured pair and its single-host disparity map (what every merged map must equal).
fn pair_and_single_host_map(width: usize, height: usize) -> (GrayImage, GrayImage, Image<f32>) {
    let (left, right) = builtin_pair(width, height);
    let single = BlockMatcher::new(params())
        .unwrap()
        .compute(&left, &right)
        .unwrap();
    (left, right, single)
}

fn bits(d: &Image<f32>) -> Vec<u32> {
    d.data().iter().map(|v| v.to_bits()).collect()
}

struct WorkerThread {
    stop: Arc<AtomicBool>,
    handle: JoinHandle<ServeOutcome>,
}

/// A worker that connects to `endpoint`; after a fault it stays connected but silent.
fn spawn_worker(endpoint: &str, id: u64, fault: Option<WorkerFault>) -> WorkerThread {
    spawn_worker_holding(endpoint, id, fault, None)
}

/// [`spawn_worker`] with its own copy of a pair.
fn spawn_worker_holding(
    endpoint: &str,
    id: u64,
    fault: Option<WorkerFault>,
    local_pair: Option<(GrayImage, GrayImage)>,
) -> WorkerThread {
    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let endpoint = endpoint.to_string();
    let handle = std::thread::spawn(move || {
        let session = SessionOptions::peer_connecting(endpoint).open().unwrap();
        let options = WorkerOptions {
            id,
            threads: 1,
            keys: Keys::default(),
            fault,
            local_pair,
        };
        let mut worker = Worker::start(&session, options).unwrap();
        let outcome = worker.serve(|| s.load(Ordering::Relaxed)).unwrap();
        while !s.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(20));
        }
        drop(worker);
        session.close().wait().unwrap();
        outcome
    });
    WorkerThread { stop, handle }
}

impl WorkerThread {
    fn finish(self) -> ServeOutcome {
        self.stop.store(true, Ordering::Relaxed);
        self.handle.join().unwrap()
    }
}

fn host(endpoint: &str, max_workers: usize, deadline: Duration) -> (zenoh::Session, Host) {
    host_with(endpoint, max_workers, deadline, false)
}

fn host_with(
    endpoint: &str,
    max_workers: usize,
    deadline: Duration,
    pair_at_workers: bool,
) -> (zenoh::Session, Host) {
    let session = SessionOptions::peer_listening(endpoint).open().unwrap();
    let host = Host::new(
        &session,
        HostOptions {
            keys: Keys::default(),
            max_workers,
            deadline,
            params: params(),
            pair_at_workers,
        },
    )
    .unwrap();
    (session, host)
}

#[test]
fn merged_map_of_two_and_three_hosts_equals_single_host() {
    let (left, right, single) = pair_and_single_host_map(80, 61);
    let endpoint = "tcp/127.0.0.1:27411";
    let (session, mut host) = host(endpoint, 2, Duration::from_secs(20));
    let workers = [
        spawn_worker(endpoint, 1, None),
        spawn_worker(endpoint, 2, None),
    ];
    assert_eq!(host.wait_for_workers(2, JOIN_TIMEOUT).unwrap(), vec![1, 2]);
    for frame in 0..2 {
        let out = host.run_frame(frame, &left, &right).unwrap();
        assert_eq!(out.workers_used, vec![1, 2]);
        assert_eq!(out.recovered_bands, 0);
        assert_eq!(out.bands.len(), 3);
        assert_eq!(bits(&out.disparity), bits(&single), "frame {frame}");
    }
    // One worker only (N = 2).
    let mut host2 = Host::new(
        &session,
        HostOptions {
            keys: Keys::default(),
            max_workers: 1,
            deadline: Duration::from_secs(20),
            params: params(),
            pair_at_workers: false,
        },
    )
    .unwrap();
    host2.wait_for_workers(2, JOIN_TIMEOUT).unwrap();
    let out = host2.run_frame(7, &left, &right).unwrap();
    assert_eq!(out.workers_used.len(), 1);
    assert_eq!(out.recovered_bands, 0);
    assert_eq!(bits(&out.disparity), bits(&single));
    // A probe is answered with a positive latency.
    let lat = host2.probe(1, 10_000, 3, Duration::from_secs(5)).unwrap();
    assert_eq!(lat.len(), 3);
    assert!(lat.iter().all(|d| !d.is_zero()));
    for w in workers {
        assert_eq!(w.finish(), ServeOutcome::Stopped);
    }
    assert_eq!(host.drops().total(), 0);
}

#[test]
fn stalled_worker_is_recovered_by_deadline_and_late_joiner_is_used_next_frame() {
    let (left, right, single) = pair_and_single_host_map(64, 40);
    let endpoint = "tcp/127.0.0.1:27421";
    let (_session, mut host) = host(endpoint, 2, Duration::from_millis(700));
    let stalling = spawn_worker(endpoint, 11, Some(WorkerFault::StopAfterFrames(1)));
    host.wait_for_workers(1, JOIN_TIMEOUT).unwrap();

    let f0 = host.run_frame(0, &left, &right).unwrap();
    assert_eq!((f0.workers_used.clone(), f0.recovered_bands), (vec![11], 0));

    // Frame 1: the worker receives the pair and stalls; host 1 recomputes its band.
    let f1 = host.run_frame(1, &left, &right).unwrap();
    assert_eq!((f1.workers_used.clone(), f1.recovered_bands), (vec![11], 1));
    assert!(f1
        .bands
        .iter()
        .any(|b| b.recovered && b.worker_id == Some(11)));
    assert!(f1.t_response >= Duration::from_millis(700));
    assert_eq!(bits(&f1.disparity), bits(&single));

    // A worker joins; the silent one is not assigned again.
    let late = spawn_worker(endpoint, 12, None);
    host.wait_for_workers(2, JOIN_TIMEOUT).unwrap();
    let f2 = host.run_frame(2, &left, &right).unwrap();
    assert_eq!((f2.workers_used.clone(), f2.recovered_bands), (vec![12], 0));
    assert_eq!(bits(&f2.disparity), bits(&single));

    assert_eq!(stalling.finish(), ServeOutcome::Faulted { frame_id: 1 });
    assert_eq!(late.finish(), ServeOutcome::Stopped);
}

#[test]
fn garbage_on_the_wire_is_dropped_and_counted() {
    let (left, right, single) = pair_and_single_host_map(48, 32);
    let endpoint = "tcp/127.0.0.1:27431";
    let (_session, mut host) = host(endpoint, 1, Duration::from_secs(20));
    let worker = spawn_worker(endpoint, 21, None);
    host.wait_for_workers(1, JOIN_TIMEOUT).unwrap();
    // A run to be sure routes are in place.
    host.run_frame(0, &left, &right).unwrap();

    let vandal = SessionOptions::peer_connecting(endpoint).open().unwrap();
    let keys = Keys::default();
    let good_band = parallax_transport::wire::encode_band(1, 21, 0, &Image::new(48, 2, 1.0), 0);
    let mut bad_crc = good_band.clone();
    bad_crc[30] ^= 1;
    let mut bad_version = good_band.clone();
    bad_version[4] = 9;
    let garbage: Vec<Vec<u8>> = vec![
        vec![],
        b"hello".to_vec(),
        good_band[..good_band.len() / 2].to_vec(),
        bad_crc,
        bad_version,
        good_band.clone(), // well-formed but not for any frame in progress: stale
    ];
    for g in &garbage {
        vandal.put(keys.band(21), g.clone()).wait().unwrap();
        vandal.put(keys.pair(21), g.clone()).wait().unwrap();
    }
    // Let them arrive, then run a frame: it must still be complete and exact.
    std::thread::sleep(Duration::from_millis(300));
    let out = host.run_frame(1, &left, &right).unwrap();
    assert_eq!(out.recovered_bands, 0);
    assert_eq!(bits(&out.disparity), bits(&single));
    // On a loaded machine some may arrive only now.
    for _ in 0..100 {
        host.poll();
        if host.drops().total() >= garbage.len() as u64 {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let d = host.drops();
    assert_eq!(d.total(), garbage.len() as u64, "{d:?}");
    assert_eq!(d.bad_checksum, 1);
    assert_eq!(d.wrong_version, 1);
    assert_eq!(d.stale, 1);
    worker.finish();
}

/// With the pair at every host (paper Figure 1), host 1 sends triggers: workers holding the
/// same pair give the exact map; one holding another pair refuses, says why, and host 1
/// recomputes its band at once (long before the 20 s deadline).
#[test]
fn triggers_use_the_workers_own_pair_and_a_foreign_pair_is_refused() {
    let (left, right, single) = pair_and_single_host_map(80, 61);
    let endpoint = "tcp/127.0.0.1:27441";
    let (_session, mut host) = host_with(endpoint, 2, Duration::from_secs(20), true);
    let same = Some((left.clone(), right.clone()));
    let (other_left, other_right) = builtin_pair(80, 61);
    let mut other_left = other_left;
    other_left.data_mut()[100] ^= 0x55;
    let workers = [
        spawn_worker_holding(endpoint, 31, None, same),
        spawn_worker_holding(endpoint, 32, None, Some((other_left, other_right))),
    ];
    host.wait_for_workers(2, JOIN_TIMEOUT).unwrap();
    let out = host.run_frame(0, &left, &right).unwrap();
    assert_eq!(bits(&out.disparity), bits(&single));
    assert_eq!(out.recovered_bands, 1, "worker 32 holds another pair");
    let recovered: Vec<_> = out.bands.iter().filter(|b| b.recovered).collect();
    assert_eq!(recovered.len(), 1);
    assert_eq!(recovered[0].worker_id, Some(32));
    assert_eq!(out.refusals.len(), 1);
    assert_eq!(out.refusals[0].0, 32);
    assert!(
        out.refusals[0].1.contains("another pair"),
        "{}",
        out.refusals[0].1
    );
    assert!(
        out.t_response < Duration::from_secs(10),
        "{:?}",
        out.t_response
    );
    // worker 31's band came over the network, computed on its own copy
    assert!(out
        .bands
        .iter()
        .any(|b| b.worker_id == Some(31) && !b.recovered));
    for w in workers {
        assert_eq!(w.finish(), ServeOutcome::Stopped);
    }
}

/// A forger that reads worker 41's pair and at once answers it with a band that claims to
/// be worker 41's, but on another worker's key: the host takes a band only from the key of
/// the worker its body names (and that was assigned), so it is counted and never merged.
#[test]
fn a_band_on_another_workers_key_is_counted_not_merged() {
    use parallax_transport::wire::{self, Message};
    let (left, right, single) = pair_and_single_host_map(64, 48);
    let endpoint = "tcp/127.0.0.1:27451";
    let (_session, mut host) = host(endpoint, 1, Duration::from_secs(20));
    let worker = spawn_worker(endpoint, 41, None);
    host.wait_for_workers(1, JOIN_TIMEOUT).unwrap();
    host.run_frame(0, &left, &right).unwrap();

    let forger = SessionOptions::peer_connecting(endpoint).open().unwrap();
    let keys = Keys::default();
    let wrong_key = keys.band(42);
    let sender = forger.clone();
    let forged = Arc::new(std::sync::atomic::AtomicU64::new(0));
    let count = forged.clone();
    let _sub = forger
        .declare_subscriber(keys.pair(41))
        .callback(move |s| {
            let bytes = s.payload().to_bytes();
            if let Ok(Message::Pair(p)) = wire::decode(&bytes) {
                if let Some(rows) = p.rows_for(41) {
                    let fake = Image::new(p.width, rows.len(), 3.0);
                    let band = wire::encode_band(p.frame_id, 41, rows.start, &fake, 0);
                    sender.put(&wrong_key, band).wait().unwrap();
                    count.fetch_add(1, Ordering::Relaxed);
                }
            }
        })
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(300));
    for frame in 1..4 {
        let out = host.run_frame(frame, &left, &right).unwrap();
        assert_eq!(bits(&out.disparity), bits(&single), "frame {frame}");
    }
    for _ in 0..100 {
        host.poll();
        if host.drops().wrong_key >= 3 {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(
        forged.load(Ordering::Relaxed),
        3,
        "the forger read every pair"
    );
    let d = host.drops();
    assert_eq!(d.wrong_key, 3, "{d:?}");
    worker.finish();
}
