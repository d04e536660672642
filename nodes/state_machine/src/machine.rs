//! The humanoid agent state machine (paper C.3): keeps the active action commands, turns them
//! into one executor command per frame, and reports how they are going.

use bibo_core::scene::Scene;
use bibo_core::skeleton::{contact_point, Joint};
use bibo_msgs::geometry_msgs::{Point, Vector3};
use bibo_msgs::{ActionCommand, AgentStatus, ExecutorCommand, JointTarget};

use crate::action::{
    has_pelvis_target, locate, InteractionKind, Progress, TrackedAction, WorldAction, WorldTarget,
};
use crate::completion::is_complete;
use crate::feedback::AgentFeedback;
use crate::geometry::{
    angle_between, distance2, distance3, nearest_footprint_point, normalize2, object_center, xy,
};
use crate::grip::{both_hands_press, is_two_hand_lift, reaching_targets, Grip};
use crate::merge::merge_captions;
use crate::navigation::{navigation_step, remaining_length};
use crate::params::StateMachineParams;
use crate::planner::PathPlanner;
use crate::turn::TurnInPlace;

/// The state the agent is in this frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AgentState {
    /// No active action.
    Idle,
    /// Walking or turning towards the newest action's stand location.
    Navigating,
    /// At the stand location, executing (or closing in to start).
    Interacting,
}

/// What one update produces.
#[derive(Debug, Clone, PartialEq)]
pub struct Update {
    /// The state this frame.
    pub state: AgentState,
    /// The command for the motion executor (header left for the node to stamp).
    pub command: ExecutorCommand,
    /// The status for the planner (header left for the node to stamp).
    pub status: AgentStatus,
    /// One line for `/status_text`.
    pub text: String,
}

/// A planned path kept between frames.
#[derive(Debug, Clone)]
struct CachedPath {
    goal: [f32; 2],
    planned_at: u32,
    waypoints: Vec<[f32; 2]>,
}

/// The state machine for one scene.
pub struct StateMachine<P: PathPlanner> {
    params: StateMachineParams,
    scene: Scene,
    planner: P,
    /// Every action received, oldest first; finished ones stay for the status report.
    actions: Vec<TrackedAction>,
    /// Commands rejected on arrival, reported once as failed.
    rejected: Vec<(String, String)>,
    path: Option<CachedPath>,
    last_command: Option<ExecutorCommand>,
    /// The command sent last frame: what a seated or lifting body keeps once done (the
    /// last numbered one lags up to `new_command_distance` behind a rising grip).
    last_sent: Option<ExecutorCommand>,
    command_id: u32,
    /// The turn in place in progress (also the navigation's turn hysteresis).
    turn: Option<TurnInPlace>,
    /// This frame's command is a turn in place (else the turn ends).
    turned: bool,
    /// The action whose stand location the agent has arrived at (see
    /// `arrival_leave_distance`).
    arrived: Option<String>,
}

impl<P: PathPlanner> StateMachine<P> {
    /// A state machine with no actions.
    pub fn new(scene: Scene, planner: P, params: StateMachineParams) -> Self {
        StateMachine {
            params,
            scene,
            planner,
            actions: Vec::new(),
            rejected: Vec::new(),
            path: None,
            last_command: None,
            last_sent: None,
            command_id: 0,
            turn: None,
            turned: false,
            arrived: None,
        }
    }

    /// The tracked actions, oldest first.
    pub fn actions(&self) -> &[TrackedAction] {
        &self.actions
    }

    /// The waypoints of the path being followed (world floor coordinates), if any.
    pub fn path(&self) -> Option<&[[f32; 2]]> {
        self.path.as_ref().map(|p| p.waypoints.as_slice())
    }

    /// Takes a command from the planner: START adds an action (replacing any earlier one with
    /// the same id), STOP ends the named action as done.
    pub fn handle_command(&mut self, command: ActionCommand) {
        if command.op == ActionCommand::OP_STOP {
            if let Some(a) = self
                .actions
                .iter_mut()
                .find(|a| a.id() == command.id && a.is_active())
            {
                // Stopped on the planner's request: it ended as the planner wanted.
                a.progress = Progress::Done {
                    frames: a.executed_frames(a.received_frame.unwrap_or(0)),
                };
            }
            return;
        }
        if command.op != ActionCommand::OP_START {
            self.rejected
                .push((command.id.clone(), format!("unknown op {}", command.op)));
            return;
        }
        match TrackedAction::new(command) {
            Ok(action) => {
                self.actions.retain(|a| a.id() != action.id());
                self.actions.push(action);
            }
            Err(reason) => self.rejected.push((String::new(), reason)),
        }
    }

    /// Advances one feedback frame and returns the executor command and status.
    pub fn update(&mut self, feedback: &AgentFeedback) -> Update {
        let frame = feedback.frame;
        for a in self
            .actions
            .iter_mut()
            .filter(|a| a.received_frame.is_none())
        {
            a.received_frame = Some(frame);
        }
        if feedback.fallen {
            self.fail_active(frame, "the humanoid fell");
        }
        let worlds = self.resolve_and_check(feedback);
        self.turned = false;
        let (state, command) = self.command_for(feedback, &worlds);
        if !self.turned {
            self.turn = None;
        }
        let command = self.number(command);
        self.last_sent = Some(command.clone());
        let status = self.status(feedback, state);
        let text = self.status_text(frame, state, &command);
        Update {
            state,
            command,
            status,
            text,
        }
    }

    fn fail_active(&mut self, frame: u32, reason: &str) {
        for a in self.actions.iter_mut().filter(|a| a.is_active()) {
            a.fail(frame, reason);
        }
    }

    /// Converts every active action to the world, applies timeouts and completion, and
    /// returns the world form of each action (by index; `None` for finished ones).
    fn resolve_and_check(&mut self, feedback: &AgentFeedback) -> Vec<Option<WorldAction>> {
        let frame = feedback.frame;
        let p = &self.params;
        self.actions
            .iter_mut()
            .map(|a| {
                if !a.is_active() {
                    return None;
                }
                let world = match a.to_world(&self.scene, feedback) {
                    Ok(w) => w,
                    Err(reason) => {
                        a.fail(frame, reason);
                        return None;
                    }
                };
                if let Some(drop) = a
                    .target_drop(&self.scene, feedback)
                    .filter(|&d| d > p.target_drop_limit)
                {
                    let reason = format!(
                        "its object {} fell: {drop:.2} m below where it was",
                        a.target().unwrap_or_default()
                    );
                    a.fail(frame, reason);
                    return None;
                }
                if a.is_executing() && a.grip.is_none() && is_two_hand_lift(a) {
                    let pressing = a
                        .target()
                        .is_some_and(|name| both_hands_press(&world.targets, name, feedback, p));
                    if pressing {
                        a.grip = Some(Grip {
                            frame,
                            targets: lift_goals(a, &world, frame, p),
                        });
                    }
                }
                a.held_frames = if is_complete(a, &world, &self.scene, feedback, p) {
                    a.held_frames + 1
                } else {
                    0
                };
                let hold = match a.kind {
                    InteractionKind::Distal => 1,
                    _ => p.completion_hold_frames,
                };
                if a.held_frames >= hold {
                    a.progress = Progress::Done {
                        frames: a.executed_frames(frame),
                    };
                    return None;
                }
                let age = frame.saturating_sub(a.received_frame.unwrap_or(frame));
                if age >= p.action_timeout_frames {
                    a.fail(frame, format!("timed out after {age} frames"));
                    return None;
                }
                Some(world)
            })
            .collect()
    }

    fn start(&mut self, index: usize, feedback: &AgentFeedback) {
        let a = &mut self.actions[index];
        a.progress = Progress::Executing {
            since: feedback.frame,
        };
        a.object_start = a
            .target()
            .and_then(|name| locate(&self.scene, feedback, name))
            .map(|(_, placement)| placement.position);
    }

    /// Chooses the state and builds the command.
    fn command_for(
        &mut self,
        feedback: &AgentFeedback,
        worlds: &[Option<WorldAction>],
    ) -> (AgentState, ExecutorCommand) {
        let agent = feedback.position();
        let facing = feedback.facing();
        // Actions with nowhere to go start at once.
        let placeless: Vec<usize> = worlds
            .iter()
            .enumerate()
            .filter(|(i, w)| {
                self.actions[*i].progress == Progress::Pending
                    && w.as_ref().is_some_and(|w| w.location.is_none())
            })
            .map(|(i, _)| i)
            .collect();
        for i in placeless {
            self.start(i, feedback);
        }
        let active: Vec<usize> = (0..self.actions.len())
            .filter(|&i| self.actions[i].is_active())
            .collect();
        if active.is_empty() {
            self.path = None;
            return (AgentState::Idle, self.rest_command(agent, facing));
        }
        let bound = active
            .iter()
            .any(|&i| self.actions[i].is_executing() && self.actions[i].binds_agent());
        let lead = active
            .iter()
            .rev()
            .copied()
            .find(|&i| worlds[i].as_ref().is_some_and(|w| w.location.is_some()));
        let Some(lead) = lead.filter(|&i| !bound && self.actions[i].progress == Progress::Pending)
        else {
            self.path = None;
            return (
                AgentState::Interacting,
                self.executing_command(feedback, worlds, lead, |_| true),
            );
        };
        let world = worlds[lead].clone().expect("lead action is resolved");
        let location = xy(world.location.expect("lead action has a location"));
        let distance = distance2(agent, location);
        let facing_error = world.facing.map_or(0.0, |f| angle_between(facing, f));
        let p = &self.params;
        let id = self.actions[lead].id();
        let arrived = distance < p.interaction_distance
            || (self.arrived.as_deref() == Some(id) && distance < p.arrival_leave_distance);
        self.arrived = arrived.then(|| id.to_string());
        if arrived && facing_error <= p.interaction_facing_deg.to_radians() {
            self.path = None;
            let approach = self.approach_location(lead, location, feedback);
            let error = distance2(agent, approach);
            if error < self.params.start_position_error {
                for &i in &active {
                    if self.actions[i].progress == Progress::Pending {
                        self.start(i, feedback);
                    }
                }
                return (
                    AgentState::Interacting,
                    self.executing_command(feedback, worlds, Some(lead), |_| true),
                );
            }
            // No speed limit here: the navigation ramp reaches 0 at 0.2 m, exactly where the
            // action would start, so a ramped approach would never arrive.
            let caption = self.params.walk_caption.clone();
            let mut command = self.moving_command(
                feedback,
                worlds,
                caption,
                approach,
                world.facing.unwrap_or(facing),
                None,
            );
            if self.params.approach_pelvis_target {
                hold_pelvis_over(&mut command, approach, feedback);
            }
            return (AgentState::Interacting, command);
        }
        if arrived {
            // Arrived but facing the wrong way: turn towards the action's facing.
            self.path = None;
            let command = self.turn_command(feedback, worlds, world.facing.unwrap_or(facing));
            return (AgentState::Navigating, command);
        }
        match self.plan(lead, agent, location, feedback) {
            Ok(waypoints) => {
                let turning = self.turn.is_some();
                let step = navigation_step(&waypoints, agent, facing, turning, &self.params)
                    .expect("a planned path has a goal");
                let command = if step.turn_in_place {
                    self.turn_command(feedback, worlds, step.facing)
                } else {
                    let caption = self.params.walk_caption.clone();
                    self.moving_command(
                        feedback,
                        worlds,
                        caption,
                        step.location,
                        step.facing,
                        Some(step.speed),
                    )
                };
                (AgentState::Navigating, command)
            }
            Err(reason) => {
                self.actions[lead].progress = Progress::Failed {
                    frames: 0,
                    reason: format!("no path to the stand location: {reason}"),
                };
                self.path = None;
                (AgentState::Navigating, self.idle_command(agent, facing))
            }
        }
    }

    /// Non-distal actions with a target object close in to `approach_distance` of it, or
    /// of the static furniture it rests on (`seat_approach_distance` with a pelvis target).
    fn approach_location(
        &self,
        index: usize,
        location: [f32; 2],
        feedback: &AgentFeedback,
    ) -> [f32; 2] {
        let action = &self.actions[index];
        if !action.binds_agent() {
            return location;
        }
        let Some((object, placement)) = action
            .target()
            .and_then(|t| locate(&self.scene, feedback, t))
        else {
            return location;
        };
        // An object on furniture is closed in on to the furniture's edge: closing in on the
        // object itself walked the body onto the coffee table under a book stack
        // (livingroom_0005/touch-6 of the benchmark).
        let support = object
            .parent
            .and_then(|id| self.scene.object_by_id(id))
            .filter(|s| !s.dynamic);
        let (object, placement) = match support {
            Some(s) => (s, s.placement),
            None => (object, placement),
        };
        let surface = nearest_footprint_point(object, &placement, location);
        let gap = distance2(surface, location);
        let close = if action.targets_pelvis() {
            self.params.seat_approach_distance
        } else {
            self.params.approach_distance
        };
        if gap <= close {
            return location;
        }
        let t = close / gap;
        [
            surface[0] + t * (location[0] - surface[0]),
            surface[1] + t * (location[1] - surface[1]),
        ]
    }

    fn plan(
        &mut self,
        lead: usize,
        agent: [f32; 2],
        goal: [f32; 2],
        feedback: &AgentFeedback,
    ) -> Result<Vec<[f32; 2]>, String> {
        let frame = feedback.frame;
        let fresh = self.path.as_ref().is_some_and(|c| {
            distance2(c.goal, goal) <= self.params.replan_goal_shift
                && frame.saturating_sub(c.planned_at) < self.params.replan_interval_frames
        });
        if !fresh {
            let stand_direction = self.actions[lead]
                .target()
                .and_then(|t| locate(&self.scene, feedback, t))
                .and_then(|(o, placement)| {
                    let c = object_center(o, &placement);
                    normalize2([goal[0] - c[0], goal[1] - c[1]])
                });
            let mut waypoints = self.planner.plan(agent, goal, stand_direction)?;
            if waypoints.is_empty() {
                return Err("the planner returned no waypoints".into());
            }
            let kept = self.path.as_ref().filter(|c| {
                distance2(c.goal, goal) <= self.params.replan_goal_shift
                    && remaining_length(&c.waypoints, agent)
                        <= remaining_length(&waypoints, agent) + self.params.replan_keep_margin
            });
            if let Some(old) = kept {
                waypoints = old.waypoints.clone();
            }
            self.path = Some(CachedPath {
                goal,
                planned_at: frame,
                waypoints,
            });
        }
        Ok(self
            .path
            .as_ref()
            .expect("path just planned")
            .waypoints
            .clone())
    }

    /// With nothing to do: after a done sit or lie-down (the newest action, with a pelvis
    /// target), the command it ended on, so the body stays on the seat, and after a done
    /// two-hand lift, so the hands keep the object up; else standing.
    /// "Standing still" made a seated humanoid get up, so a sit held for the state machine's
    /// 30 frames was gone before the evaluator's own 30.
    fn rest_command(&self, agent: [f32; 2], facing: [f32; 2]) -> ExecutorCommand {
        let seated = self.actions.last().is_some_and(|a| {
            matches!(a.progress, Progress::Done { .. })
                && (a.targets_pelvis() || is_two_hand_lift(a))
        });
        match &self.last_sent {
            Some(last) if seated => last.clone(),
            _ => self.idle_command(agent, facing),
        }
    }

    fn idle_command(&self, agent: [f32; 2], facing: [f32; 2]) -> ExecutorCommand {
        ExecutorCommand {
            caption: self.params.idle_caption.clone(),
            has_location: true,
            location: Point::from_f32([agent[0], agent[1], 0.0]),
            has_facing: true,
            facing: Vector3::from_f32([facing[0], facing[1], 0.0]),
            has_speed: true,
            speed: 0.0,
            ..Default::default()
        }
    }

    /// Turning in place towards `goal`: from where the turn began, at most `turn_step_deg`
    /// ahead, the same way round (see [`crate::turn`]).
    fn turn_command(
        &mut self,
        feedback: &AgentFeedback,
        worlds: &[Option<WorldAction>],
        goal: [f32; 2],
    ) -> ExecutorCommand {
        let (agent, facing) = (feedback.position(), feedback.facing());
        let step = self.params.turn_step_deg.to_radians();
        let turn = self
            .turn
            .get_or_insert_with(|| TurnInPlace::begin(agent, facing, goal));
        let toward = turn.command_facing(facing, goal, step);
        let anchor = turn.anchor;
        self.turned = true;
        let caption = self.params.turn_caption.clone();
        let mut command = self.moving_command(feedback, worlds, caption, anchor, toward, Some(0.0));
        if self.params.turn_pelvis_target {
            hold_pelvis_over(&mut command, anchor, feedback);
        }
        command
    }

    /// Walking or turning, merged with the executing actions that may run meanwhile.
    fn moving_command(
        &mut self,
        feedback: &AgentFeedback,
        worlds: &[Option<WorldAction>],
        caption: String,
        location: [f32; 2],
        facing: [f32; 2],
        speed: Option<f32>,
    ) -> ExecutorCommand {
        let concurrent =
            self.executing_command(feedback, worlds, None, TrackedAction::runs_while_walking);
        ExecutorCommand {
            caption: merge_captions([caption.as_str(), concurrent.caption.as_str()]),
            has_location: true,
            location: Point::from_f32([location[0], location[1], 0.0]),
            has_facing: true,
            facing: Vector3::from_f32([facing[0], facing[1], 0.0]),
            has_speed: speed.is_some() && self.params.speed_control,
            speed: speed
                .filter(|_| self.params.speed_control)
                .unwrap_or_default(),
            ..concurrent
        }
    }

    /// The merged command of the executing actions accepted by `include`: merged caption,
    /// location and facing of `pose_of` (the newest action with a location), all key joints.
    fn executing_command(
        &mut self,
        feedback: &AgentFeedback,
        worlds: &[Option<WorldAction>],
        pose_of: Option<usize>,
        include: impl Fn(&TrackedAction) -> bool,
    ) -> ExecutorCommand {
        let chosen: Vec<usize> = (0..self.actions.len())
            .filter(|&i| self.actions[i].is_executing() && include(&self.actions[i]))
            .collect();
        let caption = merge_captions(
            chosen
                .iter()
                .map(|&i| self.actions[i].command.caption.as_str()),
        );
        let mut targets: Vec<JointTarget> = Vec::new();
        let mut use_ik = false;
        for &i in &chosen {
            let world = worlds[i].as_ref().expect("executing actions are resolved");
            use_ik |= self.actions[i].command.use_ik;
            let lift = is_two_hand_lift(&self.actions[i])
                .then(|| lift_goals(&self.actions[i], world, feedback.frame, &self.params));
            for (k, t) in world.targets.iter().enumerate() {
                let position = match &lift {
                    Some(goals) => goals[k],
                    None => self.joint_goal(i, k, t, feedback),
                };
                // Newer actions overwrite an older target of the same joint.
                targets.retain(|o| o.joint as usize != t.joint);
                targets.push(JointTarget {
                    joint: t.joint as u8,
                    position: Point::from_f32(position),
                    exert_force: t.exert_force,
                    object: t.object.clone().unwrap_or_default(),
                });
            }
        }
        let pose = pose_of.and_then(|i| worlds[i].as_ref());
        let location = pose.and_then(|w| w.location);
        let facing = pose.and_then(|w| w.facing);
        let mut command = ExecutorCommand {
            caption,
            has_location: location.is_some(),
            location: location.map(Point::from_f32).unwrap_or_default(),
            has_facing: facing.is_some(),
            facing: facing
                .map(|f| Vector3::from_f32([f[0], f[1], 0.0]))
                .unwrap_or_default(),
            joint_targets: targets,
            use_ik,
            ..Default::default()
        };
        // A hand at work holds the body where it closed in: the executor's motion for a
        // touch or a lift walked on into the object (bedroom_0000/lift-13: the pelvis 5 cm
        // from a plant container's face, the arms with no room to reach its sides).
        let reaching = pose_of.filter(|&i| {
            let a = &self.actions[i];
            a.is_executing() && a.binds_agent() && !a.targets_pelvis() && a.has_wrist_target()
        });
        if let (Some(i), Some(at), true) = (reaching, location, self.params.reach_pelvis_hold) {
            let approach = self.approach_location(i, xy(at), feedback);
            hold_pelvis_over(&mut command, approach, feedback);
        }
        command
    }

    /// A force contact first targets an approach point `force_approach_offset` out from
    /// the surface point (horizontally away from the object's centre), until the joint (a wrist: its
    /// hand's centre) is within `force_retarget_distance` of it or `completion_check_frames`
    /// have passed; then the surface point, until it is that close to it; then a point
    /// `force_press_depth` past it towards the object's centre (to press on it). Sent
    /// straight to a plant on a bookshelf board at 1.48 m, the arm rose into the board below
    /// and stuck under its edge for the whole action (livingroom_0005/touch-14).
    fn joint_goal(
        &mut self,
        action: usize,
        k: usize,
        t: &WorldTarget,
        feedback: &AgentFeedback,
    ) -> [f32; 3] {
        if !t.exert_force {
            return t.position;
        }
        let Some((object, placement)) = t
            .object
            .as_deref()
            .and_then(|o| locate(&self.scene, feedback, o))
        else {
            return t.position;
        };
        let center = object_center(object, &placement);
        let p = &self.params;
        let a = &mut self.actions[action];
        let hand = contact_point(&feedback.joints, Joint::ALL[t.joint]);
        let approach = away_from(t.position, center, p.force_approach_offset);
        if !a.approached[k]
            && (distance3(hand, approach) < p.force_retarget_distance
                || a.executed_frames(feedback.frame) >= p.completion_check_frames)
        {
            a.approached[k] = true;
        }
        if a.approached[k]
            && !a.pressing[k]
            && distance3(hand, t.position) < p.force_retarget_distance
        {
            a.pressing[k] = true;
        }
        if a.pressing[k] {
            pressed_into(t.position, center, p.force_press_depth)
        } else if a.approached[k] {
            t.position
        } else {
            approach
        }
    }

    /// Gives the command its id: a new id (which makes the executor generate at once)
    /// whenever its content changes by more than the `new_command_*` tolerances since the
    /// last new id. Without the tolerances the agent's own drift renumbered the idle and
    /// turning commands every frame, and the executor regenerated every 10 frames.
    fn number(&mut self, mut command: ExecutorCommand) -> ExecutorCommand {
        let same = self
            .last_command
            .as_ref()
            .is_some_and(|last| same_command(last, &command, &self.params));
        if !same {
            self.command_id += 1;
            self.last_command = Some(command.clone());
        }
        command.command_id = self.command_id;
        command
    }

    fn status(&mut self, feedback: &AgentFeedback, state: AgentState) -> AgentStatus {
        let frame = feedback.frame;
        let fps = self.params.fps;
        let mut actions: Vec<_> = self.actions.iter().map(|a| a.status(frame, fps)).collect();
        actions.extend(
            self.rejected
                .drain(..)
                .map(|(id, reason)| bibo_msgs::ActionStatus {
                    id,
                    status: bibo_msgs::ActionStatus::FAILED,
                    reason,
                    ..Default::default()
                }),
        );
        let last_failed = actions
            .last()
            .is_some_and(|a| a.status == bibo_msgs::ActionStatus::FAILED);
        let state = match state {
            AgentState::Idle if last_failed => AgentStatus::STATE_FAILED,
            AgentState::Idle => AgentStatus::STATE_IDLE,
            AgentState::Navigating => AgentStatus::STATE_NAVIGATING,
            AgentState::Interacting => AgentStatus::STATE_INTERACTING,
        };
        let message = actions
            .iter()
            .rev()
            .find(|a| !a.reason.is_empty())
            .map(|a| a.reason.clone())
            .unwrap_or_default();
        AgentStatus {
            frame,
            state,
            agent_pose: feedback.root_pose.clone(),
            actions,
            held_objects: feedback.held_objects.clone(),
            message,
            ..Default::default()
        }
    }

    fn status_text(&self, frame: u32, state: AgentState, command: &ExecutorCommand) -> String {
        let state = match state {
            AgentState::Idle => "idle",
            AgentState::Navigating => "navigating",
            AgentState::Interacting => "interacting",
        };
        let mut text = format!("frame {frame} {state}: {}", command.caption);
        for a in self.actions.iter().filter(|a| a.is_active()) {
            let progress = if a.is_executing() {
                "executing"
            } else {
                "pending"
            };
            text.push_str(&format!(
                " | {} {progress} {:.1} s",
                a.id(),
                a.executed_frames(frame) as f32 / self.params.fps
            ));
        }
        text
    }
}

/// Whether `new` asks the executor for the same motion as `last`: the same caption, signals
/// and target joints, with locations, facing and speed within the `new_command_*` tolerances.
fn same_command(last: &ExecutorCommand, new: &ExecutorCommand, p: &StateMachineParams) -> bool {
    let near = |a: &Point, b: &Point| distance3(a.to_f32(), b.to_f32()) <= p.new_command_distance;
    let facing = |v: &Vector3| [v.x as f32, v.y as f32];
    let targets_near = last.joint_targets.len() == new.joint_targets.len()
        && last
            .joint_targets
            .iter()
            .zip(&new.joint_targets)
            .all(|(a, b)| {
                near(&a.position, &b.position)
                    && JointTarget {
                        position: b.position.clone(),
                        ..a.clone()
                    } == *b
            });
    let rest_equal = ExecutorCommand {
        header: new.header.clone(),
        command_id: new.command_id,
        location: new.location.clone(),
        facing: new.facing.clone(),
        speed: new.speed,
        joint_targets: new.joint_targets.clone(),
        ..last.clone()
    } == *new;
    rest_equal
        && targets_near
        && (!new.has_location || near(&last.location, &new.location))
        && (!new.has_facing
            || angle_between(facing(&last.facing), facing(&new.facing))
                <= p.new_command_facing_deg.to_radians())
        && (!new.has_speed || (last.speed - new.speed).abs() <= p.new_command_speed)
}

/// Adds a pelvis target over floor point `at`, at the pelvis's current height, unless the
/// command has one: the IK node's root refinement then moves each chunk onto it.
fn hold_pelvis_over(command: &mut ExecutorCommand, at: [f32; 2], feedback: &AgentFeedback) {
    if has_pelvis_target(&command.joint_targets) {
        return;
    }
    let pelvis = Joint::Pelvis as usize;
    let height = feedback.joints[pelvis][2];
    command.joint_targets.push(JointTarget {
        joint: pelvis as u8,
        position: Point::from_f32([at[0], at[1], height]),
        ..Default::default()
    });
}

/// A two-hand lift's wrist goals: squeezed past the object's sides until the grip, then
/// rising from where they were at the grip ([`crate::grip`]).
fn lift_goals(
    action: &TrackedAction,
    world: &WorldAction,
    frame: u32,
    params: &StateMachineParams,
) -> Vec<[f32; 3]> {
    match &action.grip {
        Some(grip) => grip.raised(frame, params),
        None => reaching_targets(&world.targets, params),
    }
}

/// `point` moved `depth` towards `center`, never past it.
fn pressed_into(point: [f32; 3], center: [f32; 3], depth: f32) -> [f32; 3] {
    let d = [0, 1, 2].map(|k| center[k] - point[k]);
    let length = distance3(point, center);
    if length <= depth {
        return center;
    }
    [0, 1, 2].map(|k| point[k] + d[k] / length * depth)
}

/// `point` moved `offset` further along the direction from `center` to it (unchanged when
/// they coincide).
fn away_from(point: [f32; 3], center: [f32; 3], offset: f32) -> [f32; 3] {
    // Horizontally out, at the point's own height: straight out from the centre, the
    // approach to a point low on a trinket went down into the cabinet it stood on, and the
    // bending head knocked the trinket off (livingroom_0005/touch-15). A point over the
    // centre (a top face) is approached from above.
    let d = [point[0] - center[0], point[1] - center[1]];
    let length = d[0].hypot(d[1]);
    if length < 1e-3 {
        let up = if point[2] >= center[2] {
            offset
        } else {
            -offset
        };
        return [point[0], point[1], point[2] + up];
    }
    [
        point[0] + d[0] / length * offset,
        point[1] + d[1] / length * offset,
        point[2],
    ]
}
