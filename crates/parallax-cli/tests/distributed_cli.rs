//! `parallax distributed`, `worker` and `bench net` as processes on loopback: merged maps
//! equal the single-host map, a worker killed mid-frame is recovered, the benchmark's JSON.

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Child, Command, Stdio};

mod common;
use common::{assert_fails_mentioning, read_json, Scratch};

const EXE: &str = env!("CARGO_BIN_EXE_parallax");
/// A small pair keeps these tests fast (the matcher is not what they test).
const SMALL_PAIR: [&str; 8] = [
    "--scene",
    "texture",
    "--width",
    "96",
    "--height",
    "64",
    "--num-disparities",
    "16",
];

/// Polls until something accepts TCP connections at `addr` (at most 20 s).
fn wait_for_listener(addr: &str) {
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    while std::net::TcpStream::connect(addr).is_err() {
        assert!(
            std::time::Instant::now() < deadline,
            "nothing listens at {addr} after 20 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
}

fn run_ok(args: &[&str]) -> String {
    let out = Command::new(EXE).args(args).output().unwrap();
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "parallax {args:?} failed:\n{text}");
    text
}

/// `parallax distributed` with `options`, the small pair and `--json out`.
fn distributed_args<'a>(options: &[&'a str], out: &'a Path) -> Vec<&'a str> {
    let mut args = vec!["distributed"];
    args.extend(options);
    args.extend(SMALL_PAIR);
    args.extend(["--json", out.to_str().unwrap()]);
    args
}

/// Starts `parallax args` in the background, its standard output discarded.
fn start(args: &[&str], stderr: Stdio) -> Child {
    Command::new(EXE)
        .args(args)
        .stdout(Stdio::null())
        .stderr(stderr)
        .spawn()
        .unwrap()
}

/// Kills a background process and waits for it.
fn stop(mut child: Child) {
    child.kill().unwrap();
    child.wait().unwrap();
}

fn check_spawned(hosts: usize) {
    check_spawned_with(hosts, &[]);
}

fn check_spawned_with(hosts: usize, extra: &[&str]) {
    let dir = Scratch::new(&format!("spawned{hosts}{}", extra.len()));
    let out = dir.path().join("d.json");
    let n = hosts.to_string();
    let mut options = vec![
        "--workers",
        &n,
        "--spawn",
        "--frames",
        "3",
        "--baseline-runs",
        "1",
        "--probe-runs",
        "3",
    ];
    options.extend(extra);
    let text = run_ok(&distributed_args(&options, &out));
    assert!(
        text.contains("report ->"),
        "the --json file is announced:\n{text}"
    );
    let r = read_json(&out);
    assert_eq!(r["workers"], hosts);
    assert_eq!(r["pair_at_workers"], extra.contains(&"--pair-at-workers"));
    assert_eq!(r["identical_to_single_host"], true);
    let frames = r["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 3);
    // Eq. 4 worked out here from the report's own measurements: T_stereo / N +
    // T_network (N − 1) / N, with T_network = N × the median one-way latency of one band.
    let n_hosts = hosts as f64;
    let t_network = r["network"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["hosts"] == hosts)
        .map_or(0.0, |n| n_hosts * n["t_band_one_way_ms"].as_f64().unwrap());
    let cores = r["cores"].as_f64().unwrap();
    for f in frames {
        assert_eq!(f["recovered_bands"], 0);
        assert_eq!(f["workers_used"].as_array().unwrap().len(), hosts - 1);
        assert!(f["t_response_ms"].as_f64().unwrap() > 0.0);
        let t_stereo = f["t_stereo_ms"].as_f64().unwrap();
        let eq4 = t_stereo / n_hosts + t_network * (n_hosts - 1.0) / n_hosts;
        let predicted = f["t_predicted_ms"].as_f64().unwrap();
        assert!(
            (predicted - eq4).abs() <= 1e-9 * eq4.max(1.0),
            "{predicted} vs eq. 4 {eq4}"
        );
        let parallel = n_hosts.min(cores);
        let cpu = t_stereo / parallel + t_network * (n_hosts - 1.0) / n_hosts;
        let cpu_limited = f["t_predicted_cpu_limited_ms"].as_f64().unwrap();
        assert!(
            (cpu_limited - cpu).abs() <= 1e-9 * cpu.max(1.0),
            "{cpu_limited} vs {cpu}"
        );
    }
    for key in [
        "median_t_response_ms",
        "median_t_predicted_ms",
        "single_host_t_stereo_ms",
    ] {
        assert!(r[key].as_f64().unwrap() > 0.0, "{key}");
    }
}

#[test]
fn two_hosts_spawned_equal_single_host() {
    check_spawned(2);
}

#[test]
fn three_hosts_spawned_equal_single_host() {
    check_spawned(3);
}

/// The paper's Figure 1: every host holds the pair, host 1 sends only triggers.
#[test]
fn three_hosts_holding_the_pair_equal_single_host() {
    check_spawned_with(3, &["--pair-at-workers"]);
}

/// A worker that does not hold the pair host 1 triggers refuses at once, host 1 says why
/// (stderr and JSON) and recovers the band long before the deadline.
#[test]
fn worker_without_the_pair_refuses_and_host_says_why() {
    let endpoint = "tcp/127.0.0.1:27561";
    let dir = Scratch::new("refused");
    let out = dir.path().join("d.json");
    let worker = start(
        &["worker", "--connect", endpoint, "--id", "4"],
        Stdio::null(),
    );
    let args = distributed_args(
        &[
            "--workers",
            "2",
            "--listen",
            endpoint,
            "--pair-at-workers",
            "--frames",
            "2",
            "--baseline-runs",
            "1",
            "--probe-runs",
            "2",
            "--deadline-ms",
            "30000",
        ],
        &out,
    );
    let host = Command::new(EXE).args(&args).output().unwrap();
    stop(worker);
    let err = String::from_utf8_lossy(&host.stderr);
    assert!(host.status.success(), "{err}");
    assert!(
        err.contains("worker 4 refused frame 0") && err.contains("--local-pair"),
        "{err}"
    );
    let r = read_json(&out);
    assert_eq!(r["identical_to_single_host"], true);
    let first = &r["frames"][0];
    assert_eq!(first["recovered_bands"], 1);
    assert_eq!(first["refusals"][0]["worker_id"], 4);
    assert!(first["t_response_ms"].as_f64().unwrap() < 20_000.0);
}

#[test]
fn worker_killed_mid_frame_is_recovered_and_later_frames_skip_it() {
    let endpoint = "tcp/127.0.0.1:27531";
    let dir = Scratch::new("killed");
    let out = dir.path().join("d.json");
    // Worker 1 receives the pair of its second frame and hangs; the test then kills it.
    let mut doomed = Command::new(EXE)
        .args([
            "worker",
            "--connect",
            endpoint,
            "--id",
            "1",
            "--fault-after-frames",
            "1",
            "--fault-action",
            "stall",
        ])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let healthy = start(
        &["worker", "--connect", endpoint, "--id", "2"],
        Stdio::inherit(),
    );
    let args = distributed_args(
        &[
            "--workers",
            "3",
            "--listen",
            endpoint,
            "--frames",
            "4",
            "--baseline-runs",
            "1",
            "--probe-runs",
            "3",
            "--deadline-ms",
            "30000",
        ],
        &out,
    );
    let host = start(&args, Stdio::inherit());

    let lines = BufReader::new(doomed.stdout.take().unwrap()).lines();
    let stalled = lines
        .map_while(Result::ok)
        .any(|l| l.contains("stalled at frame"));
    assert!(stalled, "worker 1 never reached its fault");
    stop(doomed);

    let status = host.wait_with_output().unwrap().status;
    stop(healthy);
    assert!(status.success());
    let r = read_json(&out);
    assert_eq!(r["identical_to_single_host"], true);
    let frames = r["frames"].as_array().unwrap();
    let recovered: Vec<u64> = frames
        .iter()
        .map(|f| f["recovered_bands"].as_u64().unwrap())
        .collect();
    assert_eq!(recovered, vec![0, 1, 0, 0]);
    // Noticed by the dropped connection, long before the 30 s deadline.
    assert!(frames[1]["t_response_ms"].as_f64().unwrap() < 20_000.0);
    assert_eq!(frames[2]["workers_used"], serde_json::json!([2]));
}

#[test]
fn bench_net_measures_both_transports_and_plots() {
    let dir = Scratch::new("bench");
    let out = dir.path().join("net.json");
    let png = dir.path().join("net.png");
    run_ok(&[
        "bench",
        "net",
        "--transport",
        "zenoh,tcp",
        "--sizes",
        "100,10000",
        "--runs",
        "3",
        "--link-mbit",
        "1000",
        "--json",
        out.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    let r = read_json(&out);
    let runs = r.as_array().unwrap();
    assert_eq!(runs.len(), 2);
    for (run, name) in runs.iter().zip(["zenoh", "tcp"]) {
        assert_eq!(run["transport"], name);
        let results = run["results"].as_array().unwrap();
        assert_eq!(results.len(), 2);
        for (res, bytes) in results.iter().zip([100, 10_000]) {
            assert_eq!(res["bytes"], bytes);
            let (min, med) = (
                res["min_us"].as_f64().unwrap(),
                res["median_us"].as_f64().unwrap(),
            );
            assert!(min > 0.0 && min <= med);
            assert!(res["efficiency"].as_f64().unwrap() > 0.0);
        }
    }
    let head = std::fs::read(&png).unwrap();
    assert_eq!(&head[..4], b"\x89PNG");
}

#[test]
fn bad_endpoints_and_counts_are_refused_clearly() {
    let err = assert_fails_mentioning(
        &["worker", "--connect", "udp/127.0.0.1:1"],
        "udp/127.0.0.1:1",
    );
    assert!(err.contains("tcp/ADDR:PORT"), "{err}");
    assert_fails_mentioning(&["distributed", "--workers", "0"], "--workers");
}

/// `parallax keys` makes a cluster folder once (keys 0600) and refuses to overwrite it.
fn make_keys(dir: &Path, workers: &str) {
    run_ok(&[
        "keys",
        "--out",
        dir.to_str().unwrap(),
        "--workers",
        workers,
        "--san",
        "198.18.0.1",
    ]);
}

#[test]
fn keys_make_a_cluster_and_tls_flags_are_checked() {
    let dir = Scratch::new("keys");
    let keys = dir.join("cluster");
    make_keys(&keys, "2");
    for f in [
        "ca.pem",
        "host.pem",
        "host.key",
        "worker-1.pem",
        "worker-2.key",
    ] {
        assert!(keys.join(f).is_file(), "{f}");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(keys.join("worker-2.key"))
            .unwrap()
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o600);
    }
    let k = keys.to_str().unwrap();
    let before = std::fs::read(keys.join("host.key")).unwrap();
    assert_fails_mentioning(&["keys", "--out", k, "--workers", "2"], "--force");
    assert_eq!(std::fs::read(keys.join("host.key")).unwrap(), before);
    assert_fails_mentioning(&["keys", "--out", k, "--workers", "0"], "--workers 0");
    // with --tls, a plain endpoint is an error, not silently plain
    let err = assert_fails_mentioning(
        &[
            "worker",
            "--tls",
            k,
            "--id",
            "1",
            "--connect",
            "tcp/127.0.0.1:1",
        ],
        "tcp/127.0.0.1:1",
    );
    assert!(
        err.contains("with --tls every endpoint must be tls/"),
        "{err}"
    );
    assert_fails_mentioning(
        &["worker", "--connect", "tls/127.0.0.1:1"],
        "needs --tls DIR",
    );
    // a worker's certificate is chosen by its id
    assert_fails_mentioning(
        &["worker", "--tls", k, "--connect", "tls/127.0.0.1:1"],
        "--id",
    );
    assert_fails_mentioning(
        &[
            "worker",
            "--tls",
            k,
            "--id",
            "3",
            "--connect",
            "tls/127.0.0.1:1",
        ],
        "worker-3.pem",
    );
    assert_fails_mentioning(
        &["bench", "net", "--transport", "zenoh-tls", "--sizes", "100"],
        "needs --tls DIR",
    );
}

#[test]
fn a_plain_listener_beyond_loopback_is_warned_about_and_a_tls_one_is_not() {
    let dir = Scratch::new("warn");
    let keys = dir.join("cluster");
    make_keys(&keys, "1");
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    for (endpoint, tls, warned) in [
        (format!("tcp/0.0.0.0:{port}"), None, true),
        (format!("tls/0.0.0.0:{port}"), Some(&keys), false),
    ] {
        let mut args = vec!["worker", "--id", "1", "--listen", &endpoint];
        let k;
        if let Some(t) = tls {
            k = t.to_str().unwrap().to_string();
            args.extend(["--tls", &k]);
        }
        let mut child = start(&args, Stdio::piped());
        wait_for_listener(&format!("127.0.0.1:{port}"));
        child.kill().unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            err.contains("the link is unauthenticated"),
            warned,
            "{endpoint}: {err}"
        );
    }
}

#[test]
fn bench_net_measures_tls_beside_plain_tcp() {
    let dir = Scratch::new("bench-tls");
    let keys = dir.join("cluster");
    make_keys(&keys, "1");
    let out = dir.join("net.json");
    run_ok(&[
        "bench",
        "net",
        "--tls",
        keys.to_str().unwrap(),
        "--sizes",
        "1000,100000",
        "--runs",
        "3",
        "--json",
        out.to_str().unwrap(),
    ]);
    let r = read_json(&out);
    let runs = r.as_array().unwrap();
    let names: Vec<_> = runs.iter().map(|r| r["transport"].clone()).collect();
    assert_eq!(names, ["zenoh", "zenoh-tls"]);
    for run in runs {
        let results = run["results"].as_array().unwrap();
        assert_eq!(results.len(), 2);
        assert!(results
            .iter()
            .all(|s| s["median_us"].as_f64().unwrap() > 0.0));
    }
}

#[test]
fn client_mode_through_a_router_process() {
    // A Parallax process in router mode stands in for zenohd; host 1 and the worker are clients.
    let router_ep = "tcp/127.0.0.1:27541";
    let router = start(
        &[
            "bench",
            "net",
            "--echo",
            "--transport",
            "zenoh",
            "--mode",
            "router",
            "--listen",
            router_ep,
            "--key-prefix",
            "router/echo",
        ],
        Stdio::inherit(),
    );
    // Clients fail at once when no router is reachable: wait until it listens.
    wait_for_listener("127.0.0.1:27541");
    let worker = start(
        &[
            "worker",
            "--mode",
            "client",
            "--connect",
            router_ep,
            "--id",
            "7",
        ],
        Stdio::inherit(),
    );
    let dir = Scratch::new("client");
    let out = dir.path().join("d.json");
    let args = distributed_args(
        &[
            "--workers",
            "2",
            "--mode",
            "client",
            "--connect",
            router_ep,
            "--frames",
            "2",
            "--baseline-runs",
            "1",
            "--probe-runs",
            "2",
        ],
        &out,
    );
    let result = Command::new(EXE).args(&args).output().unwrap();
    stop(worker);
    stop(router);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let r = read_json(&out);
    assert_eq!(r["identical_to_single_host"], true);
    assert_eq!(r["frames"][0]["workers_used"], serde_json::json!([7]));
}

/// Semi-global bands start their paths in overlap rows: on a real pair the merged map of
/// three hosts differs from one host's in under 0.5 % of pixels (by more than 1 px or in
/// validity), and the report says by how much.
#[test]
fn three_sgm_hosts_stay_within_half_a_percent_of_single_host() {
    let Some(dir) = parallax_image::testdata::shared_data_or_skip("middlebury2003/cones") else {
        return;
    };
    let scratch = Scratch::new("spawned-sgm");
    let out = scratch.path().join("d.json");
    let (l, r) = (dir.join("im2.png"), dir.join("im6.png"));
    run_ok(&[
        "distributed",
        "--workers",
        "3",
        "--spawn",
        "--frames",
        "2",
        "--baseline-runs",
        "1",
        "--probe-runs",
        "2",
        "--algorithm",
        "sgm",
        "--num-disparities",
        "64",
        "--left",
        l.to_str().unwrap(),
        "--right",
        r.to_str().unwrap(),
        "--json",
        out.to_str().unwrap(),
    ]);
    let report = read_json(&out);
    let worst = report["max_differ_over_1px_fraction"].as_f64().unwrap();
    assert!((0.0..0.005).contains(&worst), "{worst}");
    for f in report["frames"].as_array().unwrap() {
        assert!(f["differ_over_1px_fraction"].as_f64().unwrap() <= worst);
        assert_eq!(f["recovered_bands"], 0);
    }
}
