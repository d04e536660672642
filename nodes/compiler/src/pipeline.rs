//! The compiler's planning loop (paper C.1–C.2): on a new instruction, an action completing
//! or failing, or every `replan_frames` frames, it asks the [`Backend`]'s stages in turn and
//! produces action commands for the state machine.
//!
//! A started action goes through attribute analysis (majority vote over `instances`
//! answers), the conflict check against the ongoing actions ([`crate::conflict`]), pose
//! reasoning (direction label → stand point [`DIRECTION_GAP`](bibo_core::labels::DIRECTION_GAP)
//! beyond the anchor for non-distal actions; distal: distance label and facing arrow) and
//! key-joint generation (objects under 0.25 m on every side: their centre; larger ones: a
//! surface point, pushing when the backend says force is needed; the state machine moves a
//! pushing target to the centre once the joint is there). Without image labels
//! (`image_labels: false`, the paper's ablation) pose reasoning is one stand-pose question
//! answered in world coordinates, and the key-joint questions show no grid.
//!
//! Rule-based reflection: an answer in the wrong format is asked again (at most
//! `format_retries` times, no note); a conflict or implausible answer (an object the scene
//! lacks, a label not offered, a joint target out of reach) rolls the action back with a
//! [`ReflectionNote`] saying why and what might fix it, and the planner is asked again (at
//! most `max_reflections` per instruction).

use std::sync::Arc;

use bibo_core::labels::{DirectionLabel, DistanceLabel, FacingLabel};
use bibo_core::scene::{Scene, SceneObject};
use bibo_core::skeleton::Joint;
use bibo_msgs::geometry_msgs::{Point, Vector3};
use bibo_msgs::{ActionCommand, ActionStatus, AgentStatus, JointTarget};
use bibo_navigator::mapping::ObstacleMap;
use bibo_state_machine::geometry::{rotate_to_world, yaw_of};
use bibo_state_machine::merge::merge_captions;
use serde::{Deserialize, Serialize};

use crate::backend::{
    ActionReport, AgentSnapshot, AttributeQuery, Attributes, Backend, DirectionQuery, Exchange,
    InteractionKind, JointMode, JointQuery, KeyJoint, PlanAnswer, PlanQuery, PoseQuery, Progress,
    RefineQuery, ReflectionNote, Stage, StageContext, StageError,
};
use crate::conflict::conflict;
use crate::grid::ObjectGrid;
use crate::vote::vote_attributes;

/// Objects under this size on every side are grasped at their centre, metres.
pub const SMALL_OBJECT: f32 = 0.25;
/// Distance labels offered along a direction (0.5 m to 4.5 m).
pub const DISTANCE_LABELS: u8 = 5;
/// Farthest a hand or foot target may be from the stand point on the floor, metres.
pub const LIMB_REACH: f32 = 1.2;
/// Farthest a pelvis or head target may be from the stand point on the floor, metres (lying
/// down on a bed reaches across it).
pub const BODY_REACH: f32 = 2.5;

/// The pipeline's limits (`config/compiler.yaml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PipelineParams {
    /// Attribute-analysis instances voted over.
    pub instances: usize,
    /// Plan again after this many frames without another trigger.
    pub replan_frames: u32,
    /// Most next-action rounds per trigger.
    pub max_rounds: usize,
    /// Most re-asks of one stage after format violations.
    pub format_retries: usize,
    /// Most reflections (rollbacks with a note) per instruction.
    pub max_reflections: usize,
    /// Frames per second of the simulation (elapsed time in the agent's state).
    pub fps: f32,
    /// Ask for image labels (direction and distance markers, facing arrows, the key-joint
    /// grid); false: the stand pose and joint points are asked as coordinates (the paper's
    /// "w/o image labels" ablation).
    pub image_labels: bool,
}

impl Default for PipelineParams {
    fn default() -> Self {
        PipelineParams {
            instances: 5,
            replan_frames: 150,
            max_rounds: 6,
            format_retries: 2,
            max_reflections: 3,
            fps: 20.0,
            image_labels: true,
        }
    }
}

impl PipelineParams {
    /// Checks the limits are usable.
    pub fn validate(&self) -> Result<(), String> {
        if self.instances == 0 || self.max_rounds == 0 || self.replan_frames == 0 {
            return Err("instances, max_rounds and replan_frames must be at least 1".into());
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(format!("fps must be positive, got {}", self.fps));
        }
        Ok(())
    }
}

/// Checks a refinement's instructions before they are planned: each must read as an
/// instruction (hold a word of two or more letters: `>>>99<<<` is no instruction) and all
/// together must fit the limit a user's instruction has (`max_bytes`), since they are sent
/// back in every later request. A violation is a format error: the stage is asked again.
pub fn check_refined(
    instructions: Vec<String>,
    max_bytes: usize,
) -> Result<Vec<String>, StageError> {
    let bytes: usize = instructions.iter().map(|i| i.len() + 1).sum();
    if bytes > max_bytes {
        return Err(StageError::Format(format!(
            "the refined instructions are {bytes} bytes, over the {max_bytes}-byte limit of \
             an instruction (max_instruction_bytes)"
        )));
    }
    if let Some(bad) = instructions.iter().find(|i| !has_word(i)) {
        let shown: String = bad.chars().take(80).collect();
        return Err(StageError::Format(format!(
            "refined instruction {shown:?} is not an instruction: it has no word"
        )));
    }
    Ok(instructions)
}

/// Whether `text` holds two letters in a row (a word of any script).
fn has_word(text: &str) -> bool {
    let mut run = 0;
    for c in text.chars() {
        run = if c.is_alphabetic() { run + 1 } else { 0 };
        if run >= 2 {
            return true;
        }
    }
    false
}

/// Why planning was invoked.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Trigger {
    /// A new user instruction.
    Instruction,
    /// An action completed or failed.
    ActionEnded,
    /// `replan_frames` passed.
    Period,
}

/// Where the current instruction stands.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CompilerState {
    /// No instruction.
    Idle,
    /// Actions are being planned or executed.
    Running,
    /// Every action was done and stopped.
    Finished,
    /// The instruction cannot be (or was not) carried out; the reason.
    Failed(String),
}

/// One stage call, for the saved planning step.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StageLog {
    /// The stage.
    pub stage: Stage,
    /// The action concerned (empty for refinement).
    pub action: String,
    /// The query's essentials.
    pub query: serde_json::Value,
    /// The answer, or the error.
    pub answer: serde_json::Value,
}

/// What one planning step did.
#[derive(Debug, Clone)]
pub struct StepOutcome {
    /// Why it ran.
    pub trigger: Trigger,
    /// Commands for the state machine, in order.
    pub commands: Vec<ActionCommand>,
    /// Where the instruction stands afterwards.
    pub state: CompilerState,
    /// Every stage call.
    pub log: Vec<StageLog>,
    /// The backend's raw exchanges (prompts, answers, images).
    pub exchanges: Vec<Exchange>,
}

/// A started action the state machine runs.
#[derive(Debug, Clone)]
struct Planned {
    action: String,
    attributes: Attributes,
    command: ActionCommand,
    progress: Progress,
    elapsed_s: f32,
    reason: String,
}

impl Planned {
    fn report(&self) -> ActionReport {
        ActionReport {
            action: self.action.clone(),
            caption: self.attributes.caption.clone(),
            progress: self.progress,
            elapsed_s: self.elapsed_s,
            reason: self.reason.clone(),
        }
    }
}

/// Where the agent stands for an action.
struct StandPose {
    /// Stand point, anchor frame.
    location: [f32; 2],
    /// Stand point, world.
    stand: [f32; 2],
    /// Unit facing, world.
    facing: [f32; 2],
}

/// The pose of an ongoing action that holds the body (seated, lying).
struct Pinned {
    /// Its action text.
    by: String,
    /// Stand point, world.
    stand: [f32; 2],
    /// Unit facing, world.
    facing: [f32; 2],
    /// Floor point of its pelvis target, world.
    hips: [f32; 2],
}

/// How compiling an action went wrong.
enum Failure {
    /// Roll back with this note and ask the planner again.
    Reflect(ReflectionNote),
    /// Give up on the instruction.
    Fatal(String),
}

/// One instruction's conversation.
#[derive(Debug, Default)]
struct Conversation {
    instruction: String,
    refined: Vec<String>,
    history: Vec<PlanAnswer>,
    notes: Vec<ReflectionNote>,
    current: Vec<Planned>,
    finished: Vec<ActionReport>,
    reflections: usize,
    state: Option<CompilerState>,
}

/// The planning loop over one scene.
pub struct Pipeline {
    backend: Box<dyn Backend>,
    scene: Arc<Scene>,
    map: ObstacleMap,
    params: PipelineParams,
    agent: AgentSnapshot,
    last_plan_frame: u32,
    next_id: u32,
    talk: Conversation,
    log: Vec<StageLog>,
    /// Longest instruction, bytes: refinements are held to it too.
    max_instruction_bytes: usize,
}

fn json<T: Serialize>(v: &T) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or(serde_json::Value::Null)
}

fn progress_of(code: u8) -> Progress {
    match code {
        ActionStatus::EXECUTING => Progress::Executing,
        ActionStatus::DONE => Progress::Done,
        ActionStatus::FAILED => Progress::Failed,
        _ => Progress::Pending,
    }
}

fn note(stage: Stage, action: &str, reason: String, fixes: Vec<String>) -> Failure {
    Failure::Reflect(ReflectionNote {
        stage,
        action: action.to_string(),
        reason,
        fixes,
    })
}

fn floor_gap(a: [f32; 3], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A world floor direction in an object's frame.
fn to_local_direction(o: &SceneObject, v: [f32; 2]) -> [f32; 2] {
    let (s, c) = (-o.placement.yaw).sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

impl Pipeline {
    /// A pipeline asking `backend`, placing the agent on `map`'s free floor.
    pub fn new(
        backend: Box<dyn Backend>,
        scene: Arc<Scene>,
        map: ObstacleMap,
        params: PipelineParams,
    ) -> Self {
        Pipeline {
            backend,
            scene,
            map,
            params,
            agent: AgentSnapshot::default(),
            last_plan_frame: 0,
            next_id: 0,
            talk: Conversation::default(),
            log: Vec::new(),
            max_instruction_bytes: crate::node::MAX_INSTRUCTION_BYTES,
        }
    }

    /// The pipeline with refined instructions held to `max_bytes` in all (the node's
    /// `max_instruction_bytes`, the limit of a user's instruction).
    pub fn with_instruction_limit(mut self, max_bytes: usize) -> Self {
        self.max_instruction_bytes = max_bytes;
        self
    }

    /// The backend's name.
    pub fn backend_name(&self) -> &str {
        self.backend.name()
    }

    /// Where the current instruction stands.
    pub fn state(&self) -> CompilerState {
        self.talk.state.clone().unwrap_or(CompilerState::Idle)
    }

    /// Starts a new instruction and plans. When it fails before starting anything (nothing
    /// understood, an object the scene lacks) the previous instruction carries on untouched
    /// and the outcome has no commands; otherwise the previous one's ongoing actions are
    /// stopped first.
    pub fn on_instruction(&mut self, text: &str) -> StepOutcome {
        let previous = std::mem::replace(
            &mut self.talk,
            Conversation {
                instruction: text.to_string(),
                state: Some(CompilerState::Running),
                ..Default::default()
            },
        );
        let mut out = self.plan(Trigger::Instruction, true);
        if matches!(out.state, CompilerState::Failed(_)) && self.talk.history.is_empty() {
            self.talk = previous;
            out.commands.clear();
            return out;
        }
        let mut commands: Vec<ActionCommand> = previous
            .current
            .iter()
            .map(|p| Self::stop_command(&p.command.id))
            .collect();
        commands.append(&mut out.commands);
        out.commands = commands;
        out
    }

    /// Reads the state machine's status; plans when one of this instruction's actions ended
    /// or `replan_frames` passed since the last planning step.
    pub fn on_status(&mut self, status: &AgentStatus) -> Option<StepOutcome> {
        self.agent.frame = status.frame;
        let p = &status.agent_pose;
        self.agent.position = [p.position.x as f32, p.position.y as f32];
        let yaw = yaw_of(&p.orientation);
        self.agent.facing = [yaw.cos(), yaw.sin()];
        self.agent.held = status.held_objects.clone();
        let mut ended = false;
        for planned in &mut self.talk.current {
            if let Some(a) = status.actions.iter().find(|a| a.id == planned.command.id) {
                let progress = progress_of(a.status);
                ended |= progress != planned.progress
                    && matches!(progress, Progress::Done | Progress::Failed);
                planned.progress = progress;
                planned.elapsed_s = a.elapsed_s;
                planned.reason = a.reason.clone();
            }
        }
        if self.state() != CompilerState::Running {
            return None;
        }
        if ended {
            return Some(self.plan(Trigger::ActionEnded, false));
        }
        if status.frame.saturating_sub(self.last_plan_frame) >= self.params.replan_frames {
            return Some(self.plan(Trigger::Period, false));
        }
        None
    }

    /// The commands of this instruction's actions still pending or executing that
    /// `status` does not list: a state machine that was restarted has forgotten them and
    /// needs them again (the node sends them once they have been missing for a while, not
    /// for a command merely still in flight). Finished and stopped actions are not included.
    pub fn forgotten(&self, status: &AgentStatus) -> Vec<ActionCommand> {
        if self.state() != CompilerState::Running {
            return Vec::new();
        }
        self.talk
            .current
            .iter()
            .filter(|p| matches!(p.progress, Progress::Pending | Progress::Executing))
            .filter(|p| !status.actions.iter().any(|a| a.id == p.command.id))
            .map(|p| p.command.clone())
            .collect()
    }

    fn ctx(&self) -> StageContext {
        let mut agent = self.agent.clone();
        agent.actions = self.talk.current.iter().map(Planned::report).collect();
        StageContext {
            scene: self.scene.clone(),
            instruction: self.talk.instruction.clone(),
            agent,
            notes: self.talk.notes.clone(),
        }
    }

    fn stop_command(id: &str) -> ActionCommand {
        ActionCommand {
            id: id.to_string(),
            op: ActionCommand::OP_STOP,
            ..Default::default()
        }
    }

    /// Asks one stage, again after format violations (bounded), logging every call.
    fn ask<T: Serialize>(
        &mut self,
        stage: Stage,
        action: &str,
        query: serde_json::Value,
        mut call: impl FnMut(&mut dyn Backend) -> Result<T, StageError>,
    ) -> Result<T, Failure> {
        let mut attempt = 0;
        loop {
            let result = call(self.backend.as_mut());
            self.log.push(StageLog {
                stage,
                action: action.to_string(),
                query: query.clone(),
                answer: match &result {
                    Ok(v) => json(v),
                    Err(e) => serde_json::json!({ "error": e.to_string() }),
                },
            });
            match result {
                Ok(v) => return Ok(v),
                Err(StageError::Format(why)) if attempt < self.params.format_retries => {
                    tracing::debug!("{stage}: format violation ({why}), asking again");
                    attempt += 1;
                }
                Err(e) => return Err(Failure::Fatal(format!("{stage}: {e}"))),
            }
        }
    }

    fn fail(&mut self, reason: String) -> CompilerState {
        let state = CompilerState::Failed(reason);
        self.talk.state = Some(state.clone());
        state
    }

    fn plan(&mut self, trigger: Trigger, refine: bool) -> StepOutcome {
        self.last_plan_frame = self.agent.frame;
        self.log.clear();
        self.backend.begin_step();
        let mut commands = Vec::new();
        let state = self.plan_rounds(refine, &mut commands);
        StepOutcome {
            trigger,
            commands,
            state,
            log: std::mem::take(&mut self.log),
            exchanges: self.backend.take_exchanges(),
        }
    }

    fn plan_rounds(&mut self, refine: bool, commands: &mut Vec<ActionCommand>) -> CompilerState {
        if refine {
            let query = RefineQuery { ctx: self.ctx() };
            let instruction = self.talk.instruction.clone();
            let limit = self.max_instruction_bytes;
            match self.ask(
                Stage::Refine,
                "",
                serde_json::json!({ "instruction": instruction }),
                |b| {
                    let answer = b.refine(&query)?;
                    check_refined(answer.instructions, limit)
                        .map(|instructions| crate::backend::RefineAnswer { instructions })
                },
            ) {
                Ok(a) if a.instructions.is_empty() => {
                    return self.fail(format!("nothing to do for `{instruction}`"))
                }
                Ok(a) => self.talk.refined = a.instructions,
                Err(Failure::Fatal(e) | Failure::Reflect(ReflectionNote { reason: e, .. })) => {
                    return self.fail(e)
                }
            }
        }
        for _ in 0..self.params.max_rounds {
            let query = PlanQuery {
                ctx: self.ctx(),
                refined: self.talk.refined.clone(),
                history: self.talk.history.clone(),
                finished: self.talk.finished.clone(),
            };
            let summary = serde_json::json!({
                "refined": query.refined,
                "history": query.history,
                "agent": query.ctx.agent,
                "finished": query.finished,
                "notes": query.ctx.notes,
            });
            let answer = match self.ask(Stage::NextAction, "", summary, |b| b.next_action(&query)) {
                Ok(a) => a,
                Err(Failure::Fatal(e) | Failure::Reflect(ReflectionNote { reason: e, .. })) => {
                    return self.fail(e)
                }
            };
            match &answer {
                PlanAnswer::Skip => break,
                PlanAnswer::Stop(action) => {
                    let Some(i) = self.talk.current.iter().position(|p| &p.action == action) else {
                        let reason = format!("\"{action}\" is not one of your current actions");
                        if let Err(e) = self.reflect(Stage::NextAction, action, reason, vec![]) {
                            return self.fail(e);
                        }
                        continue;
                    };
                    let mut p = self.talk.current.remove(i);
                    if p.progress != Progress::Failed {
                        p.progress = Progress::Done;
                    }
                    commands.push(Self::stop_command(&p.command.id));
                    self.talk.finished.push(p.report());
                    self.talk.history.push(answer);
                }
                PlanAnswer::Start(action) => match self.compile(action) {
                    Ok(planned) => {
                        commands.push(planned.command.clone());
                        self.talk.current.push(planned);
                        self.talk.history.push(answer);
                    }
                    Err(Failure::Reflect(n)) => {
                        if let Err(e) = self.reflect(n.stage, &n.action, n.reason, n.fixes) {
                            return self.fail(e);
                        }
                    }
                    Err(Failure::Fatal(e)) => return self.fail(e),
                },
            }
        }
        let failed = self
            .talk
            .finished
            .iter()
            .find(|a| a.progress == Progress::Failed);
        let state = match (self.talk.current.is_empty(), failed) {
            (true, Some(a)) => CompilerState::Failed(format!(
                "action \"{}\" failed: {}",
                a.action,
                if a.reason.is_empty() {
                    "no reason given"
                } else {
                    &a.reason
                }
            )),
            (true, None) if !self.talk.history.is_empty() => CompilerState::Finished,
            (true, None) => CompilerState::Failed("the planner started no action".into()),
            (false, _) => CompilerState::Running,
        };
        self.talk.state = Some(state.clone());
        state
    }

    /// Records a rollback's note; errs when the instruction ran out of reflections.
    fn reflect(
        &mut self,
        stage: Stage,
        action: &str,
        reason: String,
        mut fixes: Vec<String>,
    ) -> Result<(), String> {
        self.talk.reflections += 1;
        if self.talk.reflections > self.params.max_reflections {
            return Err(format!(
                "gave up after {} reflections; last: {reason}",
                self.params.max_reflections
            ));
        }
        if fixes.is_empty() {
            fixes.push("try another action".into());
        }
        tracing::info!("reflection on \"{action}\" ({stage}): {reason}");
        self.talk.notes.push(ReflectionNote {
            stage,
            action: action.to_string(),
            reason,
            fixes,
        });
        Ok(())
    }

    fn object(&self, name: &str, stage: Stage, action: &str) -> Result<SceneObject, Failure> {
        self.scene.object(name).cloned().ok_or_else(|| {
            note(
                stage,
                action,
                format!("`{name}` is not an object of the scene"),
                vec!["name an object from the scene's object list".into()],
            )
        })
    }

    fn free(&self, o: &SceneObject, local: [f32; 2]) -> Option<[f32; 2]> {
        let w = o.placement.to_world([local[0], local[1], 0.0]);
        self.map.is_free_at([w[0], w[1]]).then_some([w[0], w[1]])
    }

    /// Runs attribute analysis, the conflict check, pose reasoning and key-joint generation
    /// for a started action.
    fn compile(&mut self, action: &str) -> Result<Planned, Failure> {
        let ctx = self.ctx();
        let query = AttributeQuery {
            ctx: ctx.clone(),
            action: action.to_string(),
            instances: self.params.instances,
        };
        let instances = self.params.instances;
        let attrs = self.ask(
            Stage::Attributes,
            action,
            serde_json::json!({ "instances": instances }),
            |b| vote_attributes(b.attributes(&query)),
        )?;
        for name in attrs
            .roles
            .target
            .iter()
            .chain(&attrs.roles.by)
            .chain(&attrs.roles.at)
        {
            self.object(name, Stage::Attributes, action)?;
        }
        let Some(anchor_name) = attrs.roles.anchor().map(str::to_string) else {
            return Err(note(
                Stage::Attributes,
                action,
                format!("\"{action}\" names no object to act on"),
                vec!["name the target object".into()],
            ));
        };
        let anchor = self.object(&anchor_name, Stage::Attributes, action)?;
        for ongoing in &self.talk.current {
            if let Some(why) = conflict(&self.scene, &ongoing.attributes, &attrs) {
                let reason = format!(
                    "You are performing \"{}\", and it is impossible to perform \"{}\" at the same time: {why}.",
                    ongoing.action, action
                );
                return Err(note(
                    Stage::Attributes,
                    action,
                    reason,
                    vec![
                        format!("stop \"{}\"", ongoing.action),
                        "try another action".into(),
                    ],
                ));
            }
        }
        let caption = merge_captions(
            self.talk
                .current
                .iter()
                .map(|p| p.attributes.caption.as_str())
                .chain([attrs.caption.as_str()]),
        );
        let target = attrs.roles.target.clone().filter(|t| *t != anchor_name);
        let other_anchors: Vec<String> = self
            .talk
            .current
            .iter()
            .filter_map(|p| p.attributes.roles.anchor().map(str::to_string))
            .collect();
        let pinned = self.pinning_pose();
        let (location, stand, facing, reach_from) = match pinned {
            Some(Pinned {
                by,
                stand,
                facing,
                hips,
            }) => {
                // Seated or lying: the body stays; the new action's pose is the ongoing one's.
                let local = anchor.placement.to_local([stand[0], stand[1], 0.0]);
                self.log.push(StageLog {
                    stage: Stage::Direction,
                    action: action.to_string(),
                    query: serde_json::json!({ "pinned_by": by }),
                    answer: serde_json::json!({ "stand": stand, "facing": facing }),
                });
                ([local[0], local[1]], stand, facing, hips)
            }
            None => {
                let pose = PoseQuery {
                    ctx: ctx.clone(),
                    action: action.to_string(),
                    caption: caption.clone(),
                    anchor: anchor_name.clone(),
                    target,
                    other_anchors,
                    interaction: attrs.interaction,
                };
                let StandPose {
                    location,
                    stand,
                    facing,
                } = if self.params.image_labels {
                    self.reason_pose(&pose, &anchor)?
                } else {
                    self.ask_stand_pose(&pose, &anchor)?
                };
                (location, stand, facing, stand)
            }
        };
        let joint_targets = self.key_joints(
            &ctx, action, &caption, &attrs, &anchor, stand, facing, reach_from,
        )?;
        let id = format!("a{}", self.next_id);
        self.next_id += 1;
        let local_facing = to_local_direction(&anchor, facing);
        let command = ActionCommand {
            id,
            op: ActionCommand::OP_START,
            caption: attrs.caption.clone(),
            interaction_type: attrs.interaction.type_code(),
            target_object: attrs.roles.target.clone().unwrap_or_default(),
            at_object: attrs.roles.at.first().cloned().unwrap_or_default(),
            by_object: attrs.roles.by.first().cloned().unwrap_or_default(),
            anchor_object: anchor_name,
            has_location: true,
            location: Point::from_f32([location[0], location[1], 0.0]),
            has_facing: true,
            facing: Vector3::from_f32([local_facing[0], local_facing[1], 0.0]),
            joint_targets,
            use_ik: attrs.use_ik,
            ..Default::default()
        };
        Ok(Planned {
            action: action.to_string(),
            attributes: attrs,
            command,
            progress: Progress::Pending,
            elapsed_s: 0.0,
            reason: String::new(),
        })
    }

    /// Pose reasoning: direction, (distal) distance and facing → stand point in the anchor's
    /// frame, and stand point and facing in the world.
    fn reason_pose(
        &mut self,
        pose: &PoseQuery,
        anchor: &SceneObject,
    ) -> Result<StandPose, Failure> {
        let action = pose.action.as_str();
        let anchor_name = &anchor.name;
        let size = [anchor.size[0], anchor.size[1]];
        let distal = pose.interaction == InteractionKind::Distal;
        let reachable = |l: DirectionLabel| {
            if distal {
                DistanceLabel::first(DISTANCE_LABELS)
                    .any(|d| self.free(anchor, d.point(l, size)).is_some())
            } else {
                self.free(anchor, l.stand_point(size)).is_some()
            }
        };
        let available: Vec<DirectionLabel> =
            DirectionLabel::all().filter(|&l| reachable(l)).collect();
        if available.is_empty() {
            return Err(Failure::Fatal(format!(
                "no free floor around {anchor_name} to stand on"
            )));
        }
        let dq = DirectionQuery {
            pose: pose.clone(),
            available: available.clone(),
        };
        let direction = self.ask(
            Stage::Direction,
            action,
            serde_json::json!({ "anchor": anchor_name, "caption": pose.caption, "available": available }),
            |b| b.direction(&dq),
        )?;
        if !available.contains(&direction) {
            return Err(note(
                Stage::Direction,
                action,
                format!("label {direction} around {anchor_name} is not on free floor"),
                vec![format!("choose one of {available:?}")],
            ));
        }
        let location = if distal {
            let offered: Vec<DistanceLabel> = DistanceLabel::first(DISTANCE_LABELS)
                .filter(|d| self.free(anchor, d.point(direction, size)).is_some())
                .collect();
            let q = pose.distance_query(direction, offered.clone());
            let d = self.ask(
                Stage::Distance,
                action,
                serde_json::json!({ "direction": direction, "available": offered }),
                |b| b.distance(&q),
            )?;
            if !offered.contains(&d) {
                return Err(note(
                    Stage::Distance,
                    action,
                    format!("distance label {d} is not on free floor"),
                    vec![format!("choose one of {offered:?}")],
                ));
            }
            d.point(direction, size)
        } else {
            direction.stand_point(size)
        };
        let stand = self
            .free(anchor, location)
            .expect("offered labels lie on free floor");
        let fq = pose.facing_query(stand);
        let facing_label: FacingLabel = self.ask(
            Stage::Facing,
            action,
            serde_json::json!({ "stand": stand }),
            |b| b.facing(&fq),
        )?;
        let faced = pose
            .target
            .as_deref()
            .and_then(|t| self.scene.object(t))
            .unwrap_or(anchor)
            .center();
        let facing = facing_label.facing(stand, [faced[0], faced[1]]);
        Ok(StandPose {
            location,
            stand,
            facing,
        })
    }

    /// Pose without image labels: the stand point and facing asked as coordinates; a point
    /// off the free floor is rolled back with a note.
    fn ask_stand_pose(
        &mut self,
        pose: &PoseQuery,
        anchor: &SceneObject,
    ) -> Result<StandPose, Failure> {
        let action = pose.action.as_str();
        let answer = self.ask(
            Stage::StandPose,
            action,
            serde_json::json!({ "anchor": pose.anchor, "caption": pose.caption }),
            |b| b.stand_pose(pose),
        )?;
        let [x, y] = answer.stand;
        if !(x.is_finite() && y.is_finite() && answer.yaw.is_finite()) {
            return Err(Failure::Fatal(format!(
                "{}: the stand pose is not finite: {answer:?}",
                Stage::StandPose
            )));
        }
        if !self.map.is_free_at(answer.stand) {
            return Err(note(
                Stage::StandPose,
                action,
                format!(
                    "({x:.2}, {y:.2}) is not free floor: it is inside or too close to an object, or outside the room"
                ),
                vec![format!("choose a point on the open floor near {}", anchor.name)],
            ));
        }
        let local = anchor.placement.to_local([x, y, 0.0]);
        Ok(StandPose {
            location: [local[0], local[1]],
            stand: answer.stand,
            facing: [answer.yaw.cos(), answer.yaw.sin()],
        })
    }

    /// The pose of the newest ongoing action that holds the body on an object (a contact with
    /// a pelvis target: seated, lying): its name, stand point and facing in the world, and
    /// the floor point of its pelvis target.
    fn pinning_pose(&self) -> Option<Pinned> {
        let p = self.talk.current.iter().rev().find(|p| {
            p.attributes.interaction == InteractionKind::Contact
                && p.attributes.key_joints.contains(&KeyJoint::Pelvis)
        })?;
        let c = &p.command;
        let anchor = self.scene.object(&c.anchor_object)?;
        let stand = anchor.placement.to_world(c.location.to_f32());
        let facing = rotate_to_world(&anchor.placement, c.facing.to_f32());
        let hips = c
            .joint_targets
            .iter()
            .find(|t| t.joint == Joint::Pelvis as u8)
            .map(|t| anchor.placement.to_world(t.position.to_f32()))
            .unwrap_or(stand);
        Some(Pinned {
            by: p.action.clone(),
            stand: [stand[0], stand[1]],
            facing: [facing[0], facing[1]],
            hips: [hips[0], hips[1]],
        })
    }

    /// The key-joint targets, in the anchor's frame; each within reach of `reach_from` (the
    /// stand point, or the hips of a seated agent).
    #[allow(clippy::too_many_arguments)]
    fn key_joints(
        &mut self,
        ctx: &StageContext,
        action: &str,
        caption: &str,
        attrs: &Attributes,
        anchor: &SceneObject,
        stand: [f32; 2],
        facing: [f32; 2],
        reach_from: [f32; 2],
    ) -> Result<Vec<JointTarget>, Failure> {
        let object_name = attrs
            .roles
            .target
            .clone()
            .unwrap_or_else(|| anchor.name.clone());
        let object = self.object(&object_name, Stage::KeyJoint, action)?;
        let small = object.size.iter().all(|&s| s < SMALL_OBJECT);
        let mode = match attrs.interaction {
            InteractionKind::Contact | InteractionKind::Manipulation => JointMode::Surface,
            _ => JointMode::Full,
        };
        let grid = ObjectGrid::new(&object, stand);
        let mut targets = Vec::new();
        for &joint in &attrs.key_joints {
            let (world, exert_force) = if small {
                (
                    object.placement.to_world([0.0, 0.0, object.size[2] / 2.0]),
                    false,
                )
            } else {
                let q = JointQuery {
                    ctx: ctx.clone(),
                    action: action.to_string(),
                    caption: caption.to_string(),
                    object: object_name.clone(),
                    joint,
                    mode,
                    stand,
                    facing,
                    grid: self.params.image_labels,
                };
                let a = self.ask(
                    Stage::KeyJoint,
                    action,
                    serde_json::json!({ "object": object_name, "joint": joint, "mode": mode, "stand": stand }),
                    |b| b.key_joint(&q),
                )?;
                let Some(surface) = a
                    .surface_point
                    .or_else(|| a.cell.map(|c| grid.cell_point(c)))
                else {
                    return Err(note(
                        Stage::KeyJoint,
                        action,
                        format!(
                            "the {} target names no point on {object_name}",
                            joint.name()
                        ),
                        vec!["name a point on the object".into()],
                    ));
                };
                let offset = match (mode, a.direction, a.distance) {
                    (JointMode::Full, Some(d), Some(m)) if m.is_finite() && m >= 0.0 => {
                        let (normal, inward) = grid.normal_and_inward(surface);
                        let v = d.vector(grid.view_world(), normal, inward);
                        [v[0] * m, v[1] * m, v[2] * m]
                    }
                    (JointMode::Full, _, _) => {
                        return Err(note(
                            Stage::KeyJoint,
                            action,
                            format!(
                                "the {} target lacks a direction or a distance",
                                joint.name()
                            ),
                            vec!["give a direction from the list and a distance in metres".into()],
                        ))
                    }
                    _ => [0.0; 3],
                };
                let p = [
                    surface[0] + offset[0],
                    surface[1] + offset[1],
                    surface[2] + offset[2],
                ];
                (p, a.exert_force)
            };
            let reach = match joint {
                KeyJoint::Pelvis | KeyJoint::Head => BODY_REACH,
                _ => LIMB_REACH,
            };
            let gap = floor_gap(world, reach_from);
            if !world.iter().all(|v| v.is_finite()) || gap > reach || world[2] < -0.05 {
                return Err(note(
                    Stage::KeyJoint,
                    action,
                    format!(
                        "the {} target is {gap:.1} m from where you stand, beyond reach ({reach} m)",
                        joint.name()
                    ),
                    vec!["choose a point on the side of the object facing you".into()],
                ));
            }
            targets.push(JointTarget {
                joint: joint.joint() as u8,
                position: Point::from_f32(anchor.placement.to_local(world)),
                exert_force,
                object: object_name.clone(),
            });
        }
        Ok(targets)
    }
}
