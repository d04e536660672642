//! Lying down on a bed: a chunk with a pelvis and a head target on the same object (the
//! planner's sleep targets) is carried, frame by frame, from the executor's seated motion to
//! a body lying on its back along the pelvis-to-head line, the head raised onto its pillow.
//!
//! Why: the shipped executor sits upright when asked to lie down (docs/executor.md), so no
//! sleep was ever met in physics (0 of 5 on the reduced benchmark). The simulator tracks a
//! lying reference onto a generated bed with the mattress carrying 0.9 body weights
//! (`bibo_sim` test `a_scripted_lie_down_on_a_generated_bed_satisfies_sleep_...`); this
//! gives the executor's sit that reference. It is one of the IK node's extras beyond the
//! paper, off with `lie_frames: 0`.
//!
//! The way down is the scripted one's: first the body turns on its seat to face away from
//! the head target (its back to the pillow) while the legs come up along the mattress,
//! then the trunk lies back about the pelvis, arms along the sides. Blending straight from
//! a seat facing elsewhere would swing the legs through the pelvis.

use bibo_core::skeleton::{Joint, NUM_JOINTS};

use crate::fabrik::{add_scaled, cross, distance, sub, unit};
use crate::joint;
use crate::swivel::{smoothstep, turn_towards};

/// The two phases of the way down, as shares of `lie_frames`: turning and legs up over the
/// first `TURN_SHARE`, lying back from `BACK_FROM` to the end.
const TURN_SHARE: f32 = 0.5;
const BACK_FROM: f32 = 0.35;

/// How far the upper arms and the forearms point down to the mattress, radians: along the
/// sides at shoulder height the elbows hung 0.11 m over it, past the sleep criterion's
/// 0.1 m; at 0.2 rad both, still 0.10-0.11 m in the benchmark's bedroom_0004.
const UPPER_ARM_DOWN: f32 = 0.4;
const FOREARM_DOWN: f32 = 0.1;

/// How far the head is aimed into its pillow, metres: aimed at its surface it hovered
/// 2-5 cm over it, and 3 cm in it still left the pillow in some frames, with no force on
/// the head for the action's "done" to hold.
const INTO_PILLOW: f32 = 0.05;

/// Hip, knee, ankle, foot of each leg.
const LEGS: [[Joint; 4]; 2] = [
    [
        Joint::LeftHip,
        Joint::LeftKnee,
        Joint::LeftAnkle,
        Joint::LeftFoot,
    ],
    [
        Joint::RightHip,
        Joint::RightKnee,
        Joint::RightAnkle,
        Joint::RightFoot,
    ],
];

/// Shoulder, elbow, wrist of each arm.
const ARMS: [[Joint; 3]; 2] = [
    [Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist],
    [Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist],
];

fn get(frame: &[f32], j: Joint) -> [f32; 3] {
    joint(frame, j as usize)
}

fn set(frame: &mut [f32], j: Joint, p: [f32; 3]) {
    frame[j as usize * 3..j as usize * 3 + 3].copy_from_slice(&p);
}

/// The lying pose for `frame` with its pelvis at `pelvis`: the trunk straight along
/// `toward` (horizontal unit vector to the head target), facing up, legs and arms straight
/// along the mattress, the head and neck raised `head_rise` metres onto the pillow. Only
/// the frame's bone lengths are kept: the executor's own trunk, leaning back when asked to
/// lie down, put the head under the pelvis once turned into the lying frame.
fn lying_pose(frame: &[f32], pelvis: [f32; 3], toward: [f32; 3], head_rise: f32) -> Vec<f32> {
    let mut out = frame.to_vec();
    let up = [0.0, 0.0, 1.0];
    let left = cross(toward, up);
    let length = |a: Joint, b: Joint| distance(get(frame, a), get(frame, b));
    // Along a direction given as parts of toward, left and up, the bone's own length on.
    let from = |out: &[f32], parent: Joint, child: Joint, dir: [f32; 3]| {
        let d = [
            dir[0] * toward[0] + dir[1] * left[0] + dir[2] * up[0],
            dir[0] * toward[1] + dir[1] * left[1] + dir[2] * up[1],
            dir[0] * toward[2] + dir[1] * left[2] + dir[2] * up[2],
        ];
        let d = unit(d).unwrap_or(toward);
        add_scaled(get(out, parent), d, length(parent, child))
    };
    set(&mut out, Joint::Pelvis, pelvis);
    for (parent, child) in [
        (Joint::Pelvis, Joint::Spine1),
        (Joint::Spine1, Joint::Spine2),
        (Joint::Spine2, Joint::Spine3),
        (Joint::Spine3, Joint::Neck),
        (Joint::Neck, Joint::Head),
    ] {
        let p = from(&out, parent, child, [1.0, 0.0, 0.0]);
        set(&mut out, child, p);
    }
    // The head onto its pillow: neck and head turned up about the upper spine.
    let spine3 = get(&out, Joint::Spine3);
    let reach = distance(get(&out, Joint::Head), spine3).max(1e-3);
    let lift = ((head_rise - INTO_PILLOW).max(0.0) / reach)
        .clamp(-1.0, 1.0)
        .asin();
    let (s, c) = lift.sin_cos();
    for j in [Joint::Neck, Joint::Head] {
        let d = sub(get(&out, j), spine3);
        let along = d[0] * toward[0] + d[1] * toward[1] + d[2] * toward[2];
        let rest = add_scaled(d, toward, -along);
        let turned = add_scaled(add_scaled(rest, toward, along * c), up, along * s);
        set(&mut out, j, add_scaled(spine3, turned, 1.0));
    }
    // Hips out to the sides and towards the feet; collars up the chest and out; shoulders
    // out (HumanML3D's rest proportions).
    for side in [1.0, -1.0] {
        let (hip, collar, shoulder) = if side > 0.0 {
            (Joint::LeftHip, Joint::LeftCollar, Joint::LeftShoulder)
        } else {
            (Joint::RightHip, Joint::RightCollar, Joint::RightShoulder)
        };
        let h = from(&out, Joint::Pelvis, hip, [-0.83, 0.55 * side, 0.0]);
        set(&mut out, hip, h);
        let c = from(&out, Joint::Spine3, collar, [0.6, 0.8 * side, 0.0]);
        set(&mut out, collar, c);
        let sh = from(&out, collar, shoulder, [0.0, side, 0.0]);
        set(&mut out, shoulder, sh);
    }
    // Legs straight from the hips away from the head, toes up.
    for [hip, knee, ankle, foot] in LEGS {
        let k = from(&out, hip, knee, [-1.0, 0.0, 0.0]);
        set(&mut out, knee, k);
        let a = from(&out, knee, ankle, [-1.0, 0.0, 0.0]);
        set(&mut out, ankle, a);
        let f = from(&out, ankle, foot, [0.0, 0.0, 1.0]);
        set(&mut out, foot, f);
    }
    // Arms along the sides, down to the mattress.
    let down = |a: f32| [-a.cos(), 0.0, -a.sin()];
    for [shoulder, elbow, wrist] in ARMS {
        let e = from(&out, shoulder, elbow, down(UPPER_ARM_DOWN));
        set(&mut out, elbow, e);
        let w = from(&out, elbow, wrist, down(FOREARM_DOWN));
        set(&mut out, wrist, w);
    }
    out
}

/// Carries one 22-joint `frame` (xyz, world) `progress` (0–1) of the way from its own pose
/// to lying on its back with the head towards `head` (the head target) and the pelvis at
/// `pelvis_height`: turning to face away from it first, then lying back. `head_rise` lifts
/// the head onto its pillow.
pub fn lie_towards(
    frame: &mut [f32],
    head: [f32; 3],
    pelvis_height: f32,
    head_rise: f32,
    progress: f32,
) {
    debug_assert_eq!(frame.len(), NUM_JOINTS * 3);
    let pelvis = get(frame, Joint::Pelvis);
    let Some(toward) = unit([head[0] - pelvis[0], head[1] - pelvis[1], 0.0]) else {
        return;
    };
    let turn = smoothstep(progress / TURN_SHARE);
    let back = smoothstep((progress - BACK_FROM) / (1.0 - BACK_FROM));
    if turn <= 0.0 {
        return;
    }
    // Turn on the seat to face away from the head target.
    turn_towards(frame, (-toward[1]).atan2(-toward[0]), turn);
    let lying = lying_pose(
        frame,
        [pelvis[0], pelvis[1], pelvis_height],
        toward,
        head_rise,
    );
    // Legs come up with the turn; the pelvis, trunk, arms and head lie back after.
    let legs: Vec<usize> = LEGS
        .iter()
        .flat_map(|l| l[1..].iter().map(|j| *j as usize))
        .collect();
    for j in 0..NUM_JOINTS {
        let w = if legs.contains(&j) { turn } else { back };
        for k in 0..3 {
            let at = j * 3 + k;
            frame[at] += (lying[at] - frame[at]) * w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::swivel::facing;

    /// A seated figure facing +X, pelvis at (0, 0, 0.6): thighs forward, shins down.
    fn seated() -> Vec<f32> {
        let mut f = vec![0.0; NUM_JOINTS * 3];
        let mut put = |j: Joint, p: [f32; 3]| set(&mut f, j, p);
        put(Joint::Pelvis, [0.0, 0.0, 0.6]);
        put(Joint::LeftHip, [0.0, 0.08, 0.52]);
        put(Joint::RightHip, [0.0, -0.08, 0.52]);
        put(Joint::LeftKnee, [0.4, 0.08, 0.5]);
        put(Joint::RightKnee, [0.4, -0.08, 0.5]);
        put(Joint::LeftAnkle, [0.4, 0.08, 0.1]);
        put(Joint::RightAnkle, [0.4, -0.08, 0.1]);
        put(Joint::LeftFoot, [0.52, 0.08, 0.05]);
        put(Joint::RightFoot, [0.52, -0.08, 0.05]);
        for (j, z) in [
            (Joint::Spine1, 0.72),
            (Joint::Spine2, 0.85),
            (Joint::Spine3, 0.9),
            (Joint::Neck, 1.12),
            (Joint::Head, 1.2),
        ] {
            put(j, [0.0, 0.0, z]);
        }
        for (s, y) in [(1.0, 0.08), (-1.0, 0.08)] {
            let y = s * y;
            let (c, sh, e, w) = if s > 0.0 {
                (
                    Joint::LeftCollar,
                    Joint::LeftShoulder,
                    Joint::LeftElbow,
                    Joint::LeftWrist,
                )
            } else {
                (
                    Joint::RightCollar,
                    Joint::RightShoulder,
                    Joint::RightElbow,
                    Joint::RightWrist,
                )
            };
            put(c, [0.0, y, 1.05]);
            put(sh, [0.0, 2.2 * y, 1.05]);
            put(e, [0.05, 2.2 * y, 0.78]);
            put(w, [0.25, 2.2 * y, 0.65]);
        }
        f
    }

    #[test]
    fn fully_lain_the_body_is_on_its_back_along_the_pelvis_to_head_line() {
        let mut f = seated();
        let before = f.clone();
        // The head target to the seated body's left (+Y): it must turn a quarter first.
        let head = [0.0, 0.8, 0.7];
        lie_towards(&mut f, head, 0.6, 0.12, 1.0);
        let p = get(&f, Joint::Pelvis);
        assert_eq!(p, get(&before, Joint::Pelvis), "the pelvis stays");
        // Trunk along +Y at the pelvis's height, legs along −Y.
        for j in [Joint::Spine1, Joint::Spine2, Joint::Spine3] {
            let q = get(&f, j);
            assert!(
                q[1] > p[1] + 0.1 && (q[2] - p[2]).abs() < 0.03,
                "{j:?} {q:?}"
            );
        }
        for j in [Joint::LeftKnee, Joint::RightAnkle] {
            let q = get(&f, j);
            assert!(
                q[1] < p[1] - 0.3 && (q[2] - p[2]).abs() < 0.02,
                "{j:?} {q:?}"
            );
        }
        // The head up onto the pillow (aimed a little into it), the arms along the sides,
        // down to the mattress.
        let (spine3, head) = (get(&f, Joint::Spine3), get(&f, Joint::Head));
        assert!(
            (head[2] - spine3[2] - (0.12 - INTO_PILLOW)).abs() < 0.01,
            "{head:?}"
        );
        for (sh, w) in [
            (Joint::LeftShoulder, Joint::LeftWrist),
            (Joint::RightShoulder, Joint::RightWrist),
        ] {
            let (s, w) = (get(&f, sh), get(&f, w));
            assert!(w[1] < s[1] - 0.4 && w[2] < s[2] - 0.05, "{w:?} from {s:?}");
        }
        // Bones keep their lengths.
        for (a, b) in [
            (Joint::LeftHip, Joint::LeftKnee),
            (Joint::LeftKnee, Joint::LeftAnkle),
            (Joint::RightShoulder, Joint::RightElbow),
            (Joint::Pelvis, Joint::Spine1),
        ] {
            let (l0, l1) = (
                distance(get(&before, a), get(&before, b)),
                distance(get(&f, a), get(&f, b)),
            );
            assert!((l0 - l1).abs() < 1e-4, "{a:?}-{b:?}: {l0} then {l1}");
        }
        // Facing up, not mirrored: the left hip on the lying body's left, toward × up = +X.
        let across = sub(get(&f, Joint::LeftHip), get(&f, Joint::RightHip));
        assert!(across[0] > 0.1, "{across:?}");
    }

    #[test]
    fn the_way_down_starts_from_the_frame_and_turns_before_it_lies_back() {
        let head = [0.0, 0.8, 0.7];
        let mut none = seated();
        lie_towards(&mut none, head, 0.6, 0.12, 0.0);
        assert_eq!(none, seated(), "no progress, no change");
        // A quarter of the way: turned partly, the trunk still upright.
        let mut early = seated();
        lie_towards(&mut early, head, 0.6, 0.12, 0.2);
        let (p, s3) = (get(&early, Joint::Pelvis), get(&early, Joint::Spine3));
        assert!(s3[2] - p[2] > 0.25, "upright: {s3:?}");
        assert!(facing(&early).abs() > 0.1, "turning: {}", facing(&early));
    }
}
