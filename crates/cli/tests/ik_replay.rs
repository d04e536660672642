//! Bag replay of the IK node: the raw motion recorded in `bags/ik_reach`, played into a fresh
//! `bibo node ik` with `bibo bag play`, comes back on /motion/reference exactly as recorded.
//!
//! The bag was recorded by the project's own commands: `bibo node ik` refining four chunks of
//! a standing body (no IK, a left-wrist reach, a reach further on, IK off again, so the blend
//! in and out are covered) while `bibo bag record` listened. Re-record it (after a deliberate
//! change of the IK) with `scripts/record-replay-bags.sh`.

mod common;
use bibo_core::skeleton::{Joint, JOINT_NAMES};
use bibo_msgs::geometry_msgs::Point;
use bibo_msgs::{topics, JointTarget, MotionChunk};
use common::*;
use std::path::PathBuf;
use std::time::Duration;

/// DDS domains of this file (the task's 310–349 are above ROS 2's limit of 232).
const DOMAIN_BASE: u16 = 200;
const CHUNKS: u32 = 4;
const FRAMES: u32 = 20;

fn bag_dir() -> PathBuf {
    root().join("bags/ik_reach")
}

/// Chunk `i` of the recording: a standing body, reaching with the left wrist in chunks 1–2.
fn input(i: u32) -> MotionChunk {
    let pose = bibo_sim::poses::standing_frame([0.5, -0.2], 0.4);
    let s = pose[Joint::LeftShoulder as usize];
    let reach = [s[0] + 0.25 + 0.05 * i as f32, s[1] + 0.15, s[2] - 0.2];
    let use_ik = matches!(i, 1 | 2);
    MotionChunk {
        command_id: 1 + i / 2,
        start_frame: i * FRAMES,
        fps: 20.0,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        num_frames: FRAMES,
        positions: (0..FRAMES)
            .flat_map(|f| {
                // A slight sway so every frame differs.
                let dz = 0.002 * (f as f32).sin();
                pose.iter()
                    .flat_map(move |p| [p[0], p[1], p[2] + dz])
                    .collect::<Vec<_>>()
            })
            .collect(),
        joint_targets: if use_ik {
            vec![JointTarget {
                joint: Joint::LeftWrist as u8,
                position: Point::from_f32(reach),
                exert_force: false,
                object: "cup1".into(),
            }]
        } else {
            Vec::new()
        },
        use_ik,
        ..Default::default()
    }
}

/// Records the bag: `bibo node ik` and `bibo bag record`, fed by this test's publisher.
fn record(d: u16) {
    let dir = bag_dir();
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    let mut ik = bibo(d);
    ik.args(["node", "ik"]);
    let mut ik = Proc::spawn(ik);
    ik.wait_for("ready", Duration::from_secs(20));
    let mut rec = bibo(d);
    rec.args([
        "bag",
        "record",
        "-o",
        dir.to_str().unwrap(),
        topics::MOTION_RAW.name,
        topics::MOTION_REFERENCE.name,
        "--max-messages",
        &(2 * CHUNKS).to_string(),
    ]);
    let mut rec = Proc::spawn(rec);
    rec.wait_for("recording 2 topic(s)", Duration::from_secs(20));

    let mut node = test_node("ik_bag_feeder", d);
    let raw = node.publisher::<MotionChunk>(&topics::MOTION_RAW).unwrap();
    let both = || {
        raw.get_subscription_count(node.ros_node_ref())
            .saturating_sub(1)
    };
    assert!(
        node.wait_matched(both, Duration::from_secs(20)),
        "ik and recorder"
    );
    std::thread::sleep(Duration::from_millis(500));
    for i in 0..CHUNKS {
        raw.publish(input(i)).unwrap();
        std::thread::sleep(Duration::from_millis(200));
    }
    let out = rec.child.wait().unwrap();
    assert!(out.success(), "{}", rec.seen.join("\n"));
}

fn recorded(topic: &str) -> Vec<MotionChunk> {
    bag_messages(&bag_dir(), topic)
}

#[test]
fn replaying_the_recorded_raw_motion_gives_the_recorded_reference() {
    if std::env::var_os("BIBO_REGENERATE_BAGS").is_some() {
        record(domain(DOMAIN_BASE));
    }
    let raw = recorded(topics::MOTION_RAW.name);
    let reference = recorded(topics::MOTION_REFERENCE.name);
    assert_eq!(raw.len(), CHUNKS as usize);
    assert_eq!(reference.len(), CHUNKS as usize);
    // The recording is what this file describes, and the IK did move the reaching wrist.
    for (i, chunk) in raw.iter().enumerate() {
        assert_eq!(chunk, &input(i as u32), "recorded input {i}");
    }
    assert_eq!(reference[0].positions, raw[0].positions, "no IK, no change");
    assert_ne!(
        reference[1].positions, raw[1].positions,
        "the reach moved the arm"
    );

    let d = domain(DOMAIN_BASE);
    let mut ik = bibo(d);
    ik.args(["node", "ik"]);
    let mut ik = Proc::spawn(ik);
    ik.wait_for("ready", Duration::from_secs(20));
    // Read the output as CDR in this process: a JSON detour would round the f64 targets.
    let mut node = test_node("ik_replay_check", d);
    let out = node
        .subscription::<MotionChunk>(&topics::MOTION_REFERENCE)
        .unwrap();
    let mut play = bibo(d);
    play.args([
        "bag",
        "play",
        bag_dir().to_str().unwrap(),
        "--topics",
        topics::MOTION_RAW.name,
        "--wait-matched",
        "10",
    ]);
    let played = run(play, Duration::from_secs(60));
    assert!(played.status.success(), "{}", text(&played));
    let mut replayed = Vec::new();
    let deadline = std::time::Instant::now() + Duration::from_secs(30);
    while replayed.len() < CHUNKS as usize && std::time::Instant::now() < deadline {
        match out.take().unwrap() {
            Some((chunk, _)) => replayed.push(chunk),
            None => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    // Deterministic: bit for bit the recorded output, chunk by chunk, in order.
    assert_eq!(replayed.len(), reference.len());
    for (i, (got, want)) in replayed.iter().zip(&reference).enumerate() {
        let worst = got
            .positions
            .iter()
            .zip(&want.positions)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert_eq!(got.positions.len(), want.positions.len(), "chunk {i}");
        assert!(
            worst == 0.0,
            "chunk {i}: positions differ by up to {worst} m"
        );
        let strip = |c: &MotionChunk| MotionChunk {
            positions: Vec::new(),
            ..c.clone()
        };
        assert_eq!(strip(got), strip(want), "chunk {i}");
    }
}
