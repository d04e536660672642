//! What the state machine reads from one simulator frame, checked and in plain arrays.

use std::collections::HashMap;

use bibo_core::scene::Placement;
use bibo_core::skeleton::{Joint, NUM_JOINTS};
use bibo_msgs::SimFeedback;

use crate::geometry::{normalize2, yaw_of};

/// A feedback message the state machine cannot use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FeedbackError {
    /// `joint_positions` does not hold 3 values per name.
    #[error("feedback frame {frame}: joint_positions has {values} values for {names} joint_names")]
    Length {
        /// The frame.
        frame: u32,
        /// Number of values.
        values: usize,
        /// Number of names.
        names: usize,
    },
    /// A joint of the 22-joint skeleton is missing from `joint_names`.
    #[error("feedback frame {frame}: joint_names lacks '{joint}'")]
    MissingJoint {
        /// The frame.
        frame: u32,
        /// The missing joint.
        joint: &'static str,
    },
    /// A value is NaN or infinite.
    #[error("feedback frame {frame}: field {field} is not finite")]
    NotFinite {
        /// The frame.
        frame: u32,
        /// The field.
        field: &'static str,
    },
}

/// A contact force on one body part.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactForce {
    /// Joint index of the body part.
    pub body: usize,
    /// Object touched ("floor", "wall" for the room).
    pub object: String,
    /// Force on the body part, newtons.
    pub force: [f32; 3],
}

/// Horizontal facing of world joint positions (Z up), from hips and shoulders.
pub fn facing_of(joints: &[[f32; 3]; NUM_JOINTS]) -> [f32; 2] {
    let j = |joint: Joint| joints[joint as usize];
    let across: [f32; 2] = std::array::from_fn(|k| {
        j(Joint::LeftHip)[k] - j(Joint::RightHip)[k] + j(Joint::LeftShoulder)[k]
            - j(Joint::RightShoulder)[k]
    });
    // Left = +Y when facing +X: forward = across × up.
    normalize2([across[1], -across[0]]).unwrap_or([1.0, 0.0])
}

/// One frame of the agent and the dynamic objects, world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentFeedback {
    /// Simulation frame index.
    pub frame: u32,
    /// The 22 joint positions in HumanML3D order.
    pub joints: [[f32; 3]; NUM_JOINTS],
    /// Pelvis pose as the simulator reports it.
    pub root_pose: bibo_msgs::geometry_msgs::Pose,
    /// Contacts with their forces.
    pub contacts: Vec<ContactForce>,
    /// Current placements (position, yaw) of the dynamic objects by name.
    pub objects: HashMap<String, Placement>,
    /// Objects held by the hands.
    pub held_objects: Vec<String>,
    /// Whether the humanoid fell.
    pub fallen: bool,
}

impl AgentFeedback {
    /// Converts and checks a simulator message.
    pub fn from_msg(msg: &SimFeedback) -> Result<AgentFeedback, FeedbackError> {
        let frame = msg.frame;
        if msg.joint_positions.len() != msg.joint_names.len() * 3 {
            return Err(FeedbackError::Length {
                frame,
                values: msg.joint_positions.len(),
                names: msg.joint_names.len(),
            });
        }
        if msg.joint_positions.iter().any(|v| !v.is_finite()) {
            return Err(FeedbackError::NotFinite {
                frame,
                field: "joint_positions",
            });
        }
        let mut joints = [[0.0; 3]; NUM_JOINTS];
        for joint in Joint::ALL {
            let i = msg
                .joint_names
                .iter()
                .position(|n| n == joint.name())
                .ok_or(FeedbackError::MissingJoint {
                    frame,
                    joint: joint.name(),
                })?;
            joints[joint as usize] = std::array::from_fn(|k| msg.joint_positions[3 * i + k]);
        }
        let contacts = msg
            .contacts
            .iter()
            .map(|c| ContactForce {
                body: c.body as usize,
                object: c.object.clone(),
                force: c.force.to_f32(),
            })
            .collect();
        let objects = msg
            .objects
            .iter()
            .map(|o| {
                let placement = Placement {
                    position: o.pose.position.to_f32(),
                    yaw: yaw_of(&o.pose.orientation),
                };
                (o.name.clone(), placement)
            })
            .collect();
        Ok(AgentFeedback {
            frame,
            joints,
            root_pose: msg.root_pose.clone(),
            contacts,
            objects,
            held_objects: msg.held_objects.clone(),
            fallen: msg.fallen,
        })
    }

    /// The pelvis position on the floor.
    pub fn position(&self) -> [f32; 2] {
        let p = self.joints[Joint::Pelvis as usize];
        [p[0], p[1]]
    }

    /// The body's facing on the floor, from the hips and shoulders (as HumanML3D computes
    /// it): the right-to-left across vector turned a quarter to the front. Defaults to +X
    /// when the joints are degenerate.
    pub fn facing(&self) -> [f32; 2] {
        facing_of(&self.joints)
    }

    /// Largest contact force magnitude on joint `body` from `object` (any object if `None`).
    pub fn force_on(&self, body: usize, object: Option<&str>) -> f32 {
        self.contacts
            .iter()
            .filter(|c| c.body == body && object.is_none_or(|o| c.object == o))
            .map(|c| (c.force[0].powi(2) + c.force[1].powi(2) + c.force[2].powi(2)).sqrt())
            .fold(0.0, f32::max)
    }
}
