//! Errors of task files: each names the file or task and the field at fault.

use std::path::PathBuf;

/// What is wrong with a task or a task file.
#[derive(Debug, thiserror::Error)]
pub enum TaskError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file is not JSON of the expected shape.
    #[error("{}: {source}", path.display())]
    Json {
        /// The file.
        path: PathBuf,
        /// The parse error, with line and column.
        source: serde_json::Error,
    },
    /// One task is invalid.
    #[error("{}task {task} ({prompt:?}): {field}: {message}", file_prefix(path))]
    Invalid {
        /// The file, when the task came from one.
        path: Option<PathBuf>,
        /// The task's id or position.
        task: String,
        /// The task's prompt.
        prompt: String,
        /// Where in the task, e.g. `mission[1][0].type`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
}

fn file_prefix(path: &Option<PathBuf>) -> String {
    path.as_ref()
        .map(|p| format!("{}: ", p.display()))
        .unwrap_or_default()
}

impl TaskError {
    /// The same error, said to come from file `path`.
    pub fn in_file(self, file: &std::path::Path) -> Self {
        match self {
            TaskError::Invalid {
                task,
                prompt,
                field,
                message,
                ..
            } => TaskError::Invalid {
                path: Some(file.to_path_buf()),
                task,
                prompt,
                field,
                message,
            },
            other => other,
        }
    }
}
