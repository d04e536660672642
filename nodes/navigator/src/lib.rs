//! BiBo's navigator (paper section C.4): the floor and object footprints become a square
//! obstacle map, A* with a repulsion term (Algorithm 1) finds a path that keeps away from
//! obstacles, and the dense path is simplified into sparse waypoints.
//!
//! Entry point: [`Navigator::new`] once per scene, then [`Navigator::plan`] per query.

#![warn(missing_docs)]

pub mod astar;
pub mod distance;
mod error;
pub mod grid;
pub mod mapping;
mod navigator;
mod params;
pub mod render;
pub mod repair;
pub mod segment;
pub mod simplify;

pub use error::{Endpoint, NavError};
pub use navigator::{repulsion_costs, Navigator, Path};
pub use params::NavigatorParams;
