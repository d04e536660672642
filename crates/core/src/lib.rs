//! Types shared by every bibo node and tool, free of any DDS dependency: the skeleton, the
//! scene model and a seeded random generator for reproducible data.

pub mod labels;
pub mod rng;
pub mod scene;
pub mod skeleton;
