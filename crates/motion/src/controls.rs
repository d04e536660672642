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

#[cfg(test)]
mod tests {
    use super::*;

    /// A stick pose at `x, z` facing yaw `yaw` (0 = +Z): hips and shoulders across it.
    fn pose_at(x: f32, z: f32, yaw: f32) -> Pose {
        let mut p = [[x, 0.9, z]; 22];
        // Left is (cos yaw, 0, −sin yaw) for facing (sin yaw, 0, cos yaw).
        let (lx, lz) = (yaw.cos(), -yaw.sin());
        for (j, w) in [(1usize, 0.1f32), (2, -0.1), (16, 0.18), (17, -0.18)] {
            p[j] = [x + lx * w, 1.0, z + lz * w];
        }
        p
    }

    #[test]
    fn labels_follow_the_motion() {
        // 2 s walking 1 m/s along +X while facing +X (yaw π/2).
        let frames: Vec<Pose> = (0..41)
            .map(|t| pose_at(t as f32 / 20.0, 0.0, std::f32::consts::FRAC_PI_2))
            .collect();
        let labels = control_labels(&frames, &[10, 99]).unwrap();
        assert!(
            (labels.mean_speed - 1.0).abs() < 1e-4,
            "{}",
            labels.mean_speed
        );
        assert!((labels.final_root[0] - 2.0).abs() < 1e-5);
        assert!((labels.final_facing[0] - 1.0).abs() < 1e-5 && labels.final_facing[1].abs() < 1e-5);
        let frames_sampled: Vec<usize> = labels.key_joints.iter().map(|k| k.frame).collect();
        assert_eq!(
            frames_sampled.len(),
            2 * KEY_JOINTS.len(),
            "frame 99 is past the end"
        );
        assert!(frames_sampled.contains(&10) && frames_sampled.contains(&40));
    }
}
