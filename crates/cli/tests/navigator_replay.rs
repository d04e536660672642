//! Bag replay of the navigator as the state machine drives with it: `bags/navigator_sit` holds
//! the inputs (`/action_command`, `/feedback`) and outputs (`/executor_command`) of the real
//! `state_machine` node during a `bibo run` of "sit on the sofa" in the default living room.
//! Fed to a fresh state machine planning with the real navigator on the same (regenerated)
//! scene, the inputs give back the recorded executor commands exactly: every waypoint the
//! navigator chose, every turn and the hand-over to sitting.
//!
//! Re-record (after a deliberate change of the navigator or state machine) with
//! `scripts/record-replay-bags.sh navigator_replay`: it runs `bibo run --task` and keeps
//! those three topics of the run's bag.

mod common;
use bibo::bag::metadata::QosDict;
use bibo::bag::{BagReader, BagWriter};
use bibo_msgs::cdr::decode;
use bibo_msgs::{topics, ActionCommand, AgentStatus, ExecutorCommand, SimFeedback};
use bibo_navigator::{Navigator, NavigatorParams};
use bibo_state_machine::node::StateMachineNodeParams;
use bibo_state_machine::{AgentFeedback, StateMachine};
use common::*;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// DDS domain of this file's re-recording (the task's 310–349 are above ROS 2's 232).
const DOMAIN: u16 = 216;
const KEPT: [&str; 4] = [
    "/action_command",
    "/feedback",
    "/executor_command",
    "/agent_status",
];

fn bag_dir() -> PathBuf {
    let dir = bag_path();
    assert!(
        dir.join("metadata.yaml").exists() || std::env::var_os("BIBO_REGENERATE_BAGS").is_some(),
        "{} is missing: record it with `scripts/record-replay-bags.sh navigator_replay` (it runs the \
         shipped executor checkpoint models/executor/default.safetensors)",
        dir.display()
    );
    dir
}

fn bag_path() -> PathBuf {
    root().join("bags/navigator_sit")
}

/// The default scene, regenerated into a temp dir (seed 0, first living room).
fn scene_dir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bibo_nav_replay_{}", std::process::id()));
    let opts = bibo_scene::GenOptions {
        count: 1,
        seed: 0,
        living_room_share: 1.0,
    };
    let scenes = bibo_scene::generate_scenes(&opts, &dir).unwrap();
    scenes[0].dir.clone()
}

/// The shipped state machine and navigator parameters, as the node reads them.
fn params(scene: &Path) -> (StateMachineNodeParams, NavigatorParams) {
    let text = std::fs::read_to_string(root().join("config/state_machine.yaml")).unwrap();
    let file: serde_yaml::Value = serde_yaml::from_str(&text).unwrap();
    let mut section = file["state_machine"]["ros__parameters"].clone();
    section["scene_dir"] = scene.display().to_string().into();
    section["navigator_params"] = root()
        .join("config/navigator.yaml")
        .display()
        .to_string()
        .into();
    let node: StateMachineNodeParams = serde_yaml::from_value(section).unwrap();
    let nav = NavigatorParams::from_ros_params_file(&node.navigator_params).unwrap();
    (node, nav)
}

/// Runs `bibo run` on the sofa task and keeps the state machine's topics of its bag.
fn record(scene: &Path) {
    let tasks: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scene.join("tasks.json")).unwrap()).unwrap();
    let sit = tasks["tasks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|t| t["mission"][0][0]["type"] == "sit")
        .unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let out = scene.parent().unwrap().join("run");
    let mut c = bibo(DOMAIN);
    c.args(["run", "--scene"])
        .arg(scene)
        .arg("--task")
        .arg(scene.join("tasks.json"))
        .arg(&sit)
        .arg("--out")
        .arg(&out)
        .args(["--max-frames", "400"]);
    // The replay needs the state machine's inputs and outputs, not a successful sit: any
    // verdict (done, failed, frame limit) leaves the bag.
    let done = run(c, Duration::from_secs(900));
    assert!(
        out.join("bag/metadata.yaml").is_file(),
        "no bag from the run: {}",
        text(&done)
    );
    let source = BagReader::open(&out.join("bag")).unwrap();
    let dir = bag_dir();
    if dir.exists() {
        std::fs::remove_dir_all(&dir).unwrap();
    }
    let mut bag = BagWriter::create(&dir).unwrap();
    for name in KEPT {
        let spec = topics::find(name).unwrap();
        bag.add_topic(spec.name, spec.type_name, QosDict::from_kind(spec.qos))
            .unwrap();
    }
    for m in source.messages().unwrap() {
        if KEPT.contains(&m.topic.as_str()) {
            bag.write(&m.topic, m.log_time, &m.data).unwrap();
        }
    }
    bag.finish().unwrap();
}

/// The actions read from the bag but not yet handed to the state machine.
struct Pending {
    actions: Vec<ActionCommand>,
    /// The frame of the first status listing each action.
    taken_at: HashMap<String, u32>,
    /// Whether any action was handed over yet.
    acting: bool,
}

impl Pending {
    /// Hands over the actions due by `fb`'s frame and updates the machine on it: the
    /// executor command, once the machine has had an action.
    fn answer(
        &mut self,
        machine: &mut StateMachine<Navigator>,
        fb: &SimFeedback,
    ) -> Option<ExecutorCommand> {
        let (due, later): (Vec<_>, Vec<_>) = self
            .actions
            .drain(..)
            .partition(|a| self.taken_at.get(&a.id).is_some_and(|&f| f <= fb.frame));
        self.actions = later;
        for a in due {
            machine.handle_command(a);
            self.acting = true;
        }
        let update = machine.update(&AgentFeedback::from_msg(fb).unwrap());
        self.acting.then_some(update.command)
    }
}

#[test]
fn replaying_the_recorded_run_gives_the_recorded_executor_commands() {
    let scene = scene_dir();
    if std::env::var_os("BIBO_REGENERATE_BAGS").is_some() {
        record(&scene);
    }
    let (node, nav) = params(&scene);
    let loaded = bibo_scene::load_scene(&scene).unwrap();
    let navigator = Navigator::new(&loaded, &nav).unwrap();
    let mut machine = StateMachine::new(loaded, navigator, node.machine);
    let messages = BagReader::open(&bag_dir()).unwrap().messages().unwrap();
    // The bag's order across topics is the recorder's, not the node's: an action is handed
    // over before the first frame whose status lists it, as the node took it.
    let mut taken_at: HashMap<String, u32> = HashMap::new();
    for m in messages.iter().filter(|m| m.topic == "/agent_status") {
        let s: AgentStatus = decode(&m.data).unwrap();
        for a in s.actions {
            taken_at.entry(a.id).or_insert(s.frame);
        }
    }
    let (mut recorded, mut replayed) = (Vec::new(), Vec::new());
    let mut pending = Pending {
        actions: Vec::new(),
        taken_at,
        acting: false,
    };
    let mut walked = 0;
    let mut last_frame = None;
    // Like the node: no executor command before the first action; the frame held back is
    // answered again once it comes.
    let mut held: Option<SimFeedback> = None;
    for m in &messages {
        match m.topic.as_str() {
            "/action_command" => {
                pending.actions.push(decode(&m.data).unwrap());
                if let Some(fb) = held.take() {
                    match pending.answer(&mut machine, &fb) {
                        Some(c) => replayed.push(c),
                        None => held = Some(fb),
                    }
                }
            }
            "/agent_status" => {}
            "/feedback" => {
                let fb: SimFeedback = decode(&m.data).unwrap();
                // The simulator sends its latest frame again to each new reader; which
                // copies the node saw is unknown, so each frame is answered once here and
                // repeated commands are collapsed on both sides below.
                if last_frame.replace(fb.frame) == Some(fb.frame) {
                    continue;
                }
                match pending.answer(&mut machine, &fb) {
                    Some(c) => replayed.push(c),
                    None => held = Some(fb),
                }
            }
            "/executor_command" => {
                let c: ExecutorCommand = decode(&m.data).unwrap();
                walked += usize::from(c.caption == "A person is walking.");
                recorded.push(c);
            }
            other => panic!("unexpected topic {other}"),
        }
    }
    assert!(walked > 20, "the recording walks ({walked} walking frames)");
    let strip = |c: &ExecutorCommand| ExecutorCommand {
        header: Default::default(),
        ..c.clone()
    };
    let collapse = |commands: &[ExecutorCommand]| {
        let mut out: Vec<ExecutorCommand> = commands.iter().map(strip).collect();
        out.dedup();
        out
    };
    let (recorded, replayed) = (collapse(&recorded), collapse(&replayed));
    // The run stops the state machine before the simulator, so the last frames in the bag
    // went unanswered; every answered one is compared, in order.
    assert!(
        replayed.len() >= recorded.len() && recorded.len() > replayed.len() / 2,
        "{} feedback frames, {} recorded commands",
        replayed.len(),
        recorded.len()
    );
    for (i, (got, want)) in replayed.iter().zip(&recorded).enumerate() {
        assert_eq!(got, want, "executor command {i}");
    }
}
