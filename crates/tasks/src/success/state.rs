//! The per-frame snapshot the simulator fills for the evaluator.
//!
//! Conventions: world frame Z up, metres, newtons. Joint positions are the 22 HumanML3D
//! joints of the simulated humanoid (`bibo_core::skeleton` order) in the world frame, so
//! distances are measured from joint centres, not from the body's surface. A contact's
//! `body` is the index of the joint whose body segment was touched, with the convention that
//! a hand is its wrist joint (`left_wrist` = 20, `right_wrist` = 21), the hips are `pelvis`,
//! `left_hip` and `right_hip`; `force` is the force the object exerts on the humanoid (a
//! seat pushing the hips up gives +Z).

use bibo_core::skeleton::NUM_JOINTS;
use serde::{Deserialize, Serialize};

/// One contact between a humanoid body and the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// Joint index of the touched body segment (0–21).
    pub body: usize,
    /// Name of the scene object touched; `None` for the floor or a wall.
    pub object: Option<String>,
    /// Force on the humanoid from the object, world frame, N.
    pub force: [f32; 3],
    /// Contact point, world frame.
    pub point: [f32; 3],
}

/// Pose of one scene object in a frame (dynamic objects move; static ones may be left out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectState {
    /// Object name as in the scene.
    pub name: String,
    /// Position of the object origin (bottom centre of its bounding box at rest).
    pub position: [f32; 3],
    /// Orientation quaternion `[x, y, z, w]`.
    pub orientation: [f32; 4],
}

/// What the simulator reports for one evaluated frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameState {
    /// Frame number.
    pub frame: u64,
    /// Joint positions, world frame.
    pub joints: [[f32; 3]; NUM_JOINTS],
    /// Contacts of the humanoid with objects, floor and walls.
    pub contacts: Vec<Contact>,
    /// Object poses; an object missing here stands at its scene placement.
    pub objects: Vec<ObjectState>,
}

impl FrameState {
    /// The pose reported for object `name`, if any.
    pub fn object(&self, name: &str) -> Option<&ObjectState> {
        self.objects.iter().find(|o| o.name == name)
    }
}
