//! PFM float maps, Middlebury 2014 convention: `Pf` (grey), a negative scale for
//! little-endian, rows stored bottom-to-top, `inf` for "no value".

use std::io::{BufRead, BufReader, Read};
use std::path::Path;

use crate::error::ImageError;
use crate::image::Image;

fn pfm_err(path: &Path, message: impl Into<String>) -> ImageError {
    ImageError::Pfm {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

fn io_err(path: &Path, source: std::io::Error) -> ImageError {
    ImageError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Reads the next whitespace-separated header token (PFM headers may put
/// width and height on one line or on two).
fn header_token(reader: &mut impl BufRead, path: &Path) -> Result<String, ImageError> {
    let mut token = Vec::new();
    loop {
        let mut byte = [0u8; 1];
        match reader.read(&mut byte) {
            Ok(0) => return Err(pfm_err(path, "header ended early")),
            Ok(_) => {}
            Err(e) => return Err(io_err(path, e)),
        }
        if byte[0].is_ascii_whitespace() {
            if !token.is_empty() {
                return String::from_utf8(token).map_err(|_| pfm_err(path, "header is not ASCII"));
            }
        } else {
            token.push(byte[0]);
            if token.len() > 32 {
                return Err(pfm_err(path, "header token too long"));
            }
        }
    }
}

/// Reads a single-channel (`Pf`) PFM; a colour (`PF`) file keeps its first channel.
pub fn read_pfm(path: impl AsRef<Path>) -> Result<Image<f32>, ImageError> {
    let path = path.as_ref();
    let file = std::fs::File::open(path).map_err(|e| io_err(path, e))?;
    let file_len = file.metadata().map_err(|e| io_err(path, e))?.len();
    let mut reader = BufReader::new(file);
    let magic = header_token(&mut reader, path)?;
    let channels = match magic.as_str() {
        "Pf" => 1,
        "PF" => 3,
        other => {
            return Err(pfm_err(
                path,
                format!("magic is {other:?}, expected \"Pf\" or \"PF\""),
            ))
        }
    };
    let parse_dim = |s: String, what: &str| -> Result<usize, ImageError> {
        s.parse::<usize>()
            .ok()
            .filter(|&v| v > 0 && v <= 1 << 16)
            .ok_or_else(|| pfm_err(path, format!("{what} {s:?} is not an integer in 1..=65536")))
    };
    let width = parse_dim(header_token(&mut reader, path)?, "width")?;
    let height = parse_dim(header_token(&mut reader, path)?, "height")?;
    let scale_text = header_token(&mut reader, path)?;
    let scale: f32 = scale_text
        .parse()
        .ok()
        .filter(|s: &f32| s.is_finite() && *s != 0.0)
        .ok_or_else(|| {
            pfm_err(
                path,
                format!("scale {scale_text:?} is not a non-zero number"),
            )
        })?;
    let little_endian = scale < 0.0;
    let n = width * height * channels;
    // the header alone must not decide how much memory is allocated
    if (n as u64) * 4 > file_len {
        return Err(pfm_err(
            path,
            format!(
                "truncated: the header says {width}x{height}x{channels} ({} bytes of data) but the file has {file_len} bytes",
                n * 4
            ),
        ));
    }
    let mut bytes = vec![0u8; n * 4];
    reader.read_exact(&mut bytes).map_err(|e| {
        if e.kind() == std::io::ErrorKind::UnexpectedEof {
            pfm_err(
                path,
                format!(
                    "truncated: expected {} bytes of data for {width}x{height}x{channels}",
                    n * 4
                ),
            )
        } else {
            io_err(path, e)
        }
    })?;
    let mut data = vec![0f32; width * height];
    for y in 0..height {
        let src_row = height - 1 - y; // stored bottom-to-top
        for x in 0..width {
            let i = (src_row * width + x) * channels * 4;
            let b = [bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]];
            data[y * width + x] = if little_endian {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            };
        }
    }
    Image::from_vec(width, height, data)
}

/// Writes a little-endian single-channel PFM; non-finite values are written as `inf`.
pub fn write_pfm(path: impl AsRef<Path>, image: &Image<f32>) -> Result<(), ImageError> {
    let path = path.as_ref();
    let mut out = Vec::with_capacity(image.len() * 4 + 32);
    out.extend_from_slice(format!("Pf\n{} {}\n-1\n", image.width(), image.height()).as_bytes());
    for y in (0..image.height()).rev() {
        for &v in image.row(y) {
            let v = if v.is_finite() { v } else { f32::INFINITY };
            out.extend_from_slice(&v.to_le_bytes());
        }
    }
    crate::atomic::write_file_atomically(path, &out).map_err(|e| io_err(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pfm_round_trip_is_bit_exact() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.pfm");
        let img = Image::from_fn(5, 3, |x, y| {
            if x == 2 {
                f32::INFINITY
            } else {
                x as f32 * 0.125 + y as f32
            }
        });
        write_pfm(&path, &img).unwrap();
        let back = read_pfm(&path).unwrap();
        assert_eq!(back.width(), 5);
        for (a, b) in img.data().iter().zip(back.data()) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn truncated_and_bad_headers_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.pfm");
        std::fs::write(&p, b"P5\n2 2\n-1\n").unwrap();
        assert!(matches!(read_pfm(&p), Err(ImageError::Pfm { .. })));
        std::fs::write(&p, b"Pf\n2 2\n-1\n\0\0\0\0").unwrap();
        let msg = read_pfm(&p).unwrap_err().to_string();
        assert!(msg.contains("truncated"), "{msg}");
        std::fs::write(&p, b"Pf\nx 2\n-1\n").unwrap();
        assert!(read_pfm(&p).is_err());
    }
}
