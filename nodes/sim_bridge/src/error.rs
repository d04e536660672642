//! The errors the simulator reports for bad scenes, bad reference motion or a broken state.

use thiserror::Error;

/// Everything that can go wrong building or stepping a [`crate::World`].
#[derive(Debug, Error, PartialEq)]
pub enum SimError {
    /// The scene has no floor polygon to stand on.
    #[error(
        "scene `{scene}` is empty: its floor polygon has {points} points, at least 3 are needed"
    )]
    EmptyScene {
        /// Scene name.
        scene: String,
        /// Number of floor points found.
        points: usize,
    },
    /// The floor polygon has zero area or non-finite points.
    #[error("scene `{scene}`: floor polygon is degenerate ({reason})")]
    DegenerateFloor {
        /// Scene name.
        scene: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A scalar scene field is not finite or out of range.
    #[error("scene `{scene}`: field `{field}` is invalid ({value})")]
    InvalidSceneField {
        /// Scene name.
        scene: String,
        /// The field, e.g. `wall_height` or `objects[sofa1].placement.yaw`.
        field: String,
        /// The offending value.
        value: f32,
    },
    /// A box part has a non-positive or non-finite size or centre.
    #[error("object `{object}`, part `{part}`: degenerate box (size {size:?}, centre {center:?})")]
    DegenerateBox {
        /// Object name.
        object: String,
        /// Part name.
        part: String,
        /// The part's full extents.
        size: [f32; 3],
        /// The part's centre.
        center: [f32; 3],
    },
    /// Two objects share a name, so contacts and poses could not name them apart.
    #[error("scene `{scene}`: object name `{name}` is used twice")]
    DuplicateObjectName {
        /// Scene name.
        scene: String,
        /// The repeated name.
        name: String,
    },
    /// A reference frame holds a NaN or infinite coordinate.
    #[error("reference motion: joint `{joint}` coordinate {axis} is not finite ({value})")]
    NonFiniteReference {
        /// Joint name.
        joint: &'static str,
        /// Axis index (0 = x, 1 = y, 2 = z).
        axis: usize,
        /// The value found.
        value: f32,
    },
    /// Reference joints coincide, so a bone direction or body frame is undefined.
    #[error("reference motion: {what} is degenerate (joints coincide or are collinear)")]
    DegenerateReference {
        /// The bone or frame that could not be built.
        what: &'static str,
    },
    /// A configuration value is out of range.
    #[error("simulator config: `{field}` is invalid ({value})")]
    InvalidConfig {
        /// The field name.
        field: &'static str,
        /// The offending value.
        value: f32,
    },
    /// No walkable floor point is `padding` metres clear of the walls and objects.
    #[error("scene `{scene}`: no walkable start point {padding} m clear of walls and objects")]
    NoFreeStartPose {
        /// Scene name.
        scene: String,
        /// The clearance asked for, metres.
        padding: f32,
    },
    /// The physics state became non-finite (the solver diverged).
    #[error("physics diverged at frame {frame}: the humanoid state is not finite")]
    Diverged {
        /// The 20 fps frame at which it happened.
        frame: u64,
    },
}
