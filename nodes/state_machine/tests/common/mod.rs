//! Helpers shared by the state machine's tests (and its bench): a standing body's feedback,
//! and a state machine node over DDS in a generated living room.
#![allow(dead_code)]

use std::path::PathBuf;
use std::thread::JoinHandle;

use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::{ActionCommand, SimFeedback};
use bibo_runtime::{BiboNode, NodeArgs, Shutdown};
use bibo_scene::{generate_scenes, GenOptions, WalkMap};

/// Frame `frame` of a body standing upright at `at`, facing +X.
pub fn standing(frame: u32, at: [f32; 2]) -> SimFeedback {
    let mut joints = [[at[0], at[1], 0.9]; NUM_JOINTS];
    joints[Joint::LeftHip as usize][1] += 0.1;
    joints[Joint::RightHip as usize][1] -= 0.1;
    SimFeedback {
        frame,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_positions: joints.iter().flatten().copied().collect(),
        root_pose: Pose {
            position: Point::from_f32(joints[0]),
            orientation: Quaternion::IDENTITY,
        },
        ..Default::default()
    }
}

/// A `state_machine` node running on a thread, in a generated living room, on the DDS domain
/// `domain` (loopback); the room is removed when dropped.
pub struct NodeInRoom {
    /// Where the body starts, on walkable floor.
    pub here: [f32; 2],
    /// Another walkable point, to walk to.
    pub there: [f32; 2],
    /// Stops the node (and any other node made with it).
    pub shutdown: Shutdown,
    server: Option<JoinHandle<anyhow::Result<()>>>,
    dir: PathBuf,
}

impl NodeInRoom {
    /// Generates the room (`name` keeps test files apart) and starts the node in it.
    pub fn start(name: &str, domain: u16) -> NodeInRoom {
        std::env::set_var("ROS_DOMAIN_ID", domain.to_string());
        std::env::remove_var("BIBO_DDS_NETWORKS");
        let dir = std::env::temp_dir().join(format!("bibo_{name}_{}", std::process::id()));
        let opts = GenOptions {
            count: 1,
            seed: 3,
            living_room_share: 1.0,
        };
        let scene_dir = generate_scenes(&opts, &dir).unwrap().remove(0).dir;
        let scene = bibo_scene::load_scene(&scene_dir).unwrap();
        let walk = WalkMap::new(&scene, 0.3).unwrap();
        let (here, there) = (walk.sample(1).unwrap(), walk.sample(2).unwrap());
        let shutdown = Shutdown::new();
        let args = NodeArgs::parse([
            "--ros-args".to_string(),
            "-p".into(),
            format!("scene_dir:={}", scene_dir.display()),
        ])
        .unwrap();
        let node_shutdown = shutdown.clone();
        let server = std::thread::spawn(move || {
            bibo_state_machine::node::run_state_machine(
                BiboNode::new("state_machine", &args, node_shutdown).unwrap(),
            )
        });
        NodeInRoom {
            here,
            there,
            shutdown,
            server: Some(server),
            dir,
        }
    }

    /// A node of the test's own, on the same domain and shutdown.
    pub fn script(&self) -> BiboNode {
        BiboNode::new("script", &NodeArgs::default(), self.shutdown.clone()).unwrap()
    }

    /// A distal action: walk to `there` and look around.
    pub fn go(&self) -> ActionCommand {
        ActionCommand {
            id: "go".into(),
            caption: "A person looks around.".into(),
            interaction_type: ActionCommand::TYPE_DISTAL,
            has_location: true,
            location: Point::from_f32([self.there[0], self.there[1], 0.0]),
            has_facing: true,
            facing: Vector3::from_f32([1.0, 0.0, 0.0]),
            ..Default::default()
        }
    }

    /// Stops the node; panics if it ended with an error.
    pub fn stop(mut self) {
        self.shutdown.request();
        let server = self.server.take().expect("stopped once");
        server.join().unwrap().unwrap();
    }
}

impl Drop for NodeInRoom {
    fn drop(&mut self) {
        std::fs::remove_dir_all(&self.dir).ok();
    }
}
