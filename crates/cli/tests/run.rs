//! `bibo run` end to end: the whole graph as processes on a generated living room, in
//! lockstep. The sit regression meets the paper's sit criterion within a frame budget; killed
//! nodes are restarted and the run still ends with a clear status; Ctrl-C leaves a bag that
//! `bibo bag info` and Python's rosbags read; bad input fails at once with one clear line.

mod common;
use bibo_msgs::{topics, SimFeedback};
use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// DDS domains of this file (the task's 310–349 are above ROS 2's limit of 232).
const DOMAIN_BASE: u16 = 204;
/// Frames the sit regression may take (60 s of simulated time), instruction to criterion.
const SIT_FRAME_BUDGET: u64 = 1200;
/// Frames of the two runs that must agree: walking, and turning at the sofa.
const REPEAT_FRAMES: u64 = 300;

/// The default scene (seed 0, first living room) generated into `dir`, and its sofa task.
fn living_room(dir: &Path) -> (PathBuf, String) {
    let (scene, task) = sofa_task(dir);
    (scene, task["id"].as_str().unwrap().to_string())
}

/// The default scene generated into `dir`, and the JSON of its task of sitting on a sofa.
fn sofa_task(dir: &Path) -> (PathBuf, Value) {
    let out = run(
        {
            let mut c = bibo(0);
            c.args([
                "scene",
                "gen",
                "--count",
                "1",
                "--living-room-share",
                "1",
                "--out",
            ])
            .arg(dir);
            c
        },
        Duration::from_secs(60),
    );
    assert!(out.status.success(), "{}", text(&out));
    let scene = dir.join("livingroom_0000");
    let tasks: Value =
        serde_json::from_str(&std::fs::read_to_string(scene.join("tasks.json")).unwrap()).unwrap();
    let sit = tasks["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| {
            let step = &t["mission"][0][0];
            step["type"] == "sit" && step["object"].as_str().unwrap().starts_with("sofa")
        })
        .expect("the default living room has a sofa to sit on")
        .clone();
    (scene, sit)
}

fn run_cmd(d: u16, scene: &Path, out: &Path) -> Command {
    let mut c = bibo(d);
    c.args(["run", "--scene"])
        .arg(scene)
        .arg("--task")
        .arg(scene.join("tasks.json"))
        .arg("--out")
        .arg(out);
    c
}

fn summary(out: &Path) -> Value {
    let path = out.join("summary.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// The pid in a launcher line "[launch] started NAME (pid N, start #k)".
fn pid_in(line: &str) -> u32 {
    let after = line.split("(pid ").nth(1).unwrap();
    after.split(',').next().unwrap().parse().unwrap()
}

fn node_starts(s: &Value, name: &str) -> u64 {
    s["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|n| n["name"] == name)
        .unwrap_or_else(|| panic!("no node {name} in {s}"))["starts"]
        .as_u64()
        .unwrap()
}

#[test]
fn a_task_naming_an_object_the_scene_lacks_fails_at_once_with_the_planners_reason() {
    let d = domain(DOMAIN_BASE);
    let dir = temp("missing_object");
    let (scene, _) = living_room(&dir);
    let task = dir.join("piano.json");
    std::fs::write(
        &task,
        r#"{"scene": "livingroom_0000", "tasks": [
            {"id": "play", "prompt": "sit at the piano", "mission": [[{"object": "piano1", "type": "sit"}]]}]}"#,
    )
    .unwrap();
    let out_dir = dir.join("run");
    let mut c = bibo(d);
    c.args(["run", "--scene"])
        .arg(&scene)
        .arg("--task")
        .arg(&task)
        .arg("--out")
        .arg(&out_dir)
        .arg("play");
    let started = Instant::now();
    let out = run(c, Duration::from_secs(120));
    let s = summary(&out_dir);
    assert_eq!(s["ending"], "failed", "{s:#}\n{}", text(&out));
    let reason = s["reason"].as_str().unwrap();
    assert!(
        reason.contains("gt_planner") && reason.contains("piano1"),
        "{reason}"
    );
    // Ended by the planner's verdict, not by the stall watch (60 s) or the time limit.
    assert!(
        started.elapsed() < Duration::from_secs(50),
        "took {:?}",
        started.elapsed()
    );
}

#[test]
fn bad_input_fails_at_once_with_one_clear_line() {
    let dir = temp("bad_input");
    let (scene, _) = living_room(&dir);
    let scene = scene.to_str().unwrap().to_string();
    let tasks = format!("{scene}/tasks.json");
    let cases: [(Vec<&str>, &str); 5] = [
        (vec!["run"], "give an instruction"),
        (vec!["run", "   "], "the instruction is empty"),
        (
            vec!["run", "--scene", "/no/such/scene", "have a rest"],
            "/no/such/scene",
        ),
        (
            vec!["run", "--scene", &scene, "--task", &tasks, "no-such-task"],
            "no task has the id or prompt \"no-such-task\"",
        ),
        (
            vec!["run", "--time-limit=-3", "have a rest"],
            "--time-limit",
        ),
    ];
    for (args, needle) in cases {
        let mut c = bibo(0);
        c.args(&args);
        let out = run(c, Duration::from_secs(30));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {}", text(&out));
        assert!(
            err.contains(needle) && err.starts_with("bibo: error:"),
            "{args:?} gave {err}"
        );
    }
}

#[test]
fn sit_on_the_sofa_in_lockstep_meets_the_sit_criterion_within_the_frame_budget() {
    let d = domain(DOMAIN_BASE);
    let dir = temp("sit");
    let (scene, sit) = living_room(&dir);
    let out_dir = dir.join("run");
    let mut c = run_cmd(d, &scene, &out_dir);
    c.arg(&sit)
        .args(["--max-frames", &(SIT_FRAME_BUDGET + 200).to_string()]);
    let out = run(c, Duration::from_secs(900));
    let s = summary(&out_dir);
    assert_eq!(out.status.code(), Some(0), "{s:#}\n{}", text(&out));
    assert_eq!(s["ending"], "done", "{s:#}");
    assert_eq!(s["task"]["success"], true, "{s:#}");
    let at = s["task"]["success_frame"].as_u64().unwrap();
    let from = s["frames"].as_u64().unwrap() - s["episode_frames"].as_u64().unwrap();
    assert!(
        at - from <= SIT_FRAME_BUDGET,
        "sat at frame {at}, {} frames after the instruction",
        at - from
    );
    eprintln!(
        "sit criterion met {} frames after the instruction",
        at - from
    );
}

#[test]
fn two_lockstep_runs_from_one_seed_execute_the_same_frames() {
    let dir = temp("repeat");
    let (scene, sit) = living_room(&dir);
    let frames = |n: usize| {
        let out_dir = dir.join(format!("run{n}"));
        let mut c = run_cmd(domain(DOMAIN_BASE), &scene, &out_dir);
        c.arg(&sit)
            .args(["--max-frames", &REPEAT_FRAMES.to_string()]);
        let out = run(c, Duration::from_secs(600));
        let s = summary(&out_dir);
        let reason = s["reason"].as_str().unwrap();
        assert!(
            reason.starts_with("frame limit of"),
            "{s:#}\n{}",
            text(&out)
        );
        bag_messages::<SimFeedback>(&out_dir.join("bag"), topics::FEEDBACK.name)
    };
    let (a, b) = (frames(0), frames(1));
    let executed = |fb: &[SimFeedback]| -> Vec<(u32, Vec<f32>)> {
        let mut v: Vec<_> = fb
            .iter()
            .map(|f| (f.frame, f.joint_positions.clone()))
            .collect();
        // A frame re-sent to a late reader is the same message twice.
        v.dedup();
        v
    };
    let (a, b) = (executed(&a), executed(&b));
    // The monitor stops each run at the limit, one or two frames later or earlier.
    let n = REPEAT_FRAMES as usize - 2;
    assert!(
        a.len() >= n && b.len() >= n,
        "{} and {} frames",
        a.len(),
        b.len()
    );
    for (fa, fb) in a.iter().zip(&b).take(n) {
        assert_eq!(fa.0, fb.0, "frame numbers");
        let worst =
            fa.1.iter()
                .zip(&fb.1)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f32::max);
        assert!(worst == 0.0, "frame {}: the runs differ by {worst} m", fa.0);
    }
}

#[test]
fn killed_state_machine_and_executor_are_restarted_and_the_run_ends_with_a_clear_status() {
    let d = domain(DOMAIN_BASE);
    let dir = temp("faults");
    let (scene, sit) = living_room(&dir);
    let out_dir = dir.join("run");
    let limit = 300;
    let mut c = run_cmd(d, &scene, &out_dir);
    c.arg(&sit).args(["--time-limit", &limit.to_string()]);
    let started = Instant::now();
    let mut p = Proc::spawn(c);
    p.wait_for("[run] action", Duration::from_secs(120));
    // Mid-episode: once frames flow after the instruction.
    p.wait_for("navigating", Duration::from_secs(120));
    for node in ["state_machine", "executor"] {
        let line = p.wait_for(&format!("started {node} (pid"), Duration::from_secs(1));
        signal(pid_in(&line), libc::SIGKILL);
        p.wait_for(&format!("respawning {node}"), Duration::from_secs(30));
        std::thread::sleep(Duration::from_secs(3));
    }
    // Never a hang: the run ends by itself within its time limit and the stop grace.
    let bound = Duration::from_secs(limit + 30);
    while p.child.try_wait().unwrap().is_none() {
        assert!(
            started.elapsed() < bound,
            "bibo run still running after {bound:?}"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let s = summary(&out_dir);
    assert!(
        s["ending"] == "done" || s["ending"] == "failed",
        "the run should end by its own verdict: {s:#}"
    );
    assert!(!s["reason"].as_str().unwrap().is_empty());
    assert_eq!(node_starts(&s, "state_machine"), 2, "{s:#}");
    assert_eq!(node_starts(&s, "executor"), 2, "{s:#}");
    eprintln!("after two kills: {} ({})", s["ending"], s["reason"]);
}

#[test]
fn ctrl_c_during_a_run_leaves_a_bag_that_bibo_and_rosbags_read() {
    let d = domain(DOMAIN_BASE);
    let dir = temp("ctrl_c");
    let (scene, sit) = living_room(&dir);
    let out_dir = dir.join("run");
    let mut c = run_cmd(d, &scene, &out_dir);
    c.arg(&sit).arg("--realtime");
    let mut p = Proc::spawn(c);
    p.wait_for("[run] action", Duration::from_secs(120));
    // Mid-episode, soon: the episode must not be over by itself first.
    std::thread::sleep(Duration::from_millis(500));
    let status = p.interrupt(Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{}", p.seen.join("\n"));
    let s = summary(&out_dir);
    assert_eq!(s["ending"], "interrupted");

    let bag = out_dir.join("bag");
    let mut info = bibo(d);
    info.args(["bag", "info"]).arg(&bag);
    let info = run(info, Duration::from_secs(30));
    assert!(info.status.success(), "{}", text(&info));
    let described = String::from_utf8_lossy(&info.stdout);
    for topic in ["/action_command", "/feedback", "/instruction", "/scene"] {
        assert!(described.contains(topic), "{topic} missing:\n{described}");
    }
    let script =
        "import sys\nfrom collections import Counter\nfrom rosbags.rosbag2 import Reader\n\
        with Reader(sys.argv[1]) as r:\n    c = Counter(x.topic for x, _, _ in r.messages())\n\
        print(c['/feedback'], c['/action_command'], c['/instruction'])\n";
    let py = Command::new(python())
        .arg("-c")
        .arg(script)
        .arg(&bag)
        .output()
        .unwrap();
    assert!(py.status.success(), "{}", text(&py));
    let counts: Vec<u64> = String::from_utf8_lossy(&py.stdout)
        .split_whitespace()
        .map(|n| n.parse().unwrap())
        .collect();
    assert!(counts[0] > 20, "feedback frames read back: {counts:?}");
    assert_eq!(&counts[1..], [1, 1], "one action and one instruction");
}

#[test]
fn live_mode_takes_instructions_from_rclpy_and_bibo_topic_pub() {
    let d = domain(DOMAIN_BASE);
    let dir = temp("live");
    let (scene, sit) = sofa_task(&dir);
    let out_dir = dir.join("run");
    let mut c = run_cmd(d, &scene, &out_dir);
    c.args(["--live", "--realtime"]);
    let mut p = Proc::spawn(c);
    p.wait_for("started gt_planner", Duration::from_secs(60));
    // rclpy names the task by its prompt; the planner's action names the sofa.
    let sofa = sit["mission"][0][0]["object"].as_str().unwrap();
    let prompt = sit["prompt"].as_str().unwrap();
    let user = run(
        {
            let mut u = python_cmd(d, "rclpy_live_user.py");
            u.args([prompt, sofa, "90"]);
            u
        },
        Duration::from_secs(120),
    );
    assert!(
        user.status.success(),
        "{}\n{}",
        text(&user),
        p.seen.join("\n")
    );
    p.wait_for(
        &format!("[run] action 0.0-sit-{sofa}"),
        Duration::from_secs(10),
    );
    // bibo's own tool: the same task again, by its id.
    instruct(d, sit["id"].as_str().unwrap());
    p.wait_for_count("[run] action", 2, Duration::from_secs(30));
    let status = p.interrupt(Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{}", p.seen.join("\n"));
    let s = summary(&out_dir);
    assert_eq!(s["ending"], "interrupted", "live runs end on Ctrl-C: {s:#}");
    // Regression (#30 point 13): instructed only by other clients, the summary said "0.0 s
    // since the instruction; real-time factor 0.00".
    assert!(
        p.seen.iter().any(|l| l.contains("[run] instruction heard")),
        "{}",
        p.seen.join("\n")
    );
    let since = s["episode_wall_s"].as_f64().unwrap();
    assert!(since > 1.0, "episode_wall_s {since}: {s:#}");
    assert!(s["episode_frames"].as_u64().unwrap() > 0, "{s:#}");
    assert!(s["real_time_factor"].as_f64().unwrap() > 0.0, "{s:#}");
}

/// #30 point 12: `bibo run` started outside the repository found neither its launch file nor
/// its configs, and a `--task` file given without `--scene` ran in the default living room.
/// Now the share directory is found through the binary's tree, the nodes run in it, and the
/// task file's own scene (its directory) is the run's.
#[test]
fn regression_run_outside_the_repository_finds_its_files_and_the_task_files_own_scene() {
    let d = domain(DOMAIN_BASE);
    let cwd = temp("elsewhere");
    // A scene that is not the default living room: another seed, no living rooms.
    let mut g = bibo(0);
    g.current_dir(&cwd).args([
        "scene",
        "gen",
        "--count",
        "1",
        "--seed",
        "3",
        "--living-room-share",
        "0",
        "--out",
        "scenes",
    ]);
    let out = run(g, Duration::from_secs(60));
    assert!(out.status.success(), "{}", text(&out));
    let name = std::fs::read_dir(cwd.join("scenes"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .find(|n| cwd.join("scenes").join(n).join("scene.json").exists())
        .unwrap();
    assert!(!name.starts_with("livingroom"), "{name}");
    let tasks_rel = format!("scenes/{name}/tasks.json");
    let tasks: Value =
        serde_json::from_str(&std::fs::read_to_string(cwd.join(&tasks_rel)).unwrap()).unwrap();
    let id = tasks["tasks"][0]["id"].as_str().unwrap().to_string();

    let mut c = bibo(d);
    c.current_dir(&cwd).env_remove("BIBO_HOME").args([
        "run",
        "--task",
        &tasks_rel,
        &id,
        "--out",
        "run",
        "--no-record",
        "--max-frames",
        "20",
        "--time-limit",
        "180",
    ]);
    let out = run(c, Duration::from_secs(240));
    let all = text(&out);
    assert!(
        all.contains(&format!(
            "share directory {} (from the binary's tree)",
            root().display()
        )),
        "{all}"
    );
    assert!(
        all.contains(&format!("bibo run: scene scenes/{name},")),
        "{all}"
    );
    let s = summary(&cwd.join("run"));
    assert_eq!(s["scene"], format!("scenes/{name}"), "{s:#}");
    // The graph came up from the share directory's files: the planner read its params and
    // the task, the simulator its scene, the executor its model; no node died.
    assert!(!s["actions"].as_array().unwrap().is_empty(), "{s:#}\n{all}");
    assert!(s["frames"].as_u64().unwrap() >= 20, "{s:#}\n{all}");
    for n in s["nodes"].as_array().unwrap() {
        assert_eq!(n["starts"], 1, "{n}\n{all}");
    }
}

/// #30 point 4: a VLM that accepts and never answers gave no planner failure: 5 attempts of
/// 120 s outlived the 600 s limit, the terminal showed nothing (retries only in nodes.log)
/// and the run ended "time limit". Now the planning budget is cut to fit the time limit
/// (with a note), every retried attempt is shown, and the run ends as a planner failure.
#[test]
fn regression_a_vlm_that_never_answers_fails_the_planner_within_the_time_limit_with_retries_shown()
{
    let d = domain(DOMAIN_BASE);
    let dir = temp("hung_vlm");
    let (scene, _) = living_room(&dir);
    let server = HangServer::start();
    let out_dir = dir.join("run");
    let limit = 45;
    let mut c = bibo(d);
    c.args(["run", "--scene"])
        .arg(&scene)
        .args(["--vlm-url", &server.url(), "--vlm-model", "hangs"])
        .args(["--time-limit", &limit.to_string(), "--no-record", "--out"])
        .arg(&out_dir)
        .args([
            "--param",
            "compiler:vlm.request_timeout_s=4",
            "--param",
            "compiler:vlm.backoff_initial_s=0.2",
            "have a rest",
        ])
        .env_remove("OPENAI_API_KEY");
    let started = Instant::now();
    let out = run(c, Duration::from_secs(limit + 60));
    let took = started.elapsed();
    let all = text(&out);
    assert!(
        all.contains("the VLM planning budget of 240 s")
            && all.contains(&format!("using {} s", limit - 30)),
        "{all}"
    );
    assert!(
        all.contains("[run] compiler: VLM attempt 1 of 5 failed: timed out")
            && all.contains("[run] compiler: VLM attempt 2 of 5 failed: timed out"),
        "{all}"
    );
    let s = summary(&out_dir);
    assert_eq!(s["ending"], "failed", "{s:#}\n{all}");
    let reason = s["reason"].as_str().unwrap();
    assert!(reason.contains("planning budget of 15 s"), "{reason}");
    assert!(server.accepted() >= 2);
    assert!(took < Duration::from_secs(limit), "took {took:?}");
}

/// Whether a process is still running (a zombie waiting to be reaped is not).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| s.rsplit(')').next().map(|r| r.trim_start().to_string()))
        .is_some_and(|r| !r.starts_with('Z') && !r.starts_with('X'))
}

/// #30 point 2: a SIGKILLed `bibo run` left its nodes running on the domain, the next run
/// on it failed at frame 2 ("the humanoid fell"), and the bag had no metadata.yaml. Now the
/// nodes die with their launcher, the bag reads back with a note, the next run on the same
/// domain runs, and a run that finds another graph on its domain refuses with a clear line.
#[test]
fn regression_a_killed_bibo_run_takes_its_nodes_along_and_leaves_a_readable_bag() {
    let d = domain(DOMAIN_BASE);
    let dir = temp("killed_run");
    let (scene, sit) = living_room(&dir);
    let first = dir.join("run1");
    let mut c = run_cmd(d, &scene, &first);
    c.arg(&sit);
    let mut p = Proc::spawn(c);
    p.wait_for("[run] action", Duration::from_secs(120));
    p.wait_for("navigating", Duration::from_secs(120));
    // Past a checkpoint of the bag.
    std::thread::sleep(Duration::from_secs(2));
    p.drain(Duration::from_millis(200));
    let pids: Vec<u32> = p
        .seen
        .iter()
        .filter(|l| l.contains("[launch] started "))
        .map(|l| pid_in(l))
        .collect();
    assert!(pids.len() >= 6, "{}", p.seen.join("\n"));
    signal(p.child.id(), libc::SIGKILL);
    p.child.wait().unwrap();
    let killed = Instant::now();
    while pids.iter().any(|&pid| alive(pid)) {
        let left: Vec<u32> = pids.iter().copied().filter(|&pid| alive(pid)).collect();
        assert!(
            killed.elapsed() < Duration::from_secs(8),
            "nodes still running 8 s after their bibo run was killed: {left:?}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    eprintln!("every node gone {:?} after the kill", killed.elapsed());

    let mut info = bibo(d);
    info.args(["bag", "info"]).arg(first.join("bag"));
    let info = run(info, Duration::from_secs(30));
    let described = text(&info);
    assert!(info.status.success(), "{described}");
    assert!(
        described.contains("Note:") && described.contains("/feedback"),
        "{described}"
    );

    // The next run on the same domain finds it free and runs.
    let second = dir.join("run2");
    let mut c = run_cmd(d, &scene, &second);
    c.arg(&sit)
        .args(["--max-frames", "60", "--no-record", "--time-limit", "180"]);
    let out = run(c, Duration::from_secs(240));
    let s = summary(&second);
    assert!(
        s["reason"].as_str().unwrap().starts_with("frame limit of"),
        "{s:#}\n{}",
        text(&out)
    );

    // A graph this run did not start (here a relay node on /agent_status) is refused.
    let mut relay = bibo(d);
    relay.args(["node", "relay"]);
    let mut relay = Proc::spawn(relay);
    relay.wait_for("ready", Duration::from_secs(30));
    let mut c = run_cmd(d, &scene, &dir.join("run3"));
    c.arg(&sit).arg("--no-record");
    let out = run(c, Duration::from_secs(60));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(
        err.contains(&format!("ROS_DOMAIN_ID {d} already has a graph"))
            && err.contains("/agent_status (1)"),
        "{err}"
    );
    let _ = relay.interrupt(Duration::from_secs(10));
}

/// #30 point 3: a real `/motion/reference` chunk scaled by 1e6 (finite) was accepted in a
/// live run, the pelvis went to ~1e9 m, the lockstep simulator froze and every later
/// instruction failed "the humanoid fell". Now the simulator refuses it, naming the topic
/// and the field (shown on the run's terminal), and goes on with the humanoid in the room.
#[test]
fn regression_an_absurd_motion_chunk_is_refused_and_the_live_run_goes_on() {
    let d = domain(DOMAIN_BASE);
    let dir = temp("absurd_chunk");
    let (scene, sit) = sofa_task(&dir);
    let mut c = run_cmd(d, &scene, &dir.join("run"));
    c.args(["--live", "--no-record"]);
    let mut p = Proc::spawn(c);
    p.wait_for("started gt_planner", Duration::from_secs(60));
    p.wait_for("[run] frame 0", Duration::from_secs(60));
    // The planner may match /instruction after the monitor did: say it again until heard.
    for _ in 0..4 {
        instruct(d, sit["id"].as_str().unwrap());
        p.drain(Duration::from_secs(15));
        if p.seen.iter().any(|l| l.contains("[run] action")) {
            break;
        }
    }
    p.wait_for("[run] action", Duration::from_secs(1));
    // A real chunk of the episode (not an executor's empty answer), scaled by 1e6. The
    // executor answers every frame and generates about every 30 frames, so 12 messages
    // could all be empty answers (it happened with the cores busy); 80 span two
    // generations.
    let mut chunks = echo(d, "/motion/reference", 80);
    let mut chunk: Option<Value> = None;
    for n in 1..=80 {
        let line = chunks.wait_for_count("out: ", n, Duration::from_secs(60))[n - 1].clone();
        let v: Value = serde_json::from_str(line.strip_prefix("out: ").unwrap()).unwrap();
        if v["positions"].as_array().is_some_and(|p| !p.is_empty()) {
            chunk = Some(v);
            break;
        }
    }
    let mut chunk = chunk.expect("a chunk with frames");
    for x in chunk["positions"].as_array_mut().unwrap() {
        *x = Value::from(x.as_f64().unwrap() * 1e6);
    }
    let mut publish = bibo(d);
    publish
        .args([
            "topic",
            "pub",
            "/motion/reference",
            "bibo_msgs/msg/MotionChunk",
        ])
        .arg(chunk.to_string())
        .args(["--wait-matched", "10"]);
    let out = run(publish, Duration::from_secs(60));
    assert!(out.status.success(), "{}", text(&out));
    let line = p.wait_for(
        "[run] sim_bridge: rejected /motion/reference chunk",
        Duration::from_secs(30),
    );
    assert!(
        line.contains("positions (frame 0, joint ") && line.contains("outside the scene"),
        "{line}"
    );
    // The simulator goes on, the humanoid in the room.
    let mut fb = echo(d, "/feedback", 40);
    let lines = fb.wait_for_count("out: ", 40, Duration::from_secs(120));
    let frames: Vec<(u64, [f64; 3])> = lines
        .iter()
        .map(|l| {
            let v: Value = serde_json::from_str(l.strip_prefix("out: ").unwrap()).unwrap();
            let at = &v["root_pose"]["position"];
            let xyz = ["x", "y", "z"].map(|k| at[k].as_f64().unwrap());
            (v["frame"].as_u64().unwrap(), xyz)
        })
        .collect();
    assert!(
        frames.last().unwrap().0 >= frames[0].0 + 30,
        "frames: {:?}",
        frames.iter().map(|f| f.0).collect::<Vec<_>>()
    );
    for (frame, xyz) in &frames {
        assert!(
            xyz[0].abs() < 20.0 && xyz[1].abs() < 20.0 && xyz[2] < 3.0,
            "frame {frame}: pelvis at {xyz:?}"
        );
    }
    let status = p.interrupt(Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{}", p.seen.join("\n"));
}

/// #30 point 1: with the default offline planner a killed state machine was restarted but
/// never given its action again, and the run idled until its time limit (the ground-truth
/// planner re-sends it). Now the compiler sends the actions a restarted state machine no
/// longer lists, and the run ends by its own verdict.
#[test]
fn regression_a_killed_state_machine_gets_the_offline_planners_action_again() {
    let d = domain(DOMAIN_BASE);
    let dir = temp("killed_sm_offline");
    let (scene, _) = living_room(&dir);
    let out_dir = dir.join("run");
    let limit = 300;
    let mut c = bibo(d);
    c.args(["run", "--scene"])
        .arg(&scene)
        .args(["--no-record", "--time-limit", &limit.to_string(), "--out"])
        .arg(&out_dir)
        .arg("have a rest");
    let mut p = Proc::spawn(c);
    p.wait_for("[run] action", Duration::from_secs(120));
    p.wait_for("navigating", Duration::from_secs(120));
    let line = p.wait_for("started state_machine (pid", Duration::from_secs(1));
    signal(pid_in(&line), libc::SIGKILL);
    let killed = Instant::now();
    p.wait_for("respawning state_machine", Duration::from_secs(30));
    p.wait_for(
        "[run] compiler: the state machine lost action(s)",
        Duration::from_secs(60),
    );
    let resent = killed.elapsed();
    let bound = Duration::from_secs(limit + 30);
    while p.child.try_wait().unwrap().is_none() {
        assert!(
            killed.elapsed() < bound,
            "bibo run still running {bound:?} after the kill"
        );
        std::thread::sleep(Duration::from_millis(200));
    }
    let ended = killed.elapsed();
    p.drain(Duration::from_millis(200));
    let s = summary(&out_dir);
    // #30's fault matrix: over within 60 s of the kill.
    assert!(
        ended < Duration::from_secs(60),
        "ended {ended:?} after the kill: {s:#}"
    );
    assert!(
        s["ending"] == "done" || s["ending"] == "failed",
        "the run should end by its own verdict, not its time limit: {s:#}\n{}",
        p.seen.join("\n")
    );
    assert_eq!(node_starts(&s, "state_machine"), 2, "{s:#}");
    eprintln!(
        "action sent again {resent:?} after the kill; run ended {ended:?} after it: {} ({})",
        s["ending"], s["reason"]
    );
}
