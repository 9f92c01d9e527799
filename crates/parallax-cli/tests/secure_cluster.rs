//! The secure mode against a stranger (issue #20): a Python Zenoh peer with no credentials
//! (`scripts/zenoh_intruder.py`, PyPI `eclipse-zenoh`) attacks `parallax distributed --spawn`
//! on loopback — it subscribes to the pairs, forges bands (on the assigned worker's key and on
//! a wrong one), declares a liveliness token and answers probes to be taken as a worker. With
//! `--tls` it reads nothing, nothing it sends is merged or even reaches host 1, it is never
//! used as a worker and the maps equal the single host's; the same peer against the same run
//! without `--tls` reads the pairs and gets its forged bands to host 1.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

mod common;
use common::{python_has, read_json, Scratch};

const EXE: &str = env!("CARGO_BIN_EXE_parallax");
/// How long one attacked run may take before the test gives up (kills and fails).
const RUN_LIMIT: Duration = Duration::from_secs(180);
/// The rogue's worker id: the lowest, so host 1 would pick it first.
const ROGUE_ID: &str = "0";

fn intruder_script() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scripts/zenoh_intruder.py")
}

fn free_port() -> u16 {
    let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

/// Waits for `child` at most `limit`; kills it and fails past that.
fn wait_within(child: &mut Child, limit: Duration, what: &str) -> std::process::ExitStatus {
    let until = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if Instant::now() >= until {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

fn wait_for_file(path: &Path, limit: Duration, what: &str) {
    let until = Instant::now() + limit;
    while !path.exists() {
        assert!(
            Instant::now() < until,
            "{what}: no {} after {limit:?}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

struct Attacked {
    /// host 1's `--json` report
    report: serde_json::Value,
    /// what the intruder saw and did
    intruder: serde_json::Value,
    log: String,
}

/// `parallax distributed --workers 3 --spawn` (with `--tls DIR` if given) on a fixed
/// loopback port, the intruder started first and retrying until host 1 listens.
fn attacked_run(dir: &Scratch, name: &str, tls: Option<&Path>) -> Attacked {
    let port = free_port();
    let proto = if tls.is_some() { "tls" } else { "tcp" };
    let endpoint = format!("{proto}/127.0.0.1:{port}");
    let ready = dir.join(&format!("{name}-ready"));
    let stop = dir.join(&format!("{name}-stop"));
    let seen = dir.join(&format!("{name}-intruder.json"));
    let report = dir.join(&format!("{name}.json"));
    let mut intruder = Command::new("python3")
        .arg(intruder_script())
        .args(["--address", &format!("127.0.0.1:{port}")])
        .args(["--rogue-id", ROGUE_ID, "--seconds", "150"])
        .arg("--ready-file")
        .arg(&ready)
        .arg("--stop-file")
        .arg(&stop)
        .arg("--out")
        .arg(&seen)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_file(&ready, Duration::from_secs(30), "the intruder");

    let mut args: Vec<String> = [
        "distributed",
        "--workers",
        "3",
        "--spawn",
        // long enough (about a second or more) for the intruder's link attempts, every
        // 0.1-0.2 s, to land while frames run
        "--frames",
        "100",
        "--baseline-runs",
        "100",
        "--probe-runs",
        "20",
        "--scene",
        "texture",
        "--width",
        "160",
        "--height",
        "120",
        "--num-disparities",
        "32",
        "--listen",
        &endpoint,
    ]
    .map(String::from)
    .to_vec();
    if let Some(t) = tls {
        args.extend(["--tls".into(), t.display().to_string()]);
    }
    args.extend(["--json".into(), report.display().to_string()]);
    let host = Command::new(EXE)
        .args(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = wait_output(host, RUN_LIMIT, "parallax distributed");
    std::fs::write(&stop, b"").unwrap();
    let status = wait_within(&mut intruder, Duration::from_secs(30), "the intruder");
    let intruder_err = {
        use std::io::Read;
        let mut s = String::new();
        if let Some(mut e) = intruder.stderr.take() {
            let _ = e.read_to_string(&mut s);
        }
        s
    };
    let log = format!(
        "{}{}\nintruder: {intruder_err}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "distributed {args:?} failed:\n{log}");
    assert!(status.success(), "the intruder failed:\n{log}");
    Attacked {
        report: read_json(&report),
        intruder: read_json(&seen),
        log,
    }
}

/// `wait_with_output` with a limit (the pipes are read on threads so a full pipe cannot
/// stall the child).
fn wait_output(mut child: Child, limit: Duration, what: &str) -> std::process::Output {
    use std::io::Read;
    let mut so = child.stdout.take().unwrap();
    let mut se = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = so.read_to_end(&mut v);
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = se.read_to_end(&mut v);
        v
    });
    let status = wait_within(&mut child, limit, what);
    std::process::Output {
        status,
        stdout: t_out.join().unwrap(),
        stderr: t_err.join().unwrap(),
    }
}

fn count(v: &serde_json::Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("no count `{key}` in {v}"))
}

fn workers_used(report: &serde_json::Value) -> Vec<u64> {
    let mut used: Vec<u64> = report["frames"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|f| f["workers_used"].as_array().unwrap().clone())
        .map(|w| w.as_u64().unwrap())
        .collect();
    used.sort_unstable();
    used.dedup();
    used
}

#[test]
fn a_stranger_gets_nothing_from_a_tls_cluster_and_everything_from_a_plain_one() {
    if !python_has(&["zenoh"], "eclipse-zenoh==1.10.2") {
        return;
    }
    let dir = Scratch::new("secure-cluster");
    let keys = dir.join("keys");
    let made = Command::new(EXE)
        .args(["keys", "--workers", "2", "--out"])
        .arg(&keys)
        .output()
        .unwrap();
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );

    // --- the secure run
    let secure = attacked_run(&dir, "tls", Some(&keys));
    let (r, seen) = (&secure.report, &secure.intruder);
    let log = &secure.log;
    assert_eq!(
        seen["session_opened"], true,
        "the intruder ran: {seen}\n{log}"
    );
    assert_eq!(count(seen, "pairs_read"), 0, "{seen}\n{log}");
    assert_eq!(count(seen, "probes_answered"), 0, "{seen}\n{log}");
    assert_eq!(count(seen, "assigned_to_rogue"), 0, "{seen}\n{log}");
    assert!(
        count(seen, "forged_bands_sent") > 0,
        "the intruder tried: {seen}"
    );
    assert_eq!(r["identical_to_single_host"], true, "{log}");
    assert!(r["frames"]
        .as_array()
        .unwrap()
        .iter()
        .all(|f| f["identical_to_single_host"] == true && f["recovered_bands"] == 0));
    // only the two real workers, never the rogue
    assert_eq!(workers_used(r), vec![1, 2], "{log}");
    // nothing the intruder sent reached host 1's application, not even to be dropped
    let drops = &r["dropped_messages"];
    for key in [
        "wrong_key",
        "stale",
        "malformed",
        "bad_checksum",
        "truncated",
    ] {
        assert_eq!(count(drops, key), 0, "{key}: {drops}\n{log}");
    }
    assert!(log.contains("TLS with mutual certificates"), "{log}");

    // --- the same peer against the same run without --tls
    let plain = attacked_run(&dir, "plain", None);
    let (r, seen) = (&plain.report, &plain.intruder);
    let log = &plain.log;
    // (a) it reads the pairs
    assert!(count(seen, "pairs_read") > 0, "{seen}\n{log}");
    // (b) its forged bands reach host 1: counted when on a wrong key; merged (the map
    // differs) when on the assigned worker's key before the worker's own band
    let drops = &r["dropped_messages"];
    let merged = r["identical_to_single_host"] == false;
    assert!(
        count(drops, "wrong_key") > 0 || merged,
        "{drops}, identical {}\n{log}",
        r["identical_to_single_host"]
    );
    // (c) the rogue's token, when host 1 picked it, made it a worker
    let rogue_used = workers_used(r).contains(&0);
    eprintln!(
        "without --tls: pairs read {}, forged bands counted on a wrong key {}, a forged band merged: {merged}, rogue used as a worker: {rogue_used} (probes answered {}); with --tls: nothing",
        count(seen, "pairs_read"),
        count(drops, "wrong_key"),
        count(seen, "probes_answered"),
    );
}
