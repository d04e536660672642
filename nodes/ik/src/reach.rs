//! Bringing a low wrist target within the arm's reach: the body bends forward at the hips
//! towards the target and, if that is not enough, crouches (knees bent), before FABRIK
//! solves the arm. The executor keeps the standing posture whatever the target, and a book
//! on a low table lay 0.7–0.9 m under the shoulder, past the straight arm's 0.5 m.

use bibo_core::skeleton::{Joint, NUM_JOINTS};

use crate::fabrik::{distance, sub};
use crate::refine::Arm;
use crate::root::{lower_upper_body, LEG_JOINTS};
use crate::{joint, STANDING_PELVIS_HEIGHT};

/// How far the body may go to reach a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachLimits {
    /// Largest forward bend at the hips, radians; 0: none.
    pub max_bend: f32,
    /// Deepest crouch: the pelvis at most this far under the standing height, metres; 0: none.
    pub max_crouch: f32,
}

/// The share of the arm's length the body aims the target at: a fully straight arm has no
/// give left for the IK's tolerance or the tracker's lag.
const REACH_SHARE: f32 = 0.95;

/// Bend angles tried, as steps of the largest.
const BEND_STEPS: usize = 12;

/// Whether joint `j` bends with the torso: the spine and everything above it, not the
/// pelvis, hips or legs.
fn bends_with_torso(j: usize) -> bool {
    let hips = [Joint::Pelvis, Joint::LeftHip, Joint::RightHip].map(|h| h as usize);
    !hips.contains(&j) && !LEG_JOINTS.contains(&j)
}

/// A bend of the upper body about the pelvis by `angle` radians towards horizontal unit
/// direction `towards` (Rodrigues' rotation about the horizontal axis across it).
#[derive(Debug, Clone, Copy)]
struct Bend {
    towards: [f32; 2],
    angle: f32,
}

impl Bend {
    fn apply(&self, pivot: [f32; 3], p: [f32; 3]) -> [f32; 3] {
        let (sin, cos) = self.angle.sin_cos();
        let [dx, dy] = self.towards;
        let v = sub(p, pivot);
        // Split v into its part along `towards`, the vertical, and the rest (the rotation axis).
        let along = v[0] * dx + v[1] * dy;
        let up = v[2];
        let (along2, up2) = (along * cos + up * sin, up * cos - along * sin);
        [
            pivot[0] + v[0] + (along2 - along) * dx,
            pivot[1] + v[1] + (along2 - along) * dy,
            pivot[2] + up2,
        ]
    }
}

/// How far short of `target` the arm falls from `shoulder` (0 within its reach).
fn shortfall(shoulder: [f32; 3], target: [f32; 3], reach: f32) -> f32 {
    (distance(shoulder, target) - reach).max(0.0)
}

/// How far the upper body must come down for the arm to reach `target` from `shoulder`,
/// with `room` left above the crouch's floor; 0 when the arm already reaches it, the target
/// is above it, or it is farther away across the floor than the arm reaches (crouching
/// would not reach it; stepping closer would).
fn crouch_depth(shoulder: [f32; 3], target: [f32; 3], reach: f32, room: f32) -> f32 {
    let across = (shoulder[0] - target[0]).hypot(shoulder[1] - target[1]);
    if across >= reach {
        return 0.0;
    }
    // The shoulder height from which the target lies at arm's length.
    let above = (reach * reach - across * across).sqrt();
    (shoulder[2] - target[2] - above).min(room).max(0.0)
}

/// Bends and crouches one 22-joint `frame` (xyz, world frame), `weight` of the way, so that
/// `arm` can reach `target`: the smallest bend that brings it within reach (else the one
/// that comes closest), then the crouch that makes up the rest. Whether it did either.
pub fn reach_down(
    frame: &mut [f32],
    arm: Arm,
    target: [f32; 3],
    weight: f32,
    limits: &ReachLimits,
) -> bool {
    let [s, e, w] = arm.joints();
    let reach = (distance(joint(frame, s), joint(frame, e))
        + distance(joint(frame, e), joint(frame, w)))
        * REACH_SHARE;
    let pelvis = joint(frame, Joint::Pelvis as usize);
    let shoulder = joint(frame, s);
    let off = limits.max_bend <= 0.0 && limits.max_crouch <= 0.0;
    if off || shortfall(shoulder, target, reach) == 0.0 || target[2] >= shoulder[2] {
        return false;
    }
    let to_target = [target[0] - pelvis[0], target[1] - pelvis[1]];
    let length = to_target[0].hypot(to_target[1]);
    let bend = if length > 1e-6 && limits.max_bend > 0.0 {
        let towards = [to_target[0] / length, to_target[1] / length];
        // The first (smallest) bend with the least shortfall: bending on past the point
        // where the shoulder is over the target only takes it away again.
        (0..=BEND_STEPS)
            .map(|k| Bend {
                towards,
                angle: limits.max_bend * k as f32 / BEND_STEPS as f32,
            })
            .min_by(|a, b| {
                let miss = |bend: &Bend| shortfall(bend.apply(pelvis, shoulder), target, reach);
                miss(a).total_cmp(&miss(b))
            })
    } else {
        None
    };
    let bend = bend.filter(|b| b.angle > 0.0);
    let bent = bend.is_some();
    if let Some(bend) = bend {
        let partial = Bend {
            angle: bend.angle * weight,
            ..bend
        };
        for j in (0..NUM_JOINTS).filter(|&j| bends_with_torso(j)) {
            let moved = partial.apply(pelvis, joint(frame, j));
            frame[j * 3..j * 3 + 3].copy_from_slice(&moved);
        }
    }
    // The crouch's floor is measured from the standing height, not from the chunk: the
    // executor continues the executed, crouched motion, and a drop taken from each new
    // chunk compounded until the pelvis reached the floor.
    let room = pelvis[2] - (STANDING_PELVIS_HEIGHT - limits.max_crouch);
    let depth = crouch_depth(joint(frame, s), target, reach, room);
    if depth > 0.0 {
        lower_upper_body(frame, depth * weight);
    }
    bent || depth > 0.0
}

/// Where the free hand goes while the body reaches down with the other one: beside its own
/// hip, `TUCK_OUT` out from it and `TUCK_UP` above it. Bent forward with the torso, the
/// free arm hung ahead of the body into the table or shelf under the reaching hand; the left
/// hand pressed a book stack with 53 N until it shot off its table (bedroom_0000/touch-8).
pub fn tuck_point(frame: &[f32], free: Arm) -> [f32; 3] {
    let hip = match free {
        Arm::Left => Joint::LeftHip,
        Arm::Right => Joint::RightHip,
    } as usize;
    let (hip, pelvis) = (joint(frame, hip), joint(frame, Joint::Pelvis as usize));
    let out = [hip[0] - pelvis[0], hip[1] - pelvis[1]];
    let length = out[0].hypot(out[1]).max(1e-6);
    [
        hip[0] + out[0] / length * TUCK_OUT,
        hip[1] + out[1] / length * TUCK_OUT,
        hip[2] + TUCK_UP,
    ]
}

/// How far out from its hip the free hand is tucked, metres.
const TUCK_OUT: f32 = 0.12;
/// How far above its hip, metres.
const TUCK_UP: f32 = 0.05;
