//! The navigator's error type.

use thiserror::Error;

/// Which end of a query a point error is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Endpoint {
    /// The agent's position.
    Start,
    /// The target position.
    Goal,
}

impl std::fmt::Display for Endpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Endpoint::Start => "start",
            Endpoint::Goal => "goal",
        })
    }
}

/// Everything that can go wrong while building a map or planning a path.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum NavError {
    /// A parameter is missing, malformed or out of range.
    #[error("navigator parameters: {0}")]
    Params(String),
    /// The scene cannot be turned into a map (degenerate floor, bad object data).
    #[error("scene `{scene}`: {reason}")]
    InvalidScene {
        /// Scene name.
        scene: String,
        /// What is wrong with it.
        reason: String,
    },
    /// The map has no navigable cell at all.
    #[error("scene `{scene}`: the obstacle map has no free cell")]
    NoFreeSpace {
        /// Scene name.
        scene: String,
    },
    /// A query point is not a finite coordinate, or a direction is zero.
    #[error("{endpoint}: invalid input {value:?}")]
    InvalidInput {
        /// Which point.
        endpoint: Endpoint,
        /// The offending value.
        value: [f32; 2],
    },
    /// A query point lies outside the floor polygon.
    #[error("{endpoint} {point:?} lies outside the floor")]
    OutsideFloor {
        /// Which point.
        endpoint: Endpoint,
        /// The point, world metres.
        point: [f32; 2],
    },
    /// A query point lies in an obstacle and no free cell was found to move it to.
    #[error(
        "{endpoint} {point:?} lies in an obstacle with no free cell along the search directions"
    )]
    Blocked {
        /// Which point.
        endpoint: Endpoint,
        /// The point, world metres.
        point: [f32; 2],
    },
    /// No path connects start and goal.
    #[error("no path from {start:?} to {goal:?}")]
    Unreachable {
        /// Start, world metres (after repair).
        start: [f32; 2],
        /// Goal, world metres (after repair).
        goal: [f32; 2],
    },
    /// Writing an image failed.
    #[error("rendering {path}: {reason}")]
    Render {
        /// The output file.
        path: String,
        /// Why it failed.
        reason: String,
    },
}
