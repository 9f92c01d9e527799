//! YAML reading shared by the OpenCV FileStorage and ROS `camera_info` loaders: a small
//! pre-pass makes OpenCV's `%YAML:1.0` header and `!!opencv-matrix` tags plain YAML, and
//! helpers fetch numbers and `{rows, cols, data}` matrices by key with errors naming the key.

use std::path::Path;

use yaml_rust2::{Yaml, YamlLoader};

use crate::error::CalibError;

/// Parses `text` as one YAML mapping (the first document).
pub(crate) fn parse(path: &Path, text: &str) -> Result<Yaml, CalibError> {
    let cleaned: String = text
        .lines()
        .map(|line| {
            let trimmed = line.trim_start();
            if trimmed.starts_with("%YAML") {
                ""
            } else {
                line
            }
        })
        .map(|line| {
            line.replace("!!opencv-matrix", "")
                .replace("!!opencv-nd-matrix", "")
        })
        .collect::<Vec<_>>()
        .join("\n");
    let docs = YamlLoader::load_from_str(&cleaned).map_err(|source| CalibError::Yaml {
        path: path.to_path_buf(),
        line: source.marker().line(),
        source,
    })?;
    match docs.into_iter().next() {
        Some(doc @ Yaml::Hash(_)) => Ok(doc),
        _ => Err(CalibError::invalid(path, "expected a YAML mapping of keys")),
    }
}

/// A number (integer or real).
pub(crate) fn as_f64(y: &Yaml) -> Option<f64> {
    match y {
        Yaml::Real(_) => y.as_f64(),
        Yaml::Integer(i) => Some(*i as f64),
        Yaml::String(s) => s.trim().parse().ok(),
        _ => None,
    }
}

/// The number at `key`.
pub(crate) fn number(path: &Path, doc: &Yaml, key: &str) -> Result<f64, CalibError> {
    let v = &doc[key];
    if v.is_badvalue() {
        return Err(CalibError::missing(path, key));
    }
    as_f64(v).ok_or_else(|| CalibError::bad(path, key, "expected a number"))
}

/// A list of numbers.
fn numbers(path: &Path, key: &str, y: &Yaml) -> Result<Vec<f64>, CalibError> {
    let list = y
        .as_vec()
        .ok_or_else(|| CalibError::bad(path, key, "expected a list of numbers"))?;
    list.iter()
        .enumerate()
        .map(|(i, v)| {
            as_f64(v)
                .ok_or_else(|| CalibError::bad(path, key, format!("element {i} is not a number")))
        })
        .collect()
}

/// A matrix at `key`, written `{rows, cols, [dt,] data}` or as a plain list; returns
/// (rows, cols, row-major data). `None` when the key is absent.
pub(crate) fn matrix_opt(
    path: &Path,
    doc: &Yaml,
    key: &str,
) -> Result<Option<(usize, usize, Vec<f64>)>, CalibError> {
    let v = &doc[key];
    if v.is_badvalue() {
        return Ok(None);
    }
    if v.as_vec().is_some() {
        let data = numbers(path, key, v)?;
        return Ok(Some((1, data.len(), data)));
    }
    let dim = |name: &str| -> Result<usize, CalibError> {
        let d = &v[name];
        if d.is_badvalue() {
            return Err(CalibError::missing(path, format!("{key}.{name}")));
        }
        d.as_i64()
            .filter(|&n| n >= 0)
            .map(|n| n as usize)
            .ok_or_else(|| {
                CalibError::bad(
                    path,
                    format!("{key}.{name}"),
                    "expected a non-negative integer",
                )
            })
    };
    let (rows, cols) = (dim("rows")?, dim("cols")?);
    let d = &v["data"];
    if d.is_badvalue() {
        return Err(CalibError::missing(path, format!("{key}.data")));
    }
    let data = numbers(path, &format!("{key}.data"), d)?;
    if data.len() != rows * cols {
        return Err(CalibError::bad(
            path,
            key,
            format!("{rows}x{cols} matrix has {} values", data.len()),
        ));
    }
    Ok(Some((rows, cols, data)))
}

/// A matrix at `key` that must be present.
pub(crate) fn matrix(
    path: &Path,
    doc: &Yaml,
    key: &str,
) -> Result<(usize, usize, Vec<f64>), CalibError> {
    matrix_opt(path, doc, key)?.ok_or_else(|| CalibError::missing(path, key))
}

/// The first of `keys` that is present.
pub(crate) fn matrix_any(
    path: &Path,
    doc: &Yaml,
    keys: &[&str],
) -> Result<(usize, usize, Vec<f64>), CalibError> {
    for key in keys {
        if let Some(m) = matrix_opt(path, doc, key)? {
            return Ok(m);
        }
    }
    Err(CalibError::missing(path, keys.join(" or ")))
}

/// Converts row-major data of exactly `R x C` values into a matrix.
pub(crate) fn fixed<const R: usize, const C: usize>(
    path: &Path,
    key: &str,
    data: &[f64],
) -> Result<nalgebra::SMatrix<f64, R, C>, CalibError> {
    if data.len() != R * C {
        return Err(CalibError::bad(
            path,
            key,
            format!("expected {} values ({R}x{C}), found {}", R * C, data.len()),
        ));
    }
    Ok(nalgebra::SMatrix::<f64, R, C>::from_row_slice(data))
}

#[cfg(test)]
mod tests {
    use std::error::Error as _;

    use super::*;

    #[test]
    fn a_yaml_syntax_error_names_the_line_and_keeps_the_parser_error_as_its_source() {
        let err = parse(Path::new("c.yml"), "a: 1\nb: [1, 2\nc: 3\n").unwrap_err();
        assert!(matches!(err, CalibError::Yaml { .. }), "{err:?}");
        let message = err.to_string();
        assert!(message.starts_with("c.yml: line "), "{message}");
        let cause = err.source().map(ToString::to_string).unwrap_or_default();
        assert!(
            cause.contains("line") && cause.contains("column"),
            "{cause}"
        );
        assert!(
            !message.contains(&cause),
            "the cause is printed once: {message}"
        );
    }
}
