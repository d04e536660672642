//! Physical plausibility of executed motion as PhysDiff (Yuan et al., 2023) measures it,
//! over joint positions (world, Z up) and a flat floor: penetration (how far the lowest joint
//! is below the floor), floating (how far above it, past a tolerance) and foot skate (how far
//! feet in contact with the floor slide between frames). PhysDiff uses mesh vertices; with
//! joints only, the lowest joint stands in for the lowest vertex, so a standing body floats
//! by its ankle height unless `float_tolerance` allows for it.

use bibo_core::skeleton::{Joint, NUM_JOINTS};
use serde::{Deserialize, Serialize};

/// The thresholds of the metrics, metres.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlausibilityThresholds {
    /// Height of the floor.
    pub floor_z: f32,
    /// Lowest-joint height above the floor that does not yet count as floating.
    pub float_tolerance: f32,
    /// A foot joint this close to the floor (or below) is in contact.
    pub contact_height: f32,
}

impl Default for PlausibilityThresholds {
    fn default() -> Self {
        // PhysDiff's 5 mm tolerance plus the height of a foot joint over the sole (~4 cm).
        PlausibilityThresholds {
            floor_z: 0.0,
            float_tolerance: 0.045,
            contact_height: 0.05,
        }
    }
}

/// The three metrics of one motion, metres (means over frames or frame pairs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Plausibility {
    /// Mean depth of the lowest joint below the floor (0 for frames above it).
    pub penetration_m: f32,
    /// Mean height of the lowest joint above the floor past the tolerance.
    pub floating_m: f32,
    /// Mean horizontal slide of foot joints in contact in two consecutive frames.
    pub skate_m: f32,
    /// Share of consecutive-frame pairs with a contact foot sliding more than 2.5 cm.
    pub skate_ratio: f32,
    /// Frames measured.
    pub frames: usize,
}

/// PhysDiff's slide that makes a contact frame pair a skating one, metres.
pub const SKATE_SLIDE: f32 = 0.025;

const FEET: [Joint; 4] = [
    Joint::LeftAnkle,
    Joint::RightAnkle,
    Joint::LeftFoot,
    Joint::RightFoot,
];

/// The metrics of `frames` (joint positions per frame); `None` for an empty motion.
pub fn plausibility(
    frames: &[[[f32; 3]; NUM_JOINTS]],
    t: &PlausibilityThresholds,
) -> Option<Plausibility> {
    if frames.is_empty() {
        return None;
    }
    let lowest = |f: &[[f32; 3]; NUM_JOINTS]| f.iter().map(|p| p[2]).fold(f32::INFINITY, f32::min);
    let n = frames.len() as f32;
    let penetration = frames
        .iter()
        .map(|f| (t.floor_z - lowest(f)).max(0.0))
        .sum::<f32>()
        / n;
    let floating = frames
        .iter()
        .map(|f| (lowest(f) - t.floor_z - t.float_tolerance).max(0.0))
        .sum::<f32>()
        / n;
    let in_contact = |p: [f32; 3]| p[2] - t.floor_z <= t.contact_height;
    let (mut slide_sum, mut contacts, mut skating_pairs) = (0.0f32, 0usize, 0usize);
    for pair in frames.windows(2) {
        let mut skating = false;
        for j in FEET {
            let (a, b) = (pair[0][j as usize], pair[1][j as usize]);
            if in_contact(a) && in_contact(b) {
                let slide = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
                slide_sum += slide;
                contacts += 1;
                skating |= slide > SKATE_SLIDE;
            }
        }
        skating_pairs += usize::from(skating);
    }
    let pairs = frames.len().saturating_sub(1).max(1) as f32;
    Some(Plausibility {
        penetration_m: penetration,
        floating_m: floating,
        skate_m: if contacts > 0 {
            slide_sum / contacts as f32
        } else {
            0.0
        },
        skate_ratio: skating_pairs as f32 / pairs,
        frames: frames.len(),
    })
}

/// Frame-weighted means of several motions' metrics (episodes, clips); `None` without frames.
pub fn frame_weighted(each: &[Plausibility]) -> Option<Plausibility> {
    let frames: usize = each.iter().map(|p| p.frames).sum();
    if frames == 0 {
        return None;
    }
    let mean = |f: fn(&Plausibility) -> f32| {
        each.iter().map(|p| f(p) * p.frames as f32).sum::<f32>() / frames as f32
    };
    Some(Plausibility {
        penetration_m: mean(|p| p.penetration_m),
        floating_m: mean(|p| p.floating_m),
        skate_m: mean(|p| p.skate_m),
        skate_ratio: mean(|p| p.skate_ratio),
        frames,
    })
}

/// What an episode's recorded frames say: whether every target was reached in order, and
/// the executed motion's plausibility.
pub fn judge_frames(
    task: &bibo_tasks::Task,
    scene: &bibo_core::scene::Scene,
    frames: &[bibo_tasks::success::FrameState],
) -> Result<(bool, Option<Plausibility>), bibo_tasks::TaskError> {
    let criteria = bibo_tasks::success::Criteria::default();
    let report = bibo_tasks::success::evaluate_episode(task, scene, criteria, frames)?;
    let joints: Vec<_> = frames.iter().map(|f| f.joints).collect();
    Ok((
        report.reached,
        plausibility(&joints, &PlausibilityThresholds::default()),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body whose lowest joints (the feet) are at `foot_z`, the rest 1 m higher, moved by `x`.
    fn body(foot_z: f32, x: f32) -> [[f32; 3]; NUM_JOINTS] {
        let mut f = [[x, 0.0, foot_z + 1.0]; NUM_JOINTS];
        for j in FEET {
            f[j as usize] = [x, 0.0, foot_z];
        }
        f
    }

    #[test]
    fn a_body_standing_still_on_the_floor_scores_zero() {
        let m = plausibility(&[body(0.04, 0.0); 10], &PlausibilityThresholds::default()).unwrap();
        assert_eq!(
            (m.penetration_m, m.floating_m, m.skate_m, m.skate_ratio),
            (0.0, 0.0, 0.0, 0.0)
        );
        assert_eq!(m.frames, 10);
    }

    #[test]
    fn sinking_floating_and_sliding_are_measured_in_metres() {
        let t = PlausibilityThresholds::default();
        let m = plausibility(&[body(-0.1, 0.0), body(0.0, 0.0)], &t).unwrap();
        assert!((m.penetration_m - 0.05).abs() < 1e-6, "{m:?}");
        let m = plausibility(&[body(0.345, 0.0); 3], &t).unwrap();
        assert!((m.floating_m - 0.3).abs() < 1e-5, "{m:?}");
        assert_eq!(m.skate_m, 0.0, "floating feet are not in contact");
        let slide: Vec<_> = (0..5).map(|k| body(0.0, 0.04 * k as f32)).collect();
        let m = plausibility(&slide, &t).unwrap();
        assert!((m.skate_m - 0.04).abs() < 1e-5, "{m:?}");
        assert_eq!(m.skate_ratio, 1.0);
        let slow: Vec<_> = (0..5).map(|k| body(0.0, 0.01 * k as f32)).collect();
        assert_eq!(plausibility(&slow, &t).unwrap().skate_ratio, 0.0);
    }

    #[test]
    fn an_empty_motion_has_no_metrics() {
        assert!(plausibility(&[], &PlausibilityThresholds::default()).is_none());
    }
}
