//! The state machine's thresholds (paper C.3), read from `config/state_machine.yaml`.

use serde::{Deserialize, Serialize};

/// Every number the state machine decides with. Defaults are the paper's values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StateMachineParams {
    /// Frame rate of the feedback stream, frames per second (for elapsed seconds).
    pub fps: f32,
    /// Enter the Interaction state within this distance of the stand location, metres.
    pub interaction_distance: f32,
    /// ... and within this facing error, degrees.
    pub interaction_facing_deg: f32,
    /// Once within `interaction_distance`, the agent stays arrived (turning to the action's
    /// facing, closing in) until farther than this, metres: a turn in place drifts 0.2–0.5 m,
    /// which without the margin sent the agent back to navigating, round and round.
    /// `interaction_distance` gives the paper's single threshold.
    pub arrival_leave_distance: f32,
    /// The navigation waypoint is the first one farther than this from the path start, metres.
    pub waypoint_min_distance: f32,
    /// Turn in place when the facing error to the waypoint exceeds this, degrees.
    pub turn_in_place_deg: f32,
    /// Once turning in place, go on turning until the error is under this, degrees: with a
    /// single threshold an error hovering at it flipped between walking and turning.
    pub turn_resume_deg: f32,
    /// A turn in place is commanded at most this far ahead of the current facing, degrees.
    pub turn_step_deg: f32,
    /// Walking speed far from the waypoint, m/s.
    pub walk_speed: f32,
    /// Beyond this distance to the waypoint the agent walks at `walk_speed`, metres.
    pub slow_down_distance: f32,
    /// At this distance to the waypoint the speed has fallen linearly to 0, metres.
    pub stop_distance: f32,
    /// Send the speed target while moving; false gives the paper's "w/o speed control"
    /// ablation (location and facing only).
    pub speed_control: bool,
    /// Caption of the turn-in-place command.
    pub turn_caption: String,
    /// Caption of the walking command.
    pub walk_caption: String,
    /// Caption when no action is active.
    pub idle_caption: String,
    /// Non-distal actions move the stand location to this distance from the target object, metres.
    pub approach_distance: f32,
    /// ... and actions with a pelvis target (sitting, lying) to this distance, metres: from
    /// 0.3 m the executor sat down before it was over a chair's seat, squatting in front of
    /// it with the thighs against its edge.
    pub seat_approach_distance: f32,
    /// A non-distal action starts executing once the position error is under this, metres.
    pub start_position_error: f32,
    /// Closing in, the command also carries a pelvis target over the approach point (at the
    /// pelvis's height), which the IK node's root refinement follows: the executor walks
    /// forwards where a side or back step is needed. false: location and facing only (the paper).
    pub approach_pelvis_target: bool,
    /// Turning in place, the command also carries a pelvis target over the spot where the
    /// turn began, so the IK node's root refinement keeps the body there (the executor's
    /// turns wander forwards). false: location and facing only (the paper).
    pub turn_pelvis_target: bool,
    /// An executing touch or lift holds the pelvis over where the body closed in (a pelvis
    /// target with no object, which the IK's root refinement follows without giving up the
    /// bend and crouch towards a low hand target).
    pub reach_pelvis_hold: bool,
    /// A force contact first aims this far out from its surface point, metres (0: straight
    /// at the surface) ...
    pub force_approach_offset: f32,
    /// A force contact retargets from the surface point to a point pressed into the object
    /// within this, metres.
    pub force_retarget_distance: f32,
    /// ... that point: this far past the surface point towards the object's centre, never past
    /// the centre, metres. Aimed at the centre, a hand pressed 5–17 cm into what it touched
    /// and the arm's tracking springs pushed with tens of newtons.
    pub force_press_depth: f32,
    /// Completion is first checked after this many frames of execution.
    pub completion_check_frames: u32,
    /// ... and a contact, non-contact or manipulation action is done once its check has held
    /// this many frames in a row (the evaluator's hold, `bibo_tasks` `Criteria::hold_frames`);
    /// 1: the paper's single check. Contacts flicker, and the agent stands up as soon as a
    /// sit is done, so a single check ended sits the evaluator never saw held.
    pub completion_hold_frames: u32,
    /// Contact: the joint must be within this of its target, metres.
    pub contact_target_distance: f32,
    /// Contact: the joint must be within this of the object's surface, metres.
    pub contact_surface_distance: f32,
    /// Contact: the smallest force that counts as "under force", newtons.
    pub contact_min_force: f32,
    /// Non-contact: the joint must be within this of its target, metres.
    pub non_contact_distance: f32,
    /// Distal actions are done after executing this many frames.
    pub distal_frames: u32,
    /// Manipulation: the object must have moved more than this, metres.
    pub manipulation_move_distance: f32,
    /// Manipulation: ... while within this of a hand, metres.
    pub manipulation_hand_distance: f32,
    /// Two-hand lift: the hands aim this far past the object's sides, so they press on it,
    /// metres ([`crate::grip`]) ...
    pub lift_squeeze: f32,
    /// ... and once both press, their targets rise this far, metres ...
    pub lift_raise_height: f32,
    /// ... over this many frames; the lift is done only after them.
    pub lift_raise_frames: u32,
    /// An action not done this many frames after it arrived has failed.
    pub action_timeout_frames: u32,
    /// A touch, reach or sit has failed once its object has dropped this far below where it
    /// was when the action arrived (knocked off its table), metres: its targets follow the
    /// object, and a hand sent down after a plant swept onto the floor bent the body over
    /// the table until it fell (livingroom_0007/touch-11 of the benchmark).
    pub target_drop_limit: f32,
    /// Replan the path at least this often while navigating, frames.
    pub replan_interval_frames: u32,
    /// Replan at once when the goal moves more than this, metres.
    pub replan_goal_shift: f32,
    /// A replanned path replaces the one being followed only when shorter, from where the
    /// agent is, by more than this, metres: two routes of about equal length round a table
    /// would otherwise swap as the agent moves, and it turns back and forth between them.
    pub replan_keep_margin: f32,
    /// A command is new (the executor generates at once) when a location or joint target
    /// moved more than this since the last new command, metres ...
    pub new_command_distance: f32,
    /// ... or the facing turned more than this, degrees ...
    pub new_command_facing_deg: f32,
    /// ... or the speed changed more than this, m/s (or the caption, signals or joints did).
    pub new_command_speed: f32,
}

impl Default for StateMachineParams {
    fn default() -> Self {
        StateMachineParams {
            fps: 20.0,
            interaction_distance: 0.5,
            interaction_facing_deg: 45.0,
            arrival_leave_distance: 1.0,
            waypoint_min_distance: 0.5,
            turn_in_place_deg: 45.0,
            turn_resume_deg: 20.0,
            turn_step_deg: 90.0,
            walk_speed: 1.0,
            slow_down_distance: 1.2,
            stop_distance: 0.2,
            speed_control: true,
            turn_caption: "A person is slowly turning around in place.".into(),
            walk_caption: "A person is walking.".into(),
            idle_caption: "A person is standing still.".into(),
            approach_distance: 0.3,
            seat_approach_distance: 0.1,
            start_position_error: 0.2,
            approach_pelvis_target: true,
            turn_pelvis_target: true,
            reach_pelvis_hold: true,
            force_approach_offset: 0.15,
            force_retarget_distance: 0.1,
            force_press_depth: 0.0,
            completion_check_frames: 60,
            completion_hold_frames: 30,
            contact_target_distance: 0.25,
            contact_surface_distance: 0.1,
            contact_min_force: 1.0,
            non_contact_distance: 0.1,
            distal_frames: 120,
            manipulation_move_distance: 0.1,
            manipulation_hand_distance: 0.1,
            lift_squeeze: 0.05,
            lift_raise_height: 0.6,
            lift_raise_frames: 40,
            action_timeout_frames: 1200,
            target_drop_limit: 0.15,
            replan_interval_frames: 20,
            replan_goal_shift: 0.1,
            replan_keep_margin: 0.5,
            new_command_distance: 0.2,
            new_command_facing_deg: 10.0,
            new_command_speed: 0.2,
        }
    }
}

/// A parameter outside its meaningful range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("state machine parameter `{field}` = {value}: {why}")]
pub struct ParamsError {
    /// The field's name.
    pub field: &'static str,
    /// Its value, printed.
    pub value: String,
    /// What it must be.
    pub why: &'static str,
}

impl StateMachineParams {
    /// Checks ranges, naming the first bad field.
    pub fn validate(&self) -> Result<(), ParamsError> {
        let positive = [
            ("fps", self.fps),
            ("interaction_distance", self.interaction_distance),
            ("waypoint_min_distance", self.waypoint_min_distance),
            ("walk_speed", self.walk_speed),
            ("turn_step_deg", self.turn_step_deg),
            ("approach_distance", self.approach_distance),
            ("seat_approach_distance", self.seat_approach_distance),
            ("start_position_error", self.start_position_error),
            ("force_retarget_distance", self.force_retarget_distance),
            ("contact_target_distance", self.contact_target_distance),
            ("target_drop_limit", self.target_drop_limit),
            ("contact_surface_distance", self.contact_surface_distance),
            ("non_contact_distance", self.non_contact_distance),
            (
                "manipulation_move_distance",
                self.manipulation_move_distance,
            ),
            (
                "manipulation_hand_distance",
                self.manipulation_hand_distance,
            ),
            ("replan_goal_shift", self.replan_goal_shift),
        ];
        let non_negative = [
            ("new_command_distance", self.new_command_distance),
            ("new_command_speed", self.new_command_speed),
            ("replan_keep_margin", self.replan_keep_margin),
            ("force_approach_offset", self.force_approach_offset),
            ("force_press_depth", self.force_press_depth),
            ("lift_squeeze", self.lift_squeeze),
            ("lift_raise_height", self.lift_raise_height),
        ];
        for (field, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ParamsError {
                    field,
                    value: value.to_string(),
                    why: "must be a non-negative number",
                });
            }
        }
        for (field, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(ParamsError {
                    field,
                    value: value.to_string(),
                    why: "must be a positive number",
                });
            }
        }
        for (field, value) in [
            ("interaction_facing_deg", self.interaction_facing_deg),
            ("turn_in_place_deg", self.turn_in_place_deg),
            ("turn_resume_deg", self.turn_resume_deg),
            ("turn_step_deg", self.turn_step_deg),
            ("new_command_facing_deg", self.new_command_facing_deg),
        ] {
            if !(value.is_finite() && (0.0..=180.0).contains(&value)) {
                return Err(ParamsError {
                    field,
                    value: value.to_string(),
                    why: "must be an angle in [0, 180] degrees",
                });
            }
        }
        if !(self.stop_distance.is_finite()
            && self.stop_distance >= 0.0
            && self.stop_distance < self.slow_down_distance)
        {
            return Err(ParamsError {
                field: "stop_distance",
                value: self.stop_distance.to_string(),
                why: "must be non-negative and below slow_down_distance",
            });
        }
        if !(self.arrival_leave_distance.is_finite()
            && self.arrival_leave_distance >= self.interaction_distance)
        {
            return Err(ParamsError {
                field: "arrival_leave_distance",
                value: self.arrival_leave_distance.to_string(),
                why: "must be at least interaction_distance",
            });
        }
        if self.turn_resume_deg > self.turn_in_place_deg {
            return Err(ParamsError {
                field: "turn_resume_deg",
                value: self.turn_resume_deg.to_string(),
                why: "must not exceed turn_in_place_deg",
            });
        }
        if self.completion_hold_frames == 0 {
            return Err(ParamsError {
                field: "completion_hold_frames",
                value: "0".into(),
                why: "must be at least 1",
            });
        }
        if self.replan_interval_frames == 0 {
            return Err(ParamsError {
                field: "replan_interval_frames",
                value: "0".into(),
                why: "must be at least 1",
            });
        }
        Ok(())
    }
}
