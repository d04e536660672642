//! Bag replay of the executor with a fixed seed: `bags/executor_walk` holds what a real
//! `bibo node executor` (shipped checkpoint, seed 0) was fed — one walking command and the
//! feedback of a body following the generated motion — and the two chunks it answered on
//! `/motion/raw` (besides its pacing answers). Played into a fresh executor with `bibo bag play`, the inputs give back the
//! recorded chunks within 1e-4 m per coordinate (the generation is seeded; the tolerance
//! allows for float reassociation in the multi-threaded matrix products).
//!
//! The feedback is paced so that a generation can only be triggered by the last frame of
//! each burst (the command, then frames 1–30 with 10 frames left in the buffer), which makes
//! the triggers independent of how the node batches what arrives. Re-record (after a new
//! checkpoint or a deliberate change) with `scripts/record-replay-bags.sh executor_replay`.

mod common;
use bibo_core::skeleton::{JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::{topics, ExecutorCommand, MotionChunk, SimFeedback};
use common::*;
use std::path::PathBuf;
use std::time::{Duration, Instant};

/// DDS domains of this file (the task's 310–349 are above ROS 2's limit of 232).
const DOMAIN_BASE: u16 = 212;
/// Coordinates of replayed chunks may differ from the recording by this much, metres.
const TOLERANCE: f32 = 1e-4;
/// The last frame of the second burst: of the first chunk's frames 1..=40, frames 31..=40
/// (10, the low-water mark) are left to execute.
const SECOND_TRIGGER_FRAME: u32 = 30;

fn bag_dir() -> PathBuf {
    let dir = bag_path();
    assert!(
        dir.join("metadata.yaml").exists() || std::env::var_os("BIBO_REGENERATE_BAGS").is_some(),
        "{} is missing: record it with `scripts/record-replay-bags.sh executor_replay` (it runs the \
         shipped executor checkpoint models/executor/default.safetensors)",
        dir.display()
    );
    dir
}

fn bag_path() -> PathBuf {
    root().join("bags/executor_walk")
}

fn feedback(frame: u32, joints: &[[f32; 3]]) -> SimFeedback {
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

fn walk() -> ExecutorCommand {
    ExecutorCommand {
        command_id: 1,
        caption: "A person is walking.".into(),
        has_location: true,
        location: Point::from_f32([2.0, 0.0, 0.0]),
        has_facing: true,
        facing: Vector3::from_f32([1.0, 0.0, 0.0]),
        has_speed: true,
        speed: 1.0,
        ..Default::default()
    }
}

fn joints_of(chunk: &MotionChunk, frame: u32) -> Vec<[f32; 3]> {
    let k = (frame - chunk.start_frame) as usize * NUM_JOINTS * 3;
    chunk.positions[k..k + NUM_JOINTS * 3]
        .chunks(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect()
}

/// Records the bag: `bibo node executor` and `bibo bag record`, fed by this test.
fn record(d: u16) {
    let dir = bag_dir();
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    let mut ex = start_executor(d);
    let mut rec = bibo(d);
    rec.args(["bag", "record", "-o", dir.to_str().unwrap()])
        .args([
            topics::EXECUTOR_COMMAND.name,
            topics::FEEDBACK.name,
            topics::MOTION_RAW.name,
        ]);
    let mut rec = Proc::spawn(rec);
    rec.wait_for("recording 3 topic(s)", Duration::from_secs(20));

    let mut node = test_node("executor_feeder", d);
    let commands = node
        .publisher::<ExecutorCommand>(&topics::EXECUTOR_COMMAND)
        .unwrap();
    let fb = node.publisher::<SimFeedback>(&topics::FEEDBACK).unwrap();
    let raw = node
        .subscription::<MotionChunk>(&topics::MOTION_RAW)
        .unwrap();
    let two = |n: usize| n.saturating_sub(1);
    assert!(node.wait_matched(
        || two(fb.get_subscription_count(node.ros_node_ref())),
        Duration::from_secs(30)
    ));
    assert!(node.wait_matched(
        || two(commands.get_subscription_count(node.ros_node_ref())),
        Duration::from_secs(30)
    ));
    // /motion/raw is volatile: a chunk written before this reader matched the executor's
    // writer is lost, and the recording then waits for it forever.
    assert!(node.wait_matched(
        || raw.get_publisher_count(node.ros_node_ref()),
        Duration::from_secs(30)
    ));
    std::thread::sleep(Duration::from_secs(1));
    let next_chunk = |ex: &mut Proc| {
        let deadline = Instant::now() + Duration::from_secs(120);
        while Instant::now() < deadline {
            match raw.take().unwrap() {
                Some((c, _)) if !c.is_answer() => return c,
                Some(_) => continue,
                None => {}
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        ex.drain(Duration::from_secs(1));
        panic!(
            "no chunk from the executor; it said:\n{}",
            ex.seen.join("\n")
        );
    };
    let stand = bibo_sim::poses::standing_frame([0.0, 0.0], 0.0);
    fb.publish(feedback(0, &stand)).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    commands.publish(walk()).unwrap();
    let first = next_chunk(&mut ex);
    std::thread::sleep(Duration::from_millis(500));
    for f in 1..=SECOND_TRIGGER_FRAME {
        fb.publish(feedback(f, &joints_of(&first, f))).unwrap();
    }
    next_chunk(&mut ex);
    std::thread::sleep(Duration::from_secs(1));
    let status = rec.interrupt(Duration::from_secs(20));
    assert!(status.success(), "{}", rec.seen.join("\n"));
}

fn recorded<T: bibo_msgs::RosMessage>(topic: &str) -> Vec<T> {
    bag_messages(&bag_dir(), topic)
}

/// A `bibo node executor` with the shipped parameters on domain `d`, once it is ready.
fn start_executor(d: u16) -> Proc {
    let mut ex = bibo(d);
    ex.args([
        "node",
        "executor",
        "--ros-args",
        "--params-file",
        "config/executor.yaml",
    ]);
    let mut ex = Proc::spawn(ex);
    ex.wait_for("ready", Duration::from_secs(120));
    ex
}

#[test]
fn replaying_the_recorded_inputs_gives_the_recorded_chunks() {
    if std::env::var_os("BIBO_REGENERATE_BAGS").is_some() {
        record(domain(DOMAIN_BASE));
    }
    // The executor's pacing answers (chunks without frames) are not motion.
    let chunks: Vec<MotionChunk> = recorded::<MotionChunk>(topics::MOTION_RAW.name)
        .into_iter()
        .filter(|c| !c.is_answer())
        .collect();
    let frames: Vec<SimFeedback> = recorded(topics::FEEDBACK.name);
    assert_eq!(chunks.len(), 2, "one chunk per trigger");
    assert_eq!(frames.len(), SECOND_TRIGGER_FRAME as usize + 1);
    // Buffer low: the second chunk continues the first.
    assert_eq!(
        chunks[1].start_frame,
        chunks[0].start_frame + chunks[0].num_frames
    );

    let d = domain(DOMAIN_BASE);
    let ex = start_executor(d);
    let mut node = test_node("executor_replay_check", d);
    let out = node
        .subscription::<MotionChunk>(&topics::MOTION_RAW)
        .unwrap();
    assert!(node.wait_matched(
        || out.get_publisher_count(node.ros_node_ref()),
        Duration::from_secs(30)
    ));
    let mut play = bibo(d);
    play.args(["bag", "play", bag_dir().to_str().unwrap(), "--topics"])
        .args([topics::EXECUTOR_COMMAND.name, topics::FEEDBACK.name])
        .args(["--wait-matched", "10"]);
    let played = run(play, Duration::from_secs(120));
    assert!(played.status.success(), "{}", text(&played));
    // Motion, and the answers in order: the last feedback frame's comes after the chunk
    // generated for it (the simulator's lockstep pacing relies on that order).
    let (mut replayed, mut answers) = (Vec::new(), Vec::new());
    let deadline = Instant::now() + Duration::from_secs(120);
    while answers.last() != Some(&(SECOND_TRIGGER_FRAME, chunks.len())) && Instant::now() < deadline
    {
        match out.take().unwrap() {
            Some((c, _)) => match c.answered_frame() {
                Some(f) => answers.push((f, replayed.len())),
                None => replayed.push(c),
            },
            None => std::thread::sleep(Duration::from_millis(20)),
        }
    }
    assert_eq!(replayed.len(), chunks.len(), "{}", ex.seen.join("\n"));
    assert_eq!(
        answers.last(),
        Some(&(SECOND_TRIGGER_FRAME, chunks.len())),
        "answers (frame, chunks before it): {answers:?}"
    );
    assert!(
        answers.windows(2).all(|w| w[0].0 <= w[1].0),
        "answers go forward: {answers:?}"
    );
    for (i, (got, want)) in replayed.iter().zip(&chunks).enumerate() {
        assert_eq!(
            (got.command_id, got.start_frame, got.num_frames),
            (want.command_id, want.start_frame, want.num_frames),
            "chunk {i}"
        );
        let worst = got
            .positions
            .iter()
            .zip(&want.positions)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(worst <= TOLERANCE, "chunk {i}: off by up to {worst} m");
        eprintln!("chunk {i}: largest difference {worst} m");
    }
}
