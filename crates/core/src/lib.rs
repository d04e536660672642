//! Types shared by every bibo node and tool, free of any DDS dependency: the skeleton and
//! the scene model.

pub mod scene;
pub mod skeleton;
