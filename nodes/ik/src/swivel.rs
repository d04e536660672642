//! Turning on a seat: a body that sat down from beside a chair (pushed under its desk, so
//! nothing in front of it to stand on) faces sideways on the seat; a sit with knee targets
//! (the planner's, where the knees of a body facing the seat's front are) turns it there
//! once its pelvis is down, about the vertical through the pelvis, over `swivel_frames`.
//!
//! Why: the executor sits down where it stands and the way it faces. Facing the seat's
//! front from beside the chair, it sat down next to the chair and only the root assist
//! dragged it across (bedroom_0000/sit-5, lost under the assist's push limit); with its back
//! to the seat it sits on it, 106° off the front that the sit criterion asks to face within
//! 45°. One of the IK node's extras beyond the paper, off with `swivel_frames: 0`.

use bibo_core::skeleton::{Joint, NUM_JOINTS};

use crate::fabrik::sub;
use crate::joint;

/// `t` eased in and out over 0–1.
pub(crate) fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The heading a frame faces (radians about +Z): perpendicular to its hips' line.
pub(crate) fn facing(frame: &[f32]) -> f32 {
    let left = sub(
        joint(frame, Joint::LeftHip as usize),
        joint(frame, Joint::RightHip as usize),
    );
    // Facing f, the left is f turned +90°: f = (left.y, −left.x).
    (-left[0]).atan2(left[1])
}

/// Turns one 22-joint `frame` (xyz, world) `share` (0–1) of the way from its own heading to
/// `heading` (radians about +Z), the shorter way round, about the vertical through its
/// pelvis.
pub(crate) fn turn_towards(frame: &mut [f32], heading: f32, share: f32) {
    debug_assert_eq!(frame.len(), NUM_JOINTS * 3);
    let pi = std::f32::consts::PI;
    let by = (heading - facing(frame) + pi).rem_euclid(std::f32::consts::TAU) - pi;
    let (s, c) = (by * share).sin_cos();
    let pivot = joint(frame, Joint::Pelvis as usize);
    for j in 0..NUM_JOINTS {
        let (dx, dy) = (frame[j * 3] - pivot[0], frame[j * 3 + 1] - pivot[1]);
        frame[j * 3] = pivot[0] + c * dx - s * dy;
        frame[j * 3 + 1] = pivot[1] + s * dx + c * dy;
    }
}

/// Turns one seated `frame` `progress` (0–1, eased) of the way to facing `knees` (the mean
/// of the knee targets) from its pelvis.
pub fn swivel_towards(frame: &mut [f32], knees: [f32; 3], progress: f32) {
    let pelvis = joint(frame, Joint::Pelvis as usize);
    let (dx, dy) = (knees[0] - pelvis[0], knees[1] - pelvis[1]);
    if dx.hypot(dy) < 1e-3 {
        return;
    }
    turn_towards(frame, dy.atan2(dx), smoothstep(progress));
}
