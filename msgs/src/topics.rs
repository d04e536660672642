//! bibo's topic names, their types and QoS, in one table.

use crate::qos::QosKind;

/// The world frame id used in headers and markers.
pub const WORLD_FRAME: &str = "world";

/// A topic of the bibo graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicSpec {
    /// ROS 2 topic name.
    pub name: &'static str,
    /// Full message type name.
    pub type_name: &'static str,
    /// QoS kind of its publishers and subscribers.
    pub qos: QosKind,
    /// What flows on it.
    pub doc: &'static str,
}

/// The user's instruction (plain text), from any ROS 2 client.
pub const INSTRUCTION: TopicSpec = TopicSpec {
    name: "/instruction",
    type_name: "std_msgs/msg/String",
    qos: QosKind::Reliable,
    doc: "user instructions, e.g. \"have a rest\"",
};
/// Planned actions, compiler → state machine.
pub const ACTION_COMMAND: TopicSpec = TopicSpec {
    name: "/action_command",
    type_name: "bibo_msgs/msg/ActionCommand",
    qos: QosKind::Reliable,
    doc: "planned actions, compiler -> state machine",
};
/// Agent and action status, state machine → compiler.
pub const AGENT_STATUS: TopicSpec = TopicSpec {
    name: "/agent_status",
    type_name: "bibo_msgs/msg/AgentStatus",
    qos: QosKind::Reliable,
    doc: "agent and action status, state machine -> compiler",
};
/// What to generate, state machine → executor.
pub const EXECUTOR_COMMAND: TopicSpec = TopicSpec {
    name: "/executor_command",
    type_name: "bibo_msgs/msg/ExecutorCommand",
    qos: QosKind::Reliable,
    doc: "what to generate, state machine -> executor",
};
/// Generated motion, executor → IK.
pub const MOTION_RAW: TopicSpec = TopicSpec {
    name: "/motion/raw",
    type_name: "bibo_msgs/msg/MotionChunk",
    qos: QosKind::Reliable,
    doc: "generated motion, executor -> ik",
};
/// Refined reference motion, IK → simulator.
pub const MOTION_REFERENCE: TopicSpec = TopicSpec {
    name: "/motion/reference",
    type_name: "bibo_msgs/msg/MotionChunk",
    qos: QosKind::Reliable,
    doc: "reference motion after IK, ik -> simulator",
};
/// Executed motion, contacts and objects, simulator → everyone.
pub const FEEDBACK: TopicSpec = TopicSpec {
    name: "/feedback",
    type_name: "bibo_msgs/msg/SimFeedback",
    qos: QosKind::Reliable,
    doc: "executed motion, contacts, object poses, simulator -> all",
};
/// The root assist's force and torque on the pelvis, simulator → evaluators and bags.
pub const ROOT_ASSIST: TopicSpec = TopicSpec {
    name: "/sim/root_assist",
    type_name: "bibo_msgs/msg/RootAssist",
    qos: QosKind::Reliable,
    doc: "the root assist's wrench on the pelvis per frame, simulator -> eval",
};
/// The loaded scene, latched.
pub const SCENE: TopicSpec = TopicSpec {
    name: "/scene",
    type_name: "bibo_msgs/msg/SceneDescription",
    qos: QosKind::Latched,
    doc: "the loaded scene (transient-local)",
};
/// Simulated time.
pub const CLOCK: TopicSpec = TopicSpec {
    name: "/clock",
    type_name: "rosgraph_msgs/msg/Clock",
    qos: QosKind::Clock,
    doc: "simulated time",
};
/// Human-readable status lines, a plain string so any ROS 2 client can follow along.
pub const STATUS_TEXT: TopicSpec = TopicSpec {
    name: "/status_text",
    type_name: "std_msgs/msg/String",
    qos: QosKind::Reliable,
    doc: "human-readable status lines (plain std_msgs/String)",
};
/// Markers for RViz and Foxglove.
pub const MARKERS: TopicSpec = TopicSpec {
    name: "/markers",
    type_name: "visualization_msgs/msg/MarkerArray",
    qos: QosKind::Sensor,
    doc: "scene, humanoid, path and targets for RViz/Foxglove",
};

/// Every topic of the graph.
pub const ALL: &[TopicSpec] = &[
    INSTRUCTION,
    ACTION_COMMAND,
    AGENT_STATUS,
    STATUS_TEXT,
    EXECUTOR_COMMAND,
    MOTION_RAW,
    MOTION_REFERENCE,
    FEEDBACK,
    ROOT_ASSIST,
    SCENE,
    CLOCK,
    MARKERS,
];

/// The navigator's path-planning service (`bibo_msgs/srv/PlanPath`).
pub const PLAN_PATH_SERVICE: &str = "/plan_path";

/// Looks a graph topic up by name.
pub fn find(name: &str) -> Option<TopicSpec> {
    ALL.iter().copied().find(|t| t.name == name)
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_topic_type_is_registered() {
        for t in super::ALL {
            assert!(
                crate::registry::lookup(t.type_name).is_some(),
                "{}",
                t.type_name
            );
        }
    }
}
