//! CDR encoding of ROS 2 messages as rosbag2 and DDS carry them: a 4-byte encapsulation
//! header (`00 01 00 00`, CDR little-endian; `00 00` big-endian is read too), then the
//! fields, aligned from the end of the header (cdr-encoding's serde CDR).

use byteorder::{BigEndian, LittleEndian};
use serde::{Deserialize, Serialize};

use crate::error::RosError;

/// The encapsulation header of little-endian plain CDR.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
const CDR_BE_HEADER_ID: [u8; 2] = [0x00, 0x00];

/// Encodes `message` into `out` (cleared first; its capacity is kept, so a reused buffer
/// does not allocate once it is large enough).
pub fn encode_into<T: Serialize>(message: &T, out: &mut Vec<u8>) -> Result<(), RosError> {
    out.clear();
    out.extend_from_slice(&CDR_LE_HEADER);
    // alignment counts from the first byte after the header: serialise into a writer that
    // starts counting there
    let mut body = BodyWriter { out };
    cdr_encoding::to_writer::<T, LittleEndian, _>(&mut body, message)
        .map_err(|e| RosError::Encode(e.to_string()))
}

/// Encodes `message` into a new buffer.
pub fn encode<T: Serialize>(message: &T) -> Result<Vec<u8>, RosError> {
    let mut out = Vec::new();
    encode_into(message, &mut out)?;
    Ok(out)
}

/// Decodes one message from `bytes` (header and body); `what` names it in the error (a
/// topic and message index, say).
pub fn decode<T: for<'de> Deserialize<'de>>(bytes: &[u8], what: &str) -> Result<T, RosError> {
    decode_borrowed(bytes, what)
}

/// [`decode`] into a type that may borrow from `bytes` (a `&[u8]` field is the message's
/// own bytes, not a copy).
pub fn decode_borrowed<'de, T: Deserialize<'de>>(
    bytes: &'de [u8],
    what: &str,
) -> Result<T, RosError> {
    let bad = |problem: String| RosError::Decode {
        what: what.to_string(),
        problem,
    };
    if bytes.len() < 4 {
        return Err(bad(format!(
            "{} bytes, shorter than the 4-byte CDR header",
            bytes.len()
        )));
    }
    let (header, body) = bytes.split_at(4);
    let result = if header[..2] == CDR_LE_HEADER[..2] {
        cdr_encoding::from_bytes::<T, LittleEndian>(body)
    } else if header[..2] == CDR_BE_HEADER_ID {
        cdr_encoding::from_bytes::<T, BigEndian>(body)
    } else {
        return Err(bad(format!(
            "encapsulation {:02x} {:02x} is not plain CDR (only XCDR1 CDR_LE / CDR_BE are read)",
            header[0], header[1]
        )));
    };
    result.map(|(m, _)| m).map_err(|e| bad(e.to_string()))
}

struct BodyWriter<'a> {
    out: &'a mut Vec<u8>,
}

impl std::io::Write for BodyWriter<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
