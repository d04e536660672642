//! The `executor` node over DDS: a standing frame on /feedback and a command on
//! /executor_command give a 40-frame chunk on /motion/raw starting after that frame and
//! carrying the command's IK targets; a missing checkpoint or a bad mode ends the node with
//! an error naming it. The checkpoint is a randomly initialised model of the default config
//! (the plumbing does not depend on the weights). DDS domains 230–231: the task's 250–259
//! are above ROS_DOMAIN_ID's maximum of 232.

mod common;
use bibo_core::skeleton::{Joint, JOINT_NAMES};
use bibo_msgs::geometry_msgs::Point;
use bibo_msgs::{ExecutorCommand, JointTarget, MotionChunk, SimFeedback};
use common::*;
use std::path::PathBuf;
use std::time::Duration;

fn random_checkpoint(name: &str) -> PathBuf {
    let config =
        bibo_executor::ExecutorConfig::from_file(root().join("config/executor/default.yaml"))
            .unwrap();
    let model = bibo_executor::ExecutorModel::new(config, &candle_core::Device::Cpu).unwrap();
    let dir = root().join("target/test-executor-node");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    model.save(&path).unwrap();
    path
}

fn publish(d: u16, topic: &str, type_name: &str, json: &str) {
    let mut p = bibo(d);
    p.args([
        "topic",
        "pub",
        topic,
        type_name,
        json,
        "--wait-matched",
        "10",
    ]);
    let out = run(p, Duration::from_secs(30));
    assert!(out.status.success(), "{}", text(&out));
}

#[test]
fn executor_node_answers_a_command_with_a_chunk_after_the_executed_frame() {
    let d = domain(230);
    let checkpoint = random_checkpoint("node.safetensors");
    let mut node = bibo(d);
    node.args([
        "node",
        "executor",
        "--ros-args",
        "--params-file",
        "config/executor.yaml",
    ]);
    node.args(["-p", &format!("checkpoint:={}", checkpoint.display())]);
    let mut node = Proc::spawn(node);
    node.wait_for("ready", Duration::from_secs(60));
    // The answer to frame 7 (no command yet), the chunk, the answer again after it.
    let mut out = echo(d, "/motion/raw", 3);
    std::thread::sleep(Duration::from_secs(1));

    let pose = bibo_sim::poses::standing_frame([1.0, 2.0], 0.3);
    let feedback = SimFeedback {
        frame: 7,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_positions: pose.iter().flatten().copied().collect(),
        ..Default::default()
    };
    publish(
        d,
        "/feedback",
        "bibo_msgs/msg/SimFeedback",
        &serde_json::to_string(&feedback).unwrap(),
    );
    let target = JointTarget {
        joint: Joint::RightWrist as u8,
        position: Point::from_f32([1.4, 2.0, 1.0]),
        exert_force: false,
        object: "cup1".into(),
    };
    let command = ExecutorCommand {
        command_id: 4,
        caption: "A person is walking.".into(),
        has_location: true,
        location: Point::from_f32([3.0, 2.0, 0.0]),
        joint_targets: vec![target.clone()],
        use_ik: true,
        ..Default::default()
    };
    publish(
        d,
        "/executor_command",
        "bibo_msgs/msg/ExecutorCommand",
        &serde_json::to_string(&command).unwrap(),
    );

    let got: Vec<MotionChunk> = out
        .wait_for_count("out: ", 3, Duration::from_secs(60))
        .iter()
        .map(|l| serde_json::from_str(l.trim_start_matches("out: ")).unwrap())
        .collect();
    assert_eq!(got[0].answered_frame(), Some(7), "{:?}", got[0]);
    let chunk = &got[1];
    assert_eq!(
        got[2].answered_frame(),
        Some(7),
        "an answer follows the motion"
    );
    assert_eq!(
        (chunk.command_id, chunk.start_frame, chunk.num_frames),
        (4, 8, 40)
    );
    assert_eq!(chunk.fps, 20.0);
    assert_eq!(chunk.joint_names, JOINT_NAMES.map(String::from).to_vec());
    chunk.validate().unwrap();
    assert_eq!(
        (chunk.joint_targets.clone(), chunk.use_ik),
        (vec![target], true)
    );
    node.wait_for("command 4: frames 8..48", Duration::from_secs(10));
}

#[test]
fn executor_node_ends_with_an_error_naming_a_missing_checkpoint_or_bad_mode() {
    let d = domain(230);
    let mut node = bibo(d);
    node.args([
        "node",
        "executor",
        "--ros-args",
        "-p",
        "checkpoint:=models/none.safetensors",
    ]);
    let out = run(node, Duration::from_secs(60));
    assert!(!out.status.success());
    assert!(
        text(&out).contains("models/none.safetensors"),
        "{}",
        text(&out)
    );

    let checkpoint = random_checkpoint("mode.safetensors");
    let mut node = bibo(d);
    node.args(["node", "executor", "--ros-args"]);
    node.args(["-p", &format!("checkpoint:={}", checkpoint.display())]);
    node.args(["-p", "mode:=both"]);
    let out = run(node, Duration::from_secs(60));
    assert!(!out.status.success());
    assert!(
        text(&out).contains("parameter mode") && text(&out).contains("\"both\""),
        "{}",
        text(&out)
    );
}
