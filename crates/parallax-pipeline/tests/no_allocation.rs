//! The whole loop allocates (next to) nothing per frame once its buffers have grown: a bag
//! source (raw mono8 and png CompressedImage), the stereo engine and the sinks, and the
//! sequence source, each run through `run_source_with`, counted by a global allocator
//! between the sink's calls for frames `WARM..FRAMES` (every thread's allocations count).

use std::alloc::{GlobalAlloc, Layout, System};
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

use parallax_geometry::{GroundPose, RobotPose};
use parallax_image::GrayImage;
use parallax_matcher::MatcherParams;
use parallax_pipeline::{
    run_source_with, BagSource, BagSourceOptions, BagTopics, FrameResult, FrameSink, PipelineError,
    RunOptions, Sequence, SequenceSource,
};
use parallax_ros::bag::BagWriter;
use parallax_ros::msg::{CameraInfo, CompressedImage, Header, Image, Time};
use parallax_stereo::EngineConfig;
use parallax_terrain::{RenderOptions, TerrainParams};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);
static BYTES: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(layout.size(), Ordering::Relaxed);
        // SAFETY: the caller's layout contract is passed through unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `System.alloc` with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        BYTES.fetch_add(new_size, Ordering::Relaxed);
        // SAFETY: as for `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const FRAMES: usize = 40;
/// Frames before the count starts.
const WARM: usize = 8;
/// The queues' capacity in these runs.
const QUEUE: usize = 2;
/// The frames in flight at most (two queues, one frame in each of the three stages):
/// the loop's pool of frame buffers grows to this many, at whatever frame the stages'
/// timing first fills it, and no further.
const POOL: usize = 2 * QUEUE + 3;
/// What one more frame of the pool allocates at its first use at most: its images
/// (raw, rectified, disparity), cloud, names and calibration.
const POOL_FRAME_ALLOCATIONS: usize = 24;
const W: usize = 160;
const H: usize = 120;

/// The counters at each frame's sink call (a static: the sink is consumed by the loop).
static AT_FRAME: [(AtomicUsize, AtomicUsize); FRAMES] =
    [const { (AtomicUsize::new(0), AtomicUsize::new(0)) }; FRAMES];
static SEEN: AtomicUsize = AtomicUsize::new(0);

struct CountingSink;

impl FrameSink for CountingSink {
    fn write(&mut self, _: &FrameResult<'_>) -> Result<(), PipelineError> {
        let k = SEEN.fetch_add(1, Ordering::Relaxed);
        if let Some((a, b)) = AT_FRAME.get(k) {
            a.store(ALLOCATIONS.load(Ordering::Relaxed), Ordering::Relaxed);
            b.store(BYTES.load(Ordering::Relaxed), Ordering::Relaxed);
        }
        Ok(())
    }
    fn finish(self: Box<Self>) -> Result<BTreeMap<String, u64>, PipelineError> {
        Ok(BTreeMap::new())
    }
}

fn options(out_bag: Option<&Path>) -> RunOptions {
    RunOptions {
        engine: EngineConfig {
            matcher: MatcherParams {
                disparity_range: 32,
                ..MatcherParams::sgm()
            },
            ground: Some(GroundPose {
                camera_height_m: 1.44,
                tilt_deg: 25.0,
            }),
            ..EngineConfig::default()
        },
        terrain: TerrainParams::default(),
        fusion: parallax_terrain::FusionParams::default(),
        render: RenderOptions::default(),
        disparity_sigma_px: 0.2,
        realtime: false,
        fps: None,
        queue_capacity: QUEUE,
        out: None,
        out_bag: out_bag.map(|p| parallax_pipeline::BagOutput {
            path: p.to_path_buf(),
            namespace: "/stereo".into(),
        }),
    }
}

/// The allocations of each frame `WARM..FRAMES` (between its sink call and the one
/// before; every thread's), and the bytes of all of them.
struct Counted {
    per_frame: Vec<usize>,
    bytes: usize,
}

impl Counted {
    fn median(&self) -> usize {
        let mut v = self.per_frame.clone();
        v.sort_unstable();
        v[v.len() / 2]
    }
    fn total(&self) -> usize {
        self.per_frame.iter().sum()
    }
    fn mean(&self) -> f64 {
        self.total() as f64 / self.per_frame.len() as f64
    }
    fn line(&self) -> String {
        format!(
            "median {} / mean {:.1} allocations a frame ({:.0} B a frame, max {})",
            self.median(),
            self.mean(),
            self.bytes as f64 / self.per_frame.len() as f64,
            self.per_frame.iter().max().unwrap_or(&0)
        )
    }
}

fn per_frame(source: &mut dyn parallax_pipeline::FrameSource, out_bag: Option<&Path>) -> Counted {
    SEEN.store(0, Ordering::Relaxed);
    let report = run_source_with(
        source,
        &options(out_bag),
        Vec::new(),
        vec![Box::new(CountingSink)],
        &|_, _, _, _| {},
    )
    .unwrap();
    assert_eq!(report.frames_out, FRAMES, "{:?}", report.skip_reasons);
    let at = |k: usize| {
        (
            AT_FRAME[k].0.load(Ordering::Relaxed),
            AT_FRAME[k].1.load(Ordering::Relaxed),
        )
    };
    Counted {
        per_frame: (WARM + 1..FRAMES).map(|k| at(k).0 - at(k - 1).0).collect(),
        bytes: at(FRAMES - 1).1 - at(WARM).1,
    }
}

fn header(ns: u64) -> Header {
    Header {
        stamp: Time::from_nanos(ns),
        frame_id: "cam_left_optical".into(),
    }
}

fn camera_info(ns: u64, right: bool, s: &parallax_scene::Scene) -> CameraInfo {
    let c = &s.calib;
    let f = c.focal_px;
    let cx = if right { c.cx_px + c.doffs_px } else { c.cx_px };
    let tx = if right { -f * c.baseline_m } else { 0.0 };
    CameraInfo {
        header: header(ns),
        height: H as u32,
        width: W as u32,
        distortion_model: "plumb_bob".into(),
        d: vec![0.0; 5],
        k: [f, 0.0, cx, 0.0, f, c.cy_px, 0.0, 0.0, 1.0],
        r: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        p: [f, 0.0, cx, tx, 0.0, f, c.cy_px, 0.0, 0.0, 0.0, 1.0, 0.0],
        ..CameraInfo::default()
    }
}

fn raw(ns: u64, g: &GrayImage) -> Image {
    Image {
        header: header(ns),
        height: g.height() as u32,
        width: g.width() as u32,
        encoding: "mono8".into(),
        is_bigendian: 0,
        step: g.width() as u32,
        data: g.data().to_vec(),
    }
}

fn png(ns: u64, g: &GrayImage) -> CompressedImage {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.png");
    parallax_image::save_gray_png(&path, g).unwrap();
    CompressedImage {
        header: header(ns),
        format: "mono8; png compressed".into(),
        data: std::fs::read(&path).unwrap(),
    }
}

fn write_bag(path: &Path, compressed: bool) {
    let s = parallax_scene::builtin_scene(W, H).unwrap();
    let mut w = BagWriter::create(path).unwrap();
    let t = BagTopics::in_namespace("/stereo");
    let (l, r) = if compressed {
        (
            w.add_topic::<CompressedImage>(&t.left).unwrap(),
            w.add_topic::<CompressedImage>(&t.right).unwrap(),
        )
    } else {
        (
            w.add_topic::<Image>(&t.left).unwrap(),
            w.add_topic::<Image>(&t.right).unwrap(),
        )
    };
    let li = w.add_topic::<CameraInfo>(&t.left_info).unwrap();
    let ri = w.add_topic::<CameraInfo>(&t.right_info).unwrap();
    let (pl, pr) = (png(0, &s.left), png(0, &s.right));
    for k in 0..FRAMES as u64 {
        let ns = 1_000_000_000 + k * 100_000_000;
        if compressed {
            let (mut a, mut b) = (pl.clone(), pr.clone());
            a.header.stamp = Time::from_nanos(ns);
            b.header.stamp = Time::from_nanos(ns);
            w.write(l, ns, &a).unwrap();
            w.write(r, ns, &b).unwrap();
        } else {
            w.write(l, ns, &raw(ns, &s.left)).unwrap();
            w.write(r, ns, &raw(ns, &s.right)).unwrap();
        }
        w.write(li, ns, &camera_info(ns, false, &s)).unwrap();
        w.write(ri, ns, &camera_info(ns, true, &s)).unwrap();
    }
    w.finish().unwrap();
}

fn bag_per_frame(compressed: bool, out_bag: bool) -> Counted {
    let dir = tempfile::tempdir().unwrap();
    let bag = dir.path().join("in");
    write_bag(&bag, compressed);
    let mut source = BagSource::open(
        &bag,
        BagSourceOptions {
            topics: BagTopics::in_namespace("/stereo"),
            sync_tolerance_ns: 0,
            rectified: false,
            odom_topic: None,
        },
    )
    .unwrap();
    let out = dir.path().join("out");
    per_frame(&mut source, out_bag.then_some(out.as_path()))
}

/// One test runs them all, one after the other: the counter is the process's.
#[test]
fn frames_after_the_first_allocate_nothing() {
    // raw images: the messages read into reused buffers, decoded in place, the engine
    // filling the frame's buffers, the frames handed back to the source
    let raw = bag_per_frame(false, false);
    // the same with the bag sink: its messages are filled in place (parallax-ros's
    // no_allocation test), the MCAP writer's chunks and indexes are its own
    let raw_out = bag_per_frame(false, true);
    // png CompressedImage: the picture decoder's own buffers
    let png = bag_per_frame(true, false);

    let dir = tempfile::tempdir().unwrap();
    let scene = parallax_scene::builtin_scene(W, H).unwrap();
    let drive: Vec<_> = (0..FRAMES)
        .map(|k| {
            (
                scene.clone(),
                RobotPose::planar(k as f64 * 0.1, k as f64 * 0.05, 0.0, 0.0).unwrap(),
            )
        })
        .collect();
    parallax_scene::write_drive(&drive, dir.path()).unwrap();
    let sequence = Sequence::open(dir.path(), None).unwrap();
    // frame folders: each frame's files are read, their png decoded and calib.txt parsed
    let seq = per_frame(&mut SequenceSource::new(&sequence, None), None);
    eprintln!(
        "after frame {WARM} ({W}x{H}, {} frames counted):\n  bag mono8: {}\n  \
         bag mono8 with --out-bag: {}\n  bag png: {}\n  sequence (with its fused map): {}",
        raw.per_frame.len(),
        raw.line(),
        raw_out.line(),
        png.line(),
        seq.line()
    );
    // once its pool is full the loop itself allocates nothing a frame
    assert_eq!(
        raw.median(),
        0,
        "bag (mono8) → engine → sinks: {}",
        raw.line()
    );
    // the pool's frames made after the warm-up, at most all of it
    assert!(
        raw.total() <= POOL * POOL_FRAME_ALLOCATIONS,
        "bag (mono8): {}",
        raw.line()
    );
    // what the sinks and decoders below add is theirs, counted and bounded here so that
    // a new per-frame allocation in the loop shows
    assert!(
        raw_out.median() <= 16,
        "the MCAP writer: {}",
        raw_out.line()
    );
    // the image crate's png decoder: about 8 buffers a picture (its inflater, rows, the
    // picture), two pictures a frame
    assert!(png.median() <= 24, "the png decoder: {}", png.line());
    // two png files and calib.txt read and parsed a frame (parallax-stereo's loaders)
    assert!(seq.median() <= 96, "the sequence source: {}", seq.line());
}
