//! `bibo online`: figures of the executor's online extension without DDS. `transitions` runs the
//! extension in a lockstep loop (the reference fed back as executed motion, or executed by
//! bibo_sim in an empty room) and measures the discontinuity where each new chunk takes
//! over (paper Table 4), per extension mode; `walk` measures the closed-loop walk to a
//! target 2 m ahead over seeds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use bibo_core::scene::{RoomType, Scene};
use bibo_core::skeleton::{Joint, NUM_JOINTS};
use bibo_executor::node::{text_encoder_dir, FPS};
use bibo_executor::online::{Command, ExtensionMode, OnlineExtender, OnlineParams, WorldPose};
use bibo_executor::text::TextEncoder;
use bibo_executor::ExecutorModel;
use bibo_ik::refine::RefineParams;
use bibo_ik::root::{refine_root, RootLimits};
use bibo_sim::bridge::Bridge;
use bibo_sim::config::StartPose;
use bibo_sim::convert::motion_chunk;
use bibo_sim::SimConfig;
use bibo_state_machine::feedback::facing_of;
use bibo_state_machine::turn::{rotated, signed_angle, TurnInPlace};
use candle_core::Device;
use clap::Subcommand;

use crate::train::GuidanceArgs;
use std::f32::consts::PI;

/// The `bibo online` subcommands.
#[derive(Debug, Subcommand)]
pub enum ExecutorTool {
    /// Mean joint acceleration at the first executed frame of every new chunk, per mode.
    Transitions {
        /// The executor checkpoint.
        #[arg(long, default_value = "models/executor/default.safetensors")]
        checkpoint: PathBuf,
        /// Chunks per run (the first one, from the stance, is not a transition).
        #[arg(long, default_value_t = 6)]
        chunks: usize,
        /// Runs (seeds) per mode.
        #[arg(long, default_value_t = 3)]
        seeds: u64,
        /// Execute the motion with bibo_sim (rapier, empty room) instead of feeding the
        /// reference back unchanged.
        #[arg(long)]
        physics: bool,
        /// Modes to compare.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "full,executed_only,generated_only,no_joint_decoding"
        )]
        modes: Vec<String>,
        /// The MiniLM directory (default: $BIBO_TEXT_ENCODER_DIR or the package in .venv).
        #[arg(long, default_value = "")]
        text_encoder_dir: String,
    },
    /// Closed-loop turn in place from facing +X to `--angle` degrees, commanded as the
    /// state machine does (from the start spot, at most `--step` degrees ahead, the same way
    /// round; `--step 0`: the final facing at once): facing error and drift after each chunk.
    Turn {
        /// The final facing, degrees counter-clockwise from +X.
        #[arg(long, default_value_t = 180.0, allow_hyphen_values = true)]
        angle: f32,
        /// Largest commanded facing change ahead of the current facing, degrees; 0: none.
        #[arg(long, default_value_t = 90.0)]
        step: f32,
        /// The caption of the turn.
        #[arg(long, default_value = "A person is slowly turning around in place.")]
        caption: String,
        /// Chunks per run.
        #[arg(long, default_value_t = 4)]
        chunks: usize,
        #[command(flatten)]
        run: ClosedLoop,
    },
    /// Closed-loop sit from standing at the origin facing +X, the hips target `--behind`
    /// metres behind at `--height` (as the state machine sends a sit: location the stand
    /// point, facing +X): the lowest pelvis of each run, its distance to the target, and
    /// how many chunks after the first end still seated.
    Sit {
        /// How far behind the stand point the hips target lies, metres.
        #[arg(long, default_value_t = 0.4)]
        behind: f32,
        /// The hips target's height, metres.
        #[arg(long, default_value_t = 0.45)]
        height: f32,
        /// The caption of the sit.
        #[arg(long, default_value = "A person sits down on the sofa.")]
        caption: String,
        /// Apply the IK node's root refinement (its default ceiling over a low pelvis target
        /// included) with this largest floor shift, metres (0: none, the executor's own motion).
        #[arg(long, default_value_t = 0.0)]
        pelvis_max_shift: f32,
        /// Chunks per run.
        #[arg(long, default_value_t = 2)]
        chunks: usize,
        #[command(flatten)]
        run: ClosedLoop,
    },
    /// Closed-loop lie down on a bed behind the agent, from standing at the origin facing +X
    /// (as the state machine sends a sleep: pelvis on the mattress, head towards the pillow
    /// on the left): the torso's angle from horizontal and the pelvis's distance to its
    /// target at the end of each run; a run lies when both are within 30° and 0.15 m.
    Lie {
        /// How far behind the agent the pelvis target lies, metres.
        #[arg(long, default_value_t = 0.9)]
        behind: f32,
        /// Height of the pelvis and head targets (mattress top plus the body), metres.
        #[arg(long, default_value_t = 0.6)]
        height: f32,
        /// How far to the left of the pelvis target the head target lies, metres.
        #[arg(long, default_value_t = 0.65)]
        head_left: f32,
        /// The caption of the lie.
        #[arg(long, default_value = "A person lies down on the bed.")]
        caption: String,
        /// Chunks per run.
        #[arg(long, default_value_t = 3)]
        chunks: usize,
        #[command(flatten)]
        run: ClosedLoop,
    },
    /// Closed-loop walk to a target 2 m ahead ("A person is walking."): the root's distance
    /// to the target after each chunk, per seed.
    Walk {
        /// Chunks per run.
        #[arg(long, default_value_t = 6)]
        chunks: usize,
        #[command(flatten)]
        run: ClosedLoop,
    },
}

/// The options of `bibo online turn`, `sit` and `walk`.
#[derive(Debug, clap::Args)]
pub struct ClosedLoop {
    /// The executor checkpoint.
    #[arg(long, default_value = "models/executor/default.safetensors")]
    checkpoint: PathBuf,
    /// Runs (seeds 0..N).
    #[arg(long, default_value_t = 10)]
    seeds: u64,
    /// Execute the motion with bibo_sim (rapier, empty room) instead of feeding the
    /// reference back unchanged.
    #[arg(long)]
    physics: bool,
    /// The MiniLM directory (default: $BIBO_TEXT_ENCODER_DIR or the package in .venv).
    #[arg(long, default_value = "")]
    text_encoder_dir: String,
    /// Futures drawn per generation, the one closest to the command's targets kept.
    #[arg(long, default_value_t = OnlineParams::default().candidates)]
    candidates: usize,
    #[command(flatten)]
    guidance: GuidanceArgs,
}

/// Runs a `bibo online` subcommand; returns the process exit code.
pub fn run(cmd: ExecutorTool) -> anyhow::Result<i32> {
    match cmd {
        ExecutorTool::Walk { chunks, run } => {
            if chunks == 0 || run.seeds == 0 {
                anyhow::bail!("--chunks and --seeds must be at least 1");
            }
            walk_figures(&run, chunks)
        }
        ExecutorTool::Lie {
            behind,
            height,
            head_left,
            caption,
            chunks,
            run,
        } => {
            if chunks == 0 || run.seeds == 0 {
                anyhow::bail!("--chunks and --seeds must be at least 1");
            }
            let pelvis = [-behind, 0.0, height];
            let head = [-behind, head_left, height];
            let ex = extender(&run)?;
            lie_figures(ex, pelvis, head, &caption, chunks, run.seeds, run.physics)
        }
        ExecutorTool::Turn {
            angle,
            step,
            caption,
            chunks,
            run,
        } => {
            if chunks == 0 || run.seeds == 0 || !(step >= 0.0) {
                anyhow::bail!("--chunks and --seeds must be at least 1, --step not negative");
            }
            let ex = extender(&run)?;
            turn_figures(ex, angle, step, &caption, chunks, run.seeds, run.physics)
        }
        ExecutorTool::Sit {
            behind,
            height,
            caption,
            pelvis_max_shift,
            chunks,
            run,
        } => {
            if chunks == 0 || run.seeds == 0 || !(pelvis_max_shift >= 0.0) {
                anyhow::bail!(
                    "--chunks and --seeds must be at least 1, --pelvis-max-shift not negative"
                );
            }
            let ex = extender(&run)?;
            let target = [-behind, 0.0, height];
            let refine = (pelvis_max_shift > 0.0).then_some((
                target,
                RootLimits {
                    max_shift: pelvis_max_shift,
                    max_rise: RefineParams::default().pelvis_max_rise,
                },
            ));
            sit_figures(ex, target, refine, &caption, chunks, run.seeds, run.physics)
        }
        ExecutorTool::Transitions {
            checkpoint,
            chunks,
            seeds,
            physics,
            modes,
            text_encoder_dir: dir,
        } => {
            if chunks < 2 {
                anyhow::bail!("--chunks must be at least 2 (the first chunk has no transition)");
            }
            let modes = modes
                .iter()
                .map(|m| ExtensionMode::parse(m).context("--modes"))
                .collect::<anyhow::Result<Vec<_>>>()?;
            let dir = text_encoder_dir(&dir, Path::new("."))?;
            // Fail on a bad checkpoint before printing the table.
            ExecutorModel::load(&checkpoint, &Device::Cpu)
                .with_context(|| format!("--checkpoint {}", checkpoint.display()))?;
            println!(
                "checkpoint {}, {chunks} chunks x {seeds} seeds per mode, feedback: {}",
                checkpoint.display(),
                if physics {
                    "bibo_sim (empty room)"
                } else {
                    "the reference itself"
                }
            );
            println!("| mode | transitions | mean a at transitions (m/s²) | mean a inside chunks (m/s²) | final root error (m) |");
            println!("|---|---|---|---|---|");
            for mode in modes {
                let mut at = Vec::new();
                let mut inside = Vec::new();
                let mut final_error = 0.0;
                for seed in 0..seeds {
                    let model = ExecutorModel::load(&checkpoint, &Device::Cpu)
                        .with_context(|| format!("--checkpoint {}", checkpoint.display()))?;
                    let text = TextEncoder::load(&dir, &Device::Cpu)
                        .with_context(|| format!("text encoder {}", dir.display()))?;
                    let params = OnlineParams {
                        mode,
                        seed,
                        ..OnlineParams::default()
                    };
                    let run = run_loop(OnlineExtender::new(model, text, params)?, chunks, physics)?;
                    at.extend(run.at_transitions);
                    inside.extend(run.inside);
                    final_error += run.final_error / seeds as f32;
                }
                println!(
                    "| {} | {} | {:.4} | {:.4} | {:.2} |",
                    mode.name(),
                    at.len(),
                    mean(&at),
                    mean(&inside),
                    final_error
                );
            }
            Ok(0)
        }
    }
}

/// The online extension of `run.checkpoint`, drawing `run.candidates` futures.
fn extender(run: &ClosedLoop) -> anyhow::Result<OnlineExtender> {
    let dir = text_encoder_dir(&run.text_encoder_dir, Path::new("."))?;
    let model = ExecutorModel::load(&run.checkpoint, &Device::Cpu)
        .with_context(|| format!("--checkpoint {}", run.checkpoint.display()))?;
    let text = TextEncoder::load(&dir, &Device::Cpu)
        .with_context(|| format!("text encoder {}", dir.display()))?;
    let params = OnlineParams {
        candidates: run.candidates,
        guidance: run.guidance.guidance()?,
        ..OnlineParams::default()
    };
    Ok(OnlineExtender::new(model, text, params)?)
}

/// `bibo online turn`: prints facing error (degrees) and drift (m) after each chunk.
fn turn_figures(
    mut ex: OnlineExtender,
    angle: f32,
    step: f32,
    caption: &str,
    chunks: usize,
    seeds: u64,
    physics: bool,
) -> anyhow::Result<i32> {
    let goal = rotated([1.0, 0.0], angle.to_radians());
    let max_step = if step > 0.0 { step.to_radians() } else { PI };
    println!("turn from +X to {angle}°, step {step}°, {caption:?}: facing error (°) / drift (m) after each chunk");
    let (mut errors, mut drifts) = (Vec::new(), Vec::new());
    for seed in 0..seeds {
        ex.restart(seed);
        let mut run = Lockstep::new(&mut ex, physics)?;
        let start = run.executed[0];
        let mut turn = TurnInPlace::begin([start[0][0], start[0][1]], facing_of(&start), goal);
        let mut row = Vec::new();
        for k in 0..chunks {
            let now = *run.executed.last().expect("frames");
            ex.set_command(Command {
                id: k as u32 + 1,
                caption: caption.into(),
                location: Some(turn.anchor),
                facing: Some(turn.command_facing(facing_of(&now), goal, max_step)),
                speed: Some(0.0),
                ..Command::default()
            })?;
            run.chunk(&mut ex)?;
            let end = *run.executed.last().expect("frames");
            let error = signed_angle(facing_of(&end), goal).abs().to_degrees();
            let drift = (end[0][0] - turn.anchor[0]).hypot(end[0][1] - turn.anchor[1]);
            row.push(format!("{error:.0}°/{drift:.2}"));
            if k + 1 == chunks {
                errors.push(error);
                drifts.push(drift);
            }
        }
        println!("seed {seed}: {}", row.join(" "));
    }
    let within = errors.iter().filter(|&&e| e <= 20.0).count();
    println!(
        "after {chunks} chunks: {within} of {seeds} within 20°, mean error {:.0}°, mean drift {:.2} m",
        mean(&errors),
        mean(&drifts)
    );
    Ok(0)
}

/// `bibo online sit`: prints, per seed, where the pelvis was lowest and how far that is
/// from the hips target.
fn sit_figures(
    mut ex: OnlineExtender,
    target: [f32; 3],
    refine: Option<([f32; 3], RootLimits)>,
    caption: &str,
    chunks: usize,
    seeds: u64,
    physics: bool,
) -> anyhow::Result<i32> {
    println!("sit, hips target {target:?} from standing at the origin facing +X, {caption:?}");
    let mut misses = Vec::new();
    let (mut held, mut after_first) = (0, 0);
    for seed in 0..seeds {
        ex.restart(seed);
        let mut run = Lockstep::new(&mut ex, physics)?;
        run.pelvis_target = refine;
        ex.set_command(Command {
            id: 1,
            caption: caption.into(),
            location: Some([0.0, 0.0]),
            facing: Some([1.0, 0.0]),
            joint_targets: vec![(Joint::Pelvis, target)],
            ..Command::default()
        })?;
        let mut heights = Vec::new();
        for _ in 0..chunks {
            run.chunk(&mut ex)?;
            heights.push(run.executed.last().expect("frames")[0][2]);
        }
        let low = run
            .executed
            .iter()
            .map(|p| p[0])
            .min_by(|a, b| a[2].total_cmp(&b[2]))
            .expect("frames");
        let miss = (0..3)
            .map(|k| (low[k] - target[k]).powi(2))
            .sum::<f32>()
            .sqrt();
        let cells: Vec<String> = heights.iter().map(|h| format!("{h:.2}")).collect();
        println!(
            "seed {seed}: lowest pelvis ({:.2}, {:.2}, {:.2}), {miss:.2} m from the target; pelvis height after each chunk {}",
            low[0], low[1], low[2], cells.join(" ")
        );
        misses.push(miss);
        // Held: a chunk after the first (the sitting down) ends with the pelvis at the seat.
        for h in &heights[1..] {
            held += usize::from((h - target[2]).abs() <= SEATED_TOLERANCE);
            after_first += 1;
        }
    }
    let within = misses.iter().filter(|&&m| m <= 0.25).count();
    println!(
        "{within} of {seeds} within 0.25 m, mean {:.2} m; {held} of {after_first} later chunks end seated (pelvis within {SEATED_TOLERANCE} m of the target's height)",
        mean(&misses)
    );
    Ok(0)
}

/// `bibo online lie`: prints, per seed, the torso's angle from horizontal and the pelvis's
/// miss after each chunk, and how many runs end lying on the targets.
fn lie_figures(
    mut ex: OnlineExtender,
    pelvis: [f32; 3],
    head: [f32; 3],
    caption: &str,
    chunks: usize,
    seeds: u64,
    physics: bool,
) -> anyhow::Result<i32> {
    println!("lie, pelvis target {pelvis:?}, head target {head:?} from standing at the origin facing +X, {caption:?}");
    let mut lying = 0;
    let (mut angles, mut misses) = (Vec::new(), Vec::new());
    for seed in 0..seeds {
        ex.restart(seed);
        let mut run = Lockstep::new(&mut ex, physics)?;
        ex.set_command(Command {
            id: 1,
            caption: caption.into(),
            joint_targets: vec![(Joint::Pelvis, pelvis), (Joint::Head, head)],
            ..Command::default()
        })?;
        let mut cells = Vec::new();
        let (mut angle, mut miss) = (0.0, 0.0);
        for _ in 0..chunks {
            run.chunk(&mut ex)?;
            let pose = run.executed.last().expect("frames");
            let (p, n) = (pose[Joint::Pelvis as usize], pose[Joint::Neck as usize]);
            let rise = (n[2] - p[2]).abs();
            angle = rise.atan2((n[0] - p[0]).hypot(n[1] - p[1])).to_degrees();
            miss = (0..3)
                .map(|k| (p[k] - pelvis[k]).powi(2))
                .sum::<f32>()
                .sqrt();
            cells.push(format!("{angle:.0}° {miss:.2} m"));
        }
        println!(
            "seed {seed}: torso from horizontal, pelvis miss after each chunk: {}",
            cells.join(", ")
        );
        lying += usize::from(angle <= LYING_DEGREES && miss <= LYING_MISS);
        angles.push(angle);
        misses.push(miss);
    }
    println!(
        "{lying} of {seeds} end lying (torso within {LYING_DEGREES}° of horizontal, pelvis within {LYING_MISS} m); mean {:.0}°, {:.2} m",
        mean(&angles),
        mean(&misses)
    );
    Ok(0)
}

/// `bibo online lie`'s criterion (issue #25): the torso within this of horizontal...
const LYING_DEGREES: f32 = 30.0;
/// ... and the pelvis within this of its target, metres.
const LYING_MISS: f32 = 0.15;

/// Metres from the hips target's height within which `bibo online sit` counts a chunk's last
/// pelvis seated.
const SEATED_TOLERANCE: f32 = 0.1;

/// `bibo online walk`: prints the distance table and the share ending within 0.5 m.
fn walk_figures(run_args: &ClosedLoop, chunks: usize) -> anyhow::Result<i32> {
    let mut ex = extender(run_args)?;
    let (seeds, physics) = (run_args.seeds, run_args.physics);
    let target = [2.0f32, 0.0];
    println!(
        "checkpoint {}, {} candidates, guidance {:?}, target 2 m ahead, distance (m) after each chunk",
        run_args.checkpoint.display(),
        run_args.candidates,
        run_args.guidance.guidance()?
    );
    let mut ends = Vec::new();
    for seed in 0..seeds {
        ex.restart(seed);
        let mut run = Lockstep::new(&mut ex, physics)?;
        ex.set_command(Command {
            id: 1,
            caption: "A person is walking.".into(),
            location: Some(target),
            ..Command::default()
        })?;
        let mut row = Vec::new();
        for _ in 0..chunks {
            run.chunk(&mut ex)?;
            let p = run.executed.last().expect("frames")[0];
            row.push((p[0] - target[0]).hypot(p[1] - target[1]));
        }
        let cells: Vec<String> = row.iter().map(|d| format!("{d:.2}")).collect();
        println!("seed {seed}: {}", cells.join(" "));
        ends.push(*row.last().expect("at least one chunk"));
    }
    let within = |m: f32| ends.iter().filter(|&&d| d <= m).count();
    println!(
        "after {chunks} chunks: {} of {seeds} within 0.5 m, {} within 0.2 m, mean {:.2} m",
        within(0.5),
        within(0.2),
        mean(&ends)
    );
    Ok(0)
}

fn mean(v: &[f32]) -> f32 {
    v.iter().sum::<f32>() / v.len().max(1) as f32
}

/// The walk of a run: 2 m ahead, then (halfway) 2 m to the left of that.
fn commands() -> [Command; 2] {
    let walk = |id, location| Command {
        id,
        caption: "A person is walking.".into(),
        location: Some(location),
        ..Command::default()
    };
    [walk(1, [2.0, 0.0]), walk(2, [2.0, 2.0])]
}

/// The paper's discontinuity at frame `n`: mean over joints of |p(n+1) + p(n−1) − 2 p(n)| / t².
pub fn joint_acceleration(prev: &WorldPose, at: &WorldPose, next: &WorldPose) -> f32 {
    let dt = 1.0 / FPS;
    (0..NUM_JOINTS)
        .map(|j| {
            (0..3)
                .map(|k| (next[j][k] + prev[j][k] - 2.0 * at[j][k]).powi(2))
                .sum::<f32>()
                .sqrt()
        })
        .sum::<f32>()
        / NUM_JOINTS as f32
        / (dt * dt)
}

/// What one lockstep run measured.
struct RunFigures {
    at_transitions: Vec<f32>,
    inside: Vec<f32>,
    final_error: f32,
}

/// Executes reference frames: unchanged, or in bibo_sim.
enum Executor {
    Kinematic,
    Physics(Box<Bridge>),
}

/// The online extension in lockstep with its executor, from a standing start at the origin
/// facing +X: each [`Lockstep::chunk`] generates the due chunk and executes it.
pub(crate) struct Lockstep {
    executor: Executor,
    /// The reference stream the simulator follows, by frame.
    pub stream: BTreeMap<i64, WorldPose>,
    /// The executed poses, from frame 0 (the reference itself when kinematic).
    pub executed: Vec<WorldPose>,
    /// The IK node's root refinement applied to each chunk: pelvis target and limits.
    pub pelvis_target: Option<([f32; 3], RootLimits)>,
}

impl Lockstep {
    /// Starts `ex` (freshly made or restarted) standing; `physics`: bibo_sim in an empty room.
    pub fn new(ex: &mut OnlineExtender, physics: bool) -> anyhow::Result<Self> {
        let start = StartPose {
            position: [0.0, 0.0],
            yaw: 0.0,
        };
        let executor = if physics {
            let scene = Scene {
                name: "empty".into(),
                room_type: RoomType::LivingRoom,
                floor: vec![[-10.0, -10.0], [10.0, -10.0], [10.0, 10.0], [-10.0, 10.0]],
                wall_height: 2.5,
                objects: Vec::new(),
            };
            let config = SimConfig {
                start,
                ..SimConfig::default()
            };
            Executor::Physics(Box::new(Bridge::new(&scene, &config)?))
        } else {
            Executor::Kinematic
        };
        let first = match &executor {
            Executor::Physics(b) => b.initial_feedback().joints,
            Executor::Kinematic => bibo_sim::poses::standing_frame(start.position, start.yaw),
        };
        ex.observe(0, first)?;
        Ok(Self {
            executor,
            stream: BTreeMap::from([(0, first)]),
            executed: vec![first],
            pelvis_target: None,
        })
    }

    /// Generates the due chunk and executes its new frames; returns the chunk's first new
    /// frame and how many of its frames it brought.
    pub fn chunk(&mut self, ex: &mut OnlineExtender) -> anyhow::Result<(i64, usize)> {
        let trigger = ex
            .due()
            .context("lockstep: a chunk is due once the buffer ran out")?;
        let mut chunk = ex.generate(trigger)?;
        if let Some((target, limits)) = self.pelvis_target {
            let mut flat: Vec<f32> = chunk.frames.iter().flatten().flatten().copied().collect();
            let before = self.stream.get(&(chunk.start_frame - 1)).map(|p| p[0]);
            refine_root(&mut flat, chunk.frames.len(), target, limits, before);
            for (frame, values) in chunk
                .frames
                .iter_mut()
                .zip(flat.chunks_exact(NUM_JOINTS * 3))
            {
                for (joint, xyz) in frame.iter_mut().zip(values.chunks_exact(3)) {
                    joint.copy_from_slice(xyz);
                }
            }
        }
        let last_executed = self.executed.len() as i64 - 1;
        // Frames up to the last executed one are stale: the simulator drops them.
        let first_new = chunk.start_frame.max(last_executed + 1);
        let skip = (first_new - chunk.start_frame) as usize;
        self.stream.split_off(&first_new);
        for (i, pose) in chunk.frames.iter().enumerate().skip(skip) {
            self.stream.insert(chunk.start_frame + i as i64, *pose);
        }
        match &mut self.executor {
            Executor::Kinematic => {
                for (&f, pose) in self.stream.range(first_new..) {
                    ex.observe(f, *pose)?;
                    self.executed.push(*pose);
                }
            }
            Executor::Physics(bridge) => {
                let frames: Vec<WorldPose> = chunk.frames[skip..].to_vec();
                bridge
                    .accept(&motion_chunk(first_new as u32, FPS, &frames))
                    .map_err(|e| anyhow::anyhow!("simulator refused chunk: {e}"))?;
                while let Some(fb) = bridge.step_queued() {
                    let fb = fb?;
                    ex.observe(fb.frame as i64, fb.joints)?;
                    self.executed.push(fb.joints);
                }
            }
        }
        Ok((first_new, chunk.frames.len() - skip))
    }
}

fn run_loop(mut ex: OnlineExtender, chunks: usize, physics: bool) -> anyhow::Result<RunFigures> {
    let mut run = Lockstep::new(&mut ex, physics)?;
    let mut figures = RunFigures {
        at_transitions: Vec::new(),
        inside: Vec::new(),
        final_error: 0.0,
    };
    let [walk, turn] = commands();
    let target = turn.location.expect("a location");
    ex.set_command(walk)?;
    for k in 0..chunks {
        if k == chunks / 2 {
            ex.set_command(turn.clone())?;
        }
        let (first_new, new_frames) = run.chunk(&mut ex)?;
        let stream = &run.stream;
        if k > 0 {
            figures.at_transitions.push(joint_acceleration(
                &stream[&(first_new - 1)],
                &stream[&first_new],
                &stream[&(first_new + 1)],
            ));
        }
        for f in first_new + 1..first_new + new_frames as i64 - 1 {
            figures.inside.push(joint_acceleration(
                &stream[&(f - 1)],
                &stream[&f],
                &stream[&(f + 1)],
            ));
        }
    }
    let pelvis = run.stream.last_key_value().expect("frames").1[0];
    figures.final_error =
        ((pelvis[0] - target[0]).powi(2) + (pelvis[1] - target[1]).powi(2)).sqrt();
    Ok(figures)
}
