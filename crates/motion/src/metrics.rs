//! Plausibility measures of a motion: foot skate, joint speed and acceleration, bone length
//! constancy. Used to compare the procedural corpus with real mocap.

use bibo_core::skeleton::{Joint, NUM_JOINTS, PARENTS};
use serde::Serialize;

use crate::features::{Pose, FPS};

/// A toe joint within this height of the clip's floor counts as on the ground.
pub const CONTACT_HEIGHT: f32 = 0.05;
/// Horizontal toe speed above which a grounded frame counts as skating (m/s).
pub const SKATE_SPEED: f32 = 0.5;

/// Plausibility figures of one or more clips.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotionStats {
    /// Frames (pairs of consecutive frames) measured.
    pub frames: usize,
    /// Fraction of grounded toe frames whose horizontal speed exceeds [`SKATE_SPEED`].
    pub skate_ratio: f32,
    /// Mean horizontal speed of grounded toes (m/s): 0 for perfectly planted feet.
    pub grounded_toe_speed: f32,
    /// Mean joint speed over all joints and frames (m/s).
    pub mean_joint_speed: f32,
    /// 95th percentile of joint speed (m/s).
    pub p95_joint_speed: f32,
    /// Mean joint acceleration magnitude (m/s²).
    pub mean_joint_accel: f32,
    /// 95th percentile of joint acceleration magnitude (m/s²).
    pub p95_joint_accel: f32,
    /// Largest relative spread `(max − min) / mean` of any bone's length.
    pub max_bone_spread: f32,
    /// Mean horizontal pelvis speed (m/s).
    pub mean_root_speed: f32,
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn percentile(values: &mut [f32], q: f32) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(|a, b| a.total_cmp(b));
    values[((values.len() - 1) as f32 * q).round() as usize]
}

/// Measures `clips` (each at 20 fps, Y up) together.
pub fn measure(clips: &[&[Pose]]) -> MotionStats {
    let dt = 1.0 / FPS;
    let (mut grounded, mut skating, mut toe_speed_sum) = (0usize, 0usize, 0.0f32);
    let (mut speeds, mut accels) = (Vec::new(), Vec::new());
    let (mut root_path, mut root_time) = (0.0f32, 0.0f32);
    let mut max_bone_spread = 0.0f32;
    let mut frames = 0usize;
    for clip in clips {
        if clip.len() < 3 {
            continue;
        }
        let floor = clip
            .iter()
            .flat_map(|p| p.iter().map(|v| v[1]))
            .fold(f32::INFINITY, f32::min);
        for w in clip.windows(2) {
            frames += 1;
            for toe in [Joint::LeftFoot as usize, Joint::RightFoot as usize] {
                let (a, b) = (w[0][toe], w[1][toe]);
                if a[1] - floor < CONTACT_HEIGHT && b[1] - floor < CONTACT_HEIGHT {
                    let v = ((b[0] - a[0]).powi(2) + (b[2] - a[2]).powi(2)).sqrt() / dt;
                    grounded += 1;
                    toe_speed_sum += v;
                    if v > SKATE_SPEED {
                        skating += 1;
                    }
                }
            }
            for j in 0..NUM_JOINTS {
                speeds.push(dist(w[0][j], w[1][j]) / dt);
            }
            let (a, b) = (w[0][0], w[1][0]);
            root_path += ((b[0] - a[0]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
            root_time += dt;
        }
        for w in clip.windows(3) {
            for j in 0..NUM_JOINTS {
                let acc =
                    [0, 1, 2].map(|c| (w[2][j][c] - 2.0 * w[1][j][c] + w[0][j][c]) / (dt * dt));
                accels.push((acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]).sqrt());
            }
        }
        for (j, parent) in PARENTS.iter().enumerate() {
            if let Some(p) = parent {
                let lengths: Vec<f32> = clip.iter().map(|pose| dist(pose[j], pose[*p])).collect();
                let mean = lengths.iter().sum::<f32>() / lengths.len() as f32;
                let (lo, hi) = lengths
                    .iter()
                    .fold((f32::INFINITY, 0.0f32), |(lo, hi), &l| {
                        (lo.min(l), hi.max(l))
                    });
                if mean > 1e-6 {
                    max_bone_spread = max_bone_spread.max((hi - lo) / mean);
                }
            }
        }
    }
    let mean = |v: &[f32]| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f32>() / v.len() as f32
        }
    };
    MotionStats {
        frames,
        skate_ratio: if grounded > 0 {
            skating as f32 / grounded as f32
        } else {
            0.0
        },
        grounded_toe_speed: if grounded > 0 {
            toe_speed_sum / grounded as f32
        } else {
            0.0
        },
        mean_joint_speed: mean(&speeds),
        p95_joint_speed: percentile(&mut speeds, 0.95),
        mean_joint_accel: mean(&accels),
        p95_joint_accel: percentile(&mut accels, 0.95),
        max_bone_spread,
        mean_root_speed: if root_time > 0.0 {
            root_path / root_time
        } else {
            0.0
        },
    }
}
