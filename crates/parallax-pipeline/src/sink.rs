//! Where each frame's results go, on the terrain thread: [`FilesSink`] (OUT/<frame>/
//! disparity.pfm and the map files) and [`BagSink`] (a rosbag2 / MCAP bag: the disparity,
//! the organised cloud and the map as ROS messages, stamped like the input left image).

use std::collections::BTreeMap;
use std::path::PathBuf;

use parallax_image::{write_pfm, Image};
use parallax_ros::bag::{BagWriter, TopicId};
use parallax_ros::convert::{
    disparity_message_into, occupancy_grid_into, points2_into, DisparityRange, GROUND_FRAME_ID,
    MAP_FRAME_ID,
};
use parallax_ros::msg::{DisparityImage, Header, OccupancyGrid, PointCloud2, Time};
use parallax_stereo::RectifiedGeometry;
use parallax_terrain::{
    write_map_files, ClassCounts, FusedMapFiles, FusedTerrainMap, FusionStats, GridGeometry, Layer,
    RenderOptions, TerrainMap, TerrainParams,
};

use crate::error::PipelineError;

/// One frame's results, as a sink sees them.
pub struct FrameResult<'a> {
    pub name: &'a str,
    pub stamp_ns: u64,
    /// The left optical frame (empty: not known).
    pub frame_id: &'a str,
    pub disparity: &'a Image<f32>,
    pub geometry: &'a RectifiedGeometry,
    pub map: &'a TerrainMap,
    /// The fused map after this frame (when poses are given and a sink wants it).
    pub fused: Option<&'a TerrainMap>,
    /// What this frame did to the fused map (with `fused`).
    pub fusion: Option<FusionStats>,
}

/// Takes every frame's results; `finish` once at the end.
pub trait FrameSink: Send {
    fn write(&mut self, frame: &FrameResult<'_>) -> Result<(), PipelineError>;
    /// The fused map once every frame is in (when the loop made one), before `finish`.
    fn finish_fused(&mut self, fused: &mut FusedTerrainMap) -> Result<(), PipelineError> {
        let _ = fused;
        Ok(())
    }
    /// Completes the output; returns messages per topic for a bag (empty otherwise).
    fn finish(self: Box<Self>) -> Result<BTreeMap<String, u64>, PipelineError>;
}

/// One frame's stereo result, as a [`StereoSink`] sees it: on the stereo thread, as soon
/// as the pair is matched (before the maps).
pub struct StereoResult<'a> {
    pub name: &'a str,
    pub stamp_ns: u64,
    /// The left optical frame (empty: not known).
    pub frame_id: &'a str,
    pub disparity: &'a Image<f32>,
    pub geometry: &'a RectifiedGeometry,
}

/// Takes every frame's disparity as soon as it is matched (a live node's disparity and
/// cloud publishers).
pub trait StereoSink: Send {
    fn write(&mut self, frame: &StereoResult<'_>) -> Result<(), PipelineError>;
}

/// Per-frame files: OUT/<frame>/disparity.pfm and `parallax terrain`'s map files.
pub struct FilesSink {
    pub out: PathBuf,
    pub terrain: TerrainParams,
    /// The map files' patch side (`2 · patch_radius_cells + 1`).
    pub patch: usize,
    pub render: RenderOptions,
}

impl FrameSink for FilesSink {
    fn write(&mut self, f: &FrameResult<'_>) -> Result<(), PipelineError> {
        let dir = self.out.join(f.name);
        let write_err = |path: PathBuf, message: String| PipelineError::Write {
            frame: f.name.to_string(),
            path,
            message,
        };
        write_map_files(&dir, f.map, &self.terrain, self.patch, &self.render)
            .map_err(|e| write_err(dir.clone(), e.to_string()))?;
        let d = dir.join("disparity.pfm");
        write_pfm(&d, f.disparity).map_err(|e| write_err(d.clone(), e.to_string()))
    }

    fn finish(self: Box<Self>) -> Result<BTreeMap<String, u64>, PipelineError> {
        Ok(BTreeMap::new())
    }
}

/// The frame named in the disparity and cloud headers when the source does not say.
pub const DEFAULT_OPTICAL_FRAME: &str = "left_camera_optical_frame";
/// The frame's map's topic.
pub const GRID_TOPIC: &str = "/terrain/grid";
/// The fused map's topic.
pub const MAP_TOPIC: &str = "/terrain/map";

/// A bag of `NS/disparity` (DisparityImage), `NS/points2` (PointCloud2) and
/// `/terrain/grid` (OccupancyGrid), one of each per frame, and `/terrain/map` (the fused
/// map, OccupancyGrid in [`MAP_FRAME_ID`]) for each frame with a pose when `fused`; the
/// messages' buffers are reused from frame to frame.
pub struct BagSink {
    writer: BagWriter,
    topics: [(String, TopicId); 3],
    map_topic: Option<TopicId>,
    fused_grid: OccupancyGrid,
    range: DisparityRange,
    header: Header,
    disparity: DisparityImage,
    points: PointCloud2,
    grid: OccupancyGrid,
}

impl BagSink {
    /// Starts the bag at `path`; `namespace` prefixes the disparity and cloud topics, and
    /// `range` is the matcher's search (the messages' min / max disparity); `fused` adds
    /// the fused map's topic.
    pub fn create(
        path: &std::path::Path,
        namespace: &str,
        range: DisparityRange,
        fused: bool,
    ) -> Result<Self, PipelineError> {
        let ros = |source| PipelineError::Ros { source };
        let mut writer = BagWriter::create(path).map_err(ros)?;
        let ns = namespace.trim_end_matches('/');
        let (d, p) = (format!("{ns}/disparity"), format!("{ns}/points2"));
        let topics = [
            (
                d.clone(),
                writer.add_topic::<DisparityImage>(&d).map_err(ros)?,
            ),
            (p.clone(), writer.add_topic::<PointCloud2>(&p).map_err(ros)?),
            (
                GRID_TOPIC.to_string(),
                writer.add_topic::<OccupancyGrid>(GRID_TOPIC).map_err(ros)?,
            ),
        ];
        let map_topic = if fused {
            Some(writer.add_topic::<OccupancyGrid>(MAP_TOPIC).map_err(ros)?)
        } else {
            None
        };
        Ok(Self {
            writer,
            topics,
            map_topic,
            fused_grid: OccupancyGrid::default(),
            range,
            header: Header::default(),
            disparity: DisparityImage::default(),
            points: PointCloud2::default(),
            grid: OccupancyGrid::default(),
        })
    }
}

impl FrameSink for BagSink {
    fn write(&mut self, f: &FrameResult<'_>) -> Result<(), PipelineError> {
        let ros = |source| PipelineError::Ros { source };
        let stamp = Time::from_nanos(f.stamp_ns);
        let header = &mut self.header;
        header.stamp = stamp;
        header.frame_id.clear();
        header.frame_id.push_str(if f.frame_id.is_empty() {
            DEFAULT_OPTICAL_FRAME
        } else {
            f.frame_id
        });
        disparity_message_into(
            f.disparity,
            f.geometry,
            self.range,
            header,
            &mut self.disparity,
        );
        points2_into(f.disparity, f.geometry, header, &mut self.points);
        occupancy_grid_into(f.map, stamp, GROUND_FRAME_ID, &mut self.grid);
        let [(_, d), (_, p), (_, g)] = &self.topics;
        self.writer
            .write(*d, f.stamp_ns, &self.disparity)
            .map_err(ros)?;
        self.writer
            .write(*p, f.stamp_ns, &self.points)
            .map_err(ros)?;
        self.writer.write(*g, f.stamp_ns, &self.grid).map_err(ros)?;
        if let (Some(topic), Some(fused)) = (self.map_topic, f.fused) {
            occupancy_grid_into(fused, stamp, MAP_FRAME_ID, &mut self.fused_grid);
            self.writer
                .write(topic, f.stamp_ns, &self.fused_grid)
                .map_err(ros)?;
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<BTreeMap<String, u64>, PipelineError> {
        let mut counts: BTreeMap<String, u64> = self
            .topics
            .iter()
            .map(|(name, id)| (name.clone(), self.writer.count(*id)))
            .collect();
        if let Some(id) = self.map_topic {
            counts.insert(MAP_TOPIC.to_string(), self.writer.count(id));
        }
        self.writer
            .finish()
            .map_err(|source| PipelineError::Ros { source })?;
        Ok(counts)
    }
}

/// One frame's part in the fused map, for a progress line.
pub struct FusedFrame<'a> {
    /// From 1.
    pub index: usize,
    pub name: &'a str,
    pub stats: FusionStats,
    /// Since the previous frame's (the loop's time a frame), ms.
    pub ms: f64,
}

/// The fused map a [`FusedMapSink`] wrote.
#[derive(Clone, Debug)]
pub struct FusedSummary {
    pub frames: usize,
    pub geometry: GridGeometry,
    pub counts: ClassCounts,
    /// Known cells of the map after the first frame alone.
    pub first_frame_known: usize,
    pub files: FusedMapFiles,
    /// `layer-<name>.pfm` of every layer, when asked for.
    pub layer_files: Vec<PathBuf>,
}

/// Where the fused map of a drive is written: its folder (`map.png`, `goodness.pfm`,
/// `elevation.pfm`, `count.pfm`, `map.json`, `variance.pfm`, as
/// [`FusedTerrainMap::write_files`]) and, with `all_layers`, `layer-<name>.pfm` of each layer.
#[derive(Clone, Debug)]
pub struct FusedOutput {
    pub dir: PathBuf,
    pub render: RenderOptions,
    pub all_layers: bool,
}

/// Writes the fused map once the drive is in (the first frame's ground frame); its
/// summary is left in the shared slot, and each frame's part goes to `on_frame`.
pub struct FusedMapSink {
    out: FusedOutput,
    on_frame: Box<dyn FnMut(&FusedFrame<'_>) + Send>,
    frames: usize,
    first_frame_known: Option<usize>,
    last: std::time::Instant,
    summary: std::sync::Arc<std::sync::Mutex<Option<FusedSummary>>>,
}

impl FusedMapSink {
    pub fn new(
        out: FusedOutput,
        on_frame: Box<dyn FnMut(&FusedFrame<'_>) + Send>,
        summary: std::sync::Arc<std::sync::Mutex<Option<FusedSummary>>>,
    ) -> Self {
        Self {
            out,
            on_frame,
            frames: 0,
            first_frame_known: None,
            last: std::time::Instant::now(),
            summary,
        }
    }
}

impl FrameSink for FusedMapSink {
    fn write(&mut self, f: &FrameResult<'_>) -> Result<(), PipelineError> {
        let (Some(map), Some(stats)) = (f.fused, f.fusion) else {
            return Ok(());
        };
        self.frames += 1;
        if self.first_frame_known.is_none() {
            self.first_frame_known = Some(map.class_counts().known());
        }
        let now = std::time::Instant::now();
        (self.on_frame)(&FusedFrame {
            index: self.frames,
            name: f.name,
            stats,
            ms: (now - self.last).as_secs_f64() * 1e3,
        });
        self.last = now;
        Ok(())
    }

    fn finish_fused(&mut self, fused: &mut FusedTerrainMap) -> Result<(), PipelineError> {
        let dir = &self.out.dir;
        let write_err = |path: PathBuf, message: String| PipelineError::Write {
            frame: "(fused map)".into(),
            path,
            message,
        };
        let files = fused
            .write_files(dir, &self.out.render)
            .map_err(|e| write_err(dir.clone(), e.to_string()))?;
        let map = fused.last_map();
        let mut layer_files = Vec::new();
        if self.out.all_layers {
            for layer in Layer::ALL {
                let path = dir.join(format!("layer-{}.pfm", layer.name()));
                write_pfm(&path, &map.layer_image(layer))
                    .map_err(|e| write_err(path.clone(), e.to_string()))?;
                layer_files.push(path);
            }
        }
        let summary = FusedSummary {
            frames: self.frames,
            geometry: *map.geometry(),
            counts: map.class_counts(),
            first_frame_known: self.first_frame_known.unwrap_or(0),
            files,
            layer_files,
        };
        *self.summary.lock().unwrap_or_else(|p| p.into_inner()) = Some(summary);
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<BTreeMap<String, u64>, PipelineError> {
        Ok(BTreeMap::new())
    }
}
