//! One action command as the state machine tracks it, and its conversion from the anchor
//! object's frame into the world.

use bibo_core::scene::{Placement, Scene, SceneObject};
use bibo_msgs::{ActionCommand, ActionStatus, JointTarget};

use crate::feedback::AgentFeedback;
use crate::geometry::{normalize2, rotate_to_world, xy};

/// The interaction type of an action (paper C.2 attribute analysis).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InteractionKind {
    /// Touching with force or support (sit, touch, push).
    Contact,
    /// Reaching a position without force.
    NonContact,
    /// Acting from a distance (watch).
    Distal,
    /// Moving an object (lift, carry).
    Manipulation,
}

impl InteractionKind {
    /// From the message constant; `None` for an unknown value.
    pub fn from_msg(value: u8) -> Option<InteractionKind> {
        match value {
            ActionCommand::TYPE_CONTACT => Some(InteractionKind::Contact),
            ActionCommand::TYPE_NON_CONTACT => Some(InteractionKind::NonContact),
            ActionCommand::TYPE_DISTAL => Some(InteractionKind::Distal),
            ActionCommand::TYPE_MANIPULATION => Some(InteractionKind::Manipulation),
            _ => None,
        }
    }
}

/// Where an action is in its life.
#[derive(Debug, Clone, PartialEq)]
pub enum Progress {
    /// Waiting for the agent to arrive.
    Pending,
    /// Executing since the given frame.
    Executing {
        /// Frame execution started.
        since: u32,
    },
    /// Finished successfully after executing the given number of frames.
    Done {
        /// Frames it executed.
        frames: u32,
    },
    /// Failed, with why.
    Failed {
        /// Frames it executed (0 if it never started).
        frames: u32,
        /// Why it failed.
        reason: String,
    },
}

/// An action command in the state machine's list.
#[derive(Debug, Clone)]
pub struct TrackedAction {
    /// The command as received (anchor frame).
    pub command: ActionCommand,
    /// Its interaction type.
    pub kind: InteractionKind,
    /// Frame it arrived at (the first update after it was received).
    pub received_frame: Option<u32>,
    /// Its progress.
    pub progress: Progress,
    /// Per joint target: a force contact that reached its approach point now targets the
    /// surface point ...
    pub approached: Vec<bool>,
    /// ... and one that reached the surface now targets the centre.
    pub pressing: Vec<bool>,
    /// Position of the target object when execution started (manipulation).
    pub object_start: Option<[f32; 3]>,
    /// Height of the target object when the action was first resolved.
    pub object_first_height: Option<f32>,
    /// Frames in a row its completion check has held.
    pub held_frames: u32,
    /// The anchor object's placement when the action was first resolved: its stand and
    /// facing stay there, and its targets keep that yaw (see [`TrackedAction::to_world`]).
    pub anchor: Option<Placement>,
    /// A two-hand lift's grip, once both hands pressed on the object ([`crate::grip`]).
    pub grip: Option<crate::grip::Grip>,
}

/// A key-joint target in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldTarget {
    /// Joint index.
    pub joint: usize,
    /// Target position.
    pub position: [f32; 3],
    /// Whether the contact pushes on the object.
    pub exert_force: bool,
    /// Object the joint interacts with, if any.
    pub object: Option<String>,
}

/// An action's pose and targets in the world frame.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldAction {
    /// Stand location (pelvis on the floor).
    pub location: Option<[f32; 3]>,
    /// Facing on the floor, unit length.
    pub facing: Option<[f32; 2]>,
    /// Key-joint targets.
    pub targets: Vec<WorldTarget>,
}

/// An object of the scene and where it is now (the feedback's pose for dynamic objects).
pub fn locate<'s>(
    scene: &'s Scene,
    feedback: &AgentFeedback,
    name: &str,
) -> Option<(&'s SceneObject, Placement)> {
    let object = scene.object(name)?;
    let placement = feedback
        .objects
        .get(name)
        .copied()
        .unwrap_or(object.placement);
    Some((object, placement))
}

/// Whether `targets` hold one for the pelvis.
pub fn has_pelvis_target(targets: &[JointTarget]) -> bool {
    targets
        .iter()
        .any(|t| t.joint as usize == bibo_core::skeleton::Joint::Pelvis as usize)
}

fn non_empty(s: &str) -> Option<&str> {
    (!s.is_empty()).then_some(s)
}

impl TrackedAction {
    /// Starts tracking a START command; errors name what is wrong with it.
    pub fn new(command: ActionCommand) -> Result<TrackedAction, String> {
        let kind = InteractionKind::from_msg(command.interaction_type).ok_or_else(|| {
            format!(
                "action '{}': unknown interaction_type {}",
                command.id, command.interaction_type
            )
        })?;
        let pressing = vec![false; command.joint_targets.len()];
        Ok(TrackedAction {
            command,
            kind,
            received_frame: None,
            progress: Progress::Pending,
            approached: pressing.clone(),
            pressing,
            object_start: None,
            object_first_height: None,
            held_frames: 0,
            anchor: None,
            grip: None,
        })
    }

    /// The action's id.
    pub fn id(&self) -> &str {
        &self.command.id
    }

    /// The target object, if any.
    pub fn target(&self) -> Option<&str> {
        non_empty(&self.command.target_object)
    }

    /// Whether it is pending or executing.
    pub fn is_active(&self) -> bool {
        matches!(
            self.progress,
            Progress::Pending | Progress::Executing { .. }
        )
    }

    /// Whether it is executing.
    pub fn is_executing(&self) -> bool {
        matches!(self.progress, Progress::Executing { .. })
    }

    /// Marks it failed at `frame` with `reason`, keeping the frames it executed.
    pub fn fail(&mut self, frame: u32, reason: impl Into<String>) {
        self.progress = Progress::Failed {
            frames: self.executed_frames(frame),
            reason: reason.into(),
        };
    }

    /// Frames executed by `frame`.
    pub fn executed_frames(&self, frame: u32) -> u32 {
        match &self.progress {
            Progress::Pending => 0,
            Progress::Executing { since } => frame.saturating_sub(*since),
            Progress::Done { frames } | Progress::Failed { frames, .. } => *frames,
        }
    }

    /// Whether it holds the agent in the Interaction state (non-distal with a target object).
    pub fn binds_agent(&self) -> bool {
        self.kind != InteractionKind::Distal && self.target().is_some()
    }

    /// Whether it puts the pelvis somewhere (sitting, lying down).
    pub fn targets_pelvis(&self) -> bool {
        has_pelvis_target(&self.command.joint_targets)
    }

    /// Whether it has a target for `joint`.
    pub fn has_target(&self, joint: bibo_core::skeleton::Joint) -> bool {
        self.command
            .joint_targets
            .iter()
            .any(|t| t.joint as usize == joint as usize)
    }

    /// Whether it puts a hand somewhere (touching, lifting).
    pub fn has_wrist_target(&self) -> bool {
        use bibo_core::skeleton::Joint;
        self.has_target(Joint::LeftWrist) || self.has_target(Joint::RightWrist)
    }

    /// Whether it may run while the agent navigates: distal, manipulation or object-free.
    pub fn runs_while_walking(&self) -> bool {
        matches!(
            self.kind,
            InteractionKind::Distal | InteractionKind::Manipulation
        ) || self.target().is_none()
    }

    /// Converts the command's anchor-frame positions and directions into the world.
    ///
    /// The anchor's placement is taken once, at the first conversion: the stand and facing
    /// stay where they were then, and the targets follow the object's position but keep that
    /// yaw. A desk lamp the approach jostled tipped over, and a stand that turned with it
    /// swung 0.5-1 m around the side table each frame; the body chased it into the table
    /// (livingroom_0005/touch-8 of the benchmark).
    pub fn to_world(
        &mut self,
        scene: &Scene,
        feedback: &AgentFeedback,
    ) -> Result<WorldAction, String> {
        let c = &self.command;
        let live = match non_empty(&c.anchor_object) {
            None => Placement {
                position: [0.0; 3],
                yaw: 0.0,
            },
            Some(name) => {
                locate(scene, feedback, name)
                    .ok_or_else(|| {
                        format!("anchor object '{name}' is not in scene '{}'", scene.name)
                    })?
                    .1
            }
        };
        let anchor = *self.anchor.get_or_insert(live);
        let follow = Placement {
            position: live.position,
            yaw: anchor.yaw,
        };
        let location = c.has_location.then(|| anchor.to_world(c.location.to_f32()));
        let facing = if c.has_facing {
            let f = rotate_to_world(&anchor, c.facing.to_f32());
            Some(
                normalize2(xy(f))
                    .ok_or_else(|| format!("action '{}': facing has no floor component", c.id))?,
            )
        } else {
            None
        };
        let targets = c
            .joint_targets
            .iter()
            .map(|t| {
                if t.joint as usize >= bibo_core::skeleton::NUM_JOINTS {
                    return Err(format!(
                        "action '{}': joint index {} out of range",
                        c.id, t.joint
                    ));
                }
                Ok(WorldTarget {
                    joint: t.joint as usize,
                    position: follow.to_world(t.position.to_f32()),
                    exert_force: t.exert_force,
                    object: non_empty(&t.object).or(self.target()).map(str::to_string),
                })
            })
            .collect::<Result<_, _>>()?;
        Ok(WorldAction {
            location,
            facing,
            targets,
        })
    }

    /// How far the target object has dropped since the action was first resolved; `None`
    /// for a manipulation, which moves its object on purpose, or without a target object.
    pub fn target_drop(&mut self, scene: &Scene, feedback: &AgentFeedback) -> Option<f32> {
        if self.kind == InteractionKind::Manipulation {
            return None;
        }
        let (_, placement) = locate(scene, feedback, self.target()?)?;
        let now = placement.position[2];
        Some(*self.object_first_height.get_or_insert(now) - now)
    }

    /// The status entry for the planner at `frame`.
    pub fn status(&self, frame: u32, fps: f32) -> ActionStatus {
        let (status, reason) = match &self.progress {
            Progress::Pending => (ActionStatus::PENDING, String::new()),
            Progress::Executing { .. } => (ActionStatus::EXECUTING, String::new()),
            Progress::Done { .. } => (ActionStatus::DONE, String::new()),
            Progress::Failed { reason, .. } => (ActionStatus::FAILED, reason.clone()),
        };
        let frames = self.executed_frames(frame);
        ActionStatus {
            id: self.command.id.clone(),
            caption: self.command.caption.clone(),
            status,
            elapsed_frames: frames,
            elapsed_s: frames as f32 / fps,
            reason,
        }
    }
}
