//! Types shared by every bibo node and tool, free of any DDS dependency.

pub mod skeleton;
