//! Errors of the frame definitions: the field and what was expected.

/// A pose or plane outside what the frames can represent.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A field with a value outside its range.
    #[error("{name} = {value}: allowed {allowed}")]
    Param {
        name: &'static str,
        value: String,
        allowed: String,
    },
}
