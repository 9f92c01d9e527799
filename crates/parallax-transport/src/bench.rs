//! Ping-pong message latency, as the paper measured IPC (Figure 4): one-way latency =
//! round trip / 2 for each message size, over Zenoh pub/sub or the raw-TCP baseline
//! (`std::net`, `TCP_NODELAY`, a u64 length before each message).

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use parallax_bench::stats::{median, min_of};
use zenoh::bytes::ZBytes;
use zenoh::Wait;

use crate::error::TransportError;
use crate::keys::Keys;
use crate::session::express_publisher;

/// The paper's message sizes, bytes.
pub const PAPER_SIZES_BYTES: [usize; 6] = [100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000];
/// Smallest message (it carries an 8-byte sequence number).
pub const MIN_MESSAGE_BYTES: usize = 8;
/// How long to wait for one echo before giving up.
pub const ECHO_TIMEOUT: Duration = Duration::from_secs(90);
/// How long to wait for the echo side to come up.
pub const CONNECT_TIMEOUT: Duration = Duration::from_secs(20);
const TCP_LEN_BYTES: usize = 8;
/// Largest message measured (and echoed): 256 MiB, 25x the paper's largest. A bigger
/// entry of `BenchOptions::sizes_bytes` is an error and a bigger length from the wire ends
/// the echo, rather than an allocation that aborts the process.
pub const MAX_MESSAGE_BYTES: usize = 256 << 20;

/// Which transport is measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BenchTransport {
    /// Zenoh over plain TCP.
    Zenoh,
    /// Zenoh over TLS with mutual certificates and access control (`--tls DIR`).
    ZenohTls,
    /// Raw TCP (`std::net`, TCP_NODELAY): the baseline.
    Tcp,
}

impl BenchTransport {
    pub fn as_str(self) -> &'static str {
        match self {
            BenchTransport::Zenoh => "zenoh",
            BenchTransport::ZenohTls => "zenoh-tls",
            BenchTransport::Tcp => "tcp",
        }
    }
}

impl std::str::FromStr for BenchTransport {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "zenoh" => Ok(Self::Zenoh),
            "zenoh-tls" => Ok(Self::ZenohTls),
            "tcp" => Ok(Self::Tcp),
            other => Err(format!(
                "unknown transport `{other}` (expected zenoh, zenoh-tls or tcp)"
            )),
        }
    }
}

/// How to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    pub sizes_bytes: Vec<usize>,
    /// Round trips measured per size (after the warm-up).
    pub runs: usize,
    /// Round trips discarded per size first.
    pub warmup: usize,
    /// Stop a size early once this much time was spent on it (and 3 runs were made).
    pub max_seconds_per_size: f64,
    /// Link rate for the efficiency column, Mbit/s.
    pub link_mbit_s: Option<f64>,
}

impl BenchOptions {
    /// Errors unless there are sizes, each in 1..=[`MAX_MESSAGE_BYTES`] (smaller than
    /// [`MIN_MESSAGE_BYTES`] is measured, and reported, as that),
    /// at least one run, a positive time budget and (when given) a positive link rate.
    pub fn validate(&self) -> Result<(), TransportError> {
        let invalid = |field: &'static str, problem: String| {
            Err(TransportError::InvalidOption { field, problem })
        };
        if self.sizes_bytes.is_empty() {
            return invalid(
                "sizes_bytes",
                "is empty: give message sizes in bytes".into(),
            );
        }
        if let Some(bad) = self
            .sizes_bytes
            .iter()
            .find(|&&b| !(1..=MAX_MESSAGE_BYTES).contains(&b))
        {
            return invalid(
                "sizes_bytes",
                format!("{bad}: a message size must be 1..={MAX_MESSAGE_BYTES} bytes"),
            );
        }
        if self.runs == 0 {
            return invalid("runs", "0: at least 1 round trip per size".into());
        }
        if !(self.max_seconds_per_size.is_finite() && self.max_seconds_per_size > 0.0) {
            return invalid(
                "max_seconds_per_size",
                format!(
                    "{}: expected a finite number of seconds > 0",
                    self.max_seconds_per_size
                ),
            );
        }
        if let Some(rate) = self.link_mbit_s {
            if !(rate.is_finite() && rate > 0.0) {
                return invalid(
                    "link_mbit_s",
                    format!("{rate}: expected a finite link rate > 0 Mbit/s"),
                );
            }
        }
        Ok(())
    }
}

/// The latencies of one message size.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SizeResult {
    pub bytes: usize,
    pub runs: usize,
    pub min_us: f64,
    pub median_us: f64,
    pub max_us: f64,
    /// payload bits / (median one-way latency × link rate), when the rate is known.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub efficiency: Option<f64>,
}

/// Minimum runs before a size may stop early.
const MIN_RUNS: usize = 3;

/// payload bits / (latency × link rate).
pub fn efficiency(bytes: usize, latency_us: f64, link_mbit_s: f64) -> f64 {
    (bytes as f64 * 8.0) / (latency_us * link_mbit_s)
}

fn summarise(bytes: usize, one_way_us: &[f64], link: Option<f64>) -> SizeResult {
    let min_us = min_of(one_way_us);
    let max_us = one_way_us.iter().copied().fold(0.0, f64::max);
    let median_us = median(one_way_us);
    SizeResult {
        bytes,
        runs: one_way_us.len(),
        min_us,
        median_us,
        max_us,
        efficiency: link.map(|m| efficiency(bytes, median_us, m)),
    }
}

/// Runs `round_trip` (which returns one round trip's duration) per size as the options say.
fn measure(
    options: &BenchOptions,
    mut round_trip: impl FnMut(usize, u64) -> Result<Duration, TransportError>,
) -> Result<Vec<SizeResult>, TransportError> {
    options.validate()?;
    let mut seq = 0u64;
    let mut results = Vec::new();
    for &size in &options.sizes_bytes {
        let size = size.max(MIN_MESSAGE_BYTES);
        for _ in 0..options.warmup {
            seq += 1;
            round_trip(size, seq)?;
        }
        let started = Instant::now();
        let mut samples = Vec::with_capacity(options.runs);
        for i in 0..options.runs.max(1) {
            if i >= MIN_RUNS && started.elapsed().as_secs_f64() > options.max_seconds_per_size {
                break;
            }
            seq += 1;
            let rtt = round_trip(size, seq)?;
            samples.push(rtt.as_secs_f64() * 1e6 / 2.0);
        }
        results.push(summarise(size, &samples, options.link_mbit_s));
    }
    Ok(results)
}

fn stamp(buf: &mut [u8], seq: u64) {
    buf[..8].copy_from_slice(&seq.to_le_bytes());
}

fn seq_of(buf: &[u8]) -> Option<u64> {
    let b: [u8; 8] = buf.get(..8)?.try_into().ok()?;
    Some(u64::from_le_bytes(b))
}

// ---------------------------------------------------------------- raw TCP

/// Accepts one connection on `addr` (`ADDR:PORT`).
pub fn tcp_accept(addr: &str, timeout: Duration) -> Result<TcpStream, TransportError> {
    let listener =
        TcpListener::bind(addr).map_err(|e| TransportError::io(format!("binding {addr}"), e))?;
    listener
        .set_nonblocking(true)
        .map_err(|e| TransportError::io("listener", e))?;
    let until = Instant::now() + timeout;
    loop {
        match listener.accept() {
            Ok((s, _)) => {
                s.set_nonblocking(false)
                    .map_err(|e| TransportError::io("accepted socket", e))?;
                return tcp_setup(s);
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock && Instant::now() < until => {
                std::thread::sleep(Duration::from_millis(5))
            }
            Err(e) => return Err(TransportError::io(format!("accepting on {addr}"), e)),
        }
    }
}

/// Connects to `addr`, retrying until `timeout`.
pub fn tcp_connect(addr: &str, timeout: Duration) -> Result<TcpStream, TransportError> {
    let until = Instant::now() + timeout;
    loop {
        match TcpStream::connect(addr) {
            Ok(s) => return tcp_setup(s),
            Err(_) if Instant::now() < until => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => return Err(TransportError::io(format!("connecting to {addr}"), e)),
        }
    }
}

fn tcp_setup(s: TcpStream) -> Result<TcpStream, TransportError> {
    s.set_nodelay(true)
        .map_err(|e| TransportError::io("TCP_NODELAY", e))?;
    Ok(s)
}

/// Echoes length-prefixed messages on `stream` until the peer closes it.
pub fn tcp_echo(mut stream: TcpStream) -> Result<(), TransportError> {
    let mut buf = vec![0u8; TCP_LEN_BYTES];
    loop {
        if let Err(e) = stream.read_exact(&mut buf[..TCP_LEN_BYTES]) {
            if e.kind() == std::io::ErrorKind::UnexpectedEof {
                return Ok(());
            }
            return Err(TransportError::io("echo: reading a length", e));
        }
        let mut len_bytes = [0u8; TCP_LEN_BYTES];
        len_bytes.copy_from_slice(&buf[..TCP_LEN_BYTES]);
        let len = usize::try_from(u64::from_le_bytes(len_bytes))
            .ok()
            .filter(|&n| n <= MAX_MESSAGE_BYTES)
            .ok_or_else(|| {
                TransportError::Invalid(format!(
                    "echo: a message of {} bytes is announced, more than {MAX_MESSAGE_BYTES}",
                    u64::from_le_bytes(len_bytes)
                ))
            })?;
        if buf.len() < TCP_LEN_BYTES + len {
            buf.resize(TCP_LEN_BYTES + len, 0);
        }
        stream
            .read_exact(&mut buf[TCP_LEN_BYTES..TCP_LEN_BYTES + len])
            .map_err(|e| TransportError::io("echo: reading a message", e))?;
        stream
            .write_all(&buf[..TCP_LEN_BYTES + len])
            .map_err(|e| TransportError::io("echo: writing", e))?;
    }
}

/// Ping-pong over a connected stream whose other end runs [`tcp_echo`].
pub fn tcp_ping(
    mut stream: TcpStream,
    options: &BenchOptions,
) -> Result<Vec<SizeResult>, TransportError> {
    options.validate()?;
    let max = options
        .sizes_bytes
        .iter()
        .copied()
        .max()
        .unwrap_or(0)
        .max(MIN_MESSAGE_BYTES);
    let mut out = vec![0u8; TCP_LEN_BYTES + max];
    let mut back = vec![0u8; TCP_LEN_BYTES + max];
    measure(options, |size, seq| {
        out[..TCP_LEN_BYTES].copy_from_slice(&(size as u64).to_le_bytes());
        stamp(&mut out[TCP_LEN_BYTES..], seq);
        let t = Instant::now();
        stream
            .write_all(&out[..TCP_LEN_BYTES + size])
            .map_err(|e| TransportError::io("ping: writing", e))?;
        stream
            .read_exact(&mut back[..TCP_LEN_BYTES + size])
            .map_err(|e| TransportError::io("ping: reading the echo", e))?;
        let rtt = t.elapsed();
        if seq_of(&back[TCP_LEN_BYTES..]) != Some(seq) {
            return Err(TransportError::Invalid(format!(
                "echo of message {seq} came back altered"
            )));
        }
        Ok(rtt)
    })
}

// ---------------------------------------------------------------- Zenoh

/// Echoes every ping back as a pong until `stop()` is true (the echo runs in Zenoh's
/// receive callback, so no thread hand-off is added to the round trip).
pub fn zenoh_echo(
    session: &zenoh::Session,
    keys: &Keys,
    stop: impl Fn() -> bool,
) -> Result<(), TransportError> {
    let pong = express_publisher(session, keys.pong(), "the pong publisher")?;
    let _sub = session
        .declare_subscriber(keys.ping())
        .callback(move |s| {
            let mut put = pong.put(s.payload().clone());
            if let Some(a) = s.attachment() {
                put = put.attachment(a.clone());
            }
            if let Err(e) = put.wait() {
                eprintln!("echo: {e}");
            }
        })
        .wait()
        .map_err(|e| TransportError::zenoh("subscribing to pings", e))?;
    while !stop() {
        std::thread::sleep(Duration::from_millis(50));
    }
    Ok(())
}

/// Ping-pong over Zenoh with a peer running [`zenoh_echo`] under the same keys.
pub fn zenoh_ping(
    session: &zenoh::Session,
    keys: &Keys,
    options: &BenchOptions,
) -> Result<Vec<SizeResult>, TransportError> {
    options.validate()?;
    let ping = express_publisher(session, keys.ping(), "the ping publisher")?;
    let pong = session
        .declare_subscriber(keys.pong())
        .wait()
        .map_err(|e| TransportError::zenoh("subscribing to pongs", e))?;
    // The sequence number travels as an attachment so that the payload is one shared,
    // pre-built buffer per size (no copy per message, as the TCP side sends from one buffer).
    let mut payloads: std::collections::HashMap<usize, ZBytes> = std::collections::HashMap::new();
    let mut round_trip =
        |size: usize, seq: u64, timeout: Duration| -> Result<Option<Duration>, TransportError> {
            let payload = payloads
                .entry(size)
                .or_insert_with(|| ZBytes::from(vec![0x5Au8; size]))
                .clone();
            let t = Instant::now();
            ping.put(payload)
                .attachment(seq.to_le_bytes().to_vec())
                .wait()
                .map_err(|e| TransportError::zenoh("publishing a ping", e))?;
            let until = t + timeout;
            loop {
                let left = until.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return Ok(None);
                }
                match pong.recv_timeout(left) {
                    Ok(Some(s)) => {
                        let rtt = t.elapsed();
                        let echoed = s.attachment().map(|a| a.to_bytes());
                        if echoed.as_deref().and_then(seq_of) == Some(seq)
                            && s.payload().len() == size
                        {
                            return Ok(Some(rtt));
                        }
                    }
                    Ok(None) => return Ok(None),
                    Err(e) => return Err(TransportError::zenoh("receiving a pong", e)),
                }
            }
        };

    // Wait until the echo's subscription has reached us (puts before that are lost).
    let until = Instant::now() + CONNECT_TIMEOUT;
    let mut probe_seq = u64::MAX / 2;
    loop {
        probe_seq += 1;
        if round_trip(MIN_MESSAGE_BYTES, probe_seq, Duration::from_millis(200))?.is_some() {
            break;
        }
        if Instant::now() >= until {
            return Err(TransportError::Timeout {
                what: "the Zenoh echo peer".into(),
                waited_ms: CONNECT_TIMEOUT.as_millis() as u64,
            });
        }
    }
    measure(options, |size, seq| {
        round_trip(size, seq, ECHO_TIMEOUT)?.ok_or_else(|| TransportError::Timeout {
            what: format!("the echo of a {size}-byte message"),
            waited_ms: ECHO_TIMEOUT.as_millis() as u64,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn efficiency_of_a_full_link() {
        // 1 MB in 0.8 s at 10 Mbit/s is 100 %.
        assert!((efficiency(1_000_000, 800_000.0, 10.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn tcp_ping_pong_on_loopback() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap().to_string();
        drop(listener);
        let a = addr.clone();
        let echo = std::thread::spawn(move || tcp_echo(tcp_accept(&a, CONNECT_TIMEOUT).unwrap()));
        let stream = tcp_connect(&addr, CONNECT_TIMEOUT).unwrap();
        let options = BenchOptions {
            sizes_bytes: vec![1, 100, 100_000],
            runs: 5,
            warmup: 1,
            max_seconds_per_size: 5.0,
            link_mbit_s: Some(1000.0),
        };
        let r = tcp_ping(stream, &options).unwrap();
        assert_eq!(
            r.iter().map(|s| s.bytes).collect::<Vec<_>>(),
            vec![8, 100, 100_000]
        );
        for s in &r {
            assert_eq!(s.runs, 5);
            assert!(s.min_us > 0.0 && s.min_us <= s.median_us && s.median_us <= s.max_us);
            assert!(s.efficiency.is_some());
        }
        echo.join().unwrap().unwrap();
    }

    #[test]
    fn bad_options_are_errors_before_any_message() {
        let good = BenchOptions {
            sizes_bytes: vec![100],
            runs: 3,
            warmup: 0,
            max_seconds_per_size: 1.0,
            link_mbit_s: Some(100.0),
        };
        assert!(good.validate().is_ok());
        let cases: Vec<(BenchOptions, &str)> = vec![
            (
                BenchOptions {
                    sizes_bytes: vec![],
                    ..good.clone()
                },
                "sizes_bytes",
            ),
            (
                BenchOptions {
                    sizes_bytes: vec![0],
                    ..good.clone()
                },
                "sizes_bytes 0",
            ),
            (
                BenchOptions {
                    sizes_bytes: vec![MAX_MESSAGE_BYTES + 1],
                    ..good.clone()
                },
                "sizes_bytes",
            ),
            (
                BenchOptions {
                    runs: 0,
                    ..good.clone()
                },
                "runs 0",
            ),
            (
                BenchOptions {
                    max_seconds_per_size: f64::NAN,
                    ..good.clone()
                },
                "max_seconds_per_size",
            ),
            (
                BenchOptions {
                    max_seconds_per_size: 0.0,
                    ..good.clone()
                },
                "max_seconds_per_size",
            ),
            (
                BenchOptions {
                    link_mbit_s: Some(0.0),
                    ..good.clone()
                },
                "link_mbit_s",
            ),
            (
                BenchOptions {
                    link_mbit_s: Some(f64::NAN),
                    ..good.clone()
                },
                "link_mbit_s",
            ),
        ];
        for (options, field) in cases {
            let err = options.validate().unwrap_err();
            assert!(
                matches!(&err, TransportError::InvalidOption { field: f, .. } if field.starts_with(f)),
                "{err:?}"
            );
            let err = err.to_string();
            assert!(err.contains(field) && !err.contains("--"), "{err}");
        }
    }

    #[test]
    fn echo_refuses_an_absurd_announced_length() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap().to_string();
        drop(listener);
        let a = addr.clone();
        let echo = std::thread::spawn(move || tcp_echo(tcp_accept(&a, CONNECT_TIMEOUT).unwrap()));
        let mut stream = tcp_connect(&addr, CONNECT_TIMEOUT).unwrap();
        // 2^63 bytes announced: the echo must end with an error, not try to allocate it.
        stream.write_all(&(1u64 << 63).to_le_bytes()).unwrap();
        let err = echo.join().unwrap().unwrap_err().to_string();
        assert!(err.contains("announced"), "{err}");
    }
}
