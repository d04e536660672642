//! The `sim_bridge` node over real DDS on loopback: `/scene` for late joiners, lockstep
//! `/feedback` frame for frame, real-time pacing, and malformed reference chunks.

mod common;

use bibo_core::skeleton::Joint;
use bibo_scene::{generate_scenes, load_scene, GenOptions};
use bibo_sim::convert::motion_chunk;
use bibo_sim::poses::standing_frame;
use bibo_sim::sample_start_pose;
use common::{bibo, domain, run, text, Proc};
use serde_json::Value;
use std::path::PathBuf;
use std::time::{Duration, Instant};

const BASE: u16 = 160;
const LONG: Duration = Duration::from_secs(40);

/// One generated scene in a temp directory of its own, removed when dropped.
struct TestScene {
    root: PathBuf,
    dir: PathBuf,
}

impl TestScene {
    fn new(name: &str) -> TestScene {
        let root =
            std::env::temp_dir().join(format!("bibo_sim_bridge_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let opts = GenOptions {
            count: 1,
            seed: 11,
            living_room_share: 1.0,
        };
        let dir = generate_scenes(&opts, &root).unwrap().remove(0).dir;
        TestScene { root, dir }
    }

    /// `count` standing frames where the node puts the humanoid (start seed 0, padding 0.3).
    fn standing(&self, count: usize) -> Vec<[[f32; 3]; 22]> {
        let scene = load_scene(&self.dir).unwrap();
        let start = sample_start_pose(&scene, 0, 0.3).unwrap();
        vec![standing_frame(start.position, start.yaw); count]
    }
}

impl Drop for TestScene {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.root);
    }
}

/// Starts the node and waits until it reports ready.
fn start_node(d: u16, scene: &TestScene, extra: &[&str]) -> Proc {
    let mut c = bibo(d);
    c.args(["node", "sim_bridge", "--ros-args", "-p"])
        .arg(format!("scene_dir:={}", scene.dir.display()))
        .args(extra);
    let mut node = Proc::spawn(c);
    node.wait_for("ready", LONG);
    node
}

/// `bibo topic echo TOPIC` printing JSON, for up to `count` messages or `timeout_s`.
fn echo(d: u16, topic: &str, count: usize, timeout_s: u32) -> Proc {
    let mut c = bibo(d);
    c.args(["topic", "echo", topic, "--format", "json"]).args([
        "-n",
        &count.to_string(),
        "--timeout",
        &timeout_s.to_string(),
    ]);
    Proc::spawn(c)
}

/// Publishes one message given as YAML on `/motion/reference`.
fn publish_chunk(d: u16, yaml: &str) {
    let mut c = bibo(d);
    c.args([
        "topic",
        "pub",
        "/motion/reference",
        "bibo_msgs/msg/MotionChunk",
        yaml,
    ])
    .args(["--wait-matched", "10"]);
    let out = run(c, LONG);
    assert!(out.status.success(), "pub failed: {}", text(&out));
}

/// The JSON messages an echo printed so far.
fn messages(p: &Proc) -> Vec<Value> {
    p.seen
        .iter()
        .filter_map(|l| l.strip_prefix("out: "))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

fn frame_line(n: u64) -> String {
    format!("\"frame\":{n},")
}

#[test]
fn late_joiners_get_the_scene_and_lockstep_executes_exactly_the_frames_sent() {
    let d = domain(BASE);
    let scene = TestScene::new("lockstep");
    let objects = load_scene(&scene.dir).unwrap().objects.len();
    let _node = start_node(d, &scene, &[]);

    // A late subscriber still gets the transient-local scene.
    let mut c = bibo(d);
    c.args([
        "topic",
        "echo",
        "/scene",
        "-n",
        "1",
        "--format",
        "json",
        "--timeout",
        "30",
    ]);
    let out = run(c, LONG);
    assert!(out.status.success(), "{}", text(&out));
    let msg: Value = serde_json::from_str(String::from_utf8_lossy(&out.stdout).trim()).unwrap();
    assert_eq!(msg["objects"].as_array().unwrap().len(), objects);
    assert_eq!(msg["name"], "livingroom_0000");

    // Asking for one message more than frame 0 plus the chunk: the echo must time out with
    // exactly those, so an extra or missing frame fails the test.
    const N: usize = 30;
    let mut feedback = echo(d, "/feedback", N + 2, 15);
    feedback.wait_for(&frame_line(0), LONG);
    let chunk = motion_chunk(1, 20.0, &scene.standing(N));
    publish_chunk(d, &serde_json::to_string(&chunk).unwrap());
    feedback.wait_for(&format!("received {} of {}", N + 1, N + 2), LONG);

    let frames: Vec<u64> = messages(&feedback)
        .iter()
        .map(|m| m["frame"].as_u64().unwrap())
        .filter(|&f| f > 0)
        .collect();
    assert_eq!(frames, (1..=N as u64).collect::<Vec<_>>());
    let last = messages(&feedback).pop().unwrap();
    assert_eq!(last["fallen"], false);
    for ankle in [Joint::LeftAnkle, Joint::RightAnkle] {
        let up: f64 = last["contacts"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["body"] == ankle as u64 && c["object"] == "floor")
            .map(|c| c["force"]["z"].as_f64().unwrap())
            .sum();
        assert!(up > 200.0, "{ankle:?}: {up} N up from the floor; {last}");
    }
    for c in last["contacts"].as_array().unwrap() {
        let z = c["point"]["z"].as_f64().unwrap();
        if c["object"] == "floor" {
            assert!(z.abs() < 0.05, "a floor contact point at z = {z}: {c}");
        }
    }
}

/// Regression: lockstep ran a whole queued chunk at once, so the executor's motion for a
/// new command arrived after the frames it was generated from and started away from the
/// body. Once the executor answers, each frame waits for the answer to the one before.
#[test]
fn lockstep_runs_ahead_of_no_executor_answer() {
    let d = domain(BASE);
    let scene = TestScene::new("answers");
    let _node = start_node(d, &scene, &["-p", "answer_timeout:=60.0"]);
    let answer = |frame: u32| {
        let a = bibo_msgs::MotionChunk::answer(frame, 1, 20.0, Default::default());
        publish_chunk(d, &serde_json::to_string(&a).unwrap());
    };
    // Frames 0 to 3 and no more: the echo must time out one message short.
    let mut feedback = echo(d, "/feedback", 5, 30);
    feedback.wait_for(&frame_line(0), LONG);
    answer(0);
    publish_chunk(
        d,
        &serde_json::to_string(&motion_chunk(1, 20.0, &scene.standing(10))).unwrap(),
    );
    feedback.wait_for(&frame_line(1), LONG);
    feedback.drain(Duration::from_secs(1));
    assert!(
        !feedback.seen.iter().any(|l| l.contains(&frame_line(2))),
        "frame 2 ran before frame 1 was answered"
    );
    answer(1);
    feedback.wait_for(&frame_line(2), LONG);
    answer(2);
    feedback.wait_for("received 4 of 5", LONG);
    let frames: Vec<u64> = messages(&feedback)
        .iter()
        .map(|m| m["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(frames, vec![0, 1, 2, 3]);
}

#[test]
fn malformed_chunks_are_rejected_by_field_and_the_node_keeps_running() {
    let d = domain(BASE);
    let scene = TestScene::new("malformed");
    let mut node = start_node(d, &scene, &[]);
    let mut feedback = echo(d, "/feedback", 3, 30);
    feedback.wait_for(&frame_line(0), LONG);

    let good = motion_chunk(1, 20.0, &scene.standing(2));
    let mut short = good.clone();
    short.positions.truncate(100);
    publish_chunk(d, &serde_json::to_string(&short).unwrap());
    let line = node.wait_for("rejected", LONG);
    assert!(
        line.contains("ERROR") && line.contains("positions has 100 values"),
        "{line}"
    );

    // JSON has no NaN; YAML writes it as .nan.
    let mut nan = good.clone();
    nan.positions[40] = f32::NAN;
    publish_chunk(d, &serde_yaml::to_string(&nan).unwrap());
    let line = node.wait_for("positions[40] is not finite", LONG);
    assert!(line.contains("rejected"), "{line}");

    publish_chunk(d, &serde_json::to_string(&good).unwrap());
    feedback.wait_for(&frame_line(2), LONG);
    let frames: Vec<u64> = messages(&feedback)
        .iter()
        .map(|m| m["frame"].as_u64().unwrap())
        .collect();
    assert_eq!(frames, [0, 1, 2]);
    assert!(node.child.try_wait().unwrap().is_none(), "the node exited");
}

#[test]
fn real_time_mode_advances_the_clock_at_20_fps_without_motion() {
    let d = domain(BASE);
    let scene = TestScene::new("realtime");
    let started = Instant::now();
    let _node = start_node(d, &scene, &["-p", "mode:=realtime"]);
    let mut c = bibo(d);
    c.args([
        "topic",
        "echo",
        "/feedback",
        "-n",
        "20",
        "--format",
        "json",
        "--timeout",
        "30",
    ]);
    let out = run(c, LONG);
    let elapsed = started.elapsed().as_secs_f64();
    assert!(out.status.success(), "{}", text(&out));
    let msgs: Vec<Value> = String::from_utf8_lossy(&out.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let frames: Vec<u64> = msgs.iter().map(|m| m["frame"].as_u64().unwrap()).collect();
    assert_eq!(frames.len(), 20);
    assert!(frames.windows(2).all(|w| w[1] == w[0] + 1), "{frames:?}");
    // Paced by the wall clock: no more frames than 20 per second since the node started.
    let last = *frames.last().unwrap() as f64;
    assert!(
        last <= 20.0 * elapsed + 2.0,
        "frame {last} after {elapsed:.2} s"
    );
    for m in &msgs {
        let s = &m["header"]["stamp"];
        let t = s["sec"].as_f64().unwrap() + s["nanosec"].as_f64().unwrap() * 1e-9;
        let f = m["frame"].as_f64().unwrap();
        assert!((t - f / 20.0).abs() < 1e-6, "frame {f} stamped {t}");
        assert_eq!(
            m["fallen"], false,
            "holding the standing pose must not fall"
        );
    }
}
