//! The planning stages' typed queries and answers, and the [`Backend`] that answers them
//! (paper 3.2 and C.2): the rule-based [`crate::offline::OfflinePlanner`] and the VLM backend
//! both implement it, and the [`crate::pipeline`] drives either.
//!
//! Stages, in the order the pipeline asks them:
//! 1. [`Backend::refine`]: the user instruction and the scene's objects → clear instructions,
//!    each with one verb and naming scene objects.
//! 2. [`Backend::next_action`] (multi-round): the agent's position, held objects and current
//!    actions → [`PlanAnswer::Skip`], [`PlanAnswer::Start`] or [`PlanAnswer::Stop`].
//! 3. [`Backend::attributes`]: for a started action, N independent instances of its
//!    [`Attributes`] (roles, interaction type, key joints, IK), which the pipeline votes on.
//! 4. Pose: [`Backend::direction`] (a [`DirectionLabel`] around the anchor), then for distal
//!    actions [`Backend::distance`] (a [`DistanceLabel`]) and [`Backend::facing`] (a
//!    [`FacingLabel`]). Without image labels (the paper's ablation) [`Backend::stand_pose`]
//!    answers the stand point and facing as coordinates instead.
//! 5. [`Backend::key_joint`]: per key joint a [`GridLabel`] on the target (without image
//!    labels: the point itself), and a [`JointDirection`] and distance from that point.
//!
//! Label meanings are [`bibo_core::labels`]. Every query carries a [`StageContext`]: the
//! scene (for rendering views), the instruction, the agent's state and the conversation's
//! reflection notes (why earlier answers were rolled back and what might fix them).

use std::fmt;
use std::sync::Arc;

use bibo_core::labels::{DirectionLabel, DistanceLabel, FacingLabel, GridLabel, JointDirection};
use bibo_core::scene::Scene;
use bibo_core::skeleton::Joint;
use bibo_msgs::ActionCommand;
use serde::{Deserialize, Serialize};

/// The planning stages, for records and reflection notes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Instruction refinement.
    Refine,
    /// Next-action planning.
    NextAction,
    /// Basic attribute analysis.
    Attributes,
    /// Agent pose: direction around the anchor.
    Direction,
    /// Agent pose: distance along the direction (distal only).
    Distance,
    /// Agent pose: facing arrow.
    Facing,
    /// Agent pose without image labels: stand point and facing as coordinates.
    StandPose,
    /// Key-joint generation.
    KeyJoint,
}

impl Stage {
    /// Its name in records and logs.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Refine => "refine",
            Stage::NextAction => "next_action",
            Stage::Attributes => "attributes",
            Stage::Direction => "direction",
            Stage::Distance => "distance",
            Stage::Facing => "facing",
            Stage::StandPose => "stand_pose",
            Stage::KeyJoint => "key_joint",
        }
    }
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a stage gave no usable answer.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum StageError {
    /// The answer does not follow the stage's format (the pipeline asks again, bounded).
    #[error("answer format: {0}")]
    Format(String),
    /// The backend could not be asked (transport, server or configuration failure).
    #[error("backend: {0}")]
    Backend(String),
    /// The backend declines: the query cannot be carried out in this scene (an object the
    /// scene lacks, nothing it understands). Not asked again.
    #[error("cannot be done: {0}")]
    Refused(String),
}

/// A rollback's explanation, kept in the conversation so later answers can avoid it
/// (paper C.2, rule-based reflection).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ReflectionNote {
    /// The stage whose answer was rolled back.
    pub stage: Stage,
    /// The action it was about (the planner's action text).
    pub action: String,
    /// Why it was rolled back.
    pub reason: String,
    /// Possible fixes, e.g. "stop \"Sitting on sofa1.\"", "try another action".
    pub fixes: Vec<String>,
}

/// How an action is going, as the state machine reports it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Progress {
    /// Sent, not yet started.
    Pending,
    /// Being executed.
    Executing,
    /// Completed.
    Done,
    /// Failed (see the reason).
    Failed,
}

/// One of the agent's current actions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ActionReport {
    /// The planner's action text, as in [`PlanAnswer::Start`].
    pub action: String,
    /// The motion caption it executes with.
    pub caption: String,
    /// How it is going.
    pub progress: Progress,
    /// Seconds since it started executing.
    pub elapsed_s: f32,
    /// Why it failed; empty otherwise.
    pub reason: String,
}

/// The agent's state at a planning step.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct AgentSnapshot {
    /// Simulation frame.
    pub frame: u32,
    /// Pelvis position on the floor, world frame.
    pub position: [f32; 2],
    /// Unit facing on the floor, world frame.
    pub facing: [f32; 2],
    /// Names of the objects held.
    pub held: Vec<String>,
    /// Current actions (started and not stopped), oldest first.
    pub actions: Vec<ActionReport>,
}

/// What every query carries.
#[derive(Debug, Clone)]
pub struct StageContext {
    /// The scene (objects, room), for descriptions and rendered views.
    pub scene: Arc<Scene>,
    /// The user's instruction, as received.
    pub instruction: String,
    /// The agent's state.
    pub agent: AgentSnapshot,
    /// Reflection notes of this conversation, oldest first.
    pub notes: Vec<ReflectionNote>,
}

impl StageContext {
    /// Whether the agent has a current action other than `action` (e.g. it is seated).
    pub fn busy_besides(&self, action: &str) -> bool {
        self.agent.actions.iter().any(|a| a.action != action)
    }
}

/// Stage 1: refine the instruction into clear single-verb instructions.
#[derive(Debug, Clone)]
pub struct RefineQuery {
    /// Scene, instruction, agent, notes.
    pub ctx: StageContext,
}

/// Stage 1's answer.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct RefineAnswer {
    /// Imperative sentences, one verb each, naming scene objects by name (e.g. "Sit on sofa1.").
    pub instructions: Vec<String>,
}

/// Stage 2: decide the next action command (one per round).
#[derive(Debug, Clone)]
pub struct PlanQuery {
    /// Scene, instruction, agent (its current actions included), notes.
    pub ctx: StageContext,
    /// Stage 1's clear instructions.
    pub refined: Vec<String>,
    /// Earlier rounds' accepted answers for this instruction, oldest first.
    pub history: Vec<PlanAnswer>,
    /// Actions already stopped, with how they ended (done or failed), oldest first.
    pub finished: Vec<ActionReport>,
}

/// Stage 2's answer.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlanAnswer {
    /// Stay in the current state.
    Skip,
    /// Start an action, e.g. "Sitting on sofa1."; it joins the current actions.
    Start(String),
    /// Stop a current action, named as when it was started.
    Stop(String),
}

/// Stage 3: the basic attributes of a started action, asked of N instances for a vote.
#[derive(Debug, Clone)]
pub struct AttributeQuery {
    /// Scene, instruction, agent, notes.
    pub ctx: StageContext,
    /// The action being started (stage 2's text).
    pub action: String,
    /// How many independent instances to ask (the paper votes over 5).
    pub instances: usize,
}

/// Roles of the objects an action involves.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct Roles {
    /// The object acted upon.
    pub target: Option<String>,
    /// Objects used as tools.
    pub by: Vec<String>,
    /// Objects the action happens at (the first is the anchor).
    pub at: Vec<String>,
}

impl Roles {
    /// The anchor the agent is placed around: the first `at` object, else the target.
    pub fn anchor(&self) -> Option<&str> {
        self.at.first().or(self.target.as_ref()).map(String::as_str)
    }
}

/// Interaction type (paper C.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InteractionKind {
    /// Physical contact (sitting, touching).
    Contact,
    /// Close by without contact.
    NonContact,
    /// At a distance (watching).
    Distal,
    /// Moving the object (carrying, lifting).
    Manipulation,
}

impl InteractionKind {
    /// The `ActionCommand::TYPE_*` value.
    pub fn type_code(self) -> u8 {
        match self {
            InteractionKind::Contact => ActionCommand::TYPE_CONTACT,
            InteractionKind::NonContact => ActionCommand::TYPE_NON_CONTACT,
            InteractionKind::Distal => ActionCommand::TYPE_DISTAL,
            InteractionKind::Manipulation => ActionCommand::TYPE_MANIPULATION,
        }
    }

    /// The word prompts use: contact, non-contact, distal, manipulation.
    pub fn name(self) -> &'static str {
        match self {
            InteractionKind::Contact => "contact",
            InteractionKind::NonContact => "non-contact",
            InteractionKind::Distal => "distal",
            InteractionKind::Manipulation => "manipulation",
        }
    }

    /// The kind a word names (also the paper's "long-range" and "manipulate").
    pub fn parse(text: &str) -> Option<Self> {
        match text.trim().to_ascii_lowercase().as_str() {
            "contact" => Some(InteractionKind::Contact),
            "non-contact" | "non contact" | "noncontact" => Some(InteractionKind::NonContact),
            "distal" | "long-range" | "long range" => Some(InteractionKind::Distal),
            "manipulation" | "manipulate" => Some(InteractionKind::Manipulation),
            _ => None,
        }
    }
}

/// The key joints a planner may name (paper C.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KeyJoint {
    /// The pelvis (hips).
    Pelvis,
    /// The left foot.
    LeftFoot,
    /// The right foot.
    RightFoot,
    /// The left hand (the wrist joint).
    LeftHand,
    /// The right hand (the wrist joint).
    RightHand,
    /// The head.
    Head,
}

impl KeyJoint {
    /// Every key joint, in the order prompts list them.
    pub const ALL: [KeyJoint; 6] = [
        KeyJoint::Pelvis,
        KeyJoint::LeftFoot,
        KeyJoint::RightFoot,
        KeyJoint::LeftHand,
        KeyJoint::RightHand,
        KeyJoint::Head,
    ];

    /// Its name in prompts: pelvis, left_foot, ...
    pub fn name(self) -> &'static str {
        match self {
            KeyJoint::Pelvis => "pelvis",
            KeyJoint::LeftFoot => "left_foot",
            KeyJoint::RightFoot => "right_foot",
            KeyJoint::LeftHand => "left_hand",
            KeyJoint::RightHand => "right_hand",
            KeyJoint::Head => "head",
        }
    }

    /// The key joint a name means (quotes, case and spaces ignored).
    pub fn parse(text: &str) -> Option<Self> {
        let t = text
            .trim()
            .trim_matches(|c| c == '"' || c == '\'')
            .to_ascii_lowercase()
            .replace(' ', "_");
        Self::ALL.into_iter().find(|j| j.name() == t)
    }

    /// The skeleton joint it controls (hands are the wrists).
    pub fn joint(self) -> Joint {
        match self {
            KeyJoint::Pelvis => Joint::Pelvis,
            KeyJoint::LeftFoot => Joint::LeftFoot,
            KeyJoint::RightFoot => Joint::RightFoot,
            KeyJoint::LeftHand => Joint::LeftWrist,
            KeyJoint::RightHand => Joint::RightWrist,
            KeyJoint::Head => Joint::Head,
        }
    }
}

/// Stage 3's answer (one instance).
#[derive(Debug, Clone, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Attributes {
    /// Motion caption, e.g. "A person sits down on the sofa."
    pub caption: String,
    /// Object roles.
    pub roles: Roles,
    /// Interaction type.
    pub interaction: InteractionKind,
    /// Key joints, at most two contact points.
    pub key_joints: Vec<KeyJoint>,
    /// Refine the hands with IK.
    pub use_ik: bool,
}

/// What every pose query carries: the action and the objects the agent is placed around.
#[derive(Debug, Clone)]
pub struct PoseQuery {
    /// Scene, instruction, agent, notes.
    pub ctx: StageContext,
    /// The action being planned (stage 2's text).
    pub action: String,
    /// Motion caption, merged with the ongoing actions' when concurrent.
    pub caption: String,
    /// The anchor object's name; the agent is placed around it.
    pub anchor: String,
    /// The target object's name when it differs from the anchor.
    pub target: Option<String>,
    /// Anchors of the ongoing actions, for views centred on all of them.
    pub other_anchors: Vec<String>,
    /// The interaction type (non-distal: the agent stands next to the anchor).
    pub interaction: InteractionKind,
}

impl PoseQuery {
    /// Stage 4b's question after `direction`, offering the distance labels `available`.
    pub fn distance_query(
        &self,
        direction: DirectionLabel,
        available: Vec<DistanceLabel>,
    ) -> DistanceQuery {
        DistanceQuery {
            ctx: self.ctx.clone(),
            action: self.action.clone(),
            caption: self.caption.clone(),
            anchor: self.anchor.clone(),
            target: self.target.clone(),
            direction,
            available,
        }
    }

    /// Stage 4c's question at the stand point `stand`.
    pub fn facing_query(&self, stand: [f32; 2]) -> FacingQuery {
        FacingQuery {
            ctx: self.ctx.clone(),
            action: self.action.clone(),
            caption: self.caption.clone(),
            anchor: self.anchor.clone(),
            target: self.target.clone(),
            interaction: self.interaction,
            stand,
        }
    }
}

/// Stage 4a: where around the anchor to stand (non-distal: the label is the stand point).
#[derive(Debug, Clone)]
pub struct DirectionQuery {
    /// The action and its objects.
    pub pose: PoseQuery,
    /// Labels whose marker lies on free floor; an answer must be one of these.
    pub available: Vec<DirectionLabel>,
}

/// The stand pose without image labels ([`Backend::stand_pose`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StandPoseAnswer {
    /// The stand point on the floor, world frame.
    pub stand: [f32; 2],
    /// The facing there, world yaw in radians (0: +X, counter-clockwise).
    pub yaw: f32,
}

/// Stage 4b (distal only): how far along the chosen direction.
#[derive(Debug, Clone)]
pub struct DistanceQuery {
    /// Scene, instruction, agent, notes.
    pub ctx: StageContext,
    /// The action being planned (stage 2's text).
    pub action: String,
    /// Motion caption (merged).
    pub caption: String,
    /// The anchor object's name.
    pub anchor: String,
    /// The target object's name when it differs from the anchor.
    pub target: Option<String>,
    /// Stage 4a's direction.
    pub direction: DirectionLabel,
    /// Labels whose point lies on free floor; an answer must be one of these.
    pub available: Vec<DistanceLabel>,
}

/// Stage 4c: which way to face at the stand point.
#[derive(Debug, Clone)]
pub struct FacingQuery {
    /// Scene, instruction, agent, notes.
    pub ctx: StageContext,
    /// The action being planned (stage 2's text).
    pub action: String,
    /// Motion caption (merged).
    pub caption: String,
    /// The anchor object's name.
    pub anchor: String,
    /// The target object's name when it differs from the anchor. Arrow 1 points at the
    /// target's centre when there is one, else at the anchor's.
    pub target: Option<String>,
    /// The interaction type (the bird's-eye view is omitted for non-distal ones).
    pub interaction: InteractionKind,
    /// The stand point, world frame.
    pub stand: [f32; 2],
}

/// What a key-joint query asks for (paper C.2, key-joint generation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointMode {
    /// Target point, direction and distance.
    Full,
    /// Contact or manipulation of a large object: target point and whether to exert force.
    Surface,
}

/// Stage 5: one key joint's target.
#[derive(Debug, Clone)]
pub struct JointQuery {
    /// Scene, instruction, agent, notes.
    pub ctx: StageContext,
    /// The action being planned (stage 2's text).
    pub action: String,
    /// Motion caption (merged).
    pub caption: String,
    /// The object the joint acts on; the grid is over it.
    pub object: String,
    /// The joint.
    pub joint: KeyJoint,
    /// What to answer.
    pub mode: JointMode,
    /// The stand point the view is taken from, world frame.
    pub stand: [f32; 2],
    /// The unit facing at the stand point, world frame.
    pub facing: [f32; 2],
    /// The view carries the numbered grid (image labels); without it the backend names the
    /// point itself, in `surface_point`.
    pub grid: bool,
}

/// Stage 5's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointAnswer {
    /// The part of the object meant, in words (e.g. "seat cushion").
    pub target_point: String,
    /// The grid cell on the object; `None` when the view had no grid.
    pub cell: Option<GridLabel>,
    /// Direction of the joint from the point ([`JointMode::Full`] only).
    pub direction: Option<JointDirection>,
    /// Metres from the point ([`JointMode::Full`] only).
    pub distance: Option<f32>,
    /// Push on the object ([`JointMode::Surface`]).
    pub exert_force: bool,
    /// The point on the object's surface, world frame, when the backend resolved it itself
    /// (a renderer's back-projection, or the point asked for without a grid); otherwise the
    /// pipeline resolves `cell` with [`crate::grid`]'s view of the object.
    pub surface_point: Option<[f32; 3]>,
}

/// An image a backend showed, for the saved planning steps.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NamedImage {
    /// File name, e.g. `direction-view-2.png`.
    pub name: String,
    /// PNG bytes.
    pub png: Vec<u8>,
}

/// One exchange with a backend: what it was asked and what it answered, for inspection.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Exchange {
    /// The stage.
    pub stage: Stage,
    /// The prompt as sent (text; secrets never included).
    pub prompt: String,
    /// The raw answer.
    pub answer: String,
    /// Images sent with the prompt.
    pub images: Vec<NamedImage>,
}

/// Answers the planning stages. Implemented by the offline planner and the VLM backend.
pub trait Backend: Send {
    /// A short name for logs and records: `offline`, `vlm`.
    fn name(&self) -> &str;

    /// Stage 1: clear instructions.
    fn refine(&mut self, query: &RefineQuery) -> Result<RefineAnswer, StageError>;

    /// Stage 2: the next action command.
    fn next_action(&mut self, query: &PlanQuery) -> Result<PlanAnswer, StageError>;

    /// Stage 3: `query.instances` independent answers (the VLM backend asks them concurrently).
    fn attributes(&mut self, query: &AttributeQuery) -> Vec<Result<Attributes, StageError>>;

    /// Stage 4a: a direction label, one of `query.available`.
    fn direction(&mut self, query: &DirectionQuery) -> Result<DirectionLabel, StageError>;

    /// Stage 4b: a distance label, one of `query.available`.
    fn distance(&mut self, query: &DistanceQuery) -> Result<DistanceLabel, StageError>;

    /// Stage 4c: a facing arrow.
    fn facing(&mut self, query: &FacingQuery) -> Result<FacingLabel, StageError>;

    /// Stage 4 without image labels: the stand point and facing as coordinates (the pipeline
    /// checks the point is free floor).
    fn stand_pose(&mut self, query: &PoseQuery) -> Result<StandPoseAnswer, StageError>;

    /// Stage 5: one key joint's target (a grid cell, or without `query.grid` the point).
    fn key_joint(&mut self, query: &JointQuery) -> Result<JointAnswer, StageError>;

    /// The exchanges since the last call (prompts, raw answers, images), for the saved
    /// planning steps. Backends without prompts return none.
    fn take_exchanges(&mut self) -> Vec<Exchange> {
        Vec::new()
    }

    /// A planning step starts (an instruction, a replan): the VLM backend starts the step's
    /// request budget (`planning_budget_s`). Others have nothing to do.
    fn begin_step(&mut self) {}
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anchor_is_the_first_at_object_else_the_target() {
        let mut roles = Roles {
            target: Some("book1".into()),
            by: vec![],
            at: vec![],
        };
        assert_eq!(roles.anchor(), Some("book1"));
        roles.at = vec!["shelf1".into(), "table1".into()];
        assert_eq!(roles.anchor(), Some("shelf1"));
        assert_eq!(Roles::default().anchor(), None);
    }

    #[test]
    fn names_parse_back() {
        for j in KeyJoint::ALL {
            assert_eq!(KeyJoint::parse(&format!("'{}'", j.name())), Some(j));
        }
        assert_eq!(KeyJoint::parse("Left Hand"), Some(KeyJoint::LeftHand));
        assert_eq!(KeyJoint::parse("tail"), None);
        assert_eq!(
            InteractionKind::parse("long-range"),
            Some(InteractionKind::Distal)
        );
        for k in [
            InteractionKind::Contact,
            InteractionKind::NonContact,
            InteractionKind::Distal,
            InteractionKind::Manipulation,
        ] {
            assert_eq!(InteractionKind::parse(k.name()), Some(k));
        }
    }
}
