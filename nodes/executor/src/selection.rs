//! Best-of-N sampling: the online extension may draw several futures from different noise
//! in one batch and keep the one whose end best meets the command's control targets. The
//! paper draws one; a small model trained for minutes on a CPU often walks away from its
//! target or barely turns, and a second draw usually does not (docs/executor.md).

use bibo_core::skeleton::{Joint, KEY_JOINTS};

use crate::control::ControlInput;
use crate::control_table::wrap_angle;
use crate::node::FPS;
use crate::online::{RootFrame, WorldPose};

/// Location error (m) that counts as much as each of the tolerances below.
const LOCATION_TOLERANCE: f32 = 0.25;
/// Facing error (rad, about 20°).
const FACING_TOLERANCE: f32 = 0.35;
/// Mean-speed error (m/s).
const SPEED_TOLERANCE: f32 = 0.25;
/// Key-joint error at the last frame (m).
const KEY_JOINT_TOLERANCE: f32 = 0.25;

/// How far `frames` (a generated future placed at `anchor`) miss the targets of `control`
/// (relative to `anchor`, as the model was asked), each error over its tolerance, summed
/// over the given signals: what the model's control labels measure, at the future's end
/// (location, facing, key joints) or over it (speed). 0 when no signal is given.
pub fn control_cost(control: &ControlInput, anchor: RootFrame, frames: &[WorldPose]) -> f32 {
    let Some(last) = frames.last() else {
        return 0.0;
    };
    let end = RootFrame::of(last);
    let relative = |p: [f32; 3]| {
        let rel = anchor.rotate_in([p[0] - anchor.position[0], p[1] - anchor.position[1]]);
        [rel[0], rel[1], p[2]]
    };
    let distance = |a: &[f32], b: &[f32]| -> f32 {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).powi(2))
            .sum::<f32>()
            .sqrt()
    };
    let mut cost = 0.0;
    if let Some(target) = control.location {
        let root = relative(last[Joint::Pelvis as usize]);
        cost += distance(&root[..2], &target) / LOCATION_TOLERANCE;
    }
    if let Some(target) = control.facing {
        cost += wrap_angle(end.heading - anchor.heading - target).abs() / FACING_TOLERANCE;
    }
    if let Some(target) = control.speed {
        cost += (mean_speed(frames) - target).abs() / SPEED_TOLERANCE;
    }
    for (joint, target) in KEY_JOINTS.iter().zip(&control.key_joints) {
        if let Some(target) = target {
            cost += distance(&relative(last[*joint as usize]), target) / KEY_JOINT_TOLERANCE;
        }
    }
    cost
}

/// Mean horizontal pelvis speed over consecutive frames (m/s); 0 for fewer than two.
fn mean_speed(frames: &[WorldPose]) -> f32 {
    if frames.len() < 2 {
        return 0.0;
    }
    let pelvis = Joint::Pelvis as usize;
    let path: f32 = frames
        .windows(2)
        .map(|w| (w[1][pelvis][0] - w[0][pelvis][0]).hypot(w[1][pelvis][1] - w[0][pelvis][1]))
        .sum();
    path * FPS / (frames.len() - 1) as f32
}

/// The index of the cheapest candidate (the first of equals), `None` for no candidates.
pub fn best_candidate(costs: &[f32]) -> Option<usize> {
    costs
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The simulator's standing pose at (x, y) facing `heading` (radians from +X).
    fn pose_at(x: f32, y: f32, heading: f32) -> WorldPose {
        bibo_sim::poses::standing_frame([x, y], heading)
    }

    fn walk(to: [f32; 2], frames: usize) -> Vec<WorldPose> {
        (1..=frames)
            .map(|k| {
                let t = k as f32 / frames as f32;
                pose_at(to[0] * t, to[1] * t, 0.0)
            })
            .collect()
    }

    #[test]
    fn the_candidate_ending_at_the_location_target_is_chosen() {
        let anchor = RootFrame::of(&pose_at(0.0, 0.0, 0.0));
        let control = ControlInput {
            location: Some([1.0, 0.0]),
            ..ControlInput::default()
        };
        let backwards = control_cost(&control, anchor, &walk([-0.5, 0.0], 40));
        let forwards = control_cost(&control, anchor, &walk([0.9, 0.1], 40));
        assert!(
            (backwards - 1.5 / LOCATION_TOLERANCE).abs() < 1e-4,
            "{backwards}"
        );
        assert_eq!(best_candidate(&[backwards, forwards]), Some(1));
    }

    #[test]
    fn facing_is_measured_relative_to_the_anchor() {
        // Anchor facing +Y; the target is a further quarter turn left (facing −X).
        let anchor = RootFrame::of(&pose_at(1.0, 1.0, std::f32::consts::FRAC_PI_2));
        let control = ControlInput {
            facing: Some(std::f32::consts::FRAC_PI_2),
            ..ControlInput::default()
        };
        let turned = control_cost(&control, anchor, &[pose_at(1.0, 1.0, std::f32::consts::PI)]);
        let still = control_cost(&control, anchor, &[pose_at(1.0, 1.0, 1.5708)]);
        assert!(turned < 1e-3, "{turned}");
        assert!((still - std::f32::consts::FRAC_PI_2 / FACING_TOLERANCE).abs() < 1e-3);
    }

    #[test]
    fn speed_is_the_mean_over_the_future() {
        let anchor = RootFrame::of(&pose_at(0.0, 0.0, 0.0));
        let control = ControlInput {
            speed: Some(0.0),
            ..ControlInput::default()
        };
        // 1 m in 39 steps at 20 fps.
        let cost = control_cost(&control, anchor, &walk([1.0, 0.0], 40));
        let expected = (1.0 - 1.0 / 40.0) * FPS / 39.0 / SPEED_TOLERANCE;
        assert!((cost - expected).abs() < 1e-3, "{cost} vs {expected}");
    }

    #[test]
    fn no_signal_costs_nothing_and_the_first_candidate_wins_ties() {
        let anchor = RootFrame::of(&pose_at(0.0, 0.0, 0.0));
        let cost = control_cost(&ControlInput::default(), anchor, &walk([3.0, 0.0], 40));
        assert_eq!(cost, 0.0);
        assert_eq!(best_candidate(&[0.0, 0.0, 0.0]), Some(0));
        assert_eq!(best_candidate(&[]), None);
    }
}
