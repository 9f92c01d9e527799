//! Errors of the experiments: each names what failed and keeps its cause as the source
//! (the message never repeats the cause, so a chain printer shows each once).

/// What can go wrong in an experiment.
#[derive(Debug, thiserror::Error)]
pub enum LabError {
    /// A setting outside its range: the field and what was expected.
    #[error("{field} = {value}: expected {expected}")]
    Setting {
        field: &'static str,
        value: String,
        expected: String,
    },
    /// A requested image size that the input cannot give.
    #[error("{what}")]
    Size { what: String },
    /// The stereo engine failed at a named step.
    #[error("{what}")]
    Stereo {
        what: String,
        #[source]
        source: parallax_stereo::StereoError,
    },
    /// Rendering or loading a scene failed.
    #[error("{what}")]
    Scene {
        what: String,
        #[source]
        source: parallax_scene::SceneError,
    },
    /// Distributed stereo failed at a named step.
    #[error("{what}")]
    Transport {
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
    #[error(transparent)]
    StereoEngine(#[from] parallax_stereo::StereoError),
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
    SceneFile(#[from] parallax_scene::SceneError),
    #[error(transparent)]
    Network(#[from] parallax_transport::TransportError),
    #[error(transparent)]
    Wire(#[from] parallax_transport::wire::WireError),
}
