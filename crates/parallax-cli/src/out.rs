//! Writing the report to standard output: when the reader goes away
//! (`parallax fit … | head`) the command ends quietly instead of panicking as `println!`
//! does; any other write failure is an error.

use std::io::Write;

/// Standard output was closed by its reader; `main` ends the command successfully.
#[derive(Debug)]
pub struct StdoutClosed;

impl std::fmt::Display for StdoutClosed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("standard output was closed")
    }
}

impl std::error::Error for StdoutClosed {}

/// Writes `args` (and a newline when `newline`) to standard output.
pub fn write(args: std::fmt::Arguments<'_>, newline: bool) -> anyhow::Result<()> {
    let mut out = std::io::stdout().lock();
    let written = out.write_fmt(args).and_then(|()| {
        if newline {
            out.write_all(b"\n")
        } else {
            Ok(())
        }
    });
    match written {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(StdoutClosed.into()),
        Err(e) => Err(anyhow::Error::new(e).context("cannot write to standard output")),
    }
}

/// Whether `e` is [`StdoutClosed`] (and not, say, a closed network socket).
pub fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.downcast_ref::<StdoutClosed>().is_some()
}

/// `println!` that returns [`StdoutClosed`] or the write error from the enclosing function.
macro_rules! outln {
    () => {
        $crate::out::write(format_args!(""), true)?
    };
    ($($arg:tt)*) => {
        $crate::out::write(format_args!($($arg)*), true)?
    };
}

/// `print!` that returns [`StdoutClosed`] or the write error from the enclosing function.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::out::write(format_args!($($arg)*), false)?
    };
}

/// Makes sure a result file given with `flag` can be written, before any long work: its
/// folder is created if missing, and a path that is a folder is refused. Without this a
/// 15-second benchmark would end with "No such file or directory" and nothing saved.
pub fn prepare_output_file(flag: &str, path: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context;
    if path.is_dir() {
        anyhow::bail!(
            "{flag} {}: is a folder, expected a file name",
            path.display()
        );
    }
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() && !dir.is_dir() => std::fs::create_dir_all(dir)
            .with_context(|| {
                format!(
                    "{flag} {}: cannot create its folder {}",
                    path.display(),
                    dir.display()
                )
            }),
        _ => Ok(()),
    }
}

/// [`prepare_output_file`] for an optional flag.
pub fn prepare_optional_output(flag: &str, path: Option<&std::path::Path>) -> anyhow::Result<()> {
    path.map_or(Ok(()), |p| prepare_output_file(flag, p))
}

/// Writes `bytes` to `path` through a temporary file in the same folder, renamed over the
/// target when complete (`parallax_image::atomic`): a failure leaves the old file whole.
pub fn write_file(path: &std::path::Path, bytes: &[u8]) -> anyhow::Result<()> {
    use anyhow::Context;
    parallax_image::atomic::write_file_atomically(path, bytes)
        .with_context(|| format!("writing {}", path.display()))
}
