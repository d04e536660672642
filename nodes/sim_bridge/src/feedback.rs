//! What the simulator reports after each 20 fps frame: a plain struct the node maps to
//! ROS messages.

use crate::retarget::JointPositions;

/// A pose: position and unit quaternion `[x, y, z, w]`, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyPose {
    /// Position, metres.
    pub position: [f32; 3],
    /// Orientation quaternion `[x, y, z, w]`.
    pub orientation: [f32; 4],
}

/// The total contact force between one body part and one thing it touches.
#[derive(Debug, Clone, PartialEq)]
pub struct Contact {
    /// Body part, e.g. `left_hand`, `pelvis`, `right_thigh`.
    pub part: &'static str,
    /// What it touches: an object's name, `floor` or `wall`.
    pub object: String,
    /// Where: the impulse-weighted mean contact point over the frame, world frame, metres.
    pub point: [f32; 3],
    /// Force on the body part, newtons, world frame, averaged over the frame's substeps.
    pub force: [f32; 3],
}

/// A scene object's pose.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectPose {
    /// The object's name.
    pub name: String,
    /// Pose of the object's origin (bottom centre of its bounding box).
    pub pose: BodyPose,
}

/// Everything reported for one simulated 20 fps frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Feedback {
    /// Frame index, counting from 0 at the first `step_frame`.
    pub frame: u64,
    /// Simulated time at the end of the frame, seconds.
    pub time: f64,
    /// Executed positions of the 22 HumanML3D joints, world frame.
    pub joints: JointPositions,
    /// Pose of the pelvis link.
    pub root: BodyPose,
    /// Contacts of the humanoid's body parts with anything in the scene.
    pub contacts: Vec<Contact>,
    /// Poses of the dynamic objects, in scene order.
    pub objects: Vec<ObjectPose>,
    /// Objects held: touched by both hands, or touched by a hand and resting on nothing else.
    pub held: Vec<String>,
    /// The object the grasp constraint holds to both hands, if one is in force
    /// ([`crate::grasp`]; it is also in `held`).
    pub grasped: Option<String>,
    /// The root assist's mean force on the pelvis over the frame, newtons, world frame
    /// (+z holds the body up).
    pub assist_force: [f32; 3],
    /// The root assist's mean torque on the pelvis over the frame, N·m, world frame.
    pub assist_torque: [f32; 3],
    /// The humanoid's weight, newtons: the unit of the force figures.
    pub body_weight: f32,
    /// Pelvis joint height above the floor, metres.
    pub pelvis_height: f32,
    /// Angle between the torso (pelvis → neck) and world up, radians.
    pub torso_tilt: f32,
    /// Whether the humanoid has fallen: its pelvis is far below the (ankle-grounded)
    /// reference root or its torso tilts far more than the reference's.
    pub fallen: bool,
}

impl Feedback {
    /// The summed force on `part` from `object`, if they touch.
    pub fn force_between(&self, part: &str, object: &str) -> Option<[f32; 3]> {
        self.contacts
            .iter()
            .find(|c| c.part == part && c.object == object)
            .map(|c| c.force)
    }

    /// The summed upward force on the humanoid from the objects `from` accepts (by name),
    /// newtons: what they carry of its weight.
    pub fn upward_force_from(&self, from: impl Fn(&str) -> bool) -> f32 {
        self.contacts
            .iter()
            .filter(|c| from(&c.object))
            .map(|c| c.force[2])
            .sum()
    }

    /// The pose of a dynamic object by name.
    pub fn object(&self, name: &str) -> Option<&BodyPose> {
        self.objects
            .iter()
            .find(|o| o.name == name)
            .map(|o| &o.pose)
    }
}
