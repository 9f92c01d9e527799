//! Child processes of the commands that start their own peers (`distributed --spawn`,
//! `bench net` without endpoints): a free loopback port, and children killed when dropped.

use std::ffi::OsString;
use std::io::Write;
use std::process::{Child, Command, Stdio};

use anyhow::Context;

/// Flushes stdout so that a parent reading our lines sees them now.
pub fn flush_stdout() {
    let _ = std::io::stdout().flush();
}

/// A free TCP port on 127.0.0.1 (bound then released; the caller binds it right away).
pub fn free_loopback_port() -> anyhow::Result<u16> {
    let l = std::net::TcpListener::bind("127.0.0.1:0").context("finding a free port")?;
    Ok(l.local_addr()?.port())
}

/// Child processes that are killed when dropped.
#[derive(Default)]
pub struct Children(pub Vec<Child>);

impl Drop for Children {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Children {
    /// Starts this executable with `args` (stdin and stdout closed, stderr shared) and
    /// keeps it; `what` names it in the error.
    pub fn spawn_parallax(&mut self, args: &[OsString], what: &str) -> anyhow::Result<()> {
        let exe = std::env::current_exe().context("locating the parallax executable")?;
        let child = Command::new(exe)
            .args(args)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .with_context(|| format!("starting {what}"))?;
        self.0.push(child);
        Ok(())
    }
}
