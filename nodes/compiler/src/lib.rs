//! BiBo's embodied instruction compiler (paper 3.2, C.1–C.2): a user instruction and the scene
//! become action commands for the state machine.
//!
//! The stages (refinement, next-action planning, attribute analysis, pose reasoning, key-joint
//! generation) are asked of a [`backend::Backend`]; labels mean what [`bibo_core::labels`]
//! says; [`grid`] resolves key-joint grid cells on an object.

#![warn(missing_docs)]

pub mod accuracy;
pub mod backend;
pub mod conflict;
pub mod grid;
pub mod node;
pub mod offline;
pub mod pipeline;
pub mod record;
pub mod vote;

pub use backend::{Backend, Stage, StageError};
pub use offline::OfflinePlanner;
pub use pipeline::{CompilerState, Pipeline, PipelineParams, StepOutcome, Trigger};
