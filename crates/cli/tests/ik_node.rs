//! The `ik` node over DDS: a chunk on /motion/raw with a wrist target comes back on
//! /motion/reference with the wrist on the target, and a malformed chunk is dropped with
//! an error naming it while the node keeps serving.

mod common;
use bibo_core::skeleton::{Joint, JOINT_NAMES};
use bibo_msgs::geometry_msgs::Point;
use bibo_msgs::{JointTarget, MotionChunk};
use common::*;
use std::time::Duration;

fn chunk(start: u32, target: [f32; 3]) -> MotionChunk {
    let pose = bibo_sim::poses::standing_frame([1.0, 2.0], 0.3);
    MotionChunk {
        command_id: 3,
        start_frame: start,
        fps: 20.0,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        num_frames: 20,
        positions: (0..20)
            .flat_map(|_| pose.iter().flatten().copied().collect::<Vec<_>>())
            .collect(),
        joint_targets: vec![JointTarget {
            joint: Joint::LeftWrist as u8,
            position: Point::from_f32(target),
            exert_force: false,
            object: "cup1".into(),
        }],
        use_ik: true,
        ..Default::default()
    }
}

fn publish(d: u16, c: &MotionChunk) {
    let mut p = bibo(d);
    p.args([
        "topic",
        "pub",
        "/motion/raw",
        "bibo_msgs/msg/MotionChunk",
        &serde_json::to_string(c).unwrap(),
        "--wait-matched",
        "10",
    ]);
    let out = run(p, Duration::from_secs(30));
    assert!(out.status.success(), "{}", text(&out));
}

#[test]
fn ik_node_puts_the_wrist_on_its_target_and_survives_bad_chunks() {
    let d = domain(220);
    let mut node = bibo(d);
    node.args(["node", "ik"]);
    let mut node = Proc::spawn(node);
    node.wait_for("ready", Duration::from_secs(20));
    let pose = bibo_sim::poses::standing_frame([1.0, 2.0], 0.3);
    let s = pose[Joint::LeftShoulder as usize];
    let target = [s[0] + 0.3, s[1] + 0.1, s[2] - 0.15];

    let mut bad = chunk(0, target);
    bad.positions.truncate(10);
    let mut out = echo(d, "/motion/reference", 1);
    std::thread::sleep(Duration::from_secs(1));
    publish(d, &bad);
    node.wait_for("dropping chunk at frame 0", Duration::from_secs(20));
    publish(d, &chunk(0, target));
    let line = out.wait_for("out: ", Duration::from_secs(30));
    let refined: MotionChunk = serde_json::from_str(line.trim_start_matches("out: ")).unwrap();
    let last = refined.frame(19).unwrap();
    let w = Joint::LeftWrist as usize * 3;
    let err = ((last[w] - target[0]).powi(2)
        + (last[w + 1] - target[1]).powi(2)
        + (last[w + 2] - target[2]).powi(2))
    .sqrt();
    assert!(
        err <= 1e-3,
        "wrist {:?} vs target {target:?}",
        &last[w..w + 3]
    );
    assert_eq!(refined.command_id, 3);
}

/// The "no IK" ablation (`enabled:=false`): the chunk comes back exactly as sent.
#[test]
fn disabled_ik_node_passes_chunks_through_unrefined() {
    let d = domain(220);
    let mut node = bibo(d);
    node.args(["node", "ik", "--ros-args", "-p", "enabled:=false"]);
    let mut node = Proc::spawn(node);
    node.wait_for("disabled", Duration::from_secs(20));
    let pose = bibo_sim::poses::standing_frame([1.0, 2.0], 0.3);
    let s = pose[Joint::LeftShoulder as usize];
    let sent = chunk(0, [s[0] + 0.3, s[1] + 0.1, s[2] - 0.15]);
    let mut out = echo(d, "/motion/reference", 1);
    std::thread::sleep(Duration::from_secs(1));
    publish(d, &sent);
    let line = out.wait_for("out: ", Duration::from_secs(30));
    let passed: MotionChunk = serde_json::from_str(line.trim_start_matches("out: ")).unwrap();
    assert_eq!(passed, sent);
}
