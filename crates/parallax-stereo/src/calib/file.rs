//! Reading a calibration file's text, shared by format detection and the KITTI loaders.

use std::path::Path;

use crate::error::CalibError;

/// A calibration file's text; errors name the file (missing, unreadable, not UTF-8).
pub(crate) fn read(path: &Path) -> Result<String, CalibError> {
    let bytes = std::fs::read(path).map_err(|source| CalibError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    String::from_utf8(bytes).map_err(|_| CalibError::UnknownFormat {
        path: path.to_path_buf(),
        hint: "not UTF-8 text".into(),
    })
}
