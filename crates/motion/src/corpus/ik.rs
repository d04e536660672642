//! Analytic two-bone inverse kinematics (hip–knee–ankle, shoulder–elbow–wrist).

use crate::quat::{add, cross, dot, norm, normalize, scale, sub, V3};

/// Places the middle joint of a two-bone chain rooted at `root` so that the end reaches
/// `target`, bending towards `pole`. Returns `(middle, end)`; an unreachable target leaves
/// the chain stretched (just short of straight) towards it, a too-close one folds it.
pub fn two_bone(root: V3, target: V3, upper: f64, lower: f64, pole: V3) -> (V3, V3) {
    let to_target = sub(target, root);
    let dist = norm(to_target);
    let axis = if dist > 1e-9 {
        scale(to_target, 1.0 / dist)
    } else {
        [0.0, -1.0, 0.0]
    };
    let reach = (upper + lower) * 0.9999;
    let d = dist.clamp((upper - lower).abs() + 1e-4, reach);
    let cos_root = ((upper * upper + d * d - lower * lower) / (2.0 * upper * d)).clamp(-1.0, 1.0);
    let sin_root = (1.0 - cos_root * cos_root).sqrt();
    // Bend direction: the pole made perpendicular to the chain axis.
    let mut bend = sub(pole, scale(axis, dot(pole, axis)));
    if norm(bend) < 1e-9 {
        bend = cross(axis, [1.0, 0.0, 0.0]);
        if norm(bend) < 1e-9 {
            bend = cross(axis, [0.0, 0.0, 1.0]);
        }
    }
    let bend = normalize(bend);
    let middle = add(
        root,
        add(scale(axis, upper * cos_root), scale(bend, upper * sin_root)),
    );
    let end = add(root, scale(axis, d));
    (middle, end)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reachable_targets_are_met_with_exact_bone_lengths() {
        let root = [0.0, 1.0, 0.0];
        let target = [0.1, 0.3, 0.4];
        let (mid, end) = two_bone(root, target, 0.4, 0.42, [0.0, 0.0, 1.0]);
        assert!(norm(sub(end, target)) < 1e-9);
        assert!((norm(sub(mid, root)) - 0.4).abs() < 1e-9);
        assert!((norm(sub(end, mid)) - 0.42).abs() < 1e-9);
        assert!(mid[2] > 0.2, "knee bends towards the pole");
    }

    #[test]
    fn unreachable_targets_stretch_towards_them() {
        let (mid, end) = two_bone([0.0; 3], [0.0, 0.0, 3.0], 0.3, 0.3, [0.0, 1.0, 0.0]);
        assert!((end[2] - 0.6).abs() < 1e-3 && end[0].abs() < 1e-9);
        assert!((norm(mid) - 0.3).abs() < 1e-9);
    }
}
