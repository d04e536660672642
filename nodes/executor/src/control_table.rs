//! Control conditioning for training: the targets a window's own future reaches, expressed
//! as the executor receives them ([`ControlInput`]: relative to the root at the end of the
//! prefix, metres in its heading frame, Z up, +X forward, +Y left), and the fixed table of
//! 60 signal combinations (paper appendix D.5) from which each sample draws which of them it
//! is given.
//!
//! Conventions (the executor node converts its commands the same way):
//! * the reference is the pose at the end of the prefix; its origin is the pelvis projected
//!   to the floor, its heading the facing from hips and shoulders
//!   ([`bibo_motion::controls::facing`]);
//! * location = pelvis at the last future frame (x forward, y left); the state machine sends
//!   the next waypoint as this target;
//! * facing = yaw of the last future frame minus the reference yaw, in (−π, π], positive
//!   counter-clockwise seen from above (turning left);
//! * speed = mean horizontal pelvis speed from the reference through the last future frame;
//! * key joints = positions at the last future frame (the paper's frame 40), z = height
//!   above the floor.

use bibo_core::skeleton::KEY_JOINTS;
use bibo_motion::controls::facing;
use bibo_motion::features::{Pose, FPS};

use crate::control::{ControlInput, KEY_JOINT_COUNT};
use crate::dataset::WindowPoses;

/// Number of combinations in [`control_table`].
pub const CONTROL_COMBINATIONS: usize = 60;

/// Every control value a window's future defines.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowTargets {
    /// Pelvis at the last future frame (forward, left).
    pub location: [f32; 2],
    /// Relative yaw at the last future frame (radians).
    pub facing: f32,
    /// Mean horizontal pelvis speed (m/s).
    pub speed: f32,
    /// Key joints at the last future frame, in `KEY_JOINTS` order (forward, left, up).
    pub key_joints: [[f32; 3]; KEY_JOINT_COUNT],
}

/// Which signals one sample is given.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ControlCombination {
    /// Location target given.
    pub location: bool,
    /// Facing target given.
    pub facing: bool,
    /// Speed target given.
    pub speed: bool,
    /// Key-joint targets given, in `KEY_JOINTS` order.
    pub key_joints: [bool; KEY_JOINT_COUNT],
}

impl ControlCombination {
    /// The control input carrying the selected targets of `targets`.
    pub fn apply(&self, targets: &WindowTargets) -> ControlInput {
        let mut key_joints = [None; KEY_JOINT_COUNT];
        for (slot, (&given, &value)) in key_joints
            .iter_mut()
            .zip(self.key_joints.iter().zip(&targets.key_joints))
        {
            *slot = given.then_some(value);
        }
        ControlInput {
            location: self.location.then_some(targets.location),
            facing: self.facing.then_some(targets.facing),
            speed: self.speed.then_some(targets.speed),
            key_joints,
        }
    }
}

/// The 60 combinations: each of the 8 subsets of {location, facing, speed} with each of 8
/// key-joint sets (none, one of the six key joints, both wrists), less the 4 that give the
/// pelvis joint together with a location (the location already fixes the pelvis).
pub fn control_table() -> Vec<ControlCombination> {
    let pelvis = 0;
    let (left_wrist, right_wrist) = (2, 3);
    let mut joint_sets: Vec<[bool; KEY_JOINT_COUNT]> = vec![[false; KEY_JOINT_COUNT]];
    for j in 0..KEY_JOINT_COUNT {
        let mut set = [false; KEY_JOINT_COUNT];
        set[j] = true;
        joint_sets.push(set);
    }
    let mut wrists = [false; KEY_JOINT_COUNT];
    wrists[left_wrist] = true;
    wrists[right_wrist] = true;
    joint_sets.push(wrists);
    let mut table = Vec::with_capacity(CONTROL_COMBINATIONS);
    for bits in 0..8u8 {
        let (location, facing, speed) = (bits & 1 != 0, bits & 2 != 0, bits & 4 != 0);
        for key_joints in &joint_sets {
            if location && key_joints[pelvis] {
                continue;
            }
            table.push(ControlCombination {
                location,
                facing,
                speed,
                key_joints: *key_joints,
            });
        }
    }
    debug_assert_eq!(table.len(), CONTROL_COMBINATIONS);
    table
}

/// Yaw of a pose's facing, 0 along +Z of the HumanML3D frame, positive towards +X (left).
pub fn pose_yaw(pose: &Pose) -> f32 {
    let [s, c] = facing(pose);
    s.atan2(c)
}

/// `point` (HumanML3D frame, Y up) relative to `reference`'s floor origin, in its heading
/// frame: (forward, left, up).
pub fn to_heading_frame(reference: &Pose, point: [f32; 3]) -> [f32; 3] {
    let [s, c] = facing(reference);
    let (dx, dz) = (point[0] - reference[0][0], point[2] - reference[0][2]);
    // Forward is (sin, cos) in (x, z); left is (cos, −sin).
    [dx * s + dz * c, dx * c - dz * s, point[1]]
}

/// Wraps an angle to (−π, π].
pub fn wrap_angle(a: f32) -> f32 {
    let two_pi = 2.0 * std::f32::consts::PI;
    let w = a - two_pi * (a / two_pi).round();
    if w <= -std::f32::consts::PI {
        w + two_pi
    } else {
        w
    }
}

/// The targets the future of a window reaches (see the module docs for the frame).
pub fn window_targets(poses: &WindowPoses) -> WindowTargets {
    let reference = poses.reference;
    let last = poses.future.last().unwrap_or(reference);
    let root = to_heading_frame(reference, last[0]);
    let mut path = 0.0;
    let mut previous = reference[0];
    for pose in poses.future {
        let p = pose[0];
        path += ((p[0] - previous[0]).powi(2) + (p[2] - previous[2]).powi(2)).sqrt();
        previous = p;
    }
    let duration = poses.future.len() as f32 / FPS;
    let mut key_joints = [[0.0; 3]; KEY_JOINT_COUNT];
    for (slot, joint) in key_joints.iter_mut().zip(KEY_JOINTS) {
        *slot = to_heading_frame(reference, last[joint as usize]);
    }
    WindowTargets {
        location: [root[0], root[1]],
        facing: wrap_angle(pose_yaw(last) - pose_yaw(reference)),
        speed: if duration > 0.0 { path / duration } else { 0.0 },
        key_joints,
    }
}
