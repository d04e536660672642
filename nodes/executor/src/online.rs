//! The online extension (paper 3.3): keeps the reference buffer (the generated motion M_g,
//! numbered by simulation frame) and the executed motion M_a (the simulator's last frames),
//! and on a trigger generates the next chunk: encode M_a and M_g, denoise S_f conditioned on
//! the command and S_a, decode `[S_g : S_f]` jointly, and place the new frames in the world
//! after the last frame they continue. No DDS here; the `executor` node wires it.
//!
//! Frames are world-frame joint positions (Z up, 22 HumanML3D joints). Feature row `t` of a
//! motion describes frame `t` and the step to frame `t + 1` (the codec's convention), so the
//! row of the last prefix frame carries the step into the first generated frame.

use std::collections::{BTreeMap, VecDeque};

use bibo_core::skeleton::{hml_to_world, world_to_hml, Joint, KEY_JOINTS, NUM_JOINTS};
use bibo_motion::codec::{encode, recover_from_ric, CodecMode};
use bibo_motion::controls::facing;
use bibo_motion::{Features, Pose, FEATURE_DIM};
use candle_core::Tensor;
use serde::{Deserialize, Serialize};

use crate::control::{ControlInput, KEY_JOINT_COUNT};
use crate::guidance::Guidance;
use crate::model::{Decoding, ExecutorModel, GenerationRequest};
use crate::rng::SeededRng;
use crate::selection::{best_candidate, control_cost};
use crate::text::TextEncoder;
use crate::{ExecutorError, Result};

/// Joint positions of one frame in the world frame (Z up), metres.
pub type WorldPose = [[f32; 3]; NUM_JOINTS];

/// What the new motion is extended from and decoded with (the paper's ablations, Table 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExtensionMode {
    /// Condition on S_a (executed), decode `[S_g : S_f]` (BiBo).
    #[default]
    Full,
    /// Condition on S_a and decode `[S_a : S_f]`: extend the executed motion ("w/o Gen.").
    ExecutedOnly,
    /// Condition on S_g and decode `[S_g : S_f]`, ignoring feedback ("w/o Act.").
    GeneratedOnly,
    /// Condition on S_a and decode S_f alone.
    NoJointDecoding,
}

impl ExtensionMode {
    /// Every mode, the paper's design first.
    pub const ALL: [ExtensionMode; 4] = [
        ExtensionMode::Full,
        ExtensionMode::ExecutedOnly,
        ExtensionMode::GeneratedOnly,
        ExtensionMode::NoJointDecoding,
    ];

    /// The mode's parameter spelling.
    pub fn name(self) -> &'static str {
        match self {
            ExtensionMode::Full => "full",
            ExtensionMode::ExecutedOnly => "executed_only",
            ExtensionMode::GeneratedOnly => "generated_only",
            ExtensionMode::NoJointDecoding => "no_joint_decoding",
        }
    }

    /// Parses a parameter spelling; the error lists the valid ones.
    pub fn parse(name: &str) -> Result<ExtensionMode> {
        Self::ALL
            .into_iter()
            .find(|m| m.name() == name)
            .ok_or_else(|| {
                let valid: Vec<_> = Self::ALL.iter().map(|m| m.name()).collect();
                ExecutorError::input("mode", format!("{name:?} is not one of {valid:?}"))
            })
    }
}

/// When a new chunk is generated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TriggerPolicy {
    /// Generate when a command with a new id arrives.
    pub on_new_command: bool,
    /// A new command waits until this many frames were executed since the last generation
    /// (the state machine renumbers its command whenever a waypoint or speed changes).
    pub min_command_interval_frames: u64,
    /// Generate when at most this many generated frames are left to execute.
    pub low_water_frames: u64,
    /// A new command's chunk starts right after the last executed frame, replacing the
    /// queued rest; otherwise it is appended after the buffer.
    pub replan_on_command: bool,
}

impl Default for TriggerPolicy {
    fn default() -> Self {
        TriggerPolicy {
            on_new_command: true,
            min_command_interval_frames: 10,
            low_water_frames: 10,
            replan_on_command: true,
        }
    }
}

/// Settings of the online extension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OnlineParams {
    /// What the extension conditions on and decodes with.
    pub mode: ExtensionMode,
    /// When to generate.
    pub trigger: TriggerPolicy,
    /// A location target farther than this (metres) is pulled in to this distance, the
    /// most a 40-frame future covers in the training data.
    pub max_reach: f32,
    /// Seed of the generations (each one mixes in its index).
    pub seed: u64,
    /// When the agent's root is farther than this (metres) from the reference's, the next
    /// chunk is placed at the agent instead of continuing the reference in place.
    pub resync_distance: f32,
    /// Futures drawn per generation (one batch, different noise); the one whose end best
    /// meets the command's targets is kept (`selection`). 1: the paper's single draw.
    pub candidates: usize,
    /// Gradient guidance of each draw towards the command's targets (`guidance`); off
    /// (iterations 0) is the paper's sampler.
    pub guidance: Guidance,
}

impl Default for OnlineParams {
    fn default() -> Self {
        OnlineParams {
            mode: ExtensionMode::Full,
            trigger: TriggerPolicy::default(),
            max_reach: 2.5,
            seed: 0,
            resync_distance: 0.3,
            candidates: 1,
            guidance: Guidance::DEFAULT,
        }
    }
}

/// What the executor is asked to do, in the world frame (an `ExecutorCommand` without DDS).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Command {
    /// Increases with every new command.
    pub id: u32,
    /// Motion caption, e.g. "A person is walking.".
    pub caption: String,
    /// Target root location on the floor (x, y).
    pub location: Option<[f32; 2]>,
    /// Target facing direction on the floor plane (x, y), any length > 0.
    pub facing: Option<[f32; 2]>,
    /// Target root speed, m/s.
    pub speed: Option<f32>,
    /// Key-joint targets (joint, world position); joints outside `KEY_JOINTS` are ignored.
    pub joint_targets: Vec<(Joint, [f32; 3])>,
}

impl Command {
    /// Errors naming the first non-finite field (`command.location`, ...).
    pub fn validate(&self) -> Result<()> {
        let check = |field: String, v: &[f32]| -> Result<()> {
            match v.iter().find(|x| !x.is_finite()) {
                Some(bad) => Err(ExecutorError::input(
                    format!("command {}: {field}", self.id),
                    format!("non-finite value {bad}"),
                )),
                None => Ok(()),
            }
        };
        if let Some(l) = &self.location {
            check("location".into(), l)?;
        }
        if let Some(f) = &self.facing {
            check("facing".into(), f)?;
            if f[0] == 0.0 && f[1] == 0.0 {
                return Err(ExecutorError::input(
                    format!("command {}: facing", self.id),
                    "zero vector has no direction",
                ));
            }
        }
        if let Some(s) = self.speed {
            check("speed".into(), &[s])?;
        }
        for (joint, p) in &self.joint_targets {
            check(format!("joint_targets.{}", joint.name()), p)?;
        }
        Ok(())
    }
}

/// Why a chunk was generated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trigger {
    /// A command with a new id.
    NewCommand,
    /// The buffer ran low.
    BufferLow,
}

/// A generated chunk: consecutive world-frame poses from `start_frame` at 20 fps.
#[derive(Debug, Clone, PartialEq)]
pub struct Chunk {
    /// The command the chunk answers.
    pub command_id: u32,
    /// Simulation frame of the first pose.
    pub start_frame: i64,
    /// The poses.
    pub frames: Vec<WorldPose>,
    /// What caused it.
    pub trigger: Trigger,
}

/// A pose placed on the floor plane: root position and heading (0 faces world +X).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootFrame {
    /// Pelvis position on the floor (x, y).
    pub position: [f32; 2],
    /// Heading angle about Z, radians (0 = +X, π/2 = +Y).
    pub heading: f32,
}

impl RootFrame {
    /// The root frame of a world pose: pelvis and the hips/shoulders facing.
    pub fn of(pose: &WorldPose) -> RootFrame {
        let p = pose[Joint::Pelvis as usize];
        RootFrame {
            position: [p[0], p[1]],
            heading: hml_heading(&to_hml(pose)),
        }
    }

    /// A world vector on the floor plane in this frame's heading axes (+X forward, +Y left).
    pub(crate) fn rotate_in(&self, d: [f32; 2]) -> [f32; 2] {
        let (s, c) = self.heading.sin_cos();
        [c * d[0] + s * d[1], -s * d[0] + c * d[1]]
    }

    /// The command's targets relative to this frame, in ControlInput's convention.
    pub fn control(&self, command: &Command, max_reach: f32) -> ControlInput {
        let location = command.location.map(|l| {
            let rel = self.rotate_in([l[0] - self.position[0], l[1] - self.position[1]]);
            let dist = (rel[0] * rel[0] + rel[1] * rel[1]).sqrt();
            let scale = if dist > max_reach {
                max_reach / dist
            } else {
                1.0
            };
            [rel[0] * scale, rel[1] * scale]
        });
        let facing = command
            .facing
            .map(|f| wrap_angle(f[1].atan2(f[0]) - self.heading));
        let mut key_joints = [None; KEY_JOINT_COUNT];
        for (joint, p) in &command.joint_targets {
            if let Some(slot) = KEY_JOINTS.iter().position(|k| k == joint) {
                let rel = self.rotate_in([p[0] - self.position[0], p[1] - self.position[1]]);
                key_joints[slot] = Some([rel[0], rel[1], p[2]]);
            }
        }
        ControlInput {
            location,
            facing,
            speed: command.speed,
            key_joints,
        }
    }
}

/// An angle wrapped to (−π, π].
fn wrap_angle(a: f32) -> f32 {
    let tau = std::f32::consts::TAU;
    let w = a.rem_euclid(tau);
    if w > std::f32::consts::PI {
        w - tau
    } else {
        w
    }
}

fn to_hml(pose: &WorldPose) -> Pose {
    pose.map(world_to_hml)
}

/// Heading of a HumanML3D-frame pose as a world angle: HumanML3D yaw 0 faces +Z, which is
/// world +X, and yaw π/2 faces HumanML3D +X, which is world +Y.
fn hml_heading(pose: &Pose) -> f32 {
    let [s, c] = facing(pose);
    s.atan2(c)
}

/// Moves HumanML3D-frame poses so that `poses[0]` has the root frame `anchor`, and converts
/// them to the world frame. Heights are kept: features measure them from the floor.
fn place(poses: &[Pose], anchor: RootFrame) -> Vec<WorldPose> {
    let first = poses[0][Joint::Pelvis as usize];
    let turn = anchor.heading - hml_heading(&poses[0]);
    let (s, c) = turn.sin_cos();
    poses
        .iter()
        .map(|pose| {
            pose.map(|p| {
                // In HumanML3D axes a heading increase turns +Z towards +X.
                let (dx, dz) = (p[0] - first[0], p[2] - first[2]);
                let hml = [
                    anchor.position[1] + c * dx + s * dz,
                    p[1],
                    anchor.position[0] - s * dx + c * dz,
                ];
                hml_to_world(hml)
            })
        })
        .collect()
}

/// World poses of feature rows (flat, whole rows), the first one placed at `anchor`: the
/// inverse of [`feature_rows`] up to where the motion starts.
pub fn poses_from_rows(rows: Vec<f32>, anchor: RootFrame) -> Vec<WorldPose> {
    let features = Features::from_flat(rows).expect("whole feature rows");
    place(&recover_from_ric(&features), anchor)
}

/// Feature rows of consecutive world poses (one fewer than poses), causal codec on the
/// world floor. `what` names the motion in errors.
pub fn feature_rows(poses: &[WorldPose], what: &str) -> Result<Vec<[f32; FEATURE_DIM]>> {
    let hml: Vec<Pose> = poses.iter().map(to_hml).collect();
    let encoded = encode(&hml, CodecMode::Causal { floor_height: 0.0 })
        .map_err(|e| ExecutorError::input(what, e.to_string()))?;
    let f = &encoded.features;
    Ok((0..f.rows())
        .map(|t| f.row(t).try_into().expect("rows are FEATURE_DIM wide"))
        .collect())
}

/// One frame of the reference buffer: the pose published and its feature row.
#[derive(Debug, Clone)]
struct ReferenceFrame {
    pose: WorldPose,
    row: [f32; FEATURE_DIM],
}

/// The online extension state machine around an [`ExecutorModel`].
pub struct OnlineExtender {
    model: ExecutorModel,
    text: TextEncoder,
    params: OnlineParams,
    /// The last `prefix_frames + 1` executed frames (frame index, pose), oldest first.
    executed: VecDeque<(i64, WorldPose)>,
    /// Generated (or stance) frames by simulation frame index.
    reference: BTreeMap<i64, ReferenceFrame>,
    command: Option<Command>,
    command_pending: bool,
    last_generation_at: Option<i64>,
    generations: u64,
}

impl std::fmt::Debug for OnlineExtender {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("OnlineExtender")
            .field("params", &self.params)
            .field("generations", &self.generations)
            .finish_non_exhaustive()
    }
}

impl OnlineExtender {
    /// Wraps a model (which must work on 263-d features) and the caption encoder.
    pub fn new(model: ExecutorModel, text: TextEncoder, params: OnlineParams) -> Result<Self> {
        let m = &model.config.model;
        if m.feature_dim != FEATURE_DIM || m.text_dim != text.dim() {
            return Err(ExecutorError::input(
                "model",
                format!(
                    "feature_dim {} and text_dim {} do not match the codec's {FEATURE_DIM} and the caption encoder's {}",
                    m.feature_dim,
                    m.text_dim,
                    text.dim()
                ),
            ));
        }
        if params.candidates == 0 {
            return Err(ExecutorError::input("candidates", "must be at least 1"));
        }
        for (name, v) in [
            ("max_reach", params.max_reach),
            ("resync_distance", params.resync_distance),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ExecutorError::input(
                    name,
                    format!("{v} is not a positive number"),
                ));
            }
        }
        Ok(OnlineExtender {
            model,
            text,
            params,
            executed: VecDeque::new(),
            reference: BTreeMap::new(),
            command: None,
            command_pending: false,
            last_generation_at: None,
            generations: 0,
        })
    }

    /// Forgets every frame, command and generation and takes `seed`, as a new extender
    /// would, keeping the loaded model and caption cache.
    pub fn restart(&mut self, seed: u64) {
        self.params.seed = seed;
        self.executed.clear();
        self.reference.clear();
        self.command = None;
        self.command_pending = false;
        self.last_generation_at = None;
        self.generations = 0;
    }

    /// The settings in use.
    pub fn params(&self) -> &OnlineParams {
        &self.params
    }

    /// The model.
    pub fn model(&self) -> &ExecutorModel {
        &self.model
    }

    fn prefix(&self) -> usize {
        self.model.config.model.prefix_frames
    }

    /// The last executed frame index, once any feedback arrived.
    pub fn last_executed(&self) -> Option<i64> {
        self.executed.back().map(|(f, _)| *f)
    }

    /// The last frame generated so far (the end of the reference buffer).
    pub fn buffer_end(&self) -> Option<i64> {
        self.reference.last_key_value().map(|(f, _)| *f)
    }

    /// Generated frames not executed yet.
    pub fn frames_left(&self) -> i64 {
        match (self.buffer_end(), self.last_executed()) {
            (Some(end), Some(done)) => (end - done).max(0),
            _ => 0,
        }
    }

    /// Records one executed frame. The first one also fills the reference buffer with the
    /// stance prefix: that pose held still.
    pub fn observe(&mut self, frame: i64, pose: WorldPose) -> Result<()> {
        if let Some(j) = pose.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
            return Err(ExecutorError::input(
                format!("feedback frame {frame}"),
                format!("joint {} is not finite", Joint::ALL[j].name()),
            ));
        }
        if self.last_executed().is_some_and(|last| frame <= last) {
            return Ok(());
        }
        if self.executed.is_empty() {
            self.hold(pose, frame - self.prefix() as i64 + 1, frame)?;
        }
        self.executed.push_back((frame, pose));
        while self.executed.len() > self.prefix() + 1 {
            self.executed.pop_front();
        }
        // Keep what the next M_g can need: frames after the oldest executed one.
        let keep_from = frame - 2 * self.prefix() as i64;
        self.reference = self.reference.split_off(&keep_from);
        Ok(())
    }

    /// Fills the reference frames `from..=to` with `pose` held still (zero-velocity rows).
    fn hold(&mut self, pose: WorldPose, from: i64, to: i64) -> Result<()> {
        let row = feature_rows(&[pose, pose], "stance pose")?[0];
        for f in from..=to {
            self.reference.insert(f, ReferenceFrame { pose, row });
        }
        Ok(())
    }

    /// Takes a command; a new id makes it pending. A non-finite field is an error and the
    /// command is not taken.
    pub fn set_command(&mut self, command: Command) -> Result<()> {
        command.validate()?;
        let new = self.command.as_ref().is_none_or(|c| c.id != command.id);
        self.command_pending |= new;
        self.command = Some(command);
        Ok(())
    }

    /// What would trigger a generation now, if anything.
    pub fn due(&self) -> Option<Trigger> {
        let now = self.last_executed()?;
        self.command.as_ref()?;
        let t = &self.params.trigger;
        let since = self.last_generation_at.map(|g| now - g);
        if self.command_pending
            && (self.last_generation_at.is_none()
                || (t.on_new_command && since >= Some(t.min_command_interval_frames as i64)))
        {
            return Some(Trigger::NewCommand);
        }
        (self.frames_left() <= t.low_water_frames as i64).then_some(Trigger::BufferLow)
    }

    /// Generates a chunk if one is due.
    pub fn step(&mut self) -> Result<Option<Chunk>> {
        match self.due() {
            Some(trigger) => self.generate(trigger).map(Some),
            None => Ok(None),
        }
    }

    /// Generates the next chunk now.
    pub fn generate(&mut self, trigger: Trigger) -> Result<Chunk> {
        let (now, _) = *self
            .executed
            .back()
            .ok_or_else(|| ExecutorError::input("feedback", "no executed frame yet"))?;
        let command = self
            .command
            .clone()
            .ok_or_else(|| ExecutorError::input("command", "no command yet"))?;
        let prefix = self.prefix() as i64;
        let mode = self.params.mode;
        let (executed_poses, executed_rows) = self.executed_motion()?;
        // `start` is the first generated frame; the anchor is the frame before it, whose
        // feature row steps into it and whose root frame places the new motion.
        let (start, generated_rows, anchor_row, mut anchor) = if mode == ExtensionMode::ExecutedOnly
        {
            // The executed rows end at frame now − 1, stepping to frame now.
            let last = executed_rows.len() - 1;
            (
                now,
                None,
                executed_rows[last],
                RootFrame::of(&executed_poses[last]),
            )
        } else {
            let end = self.buffer_end().expect("the stance fills the buffer");
            let replan = trigger == Trigger::NewCommand && self.params.trigger.replan_on_command;
            let start = if replan || end < now {
                now + 1
            } else {
                end + 1
            };
            if end < start - 1 {
                // The simulator held the last pose while starved (real time): hold it too.
                let pose = self.reference[&end].pose;
                self.hold(pose, end + 1, start - 1)?;
            }
            let rows = self.reference_rows(start - prefix, start)?;
            let before = &self.reference[&(start - 1)];
            (start, Some(rows), before.row, RootFrame::of(&before.pose))
        };
        if let Some(drift) = self.drift(now) {
            anchor.position = [anchor.position[0] + drift[0], anchor.position[1] + drift[1]];
        }
        let control = anchor.control(&command, self.params.max_reach);
        let generated = generated_rows.as_ref().unwrap_or(&executed_rows);
        let (condition, previous, decoding) = match mode {
            ExtensionMode::Full => (&executed_rows, generated, Decoding::Joint),
            ExtensionMode::ExecutedOnly => (&executed_rows, &executed_rows, Decoding::Joint),
            ExtensionMode::GeneratedOnly => (generated, generated, Decoding::Joint),
            ExtensionMode::NoJointDecoding => (&executed_rows, generated, Decoding::FutureAlone),
        };
        let device = self.model.device().clone();
        let tensor = |rows: &[[f32; FEATURE_DIM]]| {
            Tensor::from_vec(
                rows.iter().flatten().copied().collect::<Vec<f32>>(),
                (1, rows.len(), FEATURE_DIM),
                &device,
            )
        };
        let n = self.params.candidates;
        let executed = tensor(condition)?.repeat((n, 1, 1))?;
        let previous = tensor(previous)?.repeat((n, 1, 1))?;
        let caption = Tensor::from_vec(
            self.text.embed(&command.caption)?,
            (1, self.text.dim()),
            &device,
        )?
        .repeat((n, 1))?;
        let seed =
            SeededRng::new(self.params.seed ^ self.generations.wrapping_mul(0x9E37_79B9_7F4A_7C15))
                .next_u64();
        let futures = self.model.generate_guided(
            &GenerationRequest {
                executed: &executed,
                previous: &previous,
                caption: &caption,
                controls: &vec![control.clone(); n],
                seed,
            },
            decoding,
            self.params.guidance,
        )?;
        crate::model::check_finite("generated motion", &futures)?;
        let mut candidates = Vec::with_capacity(n);
        for b in 0..n {
            let future: Vec<f32> = futures.get(b)?.flatten_all()?.to_vec1()?;
            let mut rows = anchor_row.to_vec();
            rows.extend_from_slice(&future);
            let frames: Vec<WorldPose> = poses_from_rows(rows, anchor)[1..].to_vec();
            let cost = control_cost(&control, anchor, &frames);
            candidates.push((future, frames, cost));
        }
        let costs: Vec<f32> = candidates.iter().map(|c| c.2).collect();
        let best = best_candidate(&costs).expect("at least one candidate");
        let (future, frames, _) = candidates.swap_remove(best);
        self.reference.split_off(&start);
        for (k, pose) in frames.iter().enumerate() {
            let row: [f32; FEATURE_DIM] = future[k * FEATURE_DIM..(k + 1) * FEATURE_DIM]
                .try_into()
                .expect("whole rows");
            self.reference
                .insert(start + k as i64, ReferenceFrame { pose: *pose, row });
        }
        self.generations += 1;
        self.last_generation_at = Some(now);
        if trigger == Trigger::NewCommand || self.command_pending {
            self.command_pending = false;
        }
        Ok(Chunk {
            command_id: command.id,
            start_frame: start,
            frames,
            trigger,
        })
    }

    /// The executed motion's last `prefix_frames + 1` frames (the oldest repeated while
    /// fewer have been executed: the stance) and their `prefix_frames` feature rows.
    fn executed_motion(&self) -> Result<(Vec<WorldPose>, Vec<[f32; FEATURE_DIM]>)> {
        let need = self.prefix() + 1;
        let oldest = self.executed.front().expect("checked by the caller").1;
        let mut poses: Vec<WorldPose> =
            std::iter::repeat_n(oldest, need - self.executed.len()).collect();
        poses.extend(self.executed.iter().map(|(_, p)| *p));
        let rows = feature_rows(&poses, "executed motion")?;
        Ok((poses, rows))
    }

    /// How far the agent's root is from the reference's at frame `now`, when more than
    /// `resync_distance` (pushed or blocked) or whenever the command has a pelvis target:
    /// the new motion is moved by it, so that the reference does not run away from the
    /// agent. The IK node moves a chunk with a pelvis target on the floor (up to 0.6 m), so
    /// the body is not where this executor's own reference is; continuing that reference
    /// undid the move at every new chunk, a jump the body sat back down from.
    fn drift(&self, now: i64) -> Option<[f32; 2]> {
        if self.params.mode == ExtensionMode::ExecutedOnly {
            return None;
        }
        let agent = self.executed.back()?.1[Joint::Pelvis as usize];
        let reference = self.reference.get(&now)?.pose[Joint::Pelvis as usize];
        let d = [agent[0] - reference[0], agent[1] - reference[1]];
        let moved_downstream = self.command.as_ref().is_some_and(|c| {
            c.joint_targets
                .iter()
                .any(|(joint, _)| *joint == Joint::Pelvis)
        });
        (moved_downstream || (d[0] * d[0] + d[1] * d[1]).sqrt() > self.params.resync_distance)
            .then_some(d)
    }

    /// The reference rows of frames `from..to`.
    fn reference_rows(&self, from: i64, to: i64) -> Result<Vec<[f32; FEATURE_DIM]>> {
        (from..to)
            .map(|f| {
                self.reference.get(&f).map(|r| r.row).ok_or_else(|| {
                    ExecutorError::input(
                        "reference buffer",
                        format!("generated frame {f} is missing"),
                    )
                })
            })
            .collect()
    }
}
