//! The `compiler` node over real DDS on loopback (domains 120–129): a std_msgs/String on
//! /instruction (published with `bibo topic pub`) yields the offline planner's action
//! commands for a generated scene; the state machine's status (played by this test) drives
//! the next step; bad instructions end in a failed status and send nothing.

mod common;

use std::time::{Duration, Instant};

use bibo_core::labels::DirectionLabel;
use bibo_msgs::{topics, ActionCommand, ActionStatus, AgentStatus};
use bibo_runtime::BiboNode;
use bibo_scene::{generate_scenes, GenOptions};
use common::{bibo, domain, instruct, Proc};

/// Domain ids 120–129: the 280–289 the task gave are above DDS's limit of 232.
const BASE: u16 = 120;

/// A generated living room with its directory; the tests' scene.
fn scene_dir(tag: &str) -> (std::path::PathBuf, bibo_core::scene::Scene) {
    let out = std::env::temp_dir().join(format!("bibo_compiler_{tag}_{}", std::process::id()));
    let scenes = generate_scenes(
        &GenOptions {
            count: 1,
            seed: 3,
            living_room_share: 1.0,
        },
        &out,
    )
    .unwrap();
    let scene = bibo_scene::load_scene(&scenes[0].dir).unwrap();
    (scenes[0].dir.clone(), scene)
}

fn start_compiler(domain: u16, dir: &std::path::Path, output: &std::path::Path) -> Proc {
    let mut c = bibo(domain);
    c.args([
        "node",
        "compiler",
        "--ros-args",
        "--params-file",
        "config/compiler.yaml",
        "-p",
        &format!("scene_dir:={}", dir.display()),
        "-p",
        &format!("output_dir:={}", output.display()),
    ]);
    let mut p = Proc::spawn(c);
    p.wait_for("ready, backend offline", Duration::from_secs(30));
    p
}

/// This test's own DDS participant on `domain`.
fn script_node(domain: u16) -> BiboNode {
    common::test_node("script", domain)
}

#[test]
fn instruction_yields_the_offline_plan_and_done_status_stops_it() {
    let d = domain(BASE);
    let (dir, scene) = scene_dir("plan");
    let sofa = scene
        .objects
        .iter()
        .find(|o| o.category == "sofa")
        .expect("a generated living room has a sofa")
        .name
        .clone();
    let output = std::env::temp_dir().join(format!("bibo_compiler_steps_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&output);
    let mut compiler = start_compiler(d, &dir, &output);

    let mut me = script_node(d);
    let commands = me
        .subscription::<ActionCommand>(&topics::ACTION_COMMAND)
        .unwrap();
    let status_pub = me.publisher::<AgentStatus>(&topics::AGENT_STATUS).unwrap();

    // Publish until a start arrives (discovery of our subscriber can lag the first publish).
    let instruction = format!("Take a seat on {sofa}");
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut start: Option<ActionCommand> = None;
    while start.is_none() && Instant::now() < deadline {
        instruct(d, &instruction);
        let until = Instant::now() + Duration::from_secs(3);
        while Instant::now() < until {
            while let Some((c, _)) = commands.take().unwrap() {
                if c.op == ActionCommand::OP_START {
                    start = Some(c);
                }
            }
            std::thread::sleep(Duration::from_millis(50));
        }
    }
    let start = start.unwrap_or_else(|| {
        panic!(
            "no action command; compiler saw:\n{}",
            compiler.seen.join("\n")
        )
    });
    assert_eq!(start.target_object, sofa);
    assert_eq!(start.anchor_object, sofa);
    assert_eq!(start.interaction_type, ActionCommand::TYPE_CONTACT);
    assert_eq!(start.caption, "A person sits down on the sofa.");
    let joints: Vec<u8> = start.joint_targets.iter().map(|t| t.joint).collect();
    assert_eq!(joints, vec![bibo_core::skeleton::Joint::Pelvis as u8]);
    assert!(start.has_location && start.has_facing);
    // A direction label on the sofa's front side (1 front, 2 front-left, 8 front-right: the
    // offline planner's order for seats), 0.4 m beyond its footprint.
    let o = scene.object(&sofa).unwrap();
    let (x, y) = (start.location.x as f32, start.location.y as f32);
    let label = [1u8, 2, 8]
        .into_iter()
        .filter_map(DirectionLabel::new)
        .find(|l| {
            let p = l.stand_point([o.size[0], o.size[1]]);
            (p[0] - x).abs() < 1e-3 && (p[1] - y).abs() < 1e-3
        });
    assert!(label.is_some(), "{:?}", start.location);
    // Facing the way the sofa faces (its +X) to sit down.
    let (fx, fy) = (start.facing.x as f32, start.facing.y as f32);
    assert!(
        (fx - 1.0).abs() < 1e-3 && fy.abs() < 1e-3,
        "{:?}",
        start.facing
    );

    // The state machine reports it done: the compiler stops it and is finished.
    let done = AgentStatus {
        frame: 300,
        state: AgentStatus::STATE_INTERACTING,
        actions: vec![ActionStatus {
            id: start.id.clone(),
            caption: start.caption.clone(),
            status: ActionStatus::DONE,
            elapsed_frames: 120,
            elapsed_s: 6.0,
            reason: String::new(),
        }],
        ..Default::default()
    };
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut stopped = false;
    while !stopped && Instant::now() < deadline {
        status_pub.publish(done.clone()).unwrap();
        std::thread::sleep(Duration::from_millis(200));
        while let Some((c, _)) = commands.take().unwrap() {
            stopped |= c.op == ActionCommand::OP_STOP && c.id == start.id;
        }
    }
    assert!(
        stopped,
        "no stop; compiler saw:\n{}",
        compiler.seen.join("\n")
    );
    compiler.wait_for(
        &format!("compiler: done: {instruction}"),
        Duration::from_secs(10),
    );
    // The planning steps were saved.
    let steps: Vec<_> = std::fs::read_dir(&output).unwrap().flatten().collect();
    assert!(steps.len() >= 2, "{steps:?}");
    let plan = std::fs::read_to_string(
        steps
            .iter()
            .map(|e| e.path())
            .find(|p| p.to_string_lossy().contains("instruction"))
            .unwrap()
            .join("plan.json"),
    )
    .unwrap();
    assert!(
        plan.contains("\"direction\"") && plan.contains(&sofa),
        "{plan}"
    );
}

#[test]
fn bad_instructions_fail_with_a_reason_and_send_nothing() {
    let d = domain(BASE);
    let (dir, _scene) = scene_dir("bad");
    let output = std::env::temp_dir().join(format!("bibo_compiler_bad_{}", std::process::id()));
    let mut compiler = start_compiler(d, &dir, &output);
    let mut me = script_node(d);
    let commands = me
        .subscription::<ActionCommand>(&topics::ACTION_COMMAND)
        .unwrap();
    let statuses = me
        .subscription::<AgentStatus>(&topics::AGENT_STATUS)
        .unwrap();
    let huge = "a".repeat(11_000);
    let cases = [
        ("", "empty instruction"),
        (huge.as_str(), "over the 10000-byte limit"),
        ("Please qwerty the zxcvb", "no action I know of"),
        ("Sit on fridge1", "`fridge1`"),
    ];
    for (text, reason) in cases {
        instruct(d, text);
        let line = compiler.wait_for(reason, Duration::from_secs(20));
        assert!(line.contains("compiler: failed"), "{line}");
    }
    // Regression (#30 point 8): an instruction's control characters (YAML \e is ESC)
    // reached the status text and the log raw.
    instruct(d, r"Please qwerty\e[2J the zxcvb");
    let line = compiler.wait_for(r"qwerty\u{1b}[2j the zxcvb", Duration::from_secs(20));
    assert!(
        line.contains("compiler: failed") && !line.contains("qwerty\u{1b}"),
        "{line:?}"
    );
    // The failed statuses reached /agent_status; no command was sent at all.
    let deadline = Instant::now() + Duration::from_secs(3);
    let mut failed = 0;
    while Instant::now() < deadline {
        while let Some((s, _)) = statuses.take().unwrap() {
            if s.header.frame_id == "compiler" && s.state == AgentStatus::STATE_FAILED {
                failed += 1;
            }
        }
        if let Some((c, _)) = commands.take().unwrap() {
            panic!("a bad instruction sent {c:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // Our subscriber may have joined after the first failures: at least the last arrived.
    assert!(failed >= 1, "no failed status on /agent_status");
}

/// #30 point 4: the compiler ignored SIGTERM while a VLM request was in flight (it checks the
/// flag between planning steps only). Now it exits within 2 s of SIGTERM.
#[test]
fn regression_the_compiler_exits_on_sigterm_with_a_vlm_request_in_flight() {
    let d = domain(BASE);
    let (dir, _) = scene_dir("sigterm");
    let server = common::HangServer::start();
    let mut c = bibo(d);
    c.args([
        "node",
        "compiler",
        "--ros-args",
        "--params-file",
        "config/compiler.yaml",
        "-p",
        &format!("scene_dir:={}", dir.display()),
        "-p",
        "backend:=vlm",
        "-p",
        &format!("vlm_url:={}", server.url()),
        "-p",
        "vlm_model:=hangs",
    ])
    .env_remove("OPENAI_API_KEY");
    let mut compiler = Proc::spawn(c);
    compiler.wait_for("ready, backend vlm", Duration::from_secs(30));
    let deadline = Instant::now() + Duration::from_secs(30);
    while server.accepted() == 0 {
        assert!(
            Instant::now() < deadline,
            "the compiler never asked the VLM"
        );
        common::instruct(d, "have a rest");
    }
    std::thread::sleep(Duration::from_millis(300));
    common::signal(compiler.child.id(), libc::SIGTERM);
    let t = Instant::now();
    while compiler.child.try_wait().unwrap().is_none() {
        assert!(
            t.elapsed() < Duration::from_secs(2),
            "the compiler still runs {:?} after SIGTERM",
            t.elapsed()
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}
