//! bibo's own interfaces, mirroring `msg/*.msg` and `srv/*.srv` field for field.

use crate::geometry_msgs::{Point, Pose, Vector3};
use crate::ros_message;
use crate::std_msgs::Header;

ros_message! {
    /// A target position for one key joint; a list of them is a joint mask.
    "bibo_msgs" / "../msg/JointTarget.msg" => pub struct JointTarget {
        pub joint: u8,
        pub position: Point,
        pub exert_force: bool,
        pub object: String,
    }
}

ros_message! {
    /// One action planned by the compiler, in the anchor object's frame.
    "bibo_msgs" / "../msg/ActionCommand.msg" => pub struct ActionCommand {
        pub header: Header,
        pub id: String,
        pub op: u8,
        pub caption: String,
        pub interaction_type: u8,
        pub target_object: String,
        pub at_object: String,
        pub by_object: String,
        pub anchor_object: String,
        pub has_location: bool,
        pub location: Point,
        pub has_facing: bool,
        pub facing: Vector3,
        pub joint_targets: Vec<JointTarget>,
        pub use_ik: bool,
    }
}

impl ActionCommand {
    /// `op`: start the action.
    pub const OP_START: u8 = 0;
    /// `op`: stop the action.
    pub const OP_STOP: u8 = 1;
    /// `interaction_type`: touching with force or resting on the object.
    pub const TYPE_CONTACT: u8 = 0;
    /// `interaction_type`: close to the object without touching it.
    pub const TYPE_NON_CONTACT: u8 = 1;
    /// `interaction_type`: at a distance (watching, pointing).
    pub const TYPE_DISTAL: u8 = 2;
    /// `interaction_type`: moving the object (lifting, carrying).
    pub const TYPE_MANIPULATION: u8 = 3;
}

ros_message! {
    /// What the executor should do now, in the world frame.
    "bibo_msgs" / "../msg/ExecutorCommand.msg" => pub struct ExecutorCommand {
        pub header: Header,
        pub command_id: u32,
        pub caption: String,
        pub has_location: bool,
        pub location: Point,
        pub has_facing: bool,
        pub facing: Vector3,
        pub has_speed: bool,
        pub speed: f32,
        pub joint_targets: Vec<JointTarget>,
        pub use_ik: bool,
    }
}

ros_message! {
    /// A chunk of reference motion: joint positions per frame, world frame.
    "bibo_msgs" / "../msg/MotionChunk.msg" => pub struct MotionChunk {
        pub header: Header,
        pub command_id: u32,
        pub start_frame: u32,
        pub fps: f32,
        pub joint_names: Vec<String>,
        pub num_frames: u32,
        pub positions: Vec<f32>,
        pub joint_targets: Vec<JointTarget>,
        pub use_ik: bool,
    }
}

impl MotionChunk {
    /// The executor's answer to feedback frame `frame`: a chunk without frames starting at
    /// `frame + 1`, sent after any motion generated for that frame. In lockstep the
    /// simulator executes the next frame only once it has it, so a new command's motion
    /// starts where the body is instead of after frames the simulator ran ahead.
    pub fn answer(frame: u32, command_id: u32, fps: f32, header: Header) -> MotionChunk {
        MotionChunk {
            header,
            command_id,
            start_frame: frame.saturating_add(1),
            fps,
            joint_names: bibo_core::skeleton::JOINT_NAMES
                .iter()
                .map(|s| s.to_string())
                .collect(),
            ..MotionChunk::default()
        }
    }

    /// Whether this is an [answer](MotionChunk::answer) (no frames) rather than motion.
    pub fn is_answer(&self) -> bool {
        self.num_frames == 0
    }

    /// The feedback frame an [answer](MotionChunk::answer) answers.
    pub fn answered_frame(&self) -> Option<u32> {
        self.is_answer()
            .then(|| self.start_frame.checked_sub(1))
            .flatten()
    }

    /// Frame `i` as joint positions, or `None` when the chunk is malformed or `i` is out of range.
    pub fn frame(&self, i: usize) -> Option<&[f32]> {
        let stride = self.joint_names.len() * 3;
        if stride == 0 || i >= self.num_frames as usize {
            return None;
        }
        self.positions.get(i * stride..(i + 1) * stride)
    }

    /// Checks that the position buffer matches `num_frames × joints × 3` and is finite.
    pub fn validate(&self) -> Result<(), String> {
        let expected = self.num_frames as usize * self.joint_names.len() * 3;
        if self.positions.len() != expected {
            return Err(format!(
                "positions has {} values, expected num_frames {} x {} joints x 3 = {}",
                self.positions.len(),
                self.num_frames,
                self.joint_names.len(),
                expected
            ));
        }
        if let Some(i) = self.positions.iter().position(|v| !v.is_finite()) {
            return Err(format!("positions[{i}] is not finite"));
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(format!("fps {} is not a positive number", self.fps));
        }
        Ok(())
    }
}

ros_message! {
    /// A contact between a body part and an object.
    "bibo_msgs" / "../msg/Contact.msg" => pub struct Contact {
        pub body: u8,
        pub object: String,
        pub point: Point,
        pub force: Vector3,
    }
}

ros_message! {
    /// The pose of one scene object.
    "bibo_msgs" / "../msg/ObjectPose.msg" => pub struct ObjectPose {
        pub name: String,
        pub pose: Pose,
    }
}

ros_message! {
    /// What physics did in one frame.
    "bibo_msgs" / "../msg/SimFeedback.msg" => pub struct SimFeedback {
        pub header: Header,
        pub frame: u32,
        pub joint_names: Vec<String>,
        pub joint_positions: Vec<f32>,
        pub root_pose: Pose,
        pub contacts: Vec<Contact>,
        pub objects: Vec<ObjectPose>,
        pub held_objects: Vec<String>,
        pub fallen: bool,
    }
}

ros_message! {
    /// The root assist's wrench on the pelvis in one frame (`/sim/root_assist`).
    "bibo_msgs" / "../msg/RootAssist.msg" => pub struct RootAssist {
        pub header: Header,
        pub frame: u32,
        pub force: Vector3,
        pub torque: Vector3,
        pub body_weight: f32,
    }
}

ros_message! {
    /// One named box of an object, in the object frame.
    "bibo_msgs" / "../msg/BoxPart.msg" => pub struct BoxPart {
        pub name: String,
        pub center: Point,
        pub size: Vector3,
    }
}

ros_message! {
    /// One object of the scene.
    "bibo_msgs" / "../msg/SceneObject.msg" => pub struct SceneObject {
        pub id: u32,
        pub name: String,
        pub category: String,
        pub pose: Pose,
        pub size: Vector3,
        pub parts: Vec<BoxPart>,
        pub is_dynamic: bool,
        pub front: Vector3,
        pub has_parent: bool,
        pub parent_id: u32,
    }
}

ros_message! {
    /// The scene the simulator loaded.
    "bibo_msgs" / "../msg/SceneDescription.msg" => pub struct SceneDescription {
        pub header: Header,
        pub name: String,
        pub room_type: u8,
        pub floor: Vec<Point>,
        pub wall_height: f32,
        pub objects: Vec<SceneObject>,
    }
}

impl SceneDescription {
    /// `room_type`: a living room.
    pub const ROOM_LIVING_ROOM: u8 = 0;
    /// `room_type`: a bedroom.
    pub const ROOM_BEDROOM: u8 = 1;
}

ros_message! {
    /// The state of one action.
    "bibo_msgs" / "../msg/ActionStatus.msg" => pub struct ActionStatus {
        pub id: String,
        pub caption: String,
        pub status: u8,
        pub elapsed_frames: u32,
        pub elapsed_s: f32,
        pub reason: String,
    }
}

impl ActionStatus {
    /// `status`: running.
    pub const EXECUTING: u8 = 0;
    /// `status`: finished successfully.
    pub const DONE: u8 = 1;
    /// `status`: given up.
    pub const FAILED: u8 = 2;
    /// `status`: accepted, not started yet.
    pub const PENDING: u8 = 3;
}

ros_message! {
    /// The agent's state for the planner.
    "bibo_msgs" / "../msg/AgentStatus.msg" => pub struct AgentStatus {
        pub header: Header,
        pub frame: u32,
        pub state: u8,
        pub agent_pose: Pose,
        pub actions: Vec<ActionStatus>,
        pub held_objects: Vec<String>,
        pub message: String,
    }
}

impl AgentStatus {
    /// `state`: nothing to do.
    pub const STATE_IDLE: u8 = 0;
    /// `state`: walking towards an action's location.
    pub const STATE_NAVIGATING: u8 = 1;
    /// `state`: performing an interaction.
    pub const STATE_INTERACTING: u8 = 2;
    /// `state`: the instruction or an action failed; `message` says why.
    pub const STATE_FAILED: u8 = 3;
}

/// The `bibo_msgs/srv/PlanPath` service: request and response.
pub mod plan_path {
    use super::*;

    /// The service definition (`srv/PlanPath.srv`).
    pub const DEFINITION: &str = include_str!("../srv/PlanPath.srv");

    /// The service's type name for ros2-client.
    pub fn service_type_name() -> ros2_client::ServiceTypeName {
        ros2_client::ServiceTypeName::new("bibo_msgs", "PlanPath")
    }

    /// Request of `PlanPath`: from where to where.
    #[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct Request {
        /// Current root position (z ignored).
        pub start: Point,
        /// Where to go (z ignored).
        pub goal: Point,
        /// Whether `stand_direction` is set.
        pub has_stand_direction: bool,
        /// Direction of the stand location from its object.
        pub stand_direction: Vector3,
    }

    /// Response of `PlanPath`: the waypoints, or why there are none.
    #[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields, default)]
    pub struct Response {
        /// Whether a path was found.
        pub success: bool,
        /// Why no path was found, empty on success.
        pub error: String,
        /// Sparse waypoints from start to goal.
        pub waypoints: Vec<Point>,
    }

    impl ros2_client::Message for Request {}
    impl ros2_client::Message for Response {}
}
