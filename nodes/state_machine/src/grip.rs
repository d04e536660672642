//! A two-hand lift (a manipulation action with a target for each wrist): the hands aim
//! `lift_squeeze` past the object's sides, towards each other, so that they press on it
//! from both sides; once
//! both are under force from it, the grip is taken, and the targets rise from where they
//! were by `lift_raise_height` over `lift_raise_frames`. The lift is done only once the
//! rise is over and the object rose `manipulation_move_distance` with a hand on it (the
//! paper's manipulation rule, upwards: a lift that only pushed the object was done).
//!
//! The planner's targets lie on the sides' surfaces: the IK stopped the palms there, and
//! friction had nothing to hold. And targets tied to the object rise with it, so a raise
//! added to them would run away: the raise starts from the targets frozen at the grip.

use bibo_core::skeleton::Joint;

use crate::action::{InteractionKind, TrackedAction, WorldTarget};
use crate::feedback::AgentFeedback;
use crate::params::StateMachineParams;

/// The grip of a lift: when both hands first pressed on the object, and their targets then.
#[derive(Debug, Clone, PartialEq)]
pub struct Grip {
    /// Frame the grip was taken.
    pub frame: u32,
    /// The world targets (squeezed) at that frame, one per key joint.
    pub targets: Vec<[f32; 3]>,
}

/// Whether `action` is a two-hand lift: a manipulation with a target for each wrist.
pub fn is_two_hand_lift(action: &TrackedAction) -> bool {
    action.kind == InteractionKind::Manipulation
        && action.has_target(Joint::LeftWrist)
        && action.has_target(Joint::RightWrist)
}

/// `target` moved `squeeze` metres across the floor towards `other` (the other hand's).
pub fn squeezed(target: [f32; 3], other: [f32; 3], squeeze: f32) -> [f32; 3] {
    let (dx, dy) = (other[0] - target[0], other[1] - target[1]);
    let length = dx.hypot(dy);
    if length < 1e-6 {
        return target;
    }
    // Never past the midpoint between the hands.
    let step = squeeze.min(length / 2.0);
    [
        target[0] + dx / length * step,
        target[1] + dy / length * step,
        target[2],
    ]
}

/// The targets of a lift not yet gripped: each hand's moved `lift_squeeze` towards the
/// other's, across the object.
pub fn reaching_targets(targets: &[WorldTarget], params: &StateMachineParams) -> Vec<[f32; 3]> {
    targets
        .iter()
        .enumerate()
        .map(|(k, t)| {
            targets
                .iter()
                .enumerate()
                .find(|(j, _)| *j != k)
                .map_or(t.position, |(_, o)| {
                    squeezed(t.position, o.position, params.lift_squeeze)
                })
        })
        .collect()
}

/// Whether every wrist target's hand is under at least `contact_min_force` from `object`.
pub fn both_hands_press(
    targets: &[WorldTarget],
    object: &str,
    feedback: &AgentFeedback,
    params: &StateMachineParams,
) -> bool {
    targets
        .iter()
        .all(|t| feedback.force_on(t.joint, Some(object)) >= params.contact_min_force)
}

impl Grip {
    /// The targets `frame` frames into the raise.
    pub fn raised(&self, frame: u32, params: &StateMachineParams) -> Vec<[f32; 3]> {
        let share = self.rise_share(frame, params);
        self.targets
            .iter()
            .map(|p| [p[0], p[1], p[2] + share * params.lift_raise_height])
            .collect()
    }

    /// How far through the raise `frame` is, 0 to 1.
    pub fn rise_share(&self, frame: u32, params: &StateMachineParams) -> f32 {
        let since = frame.saturating_sub(self.frame) as f32;
        (since / params.lift_raise_frames.max(1) as f32).min(1.0)
    }
}

/// How far `object` rose since `start` (its position when the action started), metres.
pub fn risen(start: [f32; 3], now: [f32; 3]) -> f32 {
    now[2] - start[2]
}
