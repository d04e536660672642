//! Example messages with every field set, for cross-checks, benchmarks and docs.

use crate::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use crate::std_msgs::{ColorRGBA, Header};
use crate::visualization_msgs::{Marker, MarkerArray, MeshFile, UVCoordinate};
use crate::{builtin_interfaces::*, plan_path, rosgraph_msgs::Clock, std_msgs, *};
use bibo_core::skeleton::JOINT_NAMES;

fn header(sec: i32) -> Header {
    Header {
        stamp: Time {
            sec,
            nanosec: 250_000_000,
        },
        frame_id: "world".into(),
    }
}

fn p(x: f64, y: f64, z: f64) -> Point {
    Point { x, y, z }
}

fn v(x: f64, y: f64, z: f64) -> Vector3 {
    Vector3 { x, y, z }
}

fn pose(x: f64, y: f64, yaw: f64) -> Pose {
    Pose {
        position: p(x, y, 0.9),
        orientation: Quaternion::from_yaw(yaw),
    }
}

fn joint_targets() -> Vec<JointTarget> {
    vec![
        JointTarget {
            joint: 21,
            position: p(1.5, -0.25, 0.8),
            exert_force: true,
            object: "lamp1".into(),
        },
        JointTarget {
            joint: 0,
            position: p(1.2, 0.0, 0.45),
            exert_force: false,
            object: String::new(),
        },
    ]
}

/// A motion chunk of `frames` frames of 22 joints with varied values.
pub fn motion_chunk(frames: u32) -> MotionChunk {
    let positions = (0..frames as usize * 22 * 3)
        .map(|i| (i as f32 * 0.013).sin() + 0.5)
        .collect();
    MotionChunk {
        header: header(12),
        command_id: 7,
        start_frame: 240,
        fps: 20.0,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        num_frames: frames,
        positions,
        joint_targets: joint_targets(),
        use_ik: true,
    }
}

/// One sample of every top-level message, as `(type name, CDR bytes, JSON)`.
pub fn all() -> Vec<(String, Vec<u8>, serde_json::Value)> {
    fn entry<T: RosMessage>(m: T) -> (String, Vec<u8>, serde_json::Value) {
        let json = serde_json::to_value(&m).expect("messages serialise to JSON");
        (T::type_name(), crate::cdr::encode(&m), json)
    }
    let feedback = SimFeedback {
        header: header(3),
        frame: 61,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_positions: (0..66).map(|i| i as f32 * 0.01 - 0.2).collect(),
        root_pose: pose(1.0, 2.0, 0.5),
        contacts: vec![Contact {
            body: 10,
            object: "floor".into(),
            point: p(1.0, 2.1, 0.0),
            force: v(0.5, -1.0, 345.5),
        }],
        objects: vec![ObjectPose {
            name: "cup1".into(),
            pose: pose(3.0, 1.0, -1.0),
        }],
        held_objects: vec!["cup1".into()],
        fallen: false,
    };
    let scene = SceneDescription {
        header: header(0),
        name: "livingroom_0001".into(),
        room_type: SceneDescription::ROOM_LIVING_ROOM,
        floor: vec![
            p(0.0, 0.0, 0.0),
            p(5.0, 0.0, 0.0),
            p(5.0, 4.0, 0.0),
            p(0.0, 4.0, 0.0),
        ],
        wall_height: 2.8,
        objects: vec![SceneObject {
            id: 3,
            name: "sofa1".into(),
            category: "sofa".into(),
            pose: pose(2.5, 3.5, -std::f64::consts::FRAC_PI_2),
            size: v(0.9, 2.0, 0.85),
            parts: vec![BoxPart {
                name: "seat".into(),
                center: p(0.1, 0.0, 0.22),
                size: v(0.7, 2.0, 0.44),
            }],
            is_dynamic: false,
            front: v(0.0, -1.0, 0.0),
            has_parent: true,
            parent_id: 1,
        }],
    };
    let status = AgentStatus {
        header: header(9),
        frame: 180,
        state: AgentStatus::STATE_INTERACTING,
        agent_pose: pose(2.4, 2.9, -1.57),
        actions: vec![ActionStatus {
            id: "a1".into(),
            caption: "A person sits down on the sofa.".into(),
            status: ActionStatus::EXECUTING,
            elapsed_frames: 42,
            elapsed_s: 2.1,
            reason: String::new(),
        }],
        held_objects: vec![],
        message: "sitting on sofa1".into(),
    };
    let action = ActionCommand {
        header: header(1),
        id: "a1".into(),
        op: ActionCommand::OP_START,
        caption: "A person sits down on the sofa.".into(),
        interaction_type: ActionCommand::TYPE_CONTACT,
        target_object: "sofa1".into(),
        at_object: "sofa1".into(),
        by_object: String::new(),
        anchor_object: "sofa1".into(),
        has_location: true,
        location: p(0.4, 0.0, 0.0),
        has_facing: true,
        facing: v(1.0, 0.0, 0.0),
        joint_targets: joint_targets(),
        use_ik: false,
    };
    let command = ExecutorCommand {
        header: header(2),
        command_id: 4,
        caption: "A person is walking.".into(),
        has_location: true,
        location: p(2.0, 1.0, 0.0),
        has_facing: true,
        facing: v(0.0, 1.0, 0.0),
        has_speed: true,
        speed: 0.85,
        joint_targets: joint_targets(),
        use_ik: true,
    };
    let markers = MarkerArray {
        markers: vec![Marker {
            header: header(5),
            ns: "scene".into(),
            id: 3,
            type_: Marker::CUBE,
            action: Marker::ADD,
            pose: pose(2.5, 3.5, 0.3),
            scale: v(0.9, 2.0, 0.85),
            color: ColorRGBA {
                r: 0.5,
                g: 0.4,
                b: 0.3,
                a: 1.0,
            },
            lifetime: Duration { sec: 1, nanosec: 5 },
            frame_locked: true,
            points: vec![p(0.0, 1.0, 2.0)],
            colors: vec![ColorRGBA {
                r: 1.0,
                g: 0.0,
                b: 0.0,
                a: 0.5,
            }],
            texture_resource: String::new(),
            texture: Default::default(),
            uv_coordinates: vec![UVCoordinate { u: 0.25, v: 0.75 }],
            text: "sofa1".into(),
            mesh_resource: String::new(),
            mesh_file: MeshFile {
                filename: "m.obj".into(),
                data: vec![1, 2, 3],
            },
            mesh_use_embedded_materials: false,
        }],
    };
    vec![
        entry(std_msgs::String {
            data: "have a rest".into(),
        }),
        entry(Clock {
            clock: Time {
                sec: 42,
                nanosec: 50_000_000,
            },
        }),
        entry(markers),
        entry(action),
        entry(command),
        entry(motion_chunk(3)),
        entry(feedback),
        entry(RootAssist {
            header: header(3),
            frame: 61,
            force: v(-12.5, 3.0, 240.25),
            torque: v(1.5, -0.5, 0.0),
            body_weight: 690.6,
        }),
        entry(scene),
        entry(status),
    ]
}

/// A sample `PlanPath` request and response, as `(CDR bytes, JSON)` each.
pub fn plan_path() -> [(Vec<u8>, serde_json::Value); 2] {
    let req = plan_path::Request {
        start: p(0.5, 0.5, 0.0),
        goal: p(4.0, 3.0, 0.0),
        has_stand_direction: true,
        stand_direction: v(0.0, -1.0, 0.0),
    };
    let resp = plan_path::Response {
        success: true,
        error: String::new(),
        waypoints: vec![p(0.5, 0.5, 0.0), p(2.0, 1.0, 0.0), p(4.0, 3.0, 0.0)],
    };
    [
        (
            crate::cdr::encode(&req),
            serde_json::to_value(&req).unwrap(),
        ),
        (
            crate::cdr::encode(&resp),
            serde_json::to_value(&resp).unwrap(),
        ),
    ]
}
