//! The message format between host 1 and the workers (format version [`FORMAT_VERSION`]).
//!
//! Every message, little-endian:
//!
//! | bytes | field |
//! |---|---|
//! | 0..4 | magic `PLXS` |
//! | 4..6 | format version (u16) |
//! | 6 | kind: 1 pair, 2 band, 3 probe, 4 probe reply, 5 refusal |
//! | 7 | reserved, 0 |
//! | 8..16 | frame id (u64; the sequence number for probes) |
//! | 16..20 | body length B (u32) |
//! | 20..20+B | body (per kind, below) |
//! | 20+B..24+B | CRC-32 (IEEE) of bytes 0..20+B |
//!
//! Pair body: width u32, frame height u32, params length u32 + `MatcherParams` as JSON,
//! assignment count u16 + (worker id u64, first row u32, end row u32) each, first image row
//! u32 and image row count u32 of the rows carried, pair digest u32, then the left and the
//! right pixels of those rows (width·count bytes each, row-major). Host 1 sends each worker
//! only the rows its band reads (`MatcherParams::input_rows`), not the whole pair; a pair
//! message that carries no rows is a *trigger* for a worker that has its own copy of the pair
//! (the paper's Figure 1, where every host receives the pair from the cameras), and its digest
//! ([`pair_digest`]) lets the worker check that its copy is the same pair (0 when rows are
//! carried). Band body: worker id u64, first row u32, end row u32,
//! width u32, encoding u8 (0 f32, 1 the matcher's fixed-point codes, i16 in 1/8 px with
//! `i16::MIN` = invalid ([`parallax_matcher::codes`]); used only when it reproduces every f32
//! bit for bit), 3 reserved bytes, worker compute time u32 µs,
//! then the rows. Probe body: worker id u64, then any payload (echoed back unchanged).
//! Refusal body (a worker that cannot serve a frame it was assigned, sent on its band key):
//! worker id u64, then the reason as UTF-8 text.
//!
//! Decoding borrows from the received buffer (no copy of pixels or rows until they are written
//! into their destination image); any malformed, truncated, wrong-version or wrong-checksum
//! message is an error value, never a panic (`tests/wire.rs` decodes every truncation and
//! random corruptions of every message kind).

use std::ops::Range;

use parallax_image::{GrayImage, Image, INVALID_DISPARITY};
use parallax_matcher::codes::{code_to_px, exact_code};
use parallax_matcher::MatcherParams;

/// The four bytes every message starts with.
pub const MAGIC: [u8; 4] = *b"PLXS";
/// The version of this format; messages of any other version are dropped.
pub const FORMAT_VERSION: u16 = 2;
/// Bytes before the body.
pub const HEADER_BYTES: usize = 20;
/// Bytes after the body (the checksum).
pub const TRAILER_BYTES: usize = 4;

const BAND_FIXED_HEADER_BYTES: usize = 8 + 4 + 4 + 4 + 4 + 4;

/// Why a message was refused.
#[derive(Debug, thiserror::Error)]
pub enum WireError {
    #[error("truncated: {len} bytes, at least {needed} needed")]
    Truncated { len: usize, needed: usize },
    #[error("not a Parallax message (magic {found:02x?})")]
    BadMagic { found: [u8; 4] },
    #[error("format version {found}, this build speaks {expected}")]
    Version { found: u16, expected: u16 },
    #[error("body length field says {declared} bytes, message carries {actual}")]
    Length { declared: usize, actual: usize },
    #[error("checksum {computed:08x} does not match the message's {stored:08x}")]
    Checksum { stored: u32, computed: u32 },
    #[error("unknown message kind {0}")]
    UnknownKind(u8),
    #[error("malformed {kind} body: {reason}")]
    Body { kind: &'static str, reason: String },
    /// A body field that its decoder or encoder refused; that error is the source.
    #[error("malformed {kind} body: {field}")]
    Field {
        kind: &'static str,
        field: &'static str,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// Counts of dropped messages, by cause.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct DropCounts {
    pub truncated: u64,
    pub wrong_version: u64,
    pub bad_checksum: u64,
    pub malformed: u64,
    /// Well-formed but for another frame, an unknown worker or an unassigned row range.
    pub stale: u64,
    /// A trigger for a pair this worker does not hold (no local pair, or another digest).
    pub not_held: u64,
    /// A band, refusal or probe reply whose body names another worker than its key
    /// (`…/band/K` carries only worker K's messages): forged or misrouted.
    pub wrong_key: u64,
}

impl DropCounts {
    /// Counts one refused message.
    pub fn record(&mut self, error: &WireError) {
        match error {
            WireError::Truncated { .. } | WireError::Length { .. } => self.truncated += 1,
            WireError::Version { .. } => self.wrong_version += 1,
            WireError::Checksum { .. } => self.bad_checksum += 1,
            WireError::BadMagic { .. }
            | WireError::UnknownKind(_)
            | WireError::Body { .. }
            | WireError::Field { .. } => self.malformed += 1,
        }
    }

    /// All drops.
    pub fn total(&self) -> u64 {
        self.truncated
            + self.wrong_version
            + self.bad_checksum
            + self.malformed
            + self.stale
            + self.not_held
            + self.wrong_key
    }
}

/// Message kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Kind {
    Pair = 1,
    Band = 2,
    Probe = 3,
    ProbeReply = 4,
    Refusal = 5,
}

impl Kind {
    fn from_u8(v: u8) -> Result<Self, WireError> {
        match v {
            1 => Ok(Kind::Pair),
            2 => Ok(Kind::Band),
            3 => Ok(Kind::Probe),
            4 => Ok(Kind::ProbeReply),
            5 => Ok(Kind::Refusal),
            other => Err(WireError::UnknownKind(other)),
        }
    }
}

/// Rows a worker must compute for one frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Assignment {
    pub worker_id: u64,
    pub rows: Range<usize>,
}

/// How a band's disparities are stored on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BandEncoding {
    /// 4 bytes per pixel, the f32 bits.
    F32 = 0,
    /// 2 bytes per pixel, the matcher's codes: i16 in 1/8 px,
    /// [`parallax_matcher::codes::INVALID_CODE`] = invalid.
    Fixed16 = 1,
}

impl BandEncoding {
    /// Bytes per pixel.
    pub fn bytes_per_px(self) -> usize {
        match self {
            BandEncoding::F32 => 4,
            BandEncoding::Fixed16 => 2,
        }
    }
}

/// A decoded stereo pair, borrowing the message.
#[derive(Debug)]
pub struct PairView<'a> {
    pub frame_id: u64,
    pub width: usize,
    /// Rows of the whole frame (assignments are in frame rows).
    pub height: usize,
    /// The frame rows whose pixels the message carries (empty: a trigger, see
    /// [`PairView::is_trigger`]).
    pub image_rows: Range<usize>,
    /// [`pair_digest`] of the whole pair for a trigger, 0 otherwise.
    pub digest: u32,
    pub params_json: &'a [u8],
    pub assignments: Vec<Assignment>,
    pub left: &'a [u8],
    pub right: &'a [u8],
}

impl PairView<'_> {
    /// The matcher parameters sent with the pair.
    pub fn params(&self) -> Result<MatcherParams, WireError> {
        serde_json::from_slice(self.params_json).map_err(|e| WireError::Field {
            kind: "pair",
            field: "matcher params",
            source: Box::new(e),
        })
    }

    /// No pixels: the worker computes on its own copy of the pair, whose [`pair_digest`]
    /// must equal [`PairView::digest`].
    pub fn is_trigger(&self) -> bool {
        self.image_rows.is_empty()
    }

    /// The rows assigned to `worker_id`, if any.
    pub fn rows_for(&self, worker_id: u64) -> Option<Range<usize>> {
        self.assignments
            .iter()
            .find(|a| a.worker_id == worker_id)
            .map(|a| a.rows.clone())
    }

    /// Owned images of the rows carried, [`PairView::image_rows`] (the one copy, into the
    /// matcher's input type).
    pub fn images(&self) -> Result<(GrayImage, GrayImage), WireError> {
        let rows = self.image_rows.len();
        let to_image = |px: &[u8]| {
            GrayImage::from_vec(self.width, rows, px.to_vec()).map_err(|e| WireError::Field {
                kind: "pair",
                field: "pixels",
                source: Box::new(e),
            })
        };
        Ok((to_image(self.left)?, to_image(self.right)?))
    }
}

/// A decoded disparity band, borrowing the message.
#[derive(Debug)]
pub struct BandView<'a> {
    pub frame_id: u64,
    pub worker_id: u64,
    pub rows: Range<usize>,
    pub width: usize,
    pub encoding: BandEncoding,
    /// The worker's time to compute the band, µs.
    pub compute_us: u32,
    data: &'a [u8],
}

impl BandView<'_> {
    /// Writes the band's rows into `merged` (which must have the band's width and cover its rows).
    pub fn write_into(&self, merged: &mut Image<f32>) -> Result<(), WireError> {
        if merged.width() != self.width || self.rows.end > merged.height() {
            return Err(WireError::Body {
                kind: "band",
                reason: format!(
                    "rows {:?} x {} px do not fit a {}x{} map",
                    self.rows,
                    self.width,
                    merged.width(),
                    merged.height()
                ),
            });
        }
        let start = self.rows.start * self.width;
        self.decode_into(&mut merged.data_mut()[start..start + self.rows.len() * self.width]);
        Ok(())
    }

    /// The band as its own image of `rows.len()` rows.
    pub fn to_image(&self) -> Result<Image<f32>, WireError> {
        let mut band = Image::new(self.width, self.rows.len(), INVALID_DISPARITY);
        self.decode_into(band.data_mut());
        Ok(band)
    }

    /// The band's pixels into `out` (`rows.len() * width` values).
    fn decode_into(&self, out: &mut [f32]) {
        match self.encoding {
            BandEncoding::F32 => {
                for (o, b) in out.iter_mut().zip(self.data.chunks_exact(4)) {
                    *o = f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
                }
            }
            BandEncoding::Fixed16 => {
                for (o, b) in out.iter_mut().zip(self.data.chunks_exact(2)) {
                    *o = code_to_px(i16::from_le_bytes([b[0], b[1]]));
                }
            }
        }
    }
}

/// A decoded latency probe (or its reply), borrowing the message.
#[derive(Debug)]
pub struct ProbeView<'a> {
    pub sequence: u64,
    pub worker_id: u64,
    pub payload: &'a [u8],
}

/// Any decoded message.
#[derive(Debug)]
pub enum Message<'a> {
    Pair(PairView<'a>),
    Band(BandView<'a>),
    Probe(ProbeView<'a>),
    ProbeReply(ProbeView<'a>),
    Refusal(RefusalView),
}

/// A worker's refusal of one frame, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RefusalView {
    pub frame_id: u64,
    pub worker_id: u64,
    pub reason: String,
}

fn start_message(kind: Kind, frame_id: u64, body_len: usize) -> Vec<u8> {
    let mut m = Vec::with_capacity(HEADER_BYTES + body_len + TRAILER_BYTES);
    m.extend_from_slice(&MAGIC);
    m.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    m.push(kind as u8);
    m.push(0);
    m.extend_from_slice(&frame_id.to_le_bytes());
    m.extend_from_slice(&(body_len as u32).to_le_bytes());
    m
}

fn finish_message(mut m: Vec<u8>) -> Vec<u8> {
    let crc = crc32fast::hash(&m);
    m.extend_from_slice(&crc.to_le_bytes());
    m
}

fn u32_field(kind: &'static str, name: &str, v: usize) -> Result<u32, WireError> {
    u32::try_from(v).map_err(|_| WireError::Body {
        kind,
        reason: format!("{name} = {v} does not fit in 32 bits"),
    })
}

/// The CRC-32 (IEEE) of a pair's pixels, left then right.
pub fn pair_digest(left: &GrayImage, right: &GrayImage) -> u32 {
    let mut h = crc32fast::Hasher::new();
    h.update(left.data());
    h.update(right.data());
    h.finalize()
}

/// What a pair message carries: rows of the images, or none (a trigger).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PairRows {
    /// These frame rows of both images (every assignment must lie inside them).
    Carried(Range<usize>),
    /// No pixels; the workers hold the pair whose [`pair_digest`] this is.
    Trigger { digest: u32 },
}

/// Encodes a stereo pair message with its matcher parameters and row assignments (frame
/// rows): the pixels of `rows`, or a trigger.
pub fn encode_pair(
    frame_id: u64,
    params: &MatcherParams,
    assignments: &[Assignment],
    left: &GrayImage,
    right: &GrayImage,
    rows: PairRows,
) -> Result<Vec<u8>, WireError> {
    let (image_rows, digest) = match rows {
        PairRows::Carried(r) => (r, 0),
        PairRows::Trigger { digest } => (0..0, digest),
    };
    if !left.same_size(right) {
        return Err(WireError::Body {
            kind: "pair",
            reason: format!(
                "left is {}x{}, right is {}x{}",
                left.width(),
                left.height(),
                right.width(),
                right.height()
            ),
        });
    }
    let params_json = serde_json::to_vec(params).map_err(|e| WireError::Field {
        kind: "pair",
        field: "matcher params",
        source: Box::new(e),
    })?;
    let n_assign = u16::try_from(assignments.len()).map_err(|_| WireError::Body {
        kind: "pair",
        reason: format!("{} assignments (at most 65535)", assignments.len()),
    })?;
    let h = left.height();
    if image_rows.start > image_rows.end || image_rows.end > h {
        return Err(WireError::Body {
            kind: "pair",
            reason: format!("image rows {image_rows:?} outside 0..{h}"),
        });
    }
    if let Some(a) = assignments.iter().find(|a| {
        !image_rows.is_empty() && (a.rows.start < image_rows.start || a.rows.end > image_rows.end)
            || a.rows.end > h
    }) {
        return Err(WireError::Body {
            kind: "pair",
            reason: format!(
                "worker {}'s rows {:?} are not inside the rows carried {image_rows:?}",
                a.worker_id, a.rows
            ),
        });
    }
    let w = left.width();
    let (px_start, px_end) = (image_rows.start * w, image_rows.end * w);
    let body_len =
        12 + params_json.len() + 2 + assignments.len() * 16 + 12 + 2 * (px_end - px_start);
    let mut m = start_message(Kind::Pair, frame_id, body_len);
    m.extend_from_slice(&u32_field("pair", "width", left.width())?.to_le_bytes());
    m.extend_from_slice(&u32_field("pair", "height", left.height())?.to_le_bytes());
    m.extend_from_slice(&u32_field("pair", "params length", params_json.len())?.to_le_bytes());
    m.extend_from_slice(&params_json);
    m.extend_from_slice(&n_assign.to_le_bytes());
    for a in assignments {
        m.extend_from_slice(&a.worker_id.to_le_bytes());
        m.extend_from_slice(&u32_field("pair", "row", a.rows.start)?.to_le_bytes());
        m.extend_from_slice(&u32_field("pair", "row", a.rows.end)?.to_le_bytes());
    }
    m.extend_from_slice(&u32_field("pair", "row", image_rows.start)?.to_le_bytes());
    m.extend_from_slice(&u32_field("pair", "row", image_rows.len())?.to_le_bytes());
    m.extend_from_slice(&digest.to_le_bytes());
    m.extend_from_slice(&left.data()[px_start..px_end]);
    m.extend_from_slice(&right.data()[px_start..px_end]);
    Ok(finish_message(m))
}

/// Encodes a band of disparity rows starting at map row `first_row`; fixed-point when that
/// is exact, f32 otherwise.
pub fn encode_band(
    frame_id: u64,
    worker_id: u64,
    first_row: usize,
    band: &Image<f32>,
    compute_us: u32,
) -> Vec<u8> {
    let codes: Option<Vec<i16>> = band.data().iter().map(|&v| exact_code(v)).collect();
    let encoding = if codes.is_some() {
        BandEncoding::Fixed16
    } else {
        BandEncoding::F32
    };
    let id = BandId {
        frame_id,
        worker_id,
        first_row,
        compute_us,
    };
    let mut m = start_band(&id, band.width(), band.height(), encoding);
    match codes {
        Some(codes) => extend_le(&mut m, &codes, i16::to_le_bytes),
        None => extend_le(&mut m, band.data(), f32::to_le_bytes),
    }
    finish_message(m)
}

/// Encodes a band already in the matcher's fixed-point codes ([`parallax_matcher::codes`]), as `BlockMatcher::compute_rows_speckled_fixed` returns them: no conversion,
/// and the same message as [`encode_band`] of the same disparities in pixels.
pub fn encode_band_fixed(
    frame_id: u64,
    worker_id: u64,
    first_row: usize,
    band: &Image<i16>,
    compute_us: u32,
) -> Vec<u8> {
    let id = BandId {
        frame_id,
        worker_id,
        first_row,
        compute_us,
    };
    let mut m = start_band(&id, band.width(), band.height(), BandEncoding::Fixed16);
    extend_le(&mut m, band.data(), i16::to_le_bytes);
    finish_message(m)
}

/// Who sent a band, for which frame and rows.
struct BandId {
    frame_id: u64,
    worker_id: u64,
    first_row: usize,
    compute_us: u32,
}

/// A band message up to its rows.
fn start_band(id: &BandId, width: usize, rows: usize, encoding: BandEncoding) -> Vec<u8> {
    let body_len = BAND_FIXED_HEADER_BYTES + width * rows * encoding.bytes_per_px();
    let mut m = start_message(Kind::Band, id.frame_id, body_len);
    m.extend_from_slice(&id.worker_id.to_le_bytes());
    // Row counts come from images that exist in memory: they fit in 32 bits.
    m.extend_from_slice(&(id.first_row as u32).to_le_bytes());
    m.extend_from_slice(&((id.first_row + rows) as u32).to_le_bytes());
    m.extend_from_slice(&(width as u32).to_le_bytes());
    m.extend_from_slice(&[encoding as u8, 0, 0, 0]);
    m.extend_from_slice(&id.compute_us.to_le_bytes());
    m
}

/// Appends `values` little-endian (sized once, so the loop compiles to plain stores).
fn extend_le<T: Copy, const N: usize>(m: &mut Vec<u8>, values: &[T], le: fn(T) -> [u8; N]) {
    let start = m.len();
    m.resize(start + N * values.len(), 0);
    for (o, &v) in m[start..].chunks_exact_mut(N).zip(values) {
        o.copy_from_slice(&le(v));
    }
}

/// The encoded size of a band of `rows` x `width` (fixed-point when exact), bytes.
pub fn band_message_bytes(band: &Image<f32>) -> usize {
    let fixed = band.data().iter().all(|&v| exact_code(v).is_some());
    let bpp = if fixed { 2 } else { 4 };
    HEADER_BYTES + BAND_FIXED_HEADER_BYTES + band.len() * bpp + TRAILER_BYTES
}

/// Encodes a latency probe (`reply` = false) or its echo (`reply` = true) with `payload`.
pub fn encode_probe(sequence: u64, worker_id: u64, payload: &[u8], reply: bool) -> Vec<u8> {
    let kind = if reply { Kind::ProbeReply } else { Kind::Probe };
    let mut m = start_message(kind, sequence, 8 + payload.len());
    m.extend_from_slice(&worker_id.to_le_bytes());
    m.extend_from_slice(payload);
    finish_message(m)
}

/// Encodes worker `worker_id`'s refusal of frame `frame_id` (host 1 recomputes the band at
/// once instead of waiting for its deadline).
pub fn encode_refusal(frame_id: u64, worker_id: u64, reason: &str) -> Vec<u8> {
    let mut m = start_message(Kind::Refusal, frame_id, 8 + reason.len());
    m.extend_from_slice(&worker_id.to_le_bytes());
    m.extend_from_slice(reason.as_bytes());
    finish_message(m)
}

fn decode_refusal(frame_id: u64, body: &[u8]) -> Result<RefusalView, WireError> {
    let mut r = Reader::new("refusal", body);
    let worker_id = r.u64("worker id")?;
    let reason = std::str::from_utf8(r.rest())
        .map_err(|e| WireError::Field {
            kind: "refusal",
            field: "reason is not UTF-8",
            source: Box::new(e),
        })?
        .to_string();
    Ok(RefusalView {
        frame_id,
        worker_id,
        reason,
    })
}

/// A bounds-checked reader over a body.
struct Reader<'a> {
    kind: &'static str,
    buf: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn new(kind: &'static str, buf: &'a [u8]) -> Self {
        Self { kind, buf, pos: 0 }
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], WireError> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(end) => {
                let s = &self.buf[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(WireError::Body {
                kind: self.kind,
                reason: format!(
                    "{what}: needs {n} bytes at offset {}, body has {}",
                    self.pos,
                    self.buf.len()
                ),
            }),
        }
    }
    fn u8(&mut self, what: &str) -> Result<u8, WireError> {
        Ok(self.take(1, what)?[0])
    }
    fn u16(&mut self, what: &str) -> Result<u16, WireError> {
        let b = self.take(2, what)?;
        Ok(u16::from_le_bytes([b[0], b[1]]))
    }
    fn u32(&mut self, what: &str) -> Result<usize, WireError> {
        let b = self.take(4, what)?;
        Ok(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    }
    fn u64(&mut self, what: &str) -> Result<u64, WireError> {
        let b = self.take(8, what)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }
    fn rest(&mut self) -> &'a [u8] {
        let s = &self.buf[self.pos..];
        self.pos = self.buf.len();
        s
    }
    fn end(&self) -> Result<(), WireError> {
        if self.pos == self.buf.len() {
            Ok(())
        } else {
            Err(WireError::Body {
                kind: self.kind,
                reason: format!("{} trailing bytes", self.buf.len() - self.pos),
            })
        }
    }
    fn bad(&self, reason: String) -> WireError {
        WireError::Body {
            kind: self.kind,
            reason,
        }
    }
}

/// Decodes one message, borrowing `bytes`.
pub fn decode(bytes: &[u8]) -> Result<Message<'_>, WireError> {
    let min = HEADER_BYTES + TRAILER_BYTES;
    if bytes.len() < min {
        return Err(WireError::Truncated {
            len: bytes.len(),
            needed: min,
        });
    }
    let magic = [bytes[0], bytes[1], bytes[2], bytes[3]];
    if magic != MAGIC {
        return Err(WireError::BadMagic { found: magic });
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != FORMAT_VERSION {
        return Err(WireError::Version {
            found: version,
            expected: FORMAT_VERSION,
        });
    }
    let body_len = u32::from_le_bytes([bytes[16], bytes[17], bytes[18], bytes[19]]) as usize;
    let actual = bytes.len() - min;
    if body_len != actual {
        return Err(WireError::Length {
            declared: body_len,
            actual,
        });
    }
    let (signed, crc_bytes) = bytes.split_at(bytes.len() - TRAILER_BYTES);
    let stored = u32::from_le_bytes([crc_bytes[0], crc_bytes[1], crc_bytes[2], crc_bytes[3]]);
    let computed = crc32fast::hash(signed);
    if stored != computed {
        return Err(WireError::Checksum { stored, computed });
    }
    let kind = Kind::from_u8(bytes[6])?;
    let mut id = [0u8; 8];
    id.copy_from_slice(&bytes[8..16]);
    let frame_id = u64::from_le_bytes(id);
    let body = &signed[HEADER_BYTES..];
    match kind {
        Kind::Pair => decode_pair(frame_id, body).map(Message::Pair),
        Kind::Band => decode_band(frame_id, body).map(Message::Band),
        Kind::Probe => decode_probe(frame_id, body, "probe").map(Message::Probe),
        Kind::ProbeReply => decode_probe(frame_id, body, "probe reply").map(Message::ProbeReply),
        Kind::Refusal => decode_refusal(frame_id, body).map(Message::Refusal),
    }
}

fn decode_pair(frame_id: u64, body: &[u8]) -> Result<PairView<'_>, WireError> {
    let mut r = Reader::new("pair", body);
    let width = r.u32("width")?;
    let height = r.u32("height")?;
    let params_len = r.u32("params length")?;
    let params_json = r.take(params_len, "params")?;
    let n = r.u16("assignment count")? as usize;
    let mut assignments = Vec::with_capacity(n);
    for _ in 0..n {
        let worker_id = r.u64("worker id")?;
        let start = r.u32("first row")?;
        let end = r.u32("end row")?;
        if start > end || end > height {
            return Err(r.bad(format!("rows {start}..{end} outside 0..{height}")));
        }
        assignments.push(Assignment {
            worker_id,
            rows: start..end,
        });
    }
    let first = r.u32("first image row")?;
    let count = r.u32("image row count")?;
    let digest = r.u32("pair digest")? as u32;
    let image_rows = first..first.saturating_add(count);
    if image_rows.end > height {
        return Err(r.bad(format!("image rows {image_rows:?} outside 0..{height}")));
    }
    if let Some(a) = assignments
        .iter()
        .find(|a| count > 0 && (a.rows.start < image_rows.start || a.rows.end > image_rows.end))
    {
        return Err(r.bad(format!(
            "rows {:?} are not inside the rows carried {image_rows:?}",
            a.rows
        )));
    }
    let px = width
        .checked_mul(count)
        .ok_or_else(|| r.bad(format!("{width}x{count} overflows")))?;
    let left = r.take(px, "left image")?;
    let right = r.take(px, "right image")?;
    r.end()?;
    Ok(PairView {
        frame_id,
        width,
        height,
        image_rows,
        digest,
        params_json,
        assignments,
        left,
        right,
    })
}

fn decode_band(frame_id: u64, body: &[u8]) -> Result<BandView<'_>, WireError> {
    let mut r = Reader::new("band", body);
    let worker_id = r.u64("worker id")?;
    let start = r.u32("first row")?;
    let end = r.u32("end row")?;
    let width = r.u32("width")?;
    let encoding = match r.u8("encoding")? {
        0 => BandEncoding::F32,
        1 => BandEncoding::Fixed16,
        other => return Err(r.bad(format!("unknown encoding {other}"))),
    };
    r.take(3, "reserved")?;
    let compute_us = r.u32("compute time")? as u32;
    if start > end {
        return Err(r.bad(format!("rows {start}..{end}")));
    }
    let bytes = (end - start)
        .checked_mul(width)
        .and_then(|px| px.checked_mul(encoding.bytes_per_px()))
        .ok_or_else(|| r.bad("band size overflows".to_string()))?;
    let data = r.take(bytes, "rows")?;
    r.end()?;
    Ok(BandView {
        frame_id,
        worker_id,
        rows: start..end,
        width,
        encoding,
        compute_us,
        data,
    })
}

fn decode_probe<'a>(
    sequence: u64,
    body: &'a [u8],
    kind: &'static str,
) -> Result<ProbeView<'a>, WireError> {
    let mut r = Reader::new(kind, body);
    let worker_id = r.u64("worker id")?;
    let payload = r.rest();
    Ok(ProbeView {
        sequence,
        worker_id,
        payload,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use parallax_matcher::codes::INVALID_CODE;

    fn pair() -> (GrayImage, GrayImage) {
        let l = GrayImage::from_fn(7, 5, |x, y| (x * 31 + y * 7) as u8);
        let r = GrayImage::from_fn(7, 5, |x, y| (x * 3 + y * 17) as u8);
        (l, r)
    }

    #[test]
    fn pair_round_trips() {
        let (l, r) = pair();
        let a = vec![Assignment {
            worker_id: 9,
            rows: 2..5,
        }];
        let params = MatcherParams::default();
        let m = encode_pair(42, &params, &a, &l, &r, PairRows::Carried(0..5)).unwrap();
        let Message::Pair(p) = decode(&m).unwrap() else {
            panic!("not a pair")
        };
        assert_eq!(p.frame_id, 42);
        assert_eq!(p.assignments, a);
        assert_eq!(p.rows_for(9), Some(2..5));
        assert_eq!(p.rows_for(8), None);
        let (l2, r2) = p.images().unwrap();
        assert_eq!((l2, r2), (l, r));
        assert_eq!(
            serde_json::to_vec(&p.params().unwrap()).unwrap(),
            serde_json::to_vec(&params).unwrap()
        );
    }

    #[test]
    fn pair_carries_only_the_rows_asked_for() {
        let (l, r) = pair();
        let a = vec![Assignment {
            worker_id: 3,
            rows: 2..3,
        }];
        let params = MatcherParams::default();
        let m = encode_pair(7, &params, &a, &l, &r, PairRows::Carried(1..4)).unwrap();
        let full = encode_pair(7, &params, &a, &l, &r, PairRows::Carried(0..5)).unwrap();
        assert_eq!(full.len() - m.len(), 2 * 2 * l.width());
        let Message::Pair(p) = decode(&m).unwrap() else {
            panic!("not a pair")
        };
        assert_eq!((p.height, p.image_rows.clone()), (5, 1..4));
        let (l2, r2) = p.images().unwrap();
        assert_eq!(l2.height(), 3);
        assert_eq!(l2.row(0), l.row(1));
        assert_eq!(r2.row(2), r.row(3));
        // an assignment outside the rows carried, or rows outside the frame, are refused
        assert!(encode_pair(7, &params, &a, &l, &r, PairRows::Carried(3..5)).is_err());
        assert!(encode_pair(7, &params, &[], &l, &r, PairRows::Carried(2..6)).is_err());
    }

    #[test]
    fn trigger_carries_no_pixels_and_the_digest() {
        let (l, r) = pair();
        let a = vec![Assignment {
            worker_id: 3,
            rows: 2..5,
        }];
        let digest = pair_digest(&l, &r);
        let params = MatcherParams::default();
        let m = encode_pair(8, &params, &a, &l, &r, PairRows::Trigger { digest }).unwrap();
        let Message::Pair(p) = decode(&m).unwrap() else {
            panic!("not a pair")
        };
        assert!(p.is_trigger());
        assert_eq!(
            (p.digest, p.rows_for(3), p.left.len()),
            (digest, Some(2..5), 0)
        );
        let mut other = l.clone();
        other.data_mut()[0] ^= 1;
        assert_ne!(pair_digest(&other, &r), digest);
    }

    #[test]
    fn band_round_trips_bit_for_bit_in_both_encodings() {
        let exact = Image::from_fn(6, 3, |x, y| {
            if x == y {
                INVALID_DISPARITY
            } else {
                (x + y) as f32 * 0.125
            }
        });
        let inexact = Image::from_fn(6, 3, |x, y| {
            if x == 0 {
                f32::NAN
            } else {
                (x * y) as f32 / 3.0
            }
        });
        for (band, enc) in [(exact, BandEncoding::Fixed16), (inexact, BandEncoding::F32)] {
            let m = encode_band(3, 5, 10, &band, 77);
            assert_eq!(m.len(), band_message_bytes(&band));
            let Message::Band(b) = decode(&m).unwrap() else {
                panic!("not a band")
            };
            assert_eq!(
                (b.frame_id, b.worker_id, b.rows.clone(), b.compute_us),
                (3, 5, 10..13, 77)
            );
            assert_eq!(b.encoding, enc);
            let back = b.to_image().unwrap();
            let bits = |i: &Image<f32>| i.data().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&back), bits(&band));
        }
    }

    #[test]
    fn refusal_round_trips() {
        let m = encode_refusal(12, 7, "holds another pair");
        let Message::Refusal(r) = decode(&m).unwrap() else {
            panic!("not a refusal")
        };
        assert_eq!(
            (r.frame_id, r.worker_id, r.reason.as_str()),
            (12, 7, "holds another pair")
        );
    }

    #[test]
    fn fixed_band_encodes_like_its_pixels() {
        let codes = Image::from_fn(6, 3, |x, y| {
            if x == y {
                INVALID_CODE
            } else {
                (x as i16 - 2) * 9 + y as i16
            }
        });
        let pixels = codes.map(code_to_px);
        assert_eq!(
            encode_band_fixed(4, 2, 7, &codes, 11),
            encode_band(4, 2, 7, &pixels, 11)
        );
    }

    #[test]
    fn corrupted_messages_are_counted_by_cause() {
        let (l, r) = pair();
        let good = encode_pair(
            1,
            &MatcherParams::default(),
            &[],
            &l,
            &r,
            PairRows::Carried(0..5),
        )
        .unwrap();
        let mut counts = DropCounts::default();

        let e = decode(&good[..good.len() - 1]).unwrap_err();
        assert!(matches!(e, WireError::Length { .. }), "{e}");
        counts.record(&e);
        let e = decode(&good[..10]).unwrap_err();
        assert!(matches!(e, WireError::Truncated { .. }), "{e}");
        counts.record(&e);

        let mut v = good.clone();
        v[4] = 1; // the previous format (whole pairs only)
        let e = decode(&v).unwrap_err();
        assert!(
            matches!(
                e,
                WireError::Version {
                    found: 1,
                    expected: FORMAT_VERSION
                }
            ),
            "{e}"
        );
        counts.record(&e);

        let mut c = good.clone();
        let mid = c.len() / 2;
        c[mid] ^= 0x40;
        let e = decode(&c).unwrap_err();
        assert!(matches!(e, WireError::Checksum { .. }), "{e}");
        counts.record(&e);

        let mut k = good.clone();
        k[6] = 99;
        let n = k.len();
        let crc = crc32fast::hash(&k[..n - 4]);
        k[n - 4..].copy_from_slice(&crc.to_le_bytes());
        assert!(matches!(decode(&k), Err(WireError::UnknownKind(99))));

        assert_eq!(counts.truncated, 2);
        assert_eq!(counts.wrong_version, 1);
        assert_eq!(counts.bad_checksum, 1);
        assert_eq!(counts.total(), 4);
    }

    #[test]
    fn a_well_signed_body_that_lies_about_sizes_is_refused() {
        // A band whose width field claims more rows than the body carries, re-signed.
        let band = Image::new(4, 2, 1.0f32);
        let mut m = encode_band(1, 1, 0, &band, 0);
        m[HEADER_BYTES + 16..HEADER_BYTES + 20].copy_from_slice(&u32::MAX.to_le_bytes());
        let n = m.len();
        let crc = crc32fast::hash(&m[..n - 4]);
        m[n - 4..].copy_from_slice(&crc.to_le_bytes());
        assert!(matches!(
            decode(&m),
            Err(WireError::Body { kind: "band", .. })
        ));
    }
}
