//! The secure mode's link on a slow network (issue #20): a 1 MB message over Zenoh's TLS
//! transport must arrive as soon as plain TCP's, not with the next keep-alive.
//!
//! zenoh-link-tls 1.10.2 never flushed the TLS stream after a write: when the socket would
//! block, the last encrypted records of a message stayed in rustls' buffer until the next
//! write, a keep-alive up to 2.5 s later (vendor/zenoh-link-tls/PARALLAX_PATCH.md). Loopback
//! never blocks, so the test shapes it: in a network namespace of its own (`unshare -n`),
//! loopback gets an Ethernet MTU and a 100 Mbit/s token bucket, TCP sockets small send
//! buffers (so that a message's end meets a full socket, as on a real slow link), and
//! `parallax bench net --tls` times plain and TLS ping-pong in the same run. A round trip of
//! 1 MB takes about 0.17 s there; with the unpatched link every one stalled to 5.2 s (4 of 4
//! runs failed this test). This is a liveness check with a 4x margin, not a speed target
//! (those are in docs/network-results.md).

use std::process::Command;

mod common;
use common::{read_json, Scratch};

const EXE: &str = env!("CARGO_BIN_EXE_parallax");
/// Loopback as a 100 Mbit/s Ethernet link with small socket send buffers (run after `lo up`).
const SHAPE: &str =
    "ip link set lo mtu 1500 && sysctl -qw net.ipv4.tcp_wmem='4096 16384 65536' && \
                     tc qdisc add dev lo root tbf rate 100mbit burst 3028 limit 1514000";

fn skip(why: &str) {
    assert!(
        !parallax_image::testdata::under_ci(),
        "CI=true: {why} (the shaped-link TLS test needs it)"
    );
    parallax_image::testdata::announce_skip(why);
}

/// Whether this process may make a network namespace and shape its loopback (root,
/// util-linux's `unshare`, `sysctl`, iproute2's `tc` with the tbf qdisc).
fn can_shape_loopback() -> bool {
    let ok = Command::new("unshare")
        .args(["-n", "sh", "-c", &format!("ip link set lo up && {SHAPE}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        skip("cannot shape loopback in a network namespace (root, `unshare -n`, `sysctl` and `tc` with tbf are needed)");
    }
    ok
}

/// The one-way latencies (µs) of the 1 MB size for `transport` in a `bench net --json` file.
fn one_mb(results: &serde_json::Value, transport: &str) -> (f64, f64) {
    let entry = results
        .as_array()
        .and_then(|list| list.iter().find(|t| t["transport"] == transport))
        .unwrap_or_else(|| panic!("no {transport} entry in {results}"));
    let size = &entry["results"][0];
    assert_eq!(size["bytes"], 1_000_000, "{entry}");
    let runs = size["runs"].as_u64().unwrap_or(0);
    assert!(runs >= 20, "{transport}: only {runs} round trips: {entry}");
    let median = size["median_us"].as_f64().expect("median_us");
    let max = size["max_us"].as_f64().expect("max_us");
    (median, max)
}

#[test]
fn tls_messages_arrive_as_soon_as_plain_tcp_ones_on_a_shaped_link() {
    if !can_shape_loopback() {
        return;
    }
    let sc = Scratch::new("tls_link");
    let keys = sc.join("keys");
    let out = Command::new(EXE)
        .args(["keys", "--out", &keys.to_string_lossy(), "--workers", "1"])
        .output()
        .expect("run parallax keys");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let json = sc.join("net.json");
    let script = format!(
        "set -e; ip link set lo up; {SHAPE}; \
         exec '{EXE}' bench net --tls '{}' --sizes 1000000 --runs 24 --max-seconds-per-size 60 --json '{}'",
        keys.display(),
        json.display()
    );
    let out = Command::new("unshare")
        .args(["-n", "bash", "-c", &script])
        .output()
        .expect("run unshare");
    assert!(
        out.status.success(),
        "bench net failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let results = read_json(&json);
    let (plain_median, plain_max) = one_mb(&results, "zenoh");
    let (tls_median, tls_max) = one_mb(&results, "zenoh-tls");
    // The link itself: 1 MB at 100 Mbit/s is 80 ms one way; a much faster plain run means
    // the shaping did not take and the test would prove nothing.
    assert!(
        plain_median > 60_000.0,
        "plain TCP 1 MB one-way median {plain_median:.0} µs: loopback is not shaped"
    );
    assert!(
        tls_max < 4.0 * plain_median,
        "a TLS round trip stalled: 1 MB one-way max {tls_max:.0} µs (median {tls_median:.0}) \
         against plain TCP's median {plain_median:.0} (max {plain_max:.0})"
    );
}
