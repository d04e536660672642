//! Interaction tasks in the paper's JSON format (`prompt`, two-level `mission` of
//! `{object, type}` with names `category[index][*]`): rule-based generation, validation
//! against a scene, and the success evaluator that judges simulated episodes.

#![warn(missing_docs)]

pub mod difficulty;
pub mod error;
pub mod generate;
pub mod geometry;
pub mod model;
pub mod object_ref;
pub mod success;
pub mod task_file;
pub mod validate;

pub use error::TaskError;
pub use model::{Hand, Interaction, InteractionType, Task, TaskEntry, TaskFile, TaskKind};
pub use object_ref::ObjectRef;
pub use task_file::{load_task_file, parse_task, write_task_file};
pub use validate::validate_task;
