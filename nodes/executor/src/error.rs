//! Errors of the executor's model, data and checkpoint code.

use std::path::PathBuf;

/// Everything that can go wrong in the executor library.
#[derive(Debug, thiserror::Error)]
pub enum ExecutorError {
    /// A tensor operation failed (shape mismatch, backend error).
    #[error("tensor operation failed: {0}")]
    Tensor(#[from] candle_core::Error),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file concerned.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A configuration value is missing, malformed or inconsistent.
    #[error("config {origin}: {message}")]
    Config {
        /// Where the configuration came from (file path or "checkpoint").
        origin: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// A checkpoint file is malformed or does not match the model.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong, naming the tensor or metadata key.
        message: String,
    },
    /// A data file (HumanML3D layout) is malformed.
    #[error("data {path}: {message}")]
    Data {
        /// The data file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// An input of a generation or training call is invalid (NaN, wrong shape).
    #[error("invalid input {field}: {message}")]
    Input {
        /// The input field, e.g. `control[0].speed`.
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// Result alias of the executor library.
pub type Result<T> = std::result::Result<T, ExecutorError>;

impl ExecutorError {
    /// Builds an [`ExecutorError::Input`] error.
    pub fn input(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self::Input {
            field: field.into(),
            message: message.into(),
        }
    }
}
