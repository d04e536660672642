//! `bibo eval`: every task of every scene under `--scenes`, `--repeats` times from different
//! start poses, each episode a `bibo run` process on its own DDS domain, `--jobs` at a time.
//! Finished episodes are kept in `OUT/results.jsonl` (a rerun skips them); at the end the
//! report (`OUT/report.md`, Table 1 layout) and plots are written from that file.

use crate::bag::BagReader;
use crate::run::episode::DEFAULT_SETTLE_WALL_S;
use crate::run::evaluate::frame_state;
use anyhow::Context as _;
use bibo_core::skeleton::JOINT_NAMES;
use bibo_eval::physics::judge_frames;
use bibo_eval::report::{markdown, ReportMeta};
use bibo_eval::transition::{transition_discontinuity, Chunk};
use bibo_eval::{
    classify_run, episode_list, EpisodeResult, EpisodeSpec, ResultStore, Shard, Table,
};
use bibo_msgs::topics::{FEEDBACK, MOTION_RAW};
use bibo_msgs::{MotionChunk, SimFeedback};
use bibo_runtime::Shutdown;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The highest DDS domain id ROS 2 allows (ports beyond it overflow).
const MAX_DOMAIN_ID: u32 = 232;
/// How often the pool looks at its episodes.
const POLL: Duration = Duration::from_millis(200);

/// Which planner plans the episodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Planner {
    /// The ground-truth planner (the task's mission, no language).
    Gt,
    /// The compiler's offline, rule-based planner, given the task's prompt.
    Offline,
    /// The compiler with a VLM (--vlm-url, --vlm-model; key from the environment).
    Vlm,
}

/// The Table 2 ablations, then those of our extras beyond the paper: which node parameter
/// each one sets.
const ABLATIONS: [(&str, &str); 7] = [
    ("no voting", "compiler:instances=1"),
    ("no image labels", "compiler:image_labels=false"),
    ("executed motion only", "executor:mode=executed_only"),
    ("generated motion only", "executor:mode=generated_only"),
    ("no IK", "ik:enabled=false"),
    ("no speed control", "state_machine:speed_control=false"),
    ("no root assist", "sim_bridge:root_assist=0"),
];

/// The `bibo eval` command line.
#[derive(Debug, clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct EvalArgs {
    /// Motion quality (Table 3) instead of task success.
    #[command(subcommand)]
    pub command: Option<EvalCommand>,
    /// Directory of scene directories (each with scene.json and tasks.json).
    #[arg(long, required = true)]
    pub scenes: Option<PathBuf>,
    /// The planner.
    #[arg(long, value_enum, default_value_t = Planner::Gt)]
    pub planner: Planner,
    /// Output directory: results.jsonl, report.md, plots, episodes/.
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Episodes per task, each from a different sampled start pose.
    #[arg(long, default_value_t = 3)]
    pub repeats: u32,
    /// Episodes run at once.
    #[arg(long, default_value_t = 1)]
    pub jobs: u32,
    /// First DDS domain id; job k uses domain-base + k.
    #[arg(long, default_value_t = 100)]
    pub domain_base: u32,
    /// Wall-clock limit of one episode, seconds.
    #[arg(long, default_value_t = 600.0)]
    pub time_limit: f64,
    /// Frame budget of one episode.
    #[arg(long)]
    pub max_frames: Option<u32>,
    /// `bibo run --settle` of every episode: wall seconds (and at least 40 frames) the
    /// actions must have stayed finished before it ends; default 0 for the gt planner (its
    /// steps are ready at once; the 40 frames alone end the run, the same on any machine),
    /// 0.5 for the offline planner, 3 for a VLM.
    #[arg(long)]
    pub settle: Option<f64>,
    /// The launch file of the graph (default: launch_yaml/bibo.launch.yaml in the share
    /// directory, see --share).
    #[arg(long)]
    pub launch: Option<PathBuf>,
    /// Record a bag of every episode (off by default: bags are large).
    #[arg(long)]
    pub record: bool,
    /// OpenAI-compatible endpoint for --planner vlm.
    #[arg(long)]
    pub vlm_url: Option<String>,
    /// Model name at --vlm-url.
    #[arg(long)]
    pub vlm_model: Option<String>,
    /// Ablation: one analysis instance, no voting.
    #[arg(long)]
    pub no_voting: bool,
    /// Ablation: no image labels; the stand pose and key-joint points are asked as
    /// coordinates.
    #[arg(long)]
    pub no_image_labels: bool,
    /// Ablation: the executor conditions on executed motion only.
    #[arg(long)]
    pub executed_motion_only: bool,
    /// Ablation: the executor conditions on generated motion only.
    #[arg(long)]
    pub generated_motion_only: bool,
    /// Ablation: no IK refinement.
    #[arg(long)]
    pub no_ik: bool,
    /// Ablation: no speed control while walking.
    #[arg(long)]
    pub no_speed_control: bool,
    /// Without the simulator's root assist (the spring that pulls the pelvis to the
    /// reference root): what it carries shows in the force figures and the falls.
    #[arg(long)]
    pub no_root_assist: bool,
    /// Any other node parameter, NODE:NAME=VALUE, passed to every episode.
    #[arg(long, value_name = "NODE:NAME=VALUE")]
    pub param: Vec<String>,
    /// Only part K of N (K from 0) of the episodes, every N-th of the sorted list: spread
    /// an evaluation over machines, then join the output directories with `bibo eval merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<Shard>,
}

/// The `bibo eval merge` command line.
#[derive(Debug, clap::Args)]
pub struct MergeArgs {
    /// Output directories of the shards (`bibo eval --shard K/N --out DIR`).
    #[arg(required = true, num_args = 1..)]
    pub inputs: Vec<PathBuf>,
    /// Where the joined results.jsonl, eval.json, report and plots go (new or empty).
    #[arg(long)]
    pub out: PathBuf,
}

/// What an evaluation directory was made with; a rerun must match it to resume.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Settings {
    planner: Planner,
    ablations: Vec<String>,
    params: Vec<String>,
    repeats: u32,
    /// Directories written before the option existed ran with `bibo run`'s 3 s.
    #[serde(default = "settle_before_the_option")]
    settle_s: f64,
    /// The part of the episodes this directory holds; none: all of them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shard: Option<Shard>,
}

/// The keys of the episodes an output directory is to hold, written beside its results so
/// that `bibo eval merge` knows what was planned without the scenes.
const PLANNED: &str = "planned.json";

fn settle_before_the_option() -> f64 {
    DEFAULT_SETTLE_WALL_S
}

/// `bibo eval` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum EvalCommand {
    /// Table 3 (R-precision, FID, matching distance, diversity) on a corpus's test split.
    Motion(crate::motion_eval::MotionArgs),
    /// Train the text–motion evaluator that `bibo eval motion` uses.
    Evaluator(crate::motion_eval::EvaluatorArgs),
    /// Join the output directories of `bibo eval --shard K/N` runs into one report.
    Merge(MergeArgs),
}

impl EvalArgs {
    fn scenes(&self) -> &Path {
        self.scenes
            .as_deref()
            .expect("clap requires --scenes without a subcommand")
    }

    fn out(&self) -> &Path {
        self.out
            .as_deref()
            .expect("clap requires --out without a subcommand")
    }

    fn ablations(&self) -> Vec<(&'static str, &'static str)> {
        let on = [
            self.no_voting,
            self.no_image_labels,
            self.executed_motion_only,
            self.generated_motion_only,
            self.no_ik,
            self.no_speed_control,
            self.no_root_assist,
        ];
        ABLATIONS
            .into_iter()
            .zip(on)
            .filter_map(|(a, on)| on.then_some(a))
            .collect()
    }

    /// The settle window's wall seconds of every episode (`--settle`, else by planner).
    fn settle_s(&self) -> f64 {
        self.settle.unwrap_or(match self.planner {
            Planner::Vlm => DEFAULT_SETTLE_WALL_S,
            Planner::Offline => 0.5,
            Planner::Gt => 0.0,
        })
    }

    /// The `bibo run` parameters of every episode: ablations, then --param.
    fn params(&self) -> anyhow::Result<Vec<String>> {
        let mut params = Vec::new();
        for (name, param) in self.ablations() {
            if self.planner == Planner::Gt && param.starts_with("compiler:") {
                anyhow::bail!(
                    "ablation '{name}' changes the compiler; --planner gt does not run it"
                );
            }
            params.push(param.to_string());
        }
        params.extend(self.param.iter().cloned());
        Ok(params)
    }
}

/// Runs the evaluation; returns the process exit code (0 once every episode finished).
pub fn run(args: &EvalArgs, shutdown: &Shutdown) -> anyhow::Result<i32> {
    match &args.command {
        Some(EvalCommand::Motion(m)) => return crate::motion_eval::motion(m),
        Some(EvalCommand::Evaluator(e)) => return crate::motion_eval::train_evaluator(e, shutdown),
        Some(EvalCommand::Merge(m)) => return merge(m),
        None => {}
    }
    if args.jobs == 0 {
        anyhow::bail!("--jobs must be at least 1");
    }
    if args.repeats == 0 {
        anyhow::bail!("--repeats must be at least 1");
    }
    crate::run::episode::SettleRule::with_wall(args.settle_s())?;
    if args.domain_base.saturating_add(args.jobs - 1) > MAX_DOMAIN_ID {
        anyhow::bail!(
            "--domain-base {} with --jobs {} goes past ROS 2's highest domain id {MAX_DOMAIN_ID}",
            args.domain_base,
            args.jobs
        );
    }
    if args.planner == Planner::Vlm && (args.vlm_url.is_none() || args.vlm_model.is_none()) {
        anyhow::bail!("--planner vlm needs --vlm-url and --vlm-model");
    }
    if let Some(url) = &args.vlm_url {
        bibo_compiler::vlm::check_base_url(url).map_err(|e| anyhow::anyhow!("--vlm-url: {e}"))?;
    }
    let params = args.params()?;
    let mut episodes = episode_list(args.scenes(), args.repeats)?;
    if let Some(shard) = args.shard {
        episodes = shard.select(&episodes);
    }
    std::fs::create_dir_all(args.out())
        .with_context(|| format!("--out {}", args.out().display()))?;
    // Held until the evaluation ends.
    let _out_claim = crate::claim::output_dir(args.out())?;
    let _domain_claims = crate::claim::domains(args.domain_base, args.jobs)?;
    let settings = Settings {
        planner: args.planner,
        ablations: args.ablations().iter().map(|a| a.0.to_string()).collect(),
        params: params.clone(),
        repeats: args.repeats,
        settle_s: args.settle_s(),
        shard: args.shard,
    };
    check_settings(&args.out().join("eval.json"), &settings)?;
    let planned: Vec<String> = episodes.iter().map(EpisodeSpec::key).collect();
    write_json(&args.out().join(PLANNED), &planned)?;
    let mut store = ResultStore::open(&args.out().join("results.jsonl"))?;
    let todo: Vec<&EpisodeSpec> = episodes.iter().filter(|e| !store.has(&e.key())).collect();
    eprintln!(
        "[eval] {} episodes ({} finished before), {} jobs, planner {:?}",
        episodes.len(),
        episodes.len() - todo.len(),
        args.jobs,
        args.planner
    );
    let exe = std::env::current_exe().context("finding the bibo executable")?;
    let mut pool = Pool {
        slots: (0..args.jobs).map(|_| None).collect(),
        started: Instant::now(),
        finished_now: 0,
    };
    // `bibo run` ends itself by --time-limit, or after 120 s when its graph does not come up;
    // past both and a margin it is stopped, so one stuck episode cannot hang the evaluation.
    let overdue = Duration::from_secs_f64(args.time_limit.max(0.0)) + Duration::from_secs(180);
    let mut queue = todo.into_iter();
    let mut interrupted = false;
    loop {
        if shutdown.requested() {
            interrupted = true;
            pool.stop_all();
            break;
        }
        for slot in 0..pool.slots.len() {
            if pool.slots[slot].is_none() {
                if let Some(spec) = queue.next() {
                    let domain = args.domain_base + slot as u32;
                    match start_episode(&exe, args, &params, spec, domain) {
                        Ok(r) => pool.slots[slot] = Some(r),
                        Err(e) => {
                            pool.stop_all();
                            return Err(e);
                        }
                    }
                }
            }
        }
        pool.stop_overdue(overdue);
        for (spec, summary, exit) in pool.reap()? {
            let mut result = classify_run(&spec, summary.as_ref(), &exit);
            judge_bag(&episode_dir(args.out(), &spec), &spec, &mut result);
            store.append(result)?;
            progress(&store, &episodes, &pool, queue.len());
        }
        // Slots are refilled at the top of the loop: all empty ends it only once the queue is.
        if pool.slots.iter().all(Option::is_none) && queue.len() == 0 {
            break;
        }
        std::thread::sleep(POLL);
    }
    eprintln!();
    let results: Vec<&EpisodeResult> = store.results().collect();
    let report = write_report(&results, &planned, &settings, args.out())?;
    eprintln!("[eval] report: {}", report.display());
    let finished = episodes.iter().filter(|e| store.has(&e.key())).count();
    Ok(if interrupted || finished < episodes.len() {
        1
    } else {
        0
    })
}

/// A JSON file of an evaluation directory.
fn read_json<T: serde::de::DeserializeOwned>(
    path: &Path,
    what: &str,
) -> anyhow::Result<(T, String)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let value = serde_json::from_str(&text)
        .with_context(|| format!("{}: not an evaluation's {what}", path.display()))?;
    Ok((value, text))
}

fn write_json(path: &Path, value: &impl Serialize) -> anyhow::Result<()> {
    std::fs::write(path, serde_json::to_string_pretty(value)? + "\n")
        .with_context(|| format!("writing {}", path.display()))
}

fn check_settings(path: &Path, settings: &Settings) -> anyhow::Result<()> {
    if path.exists() {
        let (before, text): (Settings, _) = read_json(path, "settings")?;
        if &before != settings {
            anyhow::bail!(
                "{} holds an evaluation with other settings ({text}); choose another --out",
                path.display()
            );
        }
        return Ok(());
    }
    write_json(path, settings)
}

/// `bibo eval merge`: the shards' results as one evaluation. Their settings must agree but
/// for the shard; the report counts every episode any of them planned, so a shard that
/// never ran shows as unfinished episodes rather than a smaller benchmark.
fn merge(args: &MergeArgs) -> anyhow::Result<i32> {
    let mut settings: Option<(Settings, &Path)> = None;
    let mut shards = Vec::new();
    let mut planned = Vec::new();
    let mut stores = Vec::new();
    for dir in &args.inputs {
        let (s, _): (Settings, _) = read_json(&dir.join("eval.json"), "settings")?;
        let (keys, _): (Vec<String>, _) = read_json(&dir.join(PLANNED), "planned episodes")?;
        let results = dir.join("results.jsonl");
        if !results.is_file() {
            anyhow::bail!("{}: no results.jsonl (did the shard run?)", dir.display());
        }
        stores.push((dir.as_path(), ResultStore::open(&results)?));
        let unsharded = Settings {
            shard: None,
            ..s.clone()
        };
        match &settings {
            None => settings = Some((unsharded, dir)),
            Some((first, from)) if first != &unsharded => anyhow::bail!(
                "{} and {} were evaluated with other settings ({} against {}): only the shards of one evaluation merge",
                from.display(),
                dir.display(),
                serde_json::to_string(first)?,
                serde_json::to_string(&unsharded)?
            ),
            Some(_) => {}
        }
        shards.push((s.shard, dir));
        planned.extend(keys);
    }
    let (settings, _) = settings.expect("clap requires at least one input");
    // Shards of one N, each once: otherwise say which are missing or doubled.
    let counts: std::collections::BTreeSet<Option<u32>> =
        shards.iter().map(|(s, _)| s.map(|s| s.count)).collect();
    if let [Some(n)] = counts.iter().copied().collect::<Vec<_>>()[..] {
        let have: Vec<u32> = shards
            .iter()
            .filter_map(|(s, _)| s.map(|s| s.index))
            .collect();
        let missing: Vec<String> = (0..n)
            .filter(|k| !have.contains(k))
            .map(|k| format!("{k}/{n}"))
            .collect();
        if !missing.is_empty() {
            eprintln!(
                "[eval merge] shards {} are not among the inputs; their episodes count as unfinished",
                missing.join(", ")
            );
        }
    } else {
        eprintln!("[eval merge] the inputs are not the shards of one N; merging them as they are");
    }
    planned.sort();
    if let Some(w) = planned.windows(2).find(|w| w[0] == w[1]) {
        anyhow::bail!(
            "episode {} is planned by two of the inputs: merge the shards of one evaluation, each once",
            w[0]
        );
    }
    let merged = bibo_eval::results::merge(stores.iter().map(|(d, s)| (*d, s)))?;
    std::fs::create_dir_all(&args.out).with_context(|| format!("--out {}", args.out.display()))?;
    let _out_claim = crate::claim::output_dir(&args.out)?;
    let results_path = args.out.join("results.jsonl");
    if results_path.exists() {
        anyhow::bail!(
            "--out {}: already holds results.jsonl; merge into a new directory",
            args.out.display()
        );
    }
    let mut store = ResultStore::open(&results_path)?;
    for r in merged.into_values() {
        store.append(r)?;
    }
    write_json(&args.out.join("eval.json"), &settings)?;
    write_json(&args.out.join(PLANNED), &planned)?;
    let results: Vec<&EpisodeResult> = store.results().collect();
    let report = write_report(&results, &planned, &settings, &args.out)?;
    eprintln!(
        "[eval merge] {} of {} planned episodes from {} directories; report: {}",
        results.len(),
        planned.len(),
        args.inputs.len(),
        report.display()
    );
    Ok(if results.len() < planned.len() { 1 } else { 0 })
}

/// One running episode.
struct Running {
    spec: EpisodeSpec,
    child: Child,
    dir: PathBuf,
    started: Instant,
    stopped: bool,
}

/// The episodes in flight, one per job slot.
struct Pool {
    slots: Vec<Option<Running>>,
    started: Instant,
    finished_now: usize,
}

impl Pool {
    /// The episodes that ended since the last call: spec, summary (if written), exit.
    fn reap(&mut self) -> anyhow::Result<Vec<(EpisodeSpec, Option<serde_json::Value>, String)>> {
        let mut done = Vec::new();
        for slot in &mut self.slots {
            let Some(r) = slot else { continue };
            let Some(status) = r.child.try_wait()? else {
                continue;
            };
            let r = slot.take().expect("slot checked above");
            let summary = std::fs::read_to_string(r.dir.join("summary.json"))
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
            let log = std::fs::read_to_string(run_log(&r.dir)).unwrap_or_default();
            let last = log
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("");
            let exit = format!("bibo run exited with {status}: {last}");
            self.finished_now += 1;
            done.push((r.spec, summary, exit));
        }
        Ok(done)
    }

    /// Sends SIGTERM (once) to every episode running longer than `limit`: `bibo run` then
    /// stops its graph and writes its summary (`interrupted`, a run error).
    fn stop_overdue(&mut self, limit: Duration) {
        for r in self.slots.iter_mut().flatten() {
            if !r.stopped && r.started.elapsed() > limit {
                eprintln!(
                    "\n[eval] {}: still running after {limit:?}; stopping it",
                    r.spec.key()
                );
                // SAFETY: kill(2) on the pid of a child this process started and has not reaped.
                unsafe { libc::kill(r.child.id() as i32, libc::SIGTERM) };
                r.stopped = true;
            }
        }
    }

    /// Ends every running episode (SIGTERM: `bibo run` stops its graph and finishes its bag);
    /// they are not recorded, so a rerun runs them again.
    fn stop_all(&mut self) {
        for r in self.slots.iter_mut().flatten() {
            // SAFETY: kill(2) on the pid of a child this process started and has not reaped.
            unsafe { libc::kill(r.child.id() as i32, libc::SIGTERM) };
        }
        for r in self.slots.iter_mut().filter_map(Option::take) {
            let mut child = r.child;
            let _ = child.wait();
        }
    }
}

/// The directory of an episode's run.
fn episode_dir(out: &Path, spec: &EpisodeSpec) -> PathBuf {
    out.join("episodes")
        .join(&spec.scene)
        .join(&spec.task)
        .join(format!("r{}", spec.repeat))
}

/// Judges an episode again from its bag (recorded with `--record`) into `result`: whether
/// it reached every target in order, the PhysDiff metrics of its executed motion
/// (`/feedback`) and the transition discontinuity of its generated motion (`/motion/raw`).
fn judge_bag(run_dir: &Path, spec: &EpisodeSpec, result: &mut EpisodeResult) {
    let bag = run_dir.join("bag");
    if !bag.join("metadata.yaml").is_file() {
        return;
    }
    let judged = (|| -> anyhow::Result<()> {
        let scene = bibo_scene::load_scene(&spec.scene_dir)
            .map_err(|e| anyhow::anyhow!("{}: {e}", spec.scene_dir.display()))?;
        let tasks_path = spec.scene_dir.join("tasks.json");
        let tasks = bibo_tasks::load_task_file(&tasks_path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", tasks_path.display()))?;
        let task = tasks
            .tasks
            .iter()
            .find(|t| t.id == spec.task)
            .ok_or_else(|| anyhow::anyhow!("{}: no task {}", tasks_path.display(), spec.task))?;
        let (mut frames, mut chunks, mut fps) = (Vec::new(), Vec::new(), 20.0);
        for m in BagReader::open(&bag)?.messages()? {
            let at = || format!("{} at {} ns", m.topic, m.log_time);
            if m.topic == FEEDBACK.name {
                let fb: SimFeedback = bibo_msgs::cdr::decode(&m.data)
                    .with_context(|| format!("{}: malformed CDR", at()))?;
                frames.push(frame_state(&fb).map_err(anyhow::Error::msg)?);
            } else if m.topic == MOTION_RAW.name {
                let c: MotionChunk = bibo_msgs::cdr::decode(&m.data)
                    .with_context(|| format!("{}: malformed CDR", at()))?;
                c.validate().map_err(|e| anyhow::anyhow!("{}: {e}", at()))?;
                if c.is_answer() {
                    continue; // the executor's pacing answer carries no motion
                }
                if c.joint_names.iter().map(String::as_str).ne(JOINT_NAMES) {
                    anyhow::bail!("{}: joints are not the 22 HumanML3D joints in order", at());
                }
                fps = c.fps;
                chunks.push(Chunk {
                    start_frame: c.start_frame,
                    frames: (0..c.num_frames as usize)
                        .filter_map(|i| c.frame(i))
                        .map(|p| std::array::from_fn(|j| [p[3 * j], p[3 * j + 1], p[3 * j + 2]]))
                        .collect(),
                });
            }
        }
        let (reached, motion) = judge_frames(&task.task, &scene, &frames)?;
        result.reached = Some(reached);
        result.plausibility = motion;
        result.discontinuity_mps2 = transition_discontinuity(&chunks, fps);
        Ok(())
    })();
    if let Err(e) = judged {
        eprintln!("\n[eval] {}: not judged from its bag: {e:#}", spec.key());
    }
}

/// Where `bibo run`'s output of an episode goes: `rN.log` next to its directory.
fn run_log(dir: &Path) -> PathBuf {
    dir.with_extension("log")
}

fn start_episode(
    exe: &Path,
    args: &EvalArgs,
    params: &[String],
    spec: &EpisodeSpec,
    domain: u32,
) -> anyhow::Result<Running> {
    let dir = episode_dir(args.out(), spec);
    // A run left by an interrupted evaluation is started again from scratch.
    if dir.exists() {
        std::fs::remove_dir_all(&dir).with_context(|| format!("clearing {}", dir.display()))?;
    }
    std::fs::create_dir_all(dir.parent().unwrap_or(&dir))?;
    let log_path = run_log(&dir);
    let log = std::fs::File::create(&log_path)
        .with_context(|| format!("creating {}", log_path.display()))?;
    let tasks = spec.scene_dir.join("tasks.json");
    let mut cmd = Command::new(exe);
    cmd.arg("run").arg("--scene").arg(&spec.scene_dir);
    match args.planner {
        Planner::Gt => {
            cmd.arg("--task").arg(&tasks).arg(&spec.task);
        }
        Planner::Offline | Planner::Vlm => {
            cmd.arg("--judge").arg(&tasks).arg(&spec.prompt);
        }
    }
    if args.planner == Planner::Vlm {
        cmd.arg("--vlm-url")
            .args(&args.vlm_url)
            .arg("--vlm-model")
            .args(&args.vlm_model);
    }
    cmd.arg("--out").arg(&dir);
    if let Some(launch) = &args.launch {
        cmd.arg("--launch").arg(std::path::absolute(launch)?);
    }
    // Every episode uses the share directory this eval found.
    cmd.arg("--share").arg(crate::share::find()?.dir);
    cmd.arg("--time-limit").arg(args.time_limit.to_string());
    cmd.arg("--settle").arg(args.settle_s().to_string());
    if let Some(n) = args.max_frames {
        cmd.arg("--max-frames").arg(n.to_string());
    }
    if !args.record {
        cmd.arg("--no-record");
    }
    // The domain is claimed for this slot (crate::claim), and the launcher's nodes die
    // with their run: no foreign graph to wait 2.5 s for.
    cmd.arg("--claimed-domain");
    cmd.arg("--param")
        .arg(format!("sim_bridge:start_seed={}", spec.seed));
    for p in params {
        cmd.arg("--param").arg(p);
    }
    cmd.env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log);
    let child = cmd
        .spawn()
        .with_context(|| format!("starting {}", exe.display()))?;
    Ok(Running {
        spec: spec.clone(),
        child,
        dir,
        started: Instant::now(),
        stopped: false,
    })
}

/// The progress line: episodes done, successes, ETA.
fn progress(store: &ResultStore, episodes: &[EpisodeSpec], pool: &Pool, queued: usize) {
    let done = episodes.iter().filter(|e| store.has(&e.key())).count();
    let successes = store.results().filter(|r| r.success).count();
    let left = queued + pool.slots.iter().flatten().count();
    let per_episode = pool.started.elapsed().as_secs_f64() / pool.finished_now.max(1) as f64;
    let eta = per_episode * left as f64;
    let bar_len = 30;
    let filled = done * bar_len / episodes.len().max(1);
    eprint!(
        "\r[eval] [{}{}] {done}/{} episodes, {successes} successes, ETA {}m{:02}s ",
        "#".repeat(filled),
        ".".repeat(bar_len - filled),
        episodes.len(),
        (eta / 60.0) as u64,
        eta as u64 % 60
    );
}

/// The report and plots of `results` in `out`, with `planned` the keys of every episode
/// that was to run.
fn write_report(
    results: &[&EpisodeResult],
    planned: &[String],
    settings: &Settings,
    out: &Path,
) -> anyhow::Result<PathBuf> {
    let table = Table::from_results(results.iter().copied());
    let planned_keys: std::collections::BTreeSet<&String> = planned.iter().collect();
    let plots = bibo_eval::plots::write_charts(&table, out)?;
    let planner = match settings.planner {
        Planner::Gt => "gt",
        Planner::Offline => "offline",
        Planner::Vlm => "vlm",
    };
    let meta = ReportMeta {
        planner: planner.to_string(),
        ablations: settings.ablations.clone(),
        planned_episodes: planned.len(),
        finished_episodes: results
            .iter()
            .filter(|r| planned_keys.contains(&r.key))
            .count(),
        plots,
    };
    let path = out.join("report.md");
    std::fs::write(&path, markdown(&table, &meta))
        .with_context(|| format!("writing {}", path.display()))?;
    Ok(path)
}
