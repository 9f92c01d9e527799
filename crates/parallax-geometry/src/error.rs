//! Errors of the frame definitions: the field, file or line and what was expected.

use std::path::PathBuf;

/// A pose, plane or pose file outside what the frames can represent.
#[derive(Debug, thiserror::Error)]
pub enum GeometryError {
    /// A field with a value outside its range.
    #[error("{name} = {value}: allowed {allowed}")]
    Param {
        name: &'static str,
        value: String,
        allowed: String,
    },
    /// One line of a TUM pose file that is not a pose.
    #[error("{source_name}, line {line}: {problem}")]
    PoseLine {
        /// The file (or other source) the text came from.
        source_name: String,
        /// 1-based line number.
        line: usize,
        problem: PoseLineProblem,
    },
    /// A pose file with a pose count other than one per frame.
    #[error("{source_name}: {found} poses for {expected} frames ({detail}): expected one pose per frame")]
    PoseCount {
        source_name: String,
        found: usize,
        expected: usize,
        /// Which line is extra, or where the file ends.
        detail: String,
    },
    /// A pose file that cannot be read; the OS error is the source.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// What is wrong with one line of a TUM pose file (`t x y z qx qy qz qw`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseLineProblem {
    /// Not eight whitespace-separated fields.
    #[error("{found} fields: expected 8, `t x y z qx qy qz qw`")]
    FieldCount { found: usize },
    /// A field that does not parse as a number.
    #[error("field `{field}` = `{text}`: expected a number")]
    Number { field: &'static str, text: String },
    /// A field that parses to NaN or ±infinity.
    #[error("field `{field}` = `{text}`: expected a finite number")]
    NonFinite { field: &'static str, text: String },
    /// A quaternion whose norm is off 1 by more than the tolerance.
    #[error("quaternion (qx qy qz qw) has norm {norm}: expected a unit quaternion (norm within {tolerance} of 1)")]
    NonUnitQuaternion { norm: f64, tolerance: f64 },
    /// A time stamp not after the previous pose's.
    #[error("time {time_s} s is not after {previous_s} s on line {previous_line}: expected increasing time stamps")]
    TimeNotIncreasing {
        time_s: f64,
        previous_s: f64,
        previous_line: usize,
    },
}
