//! What machine a benchmark ran on: CPU model, logical cores, clock (and where the clock
//! figure came from), operating system, Parallax version and git commit.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// How long the time-stamp counter is watched to estimate its rate.
const TSC_CALIBRATION: Duration = Duration::from_millis(20);
const PROC_CPUINFO: &str = "/proc/cpuinfo";
/// The policy's upper limit: what `cpupower frequency-set -u` (or pinning -d = -u) sets.
const CPUFREQ_MAX_KHZ: &str = "/sys/devices/system/cpu/cpu0/cpufreq/scaling_max_freq";
const CPUFREQ_CUR_KHZ: &str = "/sys/devices/system/cpu/cpu0/cpufreq/scaling_cur_freq";
const OS_RELEASE: &str = "/etc/os-release";
const KERNEL_RELEASE: &str = "/proc/sys/kernel/osrelease";

/// The machine a result was measured on. Every field but `clock_mhz` is informative;
/// `parallax fit` reads the clock (or `clock_period_ns` when a source gives the period).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MachineInfo {
    /// CPU model name (`/proc/cpuinfo` "model name").
    #[serde(default)]
    pub cpu_model: String,
    /// Logical cores the OS reports.
    #[serde(default)]
    pub logical_cores: usize,
    /// Core clock in MHz, as best known (see `clock_source`).
    #[serde(default)]
    pub clock_mhz: Option<f64>,
    /// The clock period in ns when the source states it directly (the paper's Table 2 gives
    /// 1.43 ns for 700 MHz); when absent the period is 1000 / `clock_mhz`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clock_period_ns: Option<f64>,
    /// Where `clock_mhz` came from: `cpufreq` (the policy's scaling_max_freq: pin the clock
    /// for a fit), `/proc/cpuinfo` ("cpu MHz"), `rdtsc` (the measured counter rate), or `paper`.
    #[serde(default)]
    pub clock_source: String,
    /// Measured time-stamp-counter rate in MHz (the unit of `min_cycles`), when there is a TSC.
    /// On CPUs with an invariant TSC (`constant_tsc`) it ticks at this rate whatever the core
    /// clock, so cycles are then wall time × this rate, not core cycles.
    #[serde(default)]
    pub tsc_mhz: Option<f64>,
    /// Operating system and kernel.
    #[serde(default)]
    pub os: String,
    /// Parallax version that measured.
    #[serde(default)]
    pub parallax_version: String,
    /// Git commit of the source tree, when known.
    #[serde(default)]
    pub git_commit: Option<String>,
}

impl MachineInfo {
    /// Reads this machine's description (takes about 20 ms to measure the TSC rate).
    pub fn detect() -> Self {
        let cpuinfo = std::fs::read_to_string(PROC_CPUINFO).unwrap_or_default();
        let tsc_mhz = measure_tsc_mhz();
        let (clock_mhz, clock_source) = if let Some(mhz) = read_khz(CPUFREQ_MAX_KHZ) {
            (Some(mhz), "cpufreq".to_string())
        } else if let Some(mhz) = cpuinfo_field(&cpuinfo, "cpu MHz").and_then(|s| s.parse().ok()) {
            (Some(mhz), PROC_CPUINFO.to_string())
        } else if let Some(mhz) = read_khz(CPUFREQ_CUR_KHZ) {
            (Some(mhz), "cpufreq".to_string())
        } else if let Some(mhz) = tsc_mhz {
            (Some(mhz), "rdtsc".to_string())
        } else {
            (None, "unknown".to_string())
        };
        Self {
            cpu_model: cpuinfo_field(&cpuinfo, "model name")
                .or_else(|| cpuinfo_field(&cpuinfo, "Model"))
                .unwrap_or_else(|| std::env::consts::ARCH.to_string()),
            logical_cores: std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1),
            clock_mhz,
            clock_period_ns: None,
            clock_source,
            tsc_mhz,
            os: os_description(),
            parallax_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: git_commit(),
        }
    }

    /// The clock period in ns: `clock_period_ns` if given, else 1000 / `clock_mhz`.
    pub fn clock_period_ns(&self) -> Option<f64> {
        self.clock_period_ns
            .or_else(|| self.clock_mhz.map(|mhz| 1000.0 / mhz))
            .filter(|p| p.is_finite() && *p > 0.0)
    }
}

/// The value of the first `key : value` line of `/proc/cpuinfo` text.
pub fn cpuinfo_field(cpuinfo: &str, key: &str) -> Option<String> {
    cpuinfo.lines().find_map(|line| {
        let (k, v) = line.split_once(':')?;
        (k.trim() == key).then(|| v.trim().to_string())
    })
}

fn read_khz(path: &str) -> Option<f64> {
    let khz: f64 = std::fs::read_to_string(path).ok()?.trim().parse().ok()?;
    (khz > 0.0).then_some(khz / 1000.0)
}

fn os_description() -> String {
    let pretty = std::fs::read_to_string(OS_RELEASE).ok().and_then(|text| {
        text.lines()
            .find_map(|l| l.strip_prefix("PRETTY_NAME="))
            .map(|v| v.trim_matches('"').to_string())
    });
    let kernel = std::fs::read_to_string(KERNEL_RELEASE)
        .ok()
        .map(|s| s.trim().to_string());
    match (pretty, kernel) {
        (Some(p), Some(k)) => format!("{p}, {} {k}", std::env::consts::OS),
        (Some(p), None) => p,
        (None, Some(k)) => format!("{} {k}", std::env::consts::OS),
        (None, None) => std::env::consts::OS.to_string(),
    }
}

/// The commit of the source tree this binary was built from, asked of `git` at run time
/// (`None` when git or the tree is not there); a `+dirty` suffix marks uncommitted changes.
fn git_commit() -> Option<String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    if !dir.exists() {
        return None;
    }
    let out = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let commit = String::from_utf8(out.stdout).ok()?.trim().to_string();
    let dirty = Command::new("git")
        .arg("-C")
        .arg(dir)
        .args(["status", "--porcelain", "--untracked-files=no"])
        .output()
        .ok()
        .is_some_and(|o| o.status.success() && !o.stdout.is_empty());
    Some(if dirty {
        format!("{commit}+dirty")
    } else {
        commit
    })
}

/// The time-stamp counter rate in MHz, measured against the monotonic clock.
fn measure_tsc_mhz() -> Option<f64> {
    let start_wall = Instant::now();
    let start_tsc = crate::clock::cycle_counter()?;
    while start_wall.elapsed() < TSC_CALIBRATION {
        std::hint::spin_loop();
    }
    let ticks = crate::clock::cycle_counter()?.wrapping_sub(start_tsc);
    let us = start_wall.elapsed().as_secs_f64() * 1e6;
    (us > 0.0).then(|| ticks as f64 / us)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cpuinfo_fields_are_read() {
        let text = "processor\t: 0\nmodel name\t: Test CPU @ 1.00GHz\ncpu MHz\t\t: 999.5\n";
        assert_eq!(
            cpuinfo_field(text, "model name").as_deref(),
            Some("Test CPU @ 1.00GHz")
        );
        assert_eq!(cpuinfo_field(text, "cpu MHz").as_deref(), Some("999.5"));
        assert_eq!(cpuinfo_field(text, "flags"), None);
    }

    #[test]
    fn period_prefers_the_stated_one() {
        let mut m = MachineInfo::detect();
        m.clock_mhz = Some(700.0);
        m.clock_period_ns = None;
        assert!((m.clock_period_ns().unwrap() - 1000.0 / 700.0).abs() < 1e-12);
        m.clock_period_ns = Some(1.43);
        assert_eq!(m.clock_period_ns(), Some(1.43));
        m.clock_period_ns = None;
        m.clock_mhz = Some(0.0);
        assert_eq!(m.clock_period_ns(), None);
    }

    #[test]
    fn detect_fills_the_basics() {
        let m = MachineInfo::detect();
        assert!(m.logical_cores >= 1);
        assert!(!m.cpu_model.is_empty());
        assert!(!m.os.is_empty());
        if cfg!(target_arch = "x86_64") {
            assert!(m.tsc_mhz.is_some_and(|f| f > 1.0));
        }
    }
}
