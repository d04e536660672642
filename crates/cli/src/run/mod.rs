//! `bibo run`: one instruction through the whole graph. Resolves the scene, starts every node
//! of `launch_yaml/bibo.launch.yaml` as a supervised process, records every topic into a
//! rosbag2 bag, publishes the instruction, follows the episode until it is done, failed or
//! out of time, and writes a summary next to the bag.
//!
//! The nodes run as processes, not threads: a node that crashes (or is killed) cannot take
//! the recorder down with it, so the bag stays readable; the launcher restarts it as
//! `bibo launch` would; and each node's CPU time is its process's, read from `/proc`.

pub mod episode;
pub mod evaluate;
pub mod setup;
pub mod summary;

use crate::bag::record::{self, RecordOptions};
use crate::launch::supervisor::{LogSink, Supervisor};
use bibo_eval::forces::ForceLedger;
use bibo_msgs::std_msgs::String as StringMsg;
use bibo_msgs::{topics, ActionCommand, AgentStatus, RootAssist, SimFeedback};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::{BiboNode, NodeArgs, Shutdown};
use episode::{Episode, Outcome, SettleRule, StallWatch};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};
use summary::{NodeFigures, RunSummary};

/// An OpenAI-compatible endpoint for the compiler's VLM backend.
#[derive(Debug, Clone, PartialEq)]
pub struct VlmEndpoint {
    /// Base URL, e.g. `http://127.0.0.1:8000/v1`.
    pub url: String,
    /// Model name.
    pub model: String,
}

/// What `bibo run` was asked to do.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The instruction; with `task`, the task's id or prompt (optional for one-task files).
    pub instruction: Option<String>,
    /// A scene directory; default: the generated default living room.
    pub scene: Option<PathBuf>,
    /// A task file: plan with the ground-truth planner instead of the compiler.
    pub task: Option<PathBuf>,
    /// Real-time simulation (20 fps wall clock) instead of lockstep.
    pub realtime: bool,
    /// Plan with a VLM at this endpoint instead of the offline planner.
    pub vlm: Option<VlmEndpoint>,
    /// Record every topic into a bag.
    pub record: bool,
    /// Keep running after the episode and take instructions on `/instruction` until Ctrl-C.
    pub live: bool,
    /// Stop after this much wall time.
    pub time_limit: Duration,
    /// Stop after this many simulator frames.
    pub max_frames: Option<u32>,
    /// Output directory; default `runs/<UTC time>`.
    pub out: Option<PathBuf>,
    /// The graph to start; default `launch_yaml/bibo.launch.yaml` in the share directory.
    pub launch_file: Option<PathBuf>,
    /// When a finished episode counts as over.
    pub settle: SettleRule,
    /// Node parameter overrides, `NODE:NAME=VALUE` (VALUE in YAML), e.g. `sim_bridge:start_seed=3`.
    pub params: Vec<String>,
    /// A task file whose task (the instruction is its id or prompt) judges the episode, the
    /// planner unchanged: how the offline and VLM planners are scored.
    pub judge: Option<PathBuf>,
    /// The caller holds `ROS_DOMAIN_ID` for this run (`bibo eval` claims its domains):
    /// skip the wait for a foreign graph on it.
    pub claimed_domain: bool,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            instruction: None,
            scene: None,
            task: None,
            realtime: false,
            vlm: None,
            record: true,
            live: false,
            time_limit: Duration::from_secs(600),
            max_frames: None,
            out: None,
            launch_file: None,
            settle: SettleRule::default(),
            claimed_domain: false,
            params: Vec::new(),
            judge: None,
        }
    }
}

/// A node restarted this often is failing, not recovering: the run ends.
const MAX_STARTS: u32 = 5;
/// How long the graph may take to come up (first agent status, planner listening).
const STARTUP_LIMIT: Duration = Duration::from_secs(120);
/// Pause between the planner matching and the instruction (FINDINGS: early samples lag).
const MATCH_SETTLE: Duration = Duration::from_millis(500);
/// Once an action is planned, a run whose simulator makes no frame this long is stuck
/// (before it, a lockstep simulator holds its start frame while the planner thinks).
const STALL_LIMIT: Duration = Duration::from_secs(60);

fn dds<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> anyhow::Error {
    move |e| anyhow::anyhow!("{what}: {e:?}")
}

/// The bag recorder on a thread of its own, stopped after the graph.
struct Recorder {
    stop: Shutdown,
    thread: std::thread::JoinHandle<anyhow::Result<u64>>,
}

impl Recorder {
    fn start(dir: PathBuf) -> anyhow::Result<Recorder> {
        let stop = Shutdown::new();
        let mut node = BiboNode::new("bibo_run_recorder", &NodeArgs::default(), stop.clone())?;
        let thread = std::thread::Builder::new()
            .name("recorder".into())
            .spawn(move || {
                let opts = RecordOptions {
                    topics: topics::ALL.iter().map(|t| t.name.to_string()).collect(),
                    all: true,
                    duration: None,
                    max_messages: None,
                    discovery_wait: Duration::from_secs(3),
                };
                record::record(&mut node, &dir, &opts)
            })?;
        Ok(Recorder { stop, thread })
    }

    fn finish(self) -> anyhow::Result<u64> {
        self.stop.request();
        self.thread
            .join()
            .map_err(|_| anyhow::anyhow!("the bag recorder panicked"))?
    }
}

/// How a run ended, for the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Every action done.
    Done,
    /// An action, the planner or a node failed.
    Failed,
    /// The wall-time or frame limit passed first.
    TimeLimit,
    /// Ctrl-C.
    Interrupted,
}

impl Ending {
    /// The process exit code: 0 done, 1 failed, 2 out of time, 130 interrupted.
    pub fn exit_code(self) -> i32 {
        match self {
            Ending::Done => 0,
            Ending::Failed => 1,
            Ending::TimeLimit => 2,
            Ending::Interrupted => 130,
        }
    }
}

/// Runs one episode (or a live session); prints progress and the summary.
pub fn run(opts: &RunOptions, shutdown: &Shutdown) -> anyhow::Result<(Ending, RunSummary)> {
    let plan = setup::prepare(opts)?;
    std::fs::create_dir_all(&plan.out)
        .map_err(|e| anyhow::anyhow!("creating output dir {}: {e}", plan.out.display()))?;
    let log_path = plan.out.join("nodes.log");
    let log = std::fs::File::create(&log_path)
        .map_err(|e| anyhow::anyhow!("{}: {e}", log_path.display()))?;
    eprintln!(
        "bibo run: share directory {} (from {})",
        plan.share.dir.display(),
        plan.share.source
    );
    eprintln!(
        "bibo run: scene {}, planner {}, {} mode, output {}",
        plan.scene_dir.display(),
        plan.planner,
        if opts.realtime {
            "realtime"
        } else {
            "lockstep"
        },
        plan.out.display()
    );

    let mut monitor = BiboNode::new("bibo_run", &NodeArgs::default(), shutdown.clone())?;
    let mut commands = monitor.subscription::<ActionCommand>(&topics::ACTION_COMMAND)?;
    let mut statuses = monitor.subscription::<AgentStatus>(&topics::AGENT_STATUS)?;
    let mut feedback = monitor.subscription::<SimFeedback>(&topics::FEEDBACK)?;
    let mut assists = monitor.subscription::<RootAssist>(&topics::ROOT_ASSIST)?;
    let mut texts = monitor.subscription::<StringMsg>(&topics::STATUS_TEXT)?;
    let instruction_pub = monitor.publisher::<StringMsg>(&topics::INSTRUCTION)?;
    let mut waits = WaitSet::new()?;
    waits.add(&mut commands)?;
    waits.add(&mut statuses)?;
    waits.add(&mut feedback)?;
    waits.add(&mut assists)?;
    waits.add(&mut texts)?;

    if !opts.claimed_domain {
        refuse_a_foreign_graph(|| {
            let node = monitor.ros_node_ref();
            [
                (topics::FEEDBACK.name, feedback.get_publisher_count(node)),
                (
                    topics::AGENT_STATUS.name,
                    statuses.get_publisher_count(node),
                ),
                (
                    topics::ACTION_COMMAND.name,
                    commands.get_publisher_count(node),
                ),
            ]
        })?;
    }
    let bag_dir = plan.out.join("bag");
    let recorder = if opts.record {
        Some(Recorder::start(bag_dir.clone())?)
    } else {
        None
    };
    let started = Instant::now();
    let mut graph = Supervisor::start_in(
        &plan.launch,
        LogSink::File(Arc::new(Mutex::new(log))),
        Some(&plan.share.dir),
    )?;

    let mut episode = Episode::new(opts.settle);
    let mut stall: Option<StallWatch> = None;
    let mut live_watch: Option<StallWatch> = None;
    let mut forces = ForceLedger::new();
    let mut judge = plan
        .task
        .as_ref()
        .map(|(_, task)| evaluate::TaskJudge::new(task, &plan.scene))
        .transpose()?;
    let mut pending_instruction = plan.instruction.clone();
    let mut sent_at: Option<(Instant, u32)> = None;
    // Live mode: instructions from other clients (rclpy, `bibo topic pub`) start the clock too.
    let mut heard: Option<ros2_client::Subscription<StringMsg>> = None;
    let mut ready_at: Option<Instant> = None;
    let mut graph_up = false;
    let mut planned = false;
    let mut last_text = String::new();
    let listeners = 1 + usize::from(opts.record);
    let (ending, reason) = loop {
        if shutdown.requested() {
            break (Ending::Interrupted, "interrupted (Ctrl-C)".to_string());
        }
        graph.poll()?;
        if let Some(n) = graph.report().into_iter().find(|n| n.starts > MAX_STARTS) {
            break (
                Ending::Failed,
                format!(
                    "node {} exited {} times; see {}",
                    n.label,
                    n.starts,
                    log_path.display()
                ),
            );
        }
        waits.wait(Duration::from_millis(50))?;
        while let Some((c, _)) = commands.take().map_err(dds("reading action command"))? {
            eprintln!("[run] action {}: {}", shown(&c.id), shown(&c.caption));
            episode.on_command(&c);
            planned = true;
        }
        while let Some((s, _)) = statuses.take().map_err(dds("reading agent status"))? {
            graph_up = true;
            episode.on_status(&s);
        }
        while let Some((a, _)) = assists.take().map_err(dds("reading the root assist"))? {
            forces.on_assist(evaluate::assist_sample(&a));
        }
        while let Some((f, _)) = feedback.take().map_err(dds("reading feedback"))? {
            episode.on_frame(f.frame);
            if sent_at.is_none() {
                continue;
            }
            match evaluate::frame_state(&f) {
                Ok(state) => {
                    forces.on_frame(&state);
                    if let Some(j) = judge.as_mut() {
                        j.on_frame(&state);
                    }
                }
                Err(e) => tracing::warn!("not evaluated: {e}"),
            }
        }
        while let Some((t, _)) = texts.take().map_err(dds("reading status text"))? {
            // "frame N state: caption | ...": show it when anything but the numbers changes.
            // A retried VLM attempt is always shown: only its numbers differ from the last.
            let gist: String = t.data.chars().filter(|c| !c.is_ascii_digit()).collect();
            if gist != last_text || t.data.contains(" VLM attempt ") {
                eprintln!("[run] {}", shown(&t.data));
                last_text = gist;
            }
        }
        if opts.live && pending_instruction.is_none() && heard.is_none() {
            heard = Some(listen_for_instructions(&mut monitor, &mut waits)?);
        }
        if let Some(sub) = heard.as_mut() {
            while let Some((m, _)) = sub.take().map_err(dds("reading instruction"))? {
                first_instruction(&mut sent_at, &m.data, Instant::now(), episode.frames());
            }
        }
        if let Some(text) = &pending_instruction {
            let matched = instruction_pub.get_subscription_count(monitor.ros_node_ref());
            if graph_up && matched >= listeners {
                let ready = *ready_at.get_or_insert_with(Instant::now);
                if ready.elapsed() >= MATCH_SETTLE {
                    eprintln!("[run] instruction: {text:?}");
                    instruction_pub
                        .publish(StringMsg { data: text.clone() })
                        .map_err(dds("publishing the instruction"))?;
                    sent_at = Some((Instant::now(), episode.frames()));
                    pending_instruction = None;
                }
            } else if started.elapsed() > STARTUP_LIMIT {
                break (
                    Ending::Failed,
                    format!(
                        "the graph did not come up within {:?} (agent status seen: {graph_up}, \
                         /instruction listeners: {matched}); see {}",
                        STARTUP_LIMIT,
                        log_path.display()
                    ),
                );
            }
        }
        if started.elapsed() >= opts.time_limit {
            break (
                Ending::TimeLimit,
                format!("time limit of {:?} reached", opts.time_limit),
            );
        }
        if opts.max_frames.is_some_and(|m| episode.frames() >= m) {
            break (
                Ending::TimeLimit,
                format!("frame limit of {} reached", episode.frames()),
            );
        }
        if sent_at.is_none() {
            continue;
        }
        if opts.live {
            // Live runs go on until Ctrl-C, but not stuck: frames that stop while an action
            // is under way fail the run, as in an episode (the lockstep simulator waits for
            // motion that never comes, and every later instruction would fail).
            let now_s = started.elapsed().as_secs_f64();
            if let Some(why) = live_stall(&episode, &mut live_watch, now_s) {
                break (Ending::Failed, format!("{why}; see {}", log_path.display()));
            }
            continue;
        }
        if !planned {
            match episode.outcome(started.elapsed().as_secs_f64()) {
                Outcome::Failed(why) => break (Ending::Failed, why),
                _ => continue,
            }
        }
        let now_s = started.elapsed().as_secs_f64();
        if let Some(frame) = stall
            .get_or_insert_with(|| StallWatch::new(STALL_LIMIT.as_secs_f64(), now_s))
            .check(episode.frames(), now_s)
        {
            break (
                Ending::Failed,
                format!(
                    "no simulator frame after frame {frame} for {STALL_LIMIT:?}: the graph is \
                     stuck (in lockstep the simulator waits for motion); see {}",
                    log_path.display()
                ),
            );
        }
        // A criterion held when the actions were done gets its hold out (30 frames at most):
        // the settle window alone cut sits off a few frames short of the evaluator's count.
        let judging = judge.as_ref().is_some_and(|j| j.is_holding());
        match episode.outcome(now_s) {
            Outcome::Running => {}
            Outcome::Done if judging => {}
            Outcome::Done => break (Ending::Done, "every action done".to_string()),
            Outcome::Failed(why) => break (Ending::Failed, why),
        }
    };
    let wall = started.elapsed();
    let since_instruction = sent_at.map(|(t, frame)| (t.elapsed(), frame));
    eprintln!("[run] stopping the graph: {}", shown(&reason));
    graph.stop();
    let nodes: Vec<NodeFigures> = graph.report().iter().map(NodeFigures::from).collect();
    drop(graph);
    let bag_messages = match recorder {
        Some(r) => Some(r.finish()?),
        None => None,
    };
    let video = match (bag_messages, ending) {
        (Some(n), e) if n > 0 && e != Ending::Interrupted => {
            draw_video(&bag_dir, &plan.scene, &plan.out.join("episode.gif"))
        }
        _ => None,
    };
    let summary = RunSummary::new(summary::RunFacts {
        plan: &plan,
        ending,
        reason,
        episode: &episode,
        wall,
        since_instruction,
        task: plan
            .task
            .as_ref()
            .zip(judge.as_ref())
            .map(|((id, task), j)| summary::TaskResult {
                id: id.clone(),
                success: j.succeeded(),
                success_frame: j.success_frame,
                completed_steps: j.completed_steps(),
                total_steps: task.mission.len(),
                reached: j.reached(),
                unmet: j.unmet(),
            }),
        forces: forces.figures(),
        nodes,
        bag: opts.record.then_some((bag_dir, bag_messages.unwrap_or(0))),
        video,
        log: log_path,
    });
    summary.write(&plan.out.join("summary.json"))?;
    Ok((ending, summary))
}

/// The live-mode stall watch: armed while an action of `episode` is pending or executing
/// (an idle live graph may well make no frame), it gives the failure once the frames have not
/// moved for [`STALL_LIMIT`].
fn live_stall(episode: &Episode, watch: &mut Option<StallWatch>, now_s: f64) -> Option<String> {
    let busy = episode.unfinished();
    if busy.is_empty() {
        *watch = None;
        return None;
    }
    let frame = watch
        .get_or_insert_with(|| StallWatch::new(STALL_LIMIT.as_secs_f64(), now_s))
        .check(episode.frames(), now_s)?;
    Some(format!(
        "no simulator frame after frame {frame} for {STALL_LIMIT:?} while action {} was under \
         way (live mode): the graph is stuck",
        busy.join(", ")
    ))
}

/// How long `bibo run` looks for another graph on its domain before starting its own.
const FOREIGN_GRAPH_WAIT: Duration = Duration::from_millis(2500);

/// Refuses to start when nodes this run did not start already publish on the graph's
/// topics (`counts`: each topic and its matched publishers, read while discovery has
/// [`FOREIGN_GRAPH_WAIT`] to find them): a `bibo run` killed earlier could leave its nodes
/// running, and their simulator on `/feedback` made the next run fail at frame 2 with "the
/// humanoid fell".
fn refuse_a_foreign_graph<const N: usize>(
    counts: impl Fn() -> [(&'static str, usize); N],
) -> anyhow::Result<()> {
    let until = Instant::now() + FOREIGN_GRAPH_WAIT;
    let found = loop {
        let found = counts();
        if found.iter().any(|(_, n)| *n > 0) || Instant::now() >= until {
            break found;
        }
        std::thread::sleep(Duration::from_millis(100));
    };
    foreign_graph_error(
        &found,
        &std::env::var("ROS_DOMAIN_ID").unwrap_or_else(|_| "0".into()),
    )
}

/// The refusal for the publishers `found` on domain `domain`, if there are any.
fn foreign_graph_error(found: &[(&str, usize)], domain: &str) -> anyhow::Result<()> {
    let busy: Vec<String> = found
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(t, n)| format!("{t} ({n})"))
        .collect();
    if busy.is_empty() {
        return Ok(());
    }
    anyhow::bail!(
        "ROS_DOMAIN_ID {domain} already has a graph this run did not start (publishers on {}); \
         stop it (nodes of an earlier `bibo run` that was killed? `bibo topic list` shows its \
         topics) or set another ROS_DOMAIN_ID",
        busy.join(", ")
    )
}

/// `text` as shown on the terminal: control characters escaped, so an instruction (or a
/// caption or reason made from one) cannot clear the screen, recolour it or fake lines.
fn shown(text: &str) -> String {
    bibo_compiler::node::escape_controls(text)
}

/// Subscribes the monitor to `/instruction`. Only once `bibo run` has sent its own
/// instruction: the publisher waits for its listeners to match, and this reader of the same
/// process must not count as one.
fn listen_for_instructions(
    monitor: &mut BiboNode,
    waits: &mut WaitSet,
) -> anyhow::Result<ros2_client::Subscription<StringMsg>> {
    let mut sub = monitor.subscription::<StringMsg>(&topics::INSTRUCTION)?;
    waits.add(&mut sub)?;
    Ok(sub)
}

/// Starts the episode clock at the first instruction seen on `/instruction` (wall time and
/// simulator frame), whoever sent it; later ones leave it. A live run instructed only by
/// other clients otherwise reported "0.0 s since the instruction".
fn first_instruction(sent_at: &mut Option<(Instant, u32)>, text: &str, at: Instant, frame: u32) {
    if sent_at.is_none() {
        eprintln!("[run] instruction heard: {text:?}");
        *sent_at = Some((at, frame));
    }
}

/// Frames of the episode video at most (feedback frames are skipped evenly to fit).
const VIDEO_MAX_FRAMES: usize = 300;

/// Draws the episode video from the bag; a failure is reported, not fatal (the bag is the
/// record, the video a view of it).
fn draw_video(
    bag: &std::path::Path,
    scene: &bibo_core::scene::Scene,
    out: &std::path::Path,
) -> Option<PathBuf> {
    eprintln!("[run] drawing the episode video into {}", out.display());
    let drawn = crate::render::episode_from_bag(bag, Some(scene.clone())).and_then(|episode| {
        crate::render::write_episode(
            &episode,
            &bibo_render::episode::EpisodeOptions::default(),
            VIDEO_MAX_FRAMES,
            out,
        )
    });
    match drawn {
        Ok(_) => Some(out.to_path_buf()),
        Err(e) => {
            eprintln!("[run] no video: {e:#}");
            None
        }
    }
}

/// The `bibo run` command line.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The instruction, e.g. "have a rest"; with --task, the task's id or prompt.
    pub instruction: Option<String>,
    /// Scene directory (default: the default living room, generated into runs/scenes once).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// A task JSON (one task, or a scene's tasks.json): plan with the ground-truth planner.
    #[arg(long)]
    pub task: Option<PathBuf>,
    /// Simulate in real time (20 fps wall clock) instead of lockstep.
    #[arg(long)]
    pub realtime: bool,
    /// OpenAI-compatible endpoint for the VLM planner (key from OPENAI_API_KEY).
    #[arg(long, requires = "vlm_model")]
    pub vlm_url: Option<String>,
    /// Model name at --vlm-url.
    #[arg(long, requires = "vlm_url")]
    pub vlm_model: Option<String>,
    /// Record every topic into a bag (the default).
    #[arg(long, overrides_with = "no_record")]
    pub record: bool,
    /// Do not record a bag.
    #[arg(long)]
    pub no_record: bool,
    /// Keep the graph running and take instructions on /instruction until Ctrl-C.
    #[arg(long)]
    pub live: bool,
    /// Stop after this many wall-clock seconds.
    #[arg(long, default_value_t = 600.0)]
    pub time_limit: f64,
    /// Stop after this many simulator frames.
    #[arg(long)]
    pub max_frames: Option<u32>,
    /// Output directory (default runs/<UTC time>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Wall seconds every action must have stayed finished (and at least 40 frames) before
    /// the run ends, so a slow planner's next step can still arrive.
    #[arg(long, default_value_t = episode::DEFAULT_SETTLE_WALL_S)]
    pub settle: f64,
    /// The launch file of the graph (default: launch_yaml/bibo.launch.yaml in the share
    /// directory, see --share).
    #[arg(long)]
    pub launch: Option<PathBuf>,
    /// Override a node's parameter, NODE:NAME=VALUE (YAML value), e.g. sim_bridge:start_seed=3.
    #[arg(long, value_name = "NODE:NAME=VALUE")]
    pub param: Vec<String>,
    /// Judge the episode by this task file's task named by the instruction (id or prompt),
    /// keeping the planner (offline or VLM).
    #[arg(long, conflicts_with = "task")]
    pub judge: Option<PathBuf>,
    /// ROS_DOMAIN_ID is held for this run by its caller (bibo eval passes it for the domains
    /// it claims): skip the 2.5 s wait for a graph this run did not start.
    #[arg(long)]
    pub claimed_domain: bool,
}

impl RunArgs {
    /// The options these arguments ask for.
    pub fn options(self) -> anyhow::Result<RunOptions> {
        let settle = SettleRule::with_wall(self.settle)?;
        let time_limit = Duration::try_from_secs_f64(self.time_limit).map_err(|_| {
            anyhow::anyhow!(
                "--time-limit must be a positive number of seconds, got {}",
                self.time_limit
            )
        })?;
        Ok(RunOptions {
            instruction: self.instruction,
            scene: self.scene,
            task: self.task,
            realtime: self.realtime,
            vlm: self
                .vlm_url
                .zip(self.vlm_model)
                .map(|(url, model)| VlmEndpoint { url, model }),
            record: !self.no_record,
            live: self.live,
            time_limit,
            max_frames: self.max_frames,
            out: self.out,
            launch_file: self.launch,
            settle,
            params: self.param,
            judge: self.judge,
            claimed_domain: self.claimed_domain,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regression_a_live_run_instructed_by_another_client_reported_zero_seconds_since_it() {
        let t0 = Instant::now();
        let mut sent_at = None;
        // An rclpy client's instruction at frame 12, another one later.
        first_instruction(&mut sent_at, "have a rest", t0, 12);
        first_instruction(&mut sent_at, "watch tv", t0 + Duration::from_secs(5), 80);
        assert_eq!(sent_at, Some((t0, 12)), "the first one starts the clock");
        // bibo run's own instruction, published first, is not moved by hearing it back.
        let mut own = Some((t0, 3));
        first_instruction(&mut own, "have a rest", t0 + Duration::from_secs(1), 4);
        assert_eq!(own, Some((t0, 3)));
    }

    /// #30 point 3: a live run had no stall watch: a simulator frozen by an absurd chunk
    /// held the run (and every later instruction) with no word until Ctrl-C.
    #[test]
    fn regression_a_live_run_whose_frames_stop_during_an_action_fails_with_a_clear_reason() {
        let mut e = Episode::new(SettleRule::default());
        let mut watch = None;
        // Idle: no action, no frames, no stall however long.
        assert_eq!(live_stall(&e, &mut watch, 0.0), None);
        assert_eq!(live_stall(&e, &mut watch, 500.0), None);
        e.on_command(&ActionCommand {
            id: "0.0-sit-sofa1".into(),
            op: ActionCommand::OP_START,
            ..Default::default()
        });
        e.on_frame(40);
        assert_eq!(live_stall(&e, &mut watch, 500.0), None);
        e.on_frame(41);
        assert_eq!(live_stall(&e, &mut watch, 530.0), None);
        let limit = STALL_LIMIT.as_secs_f64();
        assert_eq!(live_stall(&e, &mut watch, 530.0 + limit - 1.0), None);
        let why = live_stall(&e, &mut watch, 530.0 + limit).unwrap();
        assert!(
            why.contains("after frame 41") && why.contains("0.0-sit-sofa1") && why.contains("live"),
            "{why}"
        );
    }

    #[test]
    fn terminal_lines_escape_control_characters() {
        assert_eq!(
            shown("compiler: running: sit\u{1b}[2J\n[run] done"),
            r"compiler: running: sit\u{1b}[2J\n[run] done"
        );
    }
}
