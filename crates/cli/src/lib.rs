//! The `bibo` command line as a library: launch, topic, bag and scene tools, the node registry.

pub mod bag;
pub mod claim;
pub mod compiler;
pub mod demo;
pub mod dynamic;
pub mod eval;
pub mod executor;
pub mod launch;
pub mod motion_eval;
pub mod nodes;
pub mod render;
pub mod run;
pub mod scene;
pub mod share;
pub mod topic;
pub mod train;
