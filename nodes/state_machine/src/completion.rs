//! When an executing action is done (paper C.3), checked once it has run 60 frames.

use bibo_core::scene::{Placement, Scene, SceneObject};
use bibo_core::skeleton::{contact_point, Joint, KEY_JOINTS};

use crate::action::{locate, InteractionKind, TrackedAction, WorldAction};
use crate::feedback::AgentFeedback;
use crate::geometry::{distance3, distance_to_object};
use crate::grip::{is_two_hand_lift, risen};
use crate::params::StateMachineParams;

/// Whether the key joint `joint` counts as on the surface of `object`: within `near` of its
/// parts (a wrist: its hand's centre), or for the pelvis, the pelvis or both hip joints. Seated, the pelvis joint rides
/// 0.165 m above the seat and the hip joints 0.075 m (docs/simulator.md, "Sit: the hips"),
/// and the paper's rule is "hips within 0.1 m of the seat", as the evaluator's sit reads it.
fn on_surface(
    joint: usize,
    feedback: &AgentFeedback,
    object: &SceneObject,
    placement: &Placement,
    near: f32,
) -> bool {
    let close = |j: usize| {
        distance_to_object(
            object,
            placement,
            contact_point(&feedback.joints, Joint::ALL[j]),
        ) <= near
    };
    close(joint)
        || (joint == Joint::Pelvis as usize
            && close(Joint::LeftHip as usize)
            && close(Joint::RightHip as usize))
}

/// The force `object` exerts on the key joint `joint`'s body; for the pelvis, the largest on
/// the pelvis and the two thighs (the hip joints' bodies): seated, the weight rests on
/// either, and the evaluator's sit counts the force on all three.
fn force_on_key_joint(joint: usize, feedback: &AgentFeedback, object: Option<&str>) -> f32 {
    if joint != Joint::Pelvis as usize {
        return feedback.force_on(joint, object);
    }
    [Joint::Pelvis, Joint::LeftHip, Joint::RightHip]
        .iter()
        .map(|&j| feedback.force_on(j as usize, object))
        .fold(0.0, f32::max)
}

/// Whether `action` (resolved to `world`) has completed by `feedback.frame`.
///
/// - contact: every key joint is under force from its object (for the pelvis: it or a
///   thigh), within `contact_target_distance` of its target and `contact_surface_distance`
///   of the surface (for the pelvis: it or both hip joints; the head also counts as on
///   the surface while it is under that force); any other joint with a target (the knees
///   of a sit from beside) within `contact_target_distance` of it;
/// - non-contact: every key joint within `non_contact_distance` of its target;
/// - distal: executed more than `distal_frames`;
/// - manipulation: the target object moved more than `manipulation_move_distance` since the
///   start and lies within `manipulation_hand_distance` of a hand; a two-hand lift must
///   have risen that far and finished its raise ([`crate::grip`]).
///
/// A wrist is measured at its hand's centre (`bibo_core::skeleton::contact_point`).
/// A contact or non-contact action without key joints has nothing to check and holds from
/// the first check on (the state machine then waits out `completion_hold_frames`).
pub fn is_complete(
    action: &TrackedAction,
    world: &WorldAction,
    scene: &Scene,
    feedback: &AgentFeedback,
    params: &StateMachineParams,
) -> bool {
    let executed = action.executed_frames(feedback.frame);
    if executed < params.completion_check_frames {
        return false;
    }
    // A hand touches and holds with its centre, not its wrist.
    let joint = |j: usize| contact_point(&feedback.joints, Joint::ALL[j]);
    match action.kind {
        InteractionKind::Distal => executed > params.distal_frames,
        InteractionKind::NonContact => world
            .targets
            .iter()
            .all(|t| distance3(joint(t.joint), t.position) <= params.non_contact_distance),
        InteractionKind::Contact => world.targets.iter().all(|t| {
            let p = joint(t.joint);
            // A joint that is not a key joint (a seated body's knees) sets a posture: it
            // is there or not, and nothing presses on it.
            if !KEY_JOINTS.contains(&Joint::ALL[t.joint]) {
                return distance3(p, t.position) <= params.contact_target_distance;
            }
            let object = t.object.as_deref();
            let near_surface = match object.and_then(|name| locate(scene, feedback, name)) {
                Some((o, placement)) => on_surface(
                    t.joint,
                    feedback,
                    o,
                    &placement,
                    params.contact_surface_distance,
                ),
                None => false,
            };
            let pressed = force_on_key_joint(t.joint, feedback, object) >= params.contact_min_force;
            // A head the object presses is on its surface: resting on a pillow, the head
            // joint rides the head's radius, 0.10-0.105 m, over it, and a lying body's
            // sleep was never done (bedroom_0004/sleep-7). Hands keep the rule measured at
            // their centre, the pelvis the one for its hips.
            let on_surface = near_surface || t.joint == Joint::Head as usize;
            pressed && distance3(p, t.position) <= params.contact_target_distance && on_surface
        }),
        InteractionKind::Manipulation => {
            let (Some(name), Some(start)) = (action.target(), action.object_start) else {
                return false;
            };
            let Some((object, placement)) = locate(scene, feedback, name) else {
                return false;
            };
            // A two-hand lift counts the rise only: pushing a plant 0.13 m across the floor
            // was a done lift (bedroom_0000/lift-13).
            let moved = if is_two_hand_lift(action) {
                risen(start, placement.position) > params.manipulation_move_distance
            } else {
                distance3(placement.position, start) > params.manipulation_move_distance
            };
            let in_hand = [Joint::LeftWrist, Joint::RightWrist].iter().any(|&h| {
                distance_to_object(object, &placement, joint(h as usize))
                    <= params.manipulation_hand_distance
            });
            // A two-hand lift is done once its raise is over, not as it begins.
            let raised = !is_two_hand_lift(action)
                || action
                    .grip
                    .as_ref()
                    .is_some_and(|g| g.rise_share(feedback.frame, params) >= 1.0);
            moved && in_hand && raised
        }
    }
}
