//! Procedural living rooms and bedrooms standing in for InfiniGen (paper 4.1, B.1): floors of
//! varied shape, furniture of named box parts placed by rules, exported as one URDF per
//! object plus `scene.json`, with tasks, floor plans and dataset statistics.
//!
//! Entry points: [`generate_scenes`], [`load_scene`], [`check_scene_dir`], [`scene_stats`],
//! [`sample_start`].

#![warn(missing_docs)]

pub mod catalog;
pub mod check;
pub mod error;
pub mod floor;
pub mod floorplan;
pub mod generate;
pub mod hierarchy;
pub mod layout;
pub mod scene_file;
pub mod stats;
pub mod urdf;
pub mod walkable;

pub use check::check_scene_dir;
pub use error::{Result, SceneError};
pub use generate::{build_scene, generate_scenes, GenOptions, ScenePaths};
pub use scene_file::{load_scene, write_scene};
pub use stats::{scene_stats, Stats};
pub use walkable::{sample_start, WalkMap};
