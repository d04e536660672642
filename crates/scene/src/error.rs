//! Errors of scene generation, export and loading; each names the file and, where one is at
//! fault, the field.

use std::path::PathBuf;

/// What went wrong with a scene directory.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A JSON file is not well-formed or does not have the expected shape.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The parse error, with line and column.
        source: serde_json::Error,
    },
    /// A field holds a value that is not allowed.
    #[error("{}: {field}: {message}", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// Where in the file, e.g. `objects[3].category`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A URDF file is broken or not the kind this crate writes.
    #[error("{}: {message}", path.display())]
    Urdf {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A floor-plan image could not be written.
    #[error("{}: {source}", path.display())]
    Image {
        /// The file.
        path: PathBuf,
        /// The encoder's error.
        source: image::ImageError,
    },
    /// A task file of the scene is invalid.
    #[error(transparent)]
    Tasks(#[from] bibo_tasks::TaskError),
}

/// Result with [`SceneError`].
pub type Result<T, E = SceneError> = std::result::Result<T, E>;

/// Wraps an I/O error with the file it concerns.
pub(crate) fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> SceneError {
    let path = path.into();
    move |source| SceneError::Io { path, source }
}
