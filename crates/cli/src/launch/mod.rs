//! `bibo launch`: launch files in the ROS 2 YAML format, run as supervised processes or as
//! threads of one process.

pub mod cpu;
pub mod file;
pub mod supervisor;

pub use file::{LaunchError, LaunchFile, NodeDecl};
