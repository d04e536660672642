//! Bag replay of the state machine: the recorded action commands and feedback stream of
//! `bags/state_machine_sit` fed into a fresh state machine give back exactly the recorded
//! executor commands and agent statuses.
//!
//! The bag was made by this file's generator: a kinematic stand-in for the simulator walks the
//! body where the executor commands say (turning at 90°/s, walking at the commanded speed),
//! puts the hips on the seat once sitting starts, and reports the seat's force. Regenerate it
//! (after a deliberate change of the state machine's behaviour) with
//! `BIBO_REGENERATE_BAGS=1 cargo test -p bibo --test state_machine_replay`.

use std::f32::consts::PI;
use std::path::PathBuf;

use bibo::bag::metadata::QosDict;
use bibo::bag::{BagReader, BagWriter};
use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::cdr::{decode, encode};
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::{
    topics, ActionCommand, ActionStatus, AgentStatus, Contact, ExecutorCommand, JointTarget,
    SimFeedback,
};
use bibo_state_machine::{AgentFeedback, PathPlanner, StateMachine, StateMachineParams};

const FRAMES: u32 = 260;
const DT: f32 = 0.05;
const NS_PER_FRAME: u64 = 50_000_000;

fn bag_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../bags/state_machine_sit")
}

/// An empty room but for a sofa: a straight line is the shortest free path.
struct StraightLine;

impl PathPlanner for StraightLine {
    fn plan(
        &self,
        start: [f32; 2],
        goal: [f32; 2],
        _: Option<[f32; 2]>,
    ) -> Result<Vec<[f32; 2]>, String> {
        Ok(vec![start, goal])
    }
}

fn scene() -> Scene {
    Scene {
        name: "replay_room".into(),
        room_type: RoomType::LivingRoom,
        floor: vec![[-4.0, -3.0], [4.0, -3.0], [4.0, 3.0], [-4.0, 3.0]],
        wall_height: 2.8,
        objects: vec![SceneObject {
            id: 1,
            name: "sofa1".into(),
            category: "sofa".into(),
            placement: Placement {
                position: [3.0, 0.0, 0.0],
                yaw: PI,
            },
            size: [0.9, 2.0, 0.9],
            parts: vec![
                BoxPart {
                    name: "seat".into(),
                    center: [0.1, 0.0, 0.22],
                    size: [0.7, 2.0, 0.44],
                },
                BoxPart {
                    name: "backrest".into(),
                    center: [-0.35, 0.0, 0.6],
                    size: [0.2, 2.0, 0.6],
                },
            ],
            dynamic: false,
            parent: None,
        }],
    }
}

fn sit() -> ActionCommand {
    ActionCommand {
        id: "sit".into(),
        caption: "A person sits down on the sofa.".into(),
        interaction_type: ActionCommand::TYPE_CONTACT,
        target_object: "sofa1".into(),
        anchor_object: "sofa1".into(),
        has_location: true,
        location: Point::from_f32([0.6, 0.0, 0.0]),
        has_facing: true,
        facing: Vector3::from_f32([1.0, 0.0, 0.0]),
        joint_targets: vec![JointTarget {
            joint: Joint::Pelvis as u8,
            position: Point::from_f32([0.1, 0.0, 0.5]),
            exert_force: false,
            object: String::new(),
        }],
        ..Default::default()
    }
}

/// The kinematic stand-in for the simulator.
struct Body {
    at: [f32; 2],
    heading: f32,
    sitting: bool,
}

impl Body {
    fn step(&mut self, c: &ExecutorCommand) {
        let turn_rate = PI / 2.0 * DT;
        if c.has_facing {
            let want = (c.facing.y as f32).atan2(c.facing.x as f32);
            let mut d = want - self.heading;
            d = (d + PI).rem_euclid(2.0 * PI) - PI;
            self.heading += d.clamp(-turn_rate, turn_rate);
        }
        if c.has_location {
            let to = [
                c.location.x as f32 - self.at[0],
                c.location.y as f32 - self.at[1],
            ];
            let dist = to[0].hypot(to[1]);
            let speed = if c.has_speed { c.speed } else { 0.5 };
            let step = (speed * DT).min(dist);
            if dist > 1e-6 {
                self.at = [
                    self.at[0] + to[0] / dist * step,
                    self.at[1] + to[1] / dist * step,
                ];
            }
        }
        // The sit's pelvis target names the sofa; the approach's (closing in) names nothing.
        self.sitting = c
            .joint_targets
            .iter()
            .any(|t| t.joint == Joint::Pelvis as u8 && !t.object.is_empty());
    }

    fn feedback(&self, frame: u32) -> SimFeedback {
        let (s, c) = self.heading.sin_cos();
        let left = [-s, c];
        let side = |d: f32, z: f32| [self.at[0] + d * left[0], self.at[1] + d * left[1], z];
        let mut joints = [[self.at[0], self.at[1], 0.9]; NUM_JOINTS];
        joints[Joint::LeftHip as usize] = side(0.1, 0.85);
        joints[Joint::RightHip as usize] = side(-0.1, 0.85);
        joints[Joint::LeftShoulder as usize] = side(0.18, 1.4);
        joints[Joint::RightShoulder as usize] = side(-0.18, 1.4);
        let mut contacts = Vec::new();
        if self.sitting {
            joints[Joint::Pelvis as usize] = [2.9, 0.0, 0.5];
            contacts.push(Contact {
                body: Joint::Pelvis as u8,
                object: "sofa1".into(),
                force: Vector3::from_f32([0.0, 0.0, 390.0]),
                ..Default::default()
            });
        }
        SimFeedback {
            frame,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            joint_positions: joints.iter().flatten().copied().collect(),
            root_pose: Pose {
                position: Point::from_f32(joints[0]),
                orientation: Quaternion::IDENTITY,
            },
            contacts,
            ..Default::default()
        }
    }
}

/// Generates the bag: the closed loop of state machine and kinematic body.
fn generate() {
    let dir = bag_dir();
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    let mut bag = BagWriter::create(&dir).unwrap();
    for t in [
        &topics::ACTION_COMMAND,
        &topics::FEEDBACK,
        &topics::EXECUTOR_COMMAND,
        &topics::AGENT_STATUS,
    ] {
        bag.add_topic(t.name, t.type_name, QosDict::from_kind(t.qos))
            .unwrap();
    }
    let mut machine = StateMachine::new(scene(), StraightLine, StateMachineParams::default());
    let mut body = Body {
        at: [-2.0, 0.5],
        heading: PI / 2.0,
        sitting: false,
    };
    let command = sit();
    bag.write(topics::ACTION_COMMAND.name, 0, &encode(&command))
        .unwrap();
    machine.handle_command(command);
    for frame in 0..FRAMES {
        let time = frame as u64 * NS_PER_FRAME + 1;
        let fb = body.feedback(frame);
        bag.write(topics::FEEDBACK.name, time, &encode(&fb))
            .unwrap();
        let update = machine.update(&AgentFeedback::from_msg(&fb).unwrap());
        bag.write(
            topics::EXECUTOR_COMMAND.name,
            time + 1,
            &encode(&update.command),
        )
        .unwrap();
        bag.write(topics::AGENT_STATUS.name, time + 1, &encode(&update.status))
            .unwrap();
        body.step(&update.command);
    }
    bag.finish().unwrap();
}

#[test]
fn replaying_the_recorded_feedback_gives_the_recorded_commands() {
    if std::env::var_os("BIBO_REGENERATE_BAGS").is_some() {
        generate();
    }
    let bag = BagReader::open(&bag_dir()).unwrap();
    let mut machine = StateMachine::new(scene(), StraightLine, StateMachineParams::default());
    let (mut recorded_commands, mut recorded_status, mut replayed_commands, mut replayed_status) =
        (vec![], vec![], vec![], vec![]);
    for m in bag.messages().unwrap() {
        match m.topic.as_str() {
            t if t == topics::ACTION_COMMAND.name => {
                machine.handle_command(decode(&m.data).unwrap())
            }
            t if t == topics::FEEDBACK.name => {
                let fb: SimFeedback = decode(&m.data).unwrap();
                let update = machine.update(&AgentFeedback::from_msg(&fb).unwrap());
                replayed_commands.push(update.command);
                replayed_status.push(update.status);
            }
            t if t == topics::EXECUTOR_COMMAND.name => {
                recorded_commands.push(decode::<ExecutorCommand>(&m.data).unwrap())
            }
            t if t == topics::AGENT_STATUS.name => {
                recorded_status.push(decode::<AgentStatus>(&m.data).unwrap())
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!(replayed_commands.len(), FRAMES as usize);
    assert_eq!(replayed_commands, recorded_commands);
    assert_eq!(replayed_status, recorded_status);
    // The recording itself shows the whole story: turn, walk, sit, done.
    let captions: Vec<&str> = recorded_commands
        .iter()
        .map(|c| c.caption.as_str())
        .collect();
    let first = |caption: &str| {
        captions
            .iter()
            .position(|c| *c == caption)
            .unwrap_or_else(|| panic!("no {caption:?} in {captions:?}"))
    };
    let (turn, walk, sitting) = (
        first("A person is slowly turning around in place."),
        first("A person is walking."),
        first("A person sits down on the sofa."),
    );
    assert!(turn < walk && walk < sitting, "{turn} {walk} {sitting}");
    let done = recorded_status
        .iter()
        .position(|s| {
            s.actions
                .iter()
                .any(|a| a.id == "sit" && a.status == ActionStatus::DONE)
        })
        .expect("sitting completes");
    assert!(done >= sitting + 60, "done at {done}, started at {sitting}");
    eprintln!("turn from frame {turn}, walk from {walk}, sit from {sitting}, done at {done}");
}
