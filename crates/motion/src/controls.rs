//! Control labels computed from a motion itself: where it ends, which way it faces, how
//! fast it moves, and where the key joints are at chosen frames. The executor's control
//! token is built from these.

use bibo_core::skeleton::{Joint, KEY_JOINTS};
use serde::{Deserialize, Serialize};

use crate::features::{Pose, FPS};

/// A key joint's position at one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct KeyJointSample {
    /// Frame index within the clip.
    pub frame: usize,
    /// HumanML3D joint name (one of [`KEY_JOINTS`]).
    pub joint: String,
    /// Position in the clip's canonical HumanML3D frame (metres).
    pub position: [f32; 3],
}

/// Control labels of one clip, all in the clip's canonical frame (frame 0's pelvis above
/// the origin, facing +Z, Y up).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControlLabels {
    /// Number of frames the labels were computed from.
    pub frames: usize,
    /// Pelvis position at the last frame.
    pub final_root: [f32; 3],
    /// Facing direction at the last frame as `[sin yaw, cos yaw]` (yaw 0 = +Z, +π/2 = +X).
    pub final_facing: [f32; 2],
    /// Mean horizontal pelvis speed over the clip (m/s).
    pub mean_speed: f32,
    /// Key-joint positions at the chosen frames.
    pub key_joints: Vec<KeyJointSample>,
}

/// Horizontal facing `[sin yaw, cos yaw]` of a pose, from hips and shoulders (HumanML3D's
/// `up × ((r_hip − l_hip) + (r_shoulder − l_shoulder))`).
pub fn facing(pose: &Pose) -> [f32; 2] {
    let l_hip = pose[Joint::LeftHip as usize];
    let r_hip = pose[Joint::RightHip as usize];
    let l_sh = pose[Joint::LeftShoulder as usize];
    let r_sh = pose[Joint::RightShoulder as usize];
    let ax = (r_hip[0] - l_hip[0]) + (r_sh[0] - l_sh[0]);
    let az = (r_hip[2] - l_hip[2]) + (r_sh[2] - l_sh[2]);
    // up × across with up = +Y: (a_z, 0, -a_x).
    let (fx, fz) = (az, -ax);
    let n = (fx * fx + fz * fz).sqrt().max(1e-9);
    [fx / n, fz / n]
}

/// Computes the labels of `joints`, sampling the key joints at `key_frames` (frames past
/// the end are skipped); the last frame is always sampled.
pub fn control_labels(joints: &[Pose], key_frames: &[usize]) -> Option<ControlLabels> {
    let last = joints.last()?;
    let pelvis = Joint::Pelvis as usize;
    let path: f32 = joints
        .windows(2)
        .map(|w| {
            let (a, b) = (w[0][pelvis], w[1][pelvis]);
            ((b[0] - a[0]).powi(2) + (b[2] - a[2]).powi(2)).sqrt()
        })
        .sum();
    let duration = (joints.len().saturating_sub(1)) as f32 / FPS;
    let mut frames: Vec<usize> = key_frames
        .iter()
        .copied()
        .filter(|&f| f < joints.len())
        .collect();
    frames.push(joints.len() - 1);
    frames.sort_unstable();
    frames.dedup();
    let key_joints = frames
        .iter()
        .flat_map(|&frame| {
            KEY_JOINTS.iter().map(move |j| KeyJointSample {
                frame,
                joint: j.name().to_string(),
                position: joints[frame][*j as usize],
            })
        })
        .collect();
    Some(ControlLabels {
        frames: joints.len(),
        final_root: last[pelvis],
        final_facing: facing(last),
        mean_speed: if duration > 0.0 { path / duration } else { 0.0 },
        key_joints,
    })
}
