//! The one error type of `parallax-design`: every message names the file/line or the key and
//! what was expected.

use std::path::PathBuf;

/// Errors of loading, validating, sweeping and plotting.
///
/// A variant either keeps its cause as the [`source`](std::error::Error::source) (and its own
/// message leaves it out) or has no source, so a chain printer shows every cause once.
#[derive(Debug, thiserror::Error)]
pub enum DesignError {
    /// Malformed TOML (syntax or type), with the position toml reported.
    #[error("{file}:{line}:{column}: {message}")]
    Toml {
        /// The file.
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What is wrong (names the key when known).
        message: String,
    },
    /// A value outside its physically possible range.
    #[error("`{key}` = {value} ({origin}) is out of range: allowed {allowed}")]
    OutOfRange {
        /// section.key
        key: String,
        /// The value given.
        value: String,
        /// Where it came from (file and line, `--set`, preset).
        origin: String,
        /// The allowed range, e.g. `0 < camera.fov_deg < 180 (deg)`.
        allowed: String,
    },
    /// A value of the wrong TOML type.
    #[error("`{key}` ({origin}): expected {expected}, found {found}")]
    WrongType {
        /// section.key
        key: String,
        /// Where it came from.
        origin: String,
        /// The expected type.
        expected: String,
        /// What was found.
        found: String,
    },
    /// A key this crate does not know.
    #[error("unknown key `{key}` ({origin}); known keys: {known}")]
    UnknownKey {
        /// The key as given.
        key: String,
        /// Where it came from.
        origin: String,
        /// The known keys of that section (or all keys).
        known: String,
    },
    /// A required key is absent from every source.
    #[error("missing key `{key}` ({hint})")]
    Missing {
        /// section.key
        key: String,
        /// Which sources were searched.
        hint: String,
    },
    /// A rule that ties several keys together is broken; the message names the keys.
    #[error("{0}")]
    Rule(String),
    /// A `--set` argument that is not `section.key=value`.
    #[error("--set `{0}`: expected SECTION.KEY=VALUE, e.g. camera.columns=80")]
    BadAssignment(String),
    /// A preset name that does not exist.
    #[error("unknown preset `{name}` (known: {known})")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// The preset names that exist, comma-separated.
        known: String,
    },
    /// A file that cannot be read or written.
    #[error("{path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        #[source]
        error: std::io::Error,
    },
    /// A CPU catalog entry that is not usable.
    #[error("{file}: catalog entry `{entry}`: {message}")]
    Catalog {
        /// The catalog file.
        file: String,
        /// The entry's name.
        entry: String,
        /// What is wrong.
        message: String,
    },
    /// A CPU catalog entry that gives a robot this crate refuses; the refusal is the source.
    #[error("{file}: catalog entry `{entry}`")]
    CatalogEntry {
        /// The catalog file.
        file: String,
        /// The entry's name.
        entry: String,
        /// Why the configured robot is refused.
        #[source]
        source: Box<DesignError>,
    },
    /// A bug: a state the crate should never reach.
    #[error("internal error: {0}")]
    Internal(String),
    /// A bug: a robot that cannot be written as TOML; the serializer's error is the source.
    #[error("internal error")]
    Serialize(#[source] toml::ser::Error),
}

/// 1-based (line, column) of byte `offset` in `text`.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset.min(text.len())).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// Converts toml's error (which carries a byte span) into [`DesignError::Toml`].
pub fn from_toml_error(file: &str, text: &str, err: &toml::de::Error) -> DesignError {
    let (line, column) = err
        .span()
        .map_or((1, 1), |span| line_column(text, span.start));
    let message = err.message().trim().replace('\n', "; ");
    let message = message.as_str();
    let message = match key_at_line(text, line) {
        Some(key) => format!("key `{key}`: {message}"),
        None => match (1..line)
            .rev()
            .find_map(|l| key_at_line(text, l).map(|k| (l, k)))
        {
            // The error is past the value that started it (e.g. an unclosed array at EOF).
            Some((key_line, key)) => {
                format!("{message} (in the value of key `{key}` from line {key_line}?)")
            }
            None => message.to_string(),
        },
    };
    DesignError::Toml {
        file: file.to_string(),
        line,
        column,
        message,
    }
}

/// The `section.key` assigned on 1-based `line` of TOML `text`, if that line is `key = …`.
pub fn key_at_line(text: &str, line: usize) -> Option<String> {
    let mut section = String::new();
    for (index, content) in text.lines().enumerate() {
        let trimmed = content.trim();
        if index + 1 == line {
            let (lhs, _) = trimmed.split_once('=')?;
            let key = lhs.trim().trim_matches('"');
            if key.is_empty() || trimmed.starts_with('[') {
                return None;
            }
            return Some(if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            });
        }
        if let Some(header) = trimmed.strip_prefix('[') {
            section = header
                .split(']')
                .next()
                .unwrap_or_default()
                .trim()
                .to_string();
        }
    }
    None
}
