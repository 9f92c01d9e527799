//! The wire format never panics on what the network hands it: every message kind, encoded
//! from random valid inputs, round-trips to equal values untouched, and every truncation and
//! random corruptions of it decode to `Ok` or `Err` — also once re-signed (length field and
//! CRC fixed up), so that the body parsers, not only the checksum, see the damage. Whatever
//! decodes is then used through the views' accessors, which must not panic either.

use parallax_image::{GrayImage, Image};
use parallax_matcher::codes::{code_to_px, exact_code, INVALID_CODE};
use parallax_matcher::{LrCheck, MatcherParams, Prefilter, Subpixel};
use parallax_transport::wire::{
    self, Assignment, BandEncoding, Message, PairRows, HEADER_BYTES, TRAILER_BYTES,
};
use proptest::prelude::*;

/// One message of each kind, with what it must decode to.
#[derive(Clone, Debug)]
enum Sent {
    Pair(PairSent),
    Band(BandSent),
    Probe(ProbeSent),
    Refusal(RefusalSent),
}

#[derive(Clone, Debug)]
struct PairSent {
    frame_id: u64,
    params: MatcherParams,
    assignments: Vec<Assignment>,
    left: GrayImage,
    right: GrayImage,
    rows: PairRows,
}

#[derive(Clone, Debug)]
struct BandSent {
    frame_id: u64,
    worker_id: u64,
    first_row: usize,
    rows: BandRows,
    compute_us: u32,
}

#[derive(Clone, Debug)]
struct ProbeSent {
    sequence: u64,
    worker_id: u64,
    payload: Vec<u8>,
    reply: bool,
}

#[derive(Clone, Debug)]
struct RefusalSent {
    frame_id: u64,
    worker_id: u64,
    reason: String,
}

/// A band's rows as the worker hands them to the encoder.
#[derive(Clone, Debug)]
enum BandRows {
    /// Pixels ([`wire::encode_band`]: fixed point when exact).
    Px(Image<f32>),
    /// The matcher's codes ([`wire::encode_band_fixed`]).
    Codes(Image<i16>),
}

impl BandRows {
    fn size(&self) -> (usize, usize) {
        match self {
            BandRows::Px(i) => (i.width(), i.height()),
            BandRows::Codes(i) => (i.width(), i.height()),
        }
    }

    /// What the band decodes to, and in which encoding.
    fn expected(&self) -> (Image<f32>, BandEncoding) {
        match self {
            BandRows::Px(px) => {
                let exact = px.data().iter().all(|&v| exact_code(v).is_some());
                let encoding = if exact {
                    BandEncoding::Fixed16
                } else {
                    BandEncoding::F32
                };
                (px.clone(), encoding)
            }
            BandRows::Codes(codes) => (codes.map(code_to_px), BandEncoding::Fixed16),
        }
    }
}

impl Sent {
    fn encode(&self) -> Vec<u8> {
        match self {
            Sent::Pair(s) => wire::encode_pair(
                s.frame_id,
                &s.params,
                &s.assignments,
                &s.left,
                &s.right,
                s.rows.clone(),
            )
            .expect("valid pair inputs encode"),
            Sent::Band(s) => match &s.rows {
                BandRows::Px(px) => {
                    wire::encode_band(s.frame_id, s.worker_id, s.first_row, px, s.compute_us)
                }
                BandRows::Codes(codes) => wire::encode_band_fixed(
                    s.frame_id,
                    s.worker_id,
                    s.first_row,
                    codes,
                    s.compute_us,
                ),
            },
            Sent::Probe(s) => wire::encode_probe(s.sequence, s.worker_id, &s.payload, s.reply),
            Sent::Refusal(s) => wire::encode_refusal(s.frame_id, s.worker_id, &s.reason),
        }
    }

    /// The untouched message decodes to exactly what was sent.
    fn assert_round_trip(&self, bytes: &[u8]) {
        let message = wire::decode(bytes).expect("an untouched message decodes");
        match (self, message) {
            (Sent::Pair(s), Message::Pair(p)) => {
                assert_eq!(p.frame_id, s.frame_id);
                assert_eq!((p.width, p.height), (s.left.width(), s.left.height()));
                assert_eq!(p.assignments, s.assignments);
                assert_eq!(
                    serde_json::to_value(p.params().expect("params decode")).ok(),
                    serde_json::to_value(&s.params).ok()
                );
                match &s.rows {
                    PairRows::Trigger { digest } => {
                        assert!(p.is_trigger());
                        assert_eq!(p.digest, *digest);
                        assert!(p.left.is_empty() && p.right.is_empty());
                    }
                    PairRows::Carried(carried) => {
                        assert_eq!((&p.image_rows, p.digest), (carried, 0));
                        let (l, r) = p.images().expect("images decode");
                        assert_eq!(l, s.left.crop_rows(carried.start, carried.end));
                        assert_eq!(r, s.right.crop_rows(carried.start, carried.end));
                    }
                }
            }
            (Sent::Band(s), Message::Band(b)) => {
                let (width, height) = s.rows.size();
                assert_eq!(
                    (
                        b.frame_id,
                        b.worker_id,
                        b.rows.clone(),
                        b.width,
                        b.compute_us
                    ),
                    (
                        s.frame_id,
                        s.worker_id,
                        s.first_row..s.first_row + height,
                        width,
                        s.compute_us
                    )
                );
                let (want, encoding) = s.rows.expected();
                assert_eq!(b.encoding, encoding);
                assert_eq!(bits(&b.to_image().expect("band decodes")), bits(&want));
            }
            (Sent::Probe(s), m) => {
                let p = match (m, s.reply) {
                    (Message::Probe(p), false) | (Message::ProbeReply(p), true) => p,
                    (other, _) => panic!("a probe (reply {}) decoded as {other:?}", s.reply),
                };
                assert_eq!(
                    (p.sequence, p.worker_id, p.payload),
                    (s.sequence, s.worker_id, &s.payload[..])
                );
            }
            (Sent::Refusal(s), Message::Refusal(r)) => {
                assert_eq!(
                    (r.frame_id, r.worker_id, r.reason.as_str()),
                    (s.frame_id, s.worker_id, s.reason.as_str())
                );
            }
            (sent, got) => panic!("{sent:?} decoded as {got:?}"),
        }
    }
}

fn bits(d: &Image<f32>) -> Vec<u32> {
    d.data().iter().map(|v| v.to_bits()).collect()
}

/// Decodes `bytes`; whatever decodes is used through its accessors. Must not panic.
fn decode_and_use(bytes: &[u8]) {
    let Ok(message) = wire::decode(bytes) else {
        return;
    };
    match message {
        Message::Pair(p) => {
            let _ = p.params();
            let _ = p.images();
            let _ = p.is_trigger();
            for a in &p.assignments {
                let _ = p.rows_for(a.worker_id);
            }
        }
        Message::Band(b) => {
            let _ = b.to_image();
            // a map that fits only some bands: the others are errors, not panics
            let mut map = Image::new(b.width.min(64), 16, 0.0f32);
            let _ = b.write_into(&mut map);
        }
        Message::Probe(p) | Message::ProbeReply(p) => {
            let _ = p.payload.len();
        }
        Message::Refusal(r) => {
            let _ = r.reason.len();
        }
    }
}

/// `unsigned` (header and body, no CRC) made well-signed again: its length field says what
/// it carries and the CRC matches, so decoding reaches the body parser. `None` when there
/// is no whole header.
fn resigned(unsigned: &[u8]) -> Option<Vec<u8>> {
    if unsigned.len() < HEADER_BYTES {
        return None;
    }
    let mut m = unsigned.to_vec();
    let body = u32::try_from(m.len() - HEADER_BYTES).ok()?;
    m[16..20].copy_from_slice(&body.to_le_bytes());
    let crc = crc32fast::hash(&m);
    m.extend_from_slice(&crc.to_le_bytes());
    Some(m)
}

fn params() -> impl Strategy<Value = MatcherParams> {
    (
        (2usize..=10).prop_map(|h| 2 * h + 1),
        -50i32..50,
        1usize..300,
        0usize..8,
        prop_oneof![
            Just(Prefilter::Log),
            Just(Prefilter::Normalized),
            Just(Prefilter::Xsobel)
        ],
        any::<u32>(),
        0usize..500,
        0.0f32..10.0,
        -1i32..4,
        prop_oneof![Just(LrCheck::Claims), Just(LrCheck::Full)],
        prop_oneof![Just(Subpixel::Parabola), Just(Subpixel::Equiangular)],
        any::<bool>(),
    )
        .prop_map(
            |(
                window,
                min_d,
                range,
                threads,
                prefilter,
                texture,
                speckle,
                spread,
                lr,
                check,
                sub,
                refine,
            )| {
                MatcherParams {
                    correlation_window_size: window,
                    min_disparity: min_d,
                    disparity_range: range,
                    threads,
                    prefilter,
                    texture_threshold: texture,
                    speckle_size: speckle,
                    speckle_range_px: spread,
                    lr_max_diff: lr,
                    lr_check: check,
                    subpixel: sub,
                    refine_edges: refine,
                    ..MatcherParams::default()
                }
            },
        )
}

fn gray(width: usize, height: usize) -> impl Strategy<Value = GrayImage> {
    prop::collection::vec(any::<u8>(), width * height)
        .prop_map(move |px| GrayImage::from_vec(width, height, px).expect("sized to fit"))
}

fn pair() -> impl Strategy<Value = Sent> {
    (1usize..9, 1usize..9)
        .prop_flat_map(|(w, h)| {
            let rows = prop_oneof![
                (0..=h, 0..=h).prop_map(|(a, b)| PairRows::Carried(a.min(b)..a.max(b))),
                any::<u32>().prop_map(|digest| PairRows::Trigger { digest }),
            ];
            (
                any::<u64>(),
                params(),
                gray(w, h),
                gray(w, h),
                rows,
                0usize..4,
            )
        })
        .prop_flat_map(|(frame_id, params, left, right, rows, n)| {
            // assignments inside the rows carried (inside the frame for a trigger)
            let within = match &rows {
                PairRows::Carried(r) => r.clone(),
                PairRows::Trigger { .. } => 0..left.height(),
            };
            let span = within.start..=within.end;
            let assignment =
                (any::<u64>(), span.clone(), span).prop_map(move |(worker_id, a, b)| Assignment {
                    worker_id,
                    rows: a.min(b)..a.max(b),
                });
            let n = if within.is_empty() { 0 } else { n };
            (
                Just((frame_id, params, left, right, rows)),
                prop::collection::vec(assignment, n),
            )
        })
        .prop_map(|((frame_id, params, left, right, rows), assignments)| {
            Sent::Pair(PairSent {
                frame_id,
                params,
                assignments,
                left,
                right,
                rows,
            })
        })
}

/// A disparity: an exact 1/8-px code, invalid, or any f32 bits at all.
fn disparity() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => (i16::MIN + 1..=i16::MAX).prop_map(code_to_px),
        1 => Just(code_to_px(INVALID_CODE)),
        1 => any::<u32>().prop_map(f32::from_bits),
    ]
}

/// A band of up to 8 x 5 of `value`s, as `rows` makes them into the band's rows.
fn band_of<T: std::fmt::Debug + Copy + 'static>(
    value: BoxedStrategy<T>,
    rows: fn(Image<T>) -> BandRows,
) -> impl Strategy<Value = Sent> {
    (1usize..9, 0usize..6)
        .prop_flat_map(move |(w, h)| {
            (
                (any::<u64>(), any::<u64>(), 0usize..100_000, any::<u32>()),
                prop::collection::vec(value.clone(), w * h),
                Just((w, h)),
            )
        })
        .prop_map(
            move |((frame_id, worker_id, first_row, compute_us), values, (w, h))| {
                Sent::Band(BandSent {
                    frame_id,
                    worker_id,
                    first_row,
                    rows: rows(Image::from_vec(w, h, values).expect("sized to fit")),
                    compute_us,
                })
            },
        )
}

fn probe() -> impl Strategy<Value = Sent> {
    (
        any::<u64>(),
        any::<u64>(),
        prop::collection::vec(any::<u8>(), 0..64),
        any::<bool>(),
    )
        .prop_map(|(sequence, worker_id, payload, reply)| {
            Sent::Probe(ProbeSent {
                sequence,
                worker_id,
                payload,
                reply,
            })
        })
}

fn refusal() -> impl Strategy<Value = Sent> {
    (any::<u64>(), any::<u64>(), ".{0,40}").prop_map(|(frame_id, worker_id, reason)| {
        Sent::Refusal(RefusalSent {
            frame_id,
            worker_id,
            reason,
        })
    })
}

fn any_message() -> impl Strategy<Value = Sent> {
    prop_oneof![
        pair(),
        band_of(disparity().boxed(), BandRows::Px),
        band_of(any::<i16>().boxed(), BandRows::Codes),
        probe(),
        refusal()
    ]
}

/// Up to 8 (position, value) corruptions; positions are taken modulo the message length.
fn corruptions() -> impl Strategy<Value = Vec<(usize, u8)>> {
    prop::collection::vec((any::<usize>(), any::<u8>()), 1..8)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    #[test]
    fn untouched_messages_round_trip(sent in any_message()) {
        sent.assert_round_trip(&sent.encode());
    }

    #[test]
    fn every_truncation_decodes_without_a_panic(sent in any_message()) {
        let m = sent.encode();
        for len in 0..m.len() {
            decode_and_use(&m[..len]);
            // the same prefix as a well-signed message: a body cut short anywhere
            if let Some(r) = resigned(&m[..len.min(m.len() - TRAILER_BYTES)]) {
                decode_and_use(&r);
            }
        }
    }

    #[test]
    fn corrupted_messages_decode_without_a_panic(
        sent in any_message(),
        hits in corruptions(),
    ) {
        let m = sent.encode();
        let mut bad = m.clone();
        for &(at, value) in &hits {
            let n = bad.len();
            bad[at % n] = value;
        }
        decode_and_use(&bad);
        // the corruption re-signed: the body parsers see it (a changed length field is kept
        // as corrupted, then fixed by `resigned` to what the bytes carry)
        if let Some(r) = resigned(&bad[..bad.len() - TRAILER_BYTES]) {
            decode_and_use(&r);
        }
        // body-only corruptions, re-signed: every one reaches the body parser (and some make
        // its length fields lie about what follows)
        let mut lying = m[..m.len() - TRAILER_BYTES].to_vec();
        for &(at, value) in &hits {
            let body = lying.len() - HEADER_BYTES;
            if body > 0 {
                lying[HEADER_BYTES + at % body] = value;
            }
        }
        let crc = crc32fast::hash(&lying);
        lying.extend_from_slice(&crc.to_le_bytes());
        decode_and_use(&lying);
    }
}
