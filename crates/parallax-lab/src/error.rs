//! The one error type of `parallax-lab`: the experiments and their figures. Each variant
//! names what failed and either keeps its cause as the source (and its message leaves it
//! out) or has no cause, so a chain printer shows each cause once.

use std::path::PathBuf;

/// What can go wrong in an experiment or drawing its figures.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// A setting outside its range: the field and what was expected.
    #[error("{field} = {value}: expected {expected}")]
    Setting {
        field: &'static str,
        value: String,
        expected: String,
    },
    /// Input that does not fit together (sizes, geometry), named.
    #[error("{what}")]
    Input { what: String },
    /// A requested image size that the input cannot give.
    #[error("{what}")]
    Size { what: String },
    /// The stereo engine failed at a named step.
    #[error("{what}")]
    StereoAt {
        what: String,
        #[source]
        source: parallax_stereo::StereoError,
    },
    /// Rendering or loading a scene failed at a named step.
    #[error("{what}")]
    SceneAt {
        what: String,
        #[source]
        source: parallax_scene::SceneError,
    },
    /// Distributed stereo failed at a named step.
    #[error("{what}")]
    TransportAt {
        what: String,
        #[source]
        source: parallax_transport::TransportError,
    },
    /// Another experiment's error, with what was being done.
    #[error("{what}")]
    Context {
        what: String,
        #[source]
        source: Box<LabError>,
    },
    /// A scene lacks something the fidelity study needs (a file, a pose, a matchable pair).
    #[error("{path}: missing {what}")]
    Missing { path: PathBuf, what: String },
    /// The embedded font could not be registered (a corrupt build).
    #[error("the embedded DejaVu font is invalid")]
    Font,
    /// The plotting backend failed on this file; its error is the source.
    #[error("{path}: cannot draw the figure")]
    Draw {
        path: PathBuf,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// A directory or file of a figure that cannot be created; the OS error is the source.
    #[error("{path}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The data cannot make this figure (the message says what is missing).
    #[error("{0}")]
    FigureData(&'static str),
    #[error(transparent)]
    Stereo(#[from] parallax_stereo::StereoError),
    #[error(transparent)]
    Calib(#[from] parallax_stereo::CalibError),
    #[error(transparent)]
    Image(#[from] parallax_image::ImageError),
    #[error(transparent)]
    Geometry(#[from] parallax_geometry::GeometryError),
    #[error(transparent)]
    Terrain(#[from] parallax_terrain::TerrainError),
    #[error(transparent)]
    Matcher(#[from] parallax_matcher::MatchError),
    #[error(transparent)]
    Bench(#[from] parallax_bench::BenchError),
    #[error(transparent)]
    Design(#[from] parallax_design::DesignError),
    #[error(transparent)]
    Scene(#[from] parallax_scene::SceneError),
    #[error(transparent)]
    Transport(#[from] parallax_transport::TransportError),
    #[error(transparent)]
    Wire(#[from] parallax_transport::wire::WireError),
}

impl LabError {
    /// `source` (any error of the crates the experiments use) with what was being done.
    pub fn context(what: impl Into<String>, source: impl Into<LabError>) -> Self {
        Self::Context {
            what: what.into(),
            source: Box::new(source.into()),
        }
    }

    /// A backend error while drawing `path`.
    pub fn draw(
        path: &std::path::Path,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Self::Draw {
            path: path.to_path_buf(),
            source: Box::new(source),
        }
    }
}
