//! The secure mode with real Zenoh sessions on loopback: TLS with mutual certificates and
//! access control. Host 1 and worker 1 of one cluster give the exact map; a peer holding a
//! certificate of another CA never gets a session; and a peer holding the same CA's worker-2
//! certificate (a stolen worker key, without its access control) can neither read worker 1's
//! pairs, nor get a band on worker 1's key to host 1, nor pass as another worker; what it may
//! send on its own band key in worker 1's name is refused by host 1's key check.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Duration;

use parallax_image::Image;
use parallax_matcher::{BlockMatcher, DisparityMatcher, MatcherParams};
use parallax_transport::certs::{write_cluster, ClusterSpec, Identity, Role};
use parallax_transport::secure::{stereo_grants, SecureOptions};
use parallax_transport::wire;
use parallax_transport::{Host, HostOptions, Keys, SessionOptions, Worker, WorkerOptions};
use zenoh::Wait;

const JOIN_TIMEOUT: Duration = Duration::from_secs(20);

fn params() -> MatcherParams {
    MatcherParams {
        correlation_window_size: 5,
        min_disparity: 0,
        disparity_range: 16,
        threads: 1,
        ..MatcherParams::default()
    }
}

fn cluster(name: &str, workers: u64) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("plx-secure-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let spec = ClusterSpec {
        workers,
        extra_sans: vec![],
        valid_days: 2,
    };
    write_cluster(&dir, &spec, false).unwrap();
    dir
}

/// The options of `role` in `dir`'s cluster, with the stereo access control.
fn secure(dir: &Path, role: Role) -> SessionOptions {
    SessionOptions {
        tls: Some(SecureOptions {
            identity: Identity::load(dir, role).unwrap(),
            grants: stereo_grants(&Keys::default(), role),
        }),
        ..SessionOptions::default()
    }
}

/// What an intruder holding `role`'s files of `dir` runs: TLS, no access control of its own.
fn intruder(dir: &Path, role: Role, endpoint: &str) -> zenoh::Session {
    let mut o = secure(dir, role);
    o.connect.push(endpoint.to_string());
    o.overrides
        .push(("access_control/enabled".into(), "false".into()));
    o.open().unwrap()
}

fn bits(d: &Image<f32>) -> Vec<u32> {
    d.data().iter().map(|v| v.to_bits()).collect()
}

#[test]
fn tls_cluster_gives_the_exact_map_and_keeps_others_out() {
    let ours = cluster("ours", 2);
    let theirs = cluster("theirs", 2);
    let endpoint = "tls/127.0.0.1:27461";
    let (left, right) = parallax_scene::texture::texture_pair(64, 48).unwrap();
    let single = BlockMatcher::new(params())
        .unwrap()
        .compute(&left, &right)
        .unwrap();

    let mut host_options = secure(&ours, Role::Host);
    host_options.listen.push(endpoint.into());
    let session = host_options.open().unwrap();
    let mut host = Host::new(
        &session,
        HostOptions {
            keys: Keys::default(),
            max_workers: 2,
            deadline: Duration::from_secs(2),
            params: params(),
            pair_at_workers: false,
        },
    )
    .unwrap();

    let stop = Arc::new(AtomicBool::new(false));
    let s = stop.clone();
    let dir = ours.clone();
    let worker = std::thread::spawn(move || {
        let mut o = secure(&dir, Role::Worker(1));
        o.connect.push(endpoint.into());
        let session = o.open().unwrap();
        let mut w = Worker::start(
            &session,
            WorkerOptions {
                id: 1,
                threads: 1,
                keys: Keys::default(),
                fault: None,
                local_pair: None,
            },
        )
        .unwrap();
        w.serve(|| s.load(Ordering::Relaxed)).unwrap();
        let stats = w.stats();
        drop(w);
        session.close().wait().unwrap();
        stats
    });
    assert_eq!(host.wait_for_workers(1, JOIN_TIMEOUT).unwrap(), vec![1]);
    let f0 = host.run_frame(0, &left, &right).unwrap();
    assert_eq!((f0.workers_used.clone(), f0.recovered_bands), (vec![1], 0));
    assert_eq!(bits(&f0.disparity), bits(&single));

    // Another CA's worker 1 and a holder of our worker 2's key, both without access control.
    let keys = Keys::default();
    let foreign = intruder(&theirs, Role::Worker(1), endpoint);
    let stolen = intruder(&ours, Role::Worker(2), endpoint);
    let read = Arc::new(AtomicU64::new(0));
    let mut subs = Vec::new();
    for s in [&foreign, &stolen] {
        let r = read.clone();
        subs.push(
            s.declare_subscriber(format!("{}/pair/*", keys.prefix()))
                .callback(move |_| {
                    r.fetch_add(1, Ordering::Relaxed);
                })
                .wait()
                .unwrap(),
        );
    }
    // worker 2's identity claiming worker 7's and worker 1's places
    let _t7 = stolen
        .liveliness()
        .declare_token(keys.worker(7))
        .wait()
        .unwrap();
    let _t1 = foreign
        .liveliness()
        .declare_token(keys.worker(2))
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    let rows = f0
        .bands
        .iter()
        .find(|b| b.worker_id == Some(1))
        .unwrap()
        .rows
        .clone();
    for frame in 1..4u64 {
        // forged bands for the coming frame, on worker 1's key and on a wrong key
        let fake = Image::new(64, rows.len(), 3.0);
        for s in [&foreign, &stolen] {
            let band = wire::encode_band(frame, 1, rows.start, &fake, 0);
            s.put(keys.band(1), band.clone()).wait().unwrap();
            s.put(keys.band(2), band).wait().unwrap();
        }
        let out = host.run_frame(frame, &left, &right).unwrap();
        assert_eq!(out.workers_used, vec![1], "frame {frame}");
        assert_eq!(bits(&out.disparity), bits(&single), "frame {frame}");
    }
    // Access control dropped everything on worker 1's key before host 1's application saw
    // it; what worker 2's key may publish on its own key (band/2) reached host 1 and was
    // refused there, as its body names worker 1: the two layers, one behind the other.
    for _ in 0..40 {
        host.poll();
        if host.drops().wrong_key >= 3 {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let d = host.drops();
    assert_eq!((d.wrong_key, d.total()), (3, 3), "{d:?}");
    assert_eq!(host.live_workers(), vec![1]);
    assert_eq!(read.load(Ordering::Relaxed), 0, "an intruder read a pair");

    // The foreign peer has no link at all; the stolen key has one, filtered.
    let links = |s: &zenoh::Session| s.info().peers_zid().wait().count();
    assert_eq!(links(&foreign), 0, "a peer of another CA got a session");
    assert_eq!(links(&stolen), 1);

    stop.store(true, Ordering::Relaxed);
    let stats = worker.join().unwrap();
    assert_eq!(stats.frames_served, 4);
    drop(subs);
    for s in [foreign, stolen, session] {
        s.close().wait().unwrap();
    }
    for d in [ours, theirs] {
        std::fs::remove_dir_all(d).unwrap();
    }
}
