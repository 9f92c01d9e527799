//! Typed errors of the running loop; each names the frame or file it is about.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    #[error("{path}: {problem}")]
    Sequence { path: PathBuf, problem: String },
    /// A bag that cannot be read as asked (a missing topic, a wrong type).
    #[error("{path}: {problem}")]
    Bag { path: PathBuf, problem: String },
    #[error("{path}: cannot read the folder")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("frame {frame}: {source}")]
    Stereo {
        frame: String,
        #[source]
        source: parallax_stereo::StereoError,
    },
    #[error("frame {frame}: {source}")]
    Terrain {
        frame: String,
        #[source]
        source: parallax_terrain::TerrainError,
    },
    #[error("frame {frame}: writing {path}: {message}")]
    Write {
        frame: String,
        path: PathBuf,
        message: String,
    },
    #[error(transparent)]
    Geometry(#[from] parallax_geometry::GeometryError),
    #[error(transparent)]
    Ros {
        #[from]
        source: parallax_ros::RosError,
    },
    /// A live source that cannot go on (its transport failed).
    #[error("{source_name}: {problem}")]
    Live {
        source_name: String,
        problem: String,
    },
    #[error("the {stage} stage stopped unexpectedly")]
    StageLost { stage: &'static str },
}
