//! Root refinement towards a pelvis target: the chunk is moved on the floor, from none at
//! its first frame (seated: from where the refined motion was at the frame before it) to the
//! full offset at its last, so that the pelvis ends on the target; and when the target is low
//! (a seat), the upper body is kept from rising above it.
//!
//! Why: the shipped executor sits down about 0.4 m behind its hips target whatever the
//! target (`bibo online sit`), so the humanoid sat on the seat's back or climbed the sofa.
//! Seated, it hovers 0.15–0.35 m above the seat and bobs up and down, so the hips never
//! rest on it (docs/run.md): the upper body is lowered and the knees bend to match. The
//! target is the pelvis at a chunk's last frame (the executor's training convention), which
//! is where the offset is full. Seated, the executor sits down behind the target again in
//! every chunk, so a chunk eased in from no offset dragged the pelvis back into a chair's
//! backrest; starting from the refined frame before keeps the reference where the body sits.
//! Joined while still standing as well, the body sat on the lockstep test's sofa twisted 49°
//! off its front until the action timed out, so only seated chunks join.

use bibo_core::skeleton::{Joint, NUM_JOINTS};

use crate::fabrik::{add_scaled, distance, norm, sub};
use crate::{joint, STANDING_PELVIS_HEIGHT};

/// How far under the standing height the refined pelvis is once the body counts as seated,
/// metres.
const SEATED_DROP: f32 = 0.25;

/// Joints that are not lowered with the upper body: knees, ankles, feet.
pub(crate) const LEG_JOINTS: [usize; 6] = [
    Joint::LeftKnee as usize,
    Joint::RightKnee as usize,
    Joint::LeftAnkle as usize,
    Joint::RightAnkle as usize,
    Joint::LeftFoot as usize,
    Joint::RightFoot as usize,
];

/// Hip, knee and ankle of each leg.
const LEGS: [[usize; 3]; 2] = [
    [
        Joint::LeftHip as usize,
        Joint::LeftKnee as usize,
        Joint::LeftAnkle as usize,
    ],
    [
        Joint::RightHip as usize,
        Joint::RightKnee as usize,
        Joint::RightAnkle as usize,
    ],
];

/// Limits of the root refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RootLimits {
    /// Largest floor offset, metres; 0 turns the whole root refinement off.
    pub max_shift: f32,
    /// Metres the pelvis may end above a lower pelvis target before the upper body is
    /// lowered onto it.
    pub max_rise: f32,
}

/// Both root refinements of a chunk of the 22-joint skeleton towards pelvis `target`: the
/// floor offset ([`shift_to_pelvis_target`], starting from `from` once seated), then the
/// ceiling ([`lower_to_pelvis_target`]) eased from `from`'s height; `from` is the refined
/// pelvis of the frame before the chunk, if known.
pub fn refine_root(
    positions: &mut [f32],
    frames: usize,
    target: [f32; 3],
    limits: RootLimits,
    from: Option<[f32; 3]>,
) {
    if limits.max_shift <= 0.0 || frames == 0 {
        return;
    }
    // Seated, a chunk joins the refined frame before: the executor sits down behind the
    // target again in every chunk. Standing, it starts where the executor's motion does.
    let seated = from.filter(|p| p[2] < STANDING_PELVIS_HEIGHT - SEATED_DROP);
    shift_to_pelvis_target(
        positions,
        frames,
        NUM_JOINTS,
        [target[0], target[1]],
        seated.map(|p| [p[0], p[1]]),
        limits.max_shift,
    );
    let from = from.map_or(positions[2], |p| p[2]);
    lower_to_pelvis_target(positions, frames, from, target[2], limits.max_rise);
}

/// The smoothstep weight of frame `f` of `frames` (at least 2): 0 at the first, 1 at the last.
fn ease(f: usize, frames: usize) -> f32 {
    let t = f as f32 / (frames - 1) as f32;
    t * t * (3.0 - 2.0 * t)
}

/// An offset no longer than `max`.
fn capped(offset: [f32; 2], max: f32) -> [f32; 2] {
    let length = offset[0].hypot(offset[1]);
    if length > max {
        offset.map(|v| v * max / length)
    } else {
        offset
    }
}

/// Moves `frames` frames of `joints` joints (`positions`, row-major xyz) on the floor so the
/// pelvis (joint 0) of the last frame lies at `target`, eased in from an offset that puts the
/// first frame's pelvis at `from` (the refined pelvis of the frame before; `None`: the first
/// frame stays). Both offsets are capped at `max_shift` metres. Returns the last offset.
///
/// Why `from`: the executor continues from its own unrefined motion, which sits down behind
/// the target again in every chunk; eased in from no offset, each chunk's reference jumped
/// back there (0.1–0.25 m) and the tracker pressed the pelvis into the chair's backrest.
pub fn shift_to_pelvis_target(
    positions: &mut [f32],
    frames: usize,
    joints: usize,
    target: [f32; 2],
    from: Option<[f32; 2]>,
    max_shift: f32,
) -> [f32; 2] {
    let stride = joints * 3;
    if frames < 2 || positions.len() < frames * stride {
        return [0.0, 0.0];
    }
    let last = (frames - 1) * stride;
    let end = capped(
        [target[0] - positions[last], target[1] - positions[last + 1]],
        max_shift,
    );
    let start = from.map_or([0.0, 0.0], |p| {
        capped([p[0] - positions[0], p[1] - positions[1]], max_shift)
    });
    for f in 0..frames {
        let w = ease(f, frames);
        let offset = [
            start[0] + w * (end[0] - start[0]),
            start[1] + w * (end[1] - start[1]),
        ];
        for j in 0..joints {
            let at = f * stride + j * 3;
            positions[at] += offset[0];
            positions[at + 1] += offset[1];
        }
    }
    end
}

/// Keeps the pelvis (joint 0) of `frames` frames of the 22-joint skeleton (`positions`,
/// row-major xyz) under a ceiling at `target_height + max_rise`, eased into from `from`
/// (the pelvis height the motion comes from) when that is higher: where the pelvis is above
/// the ceiling, every joint but the legs below the hips is lowered by the difference (the
/// hips sink onto the seat, the feet stay) and the knees bend to keep the thighs' and shins'
/// lengths ([`bend_knee`]). A chunk whose pelvis stays under the ceiling is unchanged.
/// Returns the largest drop applied.
pub fn lower_to_pelvis_target(
    positions: &mut [f32],
    frames: usize,
    from: f32,
    target_height: f32,
    max_rise: f32,
) -> f32 {
    let stride = NUM_JOINTS * 3;
    if frames < 2 || positions.len() < frames * stride {
        return 0.0;
    }
    let last = target_height + max_rise;
    let first = from.max(last);
    let mut largest: f32 = 0.0;
    for f in 0..frames {
        let w = ease(f, frames);
        let ceiling = first + w * (last - first);
        let drop = positions[f * stride + 2] - ceiling;
        if drop <= 0.0 {
            continue;
        }
        largest = largest.max(drop);
        lower_upper_body(&mut positions[f * stride..(f + 1) * stride], drop);
    }
    largest
}

/// Lowers every joint of one 22-joint `frame` (xyz) but the legs below the hips by `drop`
/// metres, the feet staying where they are and the knees bending to keep the thighs' and
/// shins' lengths ([`bend_knee`]).
pub fn lower_upper_body(frame: &mut [f32], drop: f32) {
    let before: Vec<[[f32; 3]; 3]> = LEGS
        .iter()
        .map(|leg| leg.map(|j| joint(frame, j)))
        .collect();
    for j in (0..NUM_JOINTS).filter(|j| !LEG_JOINTS.contains(j)) {
        frame[j * 3 + 2] -= drop;
    }
    for (leg, [hip, knee, ankle]) in LEGS.iter().zip(before) {
        let lengths = [distance(hip, knee), distance(knee, ankle)];
        let bent = bend_knee(joint(frame, leg[0]), ankle, lengths, knee);
        frame[leg[1] * 3..leg[1] * 3 + 3].copy_from_slice(&bent);
    }
}

/// The knee between `hip` and `ankle` with thigh and shin `lengths`, bent the way `hint`
/// (the knee before the hip moved) lies off the hip–ankle line. Without it, a lowered hip
/// under an unmoved knee made the thigh short and pointing up: the simulator, which follows
/// bone directions, raised the knee over the hip and lifted the foot off the floor, so the
/// seated body hovered on its legs over the seat.
pub fn bend_knee(hip: [f32; 3], ankle: [f32; 3], lengths: [f32; 2], hint: [f32; 3]) -> [f32; 3] {
    let [thigh, shin] = lengths;
    let axis = sub(ankle, hip);
    let d = norm(axis);
    if d < 1e-6 {
        return hint;
    }
    let u = axis.map(|v| v / d);
    // Out of reach either way: the closest the two bones come.
    let d = d.clamp((thigh - shin).abs() + 1e-4, thigh + shin - 1e-4);
    let along = (thigh * thigh - shin * shin + d * d) / (2.0 * d);
    let out = (thigh * thigh - along * along).max(0.0).sqrt();
    // The knee bends the way the hint lies off the hip–ankle line.
    let rel = sub(hint, hip);
    let dot = rel[0] * u[0] + rel[1] * u[1] + rel[2] * u[2];
    let perp = add_scaled(rel, u, -dot);
    let n = norm(perp);
    if n < 1e-6 {
        return hint;
    }
    add_scaled(add_scaled(hip, u, along), perp.map(|p| p / n), out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two joints per frame, the pelvis walking back along −X from the origin.
    fn chunk(frames: usize) -> Vec<f32> {
        (0..frames)
            .flat_map(|f| {
                let x = -0.02 * f as f32;
                [x, 0.0, 0.9, x, 0.1, 1.4]
            })
            .collect()
    }

    #[test]
    fn the_last_pelvis_lands_on_the_target_and_the_first_frame_stays() {
        let mut p = chunk(40);
        let before = p.clone();
        let offset = shift_to_pelvis_target(&mut p, 40, 2, [-0.4, 0.1], None, 1.0);
        let last = 39 * 6;
        assert!((p[last] + 0.4).abs() < 1e-5 && (p[last + 1] - 0.1).abs() < 1e-5);
        assert!((offset[0] - 0.38).abs() < 1e-5, "{offset:?}");
        assert_eq!(&p[..6], &before[..6], "frame 0 joins the executed motion");
        // Every joint moves with the pelvis; heights are untouched.
        assert!((p[last + 3] - p[last] - (before[last + 3] - before[last])).abs() < 1e-6);
        assert_eq!(p[last + 5], before[last + 5]);
    }

    /// A 22-joint chunk whose pelvis (and every joint with it) goes from `from` to `to` m high.
    fn pelvis_path(frames: usize, from: f32, to: f32) -> Vec<f32> {
        (0..frames)
            .flat_map(|f| {
                let z = from + (to - from) * f as f32 / (frames - 1) as f32;
                (0..22).flat_map(move |j| [0.0, j as f32 * 0.01, z + j as f32 * 0.01])
            })
            .collect()
    }

    #[test]
    fn a_seated_chunk_rising_off_a_low_target_is_held_down_with_its_feet_in_place() {
        let mut p = pelvis_path(40, 0.6, 0.9);
        let before = p.clone();
        let drop = lower_to_pelvis_target(&mut p, 40, 0.6, 0.45, 0.12);
        let stride = 66;
        let last = 39 * stride;
        assert!(
            (p[last + 2] - 0.57).abs() < 1e-5,
            "pelvis ends at {}",
            p[last + 2]
        );
        assert!((drop - 0.33).abs() < 1e-5, "{drop}");
        assert_eq!(
            &p[..stride],
            &before[..stride],
            "frame 0 joins the executed motion"
        );
        for f in 0..40 {
            assert!(p[f * stride + 2] <= 0.6 + 1e-6, "frame {f} rises");
            // The ankles and feet stay (the knees bend).
            for j in &LEG_JOINTS[2..] {
                assert_eq!(p[f * stride + j * 3 + 2], before[f * stride + j * 3 + 2]);
            }
            // The upper body moves with the pelvis.
            let (head, pelvis) = (f * stride + 15 * 3 + 2, f * stride + 2);
            assert!((p[head] - p[pelvis] - (before[head] - before[pelvis])).abs() < 1e-5);
        }
    }

    #[test]
    fn a_bent_knee_keeps_both_bone_lengths_and_bends_the_hints_way() {
        let (hip, ankle) = ([0.0, 0.0, 0.5], [0.1, 0.0, 0.1]);
        let knee = bend_knee(hip, ankle, [0.4, 0.42], [0.3, 0.0, 0.6]);
        assert!((distance(hip, knee) - 0.4).abs() < 1e-4, "{knee:?}");
        assert!((distance(knee, ankle) - 0.42).abs() < 1e-4, "{knee:?}");
        assert!(knee[0] > 0.2, "forwards, as the hint: {knee:?}");
        // Out of reach: the leg straightens towards the ankle.
        let straight = bend_knee(
            [0.0, 0.0, 1.0],
            [0.0, 0.0, 0.0],
            [0.4, 0.42],
            [0.1, 0.0, 0.6],
        );
        assert!((distance([0.0, 0.0, 1.0], straight) - 0.4).abs() < 1e-3);
        assert!(straight[0].abs() < 0.02, "{straight:?}");
    }

    #[test]
    fn regression_the_lowered_hips_left_short_thighs_pointing_up_to_unmoved_knees() {
        // A half squat: hips 0.75 m over knees at 0.5 m (a step ahead), ankles under them.
        let mut frame = [[0.0f32; 3]; NUM_JOINTS];
        for (j, p) in frame.iter_mut().enumerate() {
            *p = [0.0, 0.0, 1.0 + 0.01 * j as f32];
        }
        frame[0] = [0.0, 0.0, 0.85];
        for (side, y) in [(0, 0.1), (1, -0.1)] {
            let [hip, knee, ankle] = LEGS[side];
            frame[hip] = [0.0, y, 0.75];
            frame[knee] = [0.3, y, 0.5];
            frame[ankle] = [0.25, y, 0.1];
            frame[ankle + 3] = [0.35, y, 0.03];
        }
        let mut p: Vec<f32> = (0..2)
            .flat_map(|_| frame.iter().flatten().copied())
            .collect();
        lower_to_pelvis_target(&mut p, 2, 0.6, 0.5, 0.0);
        let last = &p[66..];
        let at = |j: usize| [last[j * 3], last[j * 3 + 1], last[j * 3 + 2]];
        assert!((at(0)[2] - 0.5).abs() < 1e-5, "pelvis at {:?}", at(0));
        for [hip, knee, ankle] in LEGS {
            let before = |j: usize| frame[j];
            assert!(
                (distance(at(hip), at(knee)) - distance(before(hip), before(knee))).abs() < 1e-4
            );
            assert!(
                (distance(at(knee), at(ankle)) - distance(before(knee), before(ankle))).abs()
                    < 1e-4
            );
            assert_eq!(at(ankle), before(ankle), "the feet stay");
            assert!(
                at(knee)[0] > at(hip)[0],
                "the knee ahead of the hip: {:?}",
                at(knee)
            );
        }
    }

    #[test]
    fn regression_a_chunk_starting_below_the_ceiling_rose_unchecked() {
        // Seated at 0.5 m, the next chunk stood half up; the ceiling only eased down from a
        // higher first frame, so this chunk was left alone.
        let mut p = pelvis_path(40, 0.5, 0.8);
        lower_to_pelvis_target(&mut p, 40, 0.5, 0.45, 0.12);
        for f in 0..40 {
            assert!(
                p[f * 66 + 2] <= 0.57 + 1e-6,
                "frame {f} at {}",
                p[f * 66 + 2]
            );
        }
    }

    #[test]
    fn regression_each_chunk_rose_back_to_the_executors_own_height() {
        // The executor continues from its own (unlowered) reference, 0.7 m high, while the
        // body was lowered to 0.5 m: the ceiling eased from the chunk's first frame, so the
        // reference jumped 0.2 m up at every chunk. It eases from the refined frame before.
        let mut p = pelvis_path(40, 0.7, 0.7);
        lower_to_pelvis_target(&mut p, 40, 0.5, 0.45, 0.05);
        assert!((p[2] - 0.5).abs() < 1e-5, "first frame at {}", p[2]);
        assert!((0..40).all(|f| p[f * 66 + 2] <= 0.5 + 1e-5));
    }

    #[test]
    fn a_pelvis_below_the_ceiling_or_a_high_target_leaves_the_chunk_alone() {
        let mut rising = pelvis_path(40, 0.6, 0.9);
        let before = rising.clone();
        assert_eq!(lower_to_pelvis_target(&mut rising, 40, 0.6, 0.8, 0.12), 0.0);
        assert_eq!(rising, before);
        // Sitting down faster than the ceiling eases down.
        let mut sitting = pelvis_path(40, 0.9, 0.5);
        let before = sitting.clone();
        assert_eq!(
            lower_to_pelvis_target(&mut sitting, 40, 0.9, 0.45, 0.12),
            0.0
        );
        assert_eq!(sitting, before);
    }

    #[test]
    fn the_offset_is_capped_and_ramps_monotonically() {
        let mut p = chunk(40);
        let offset = shift_to_pelvis_target(&mut p, 40, 2, [5.0, 0.0], None, 0.5);
        assert!((offset[0] - 0.5).abs() < 1e-6 && offset[1].abs() < 1e-6);
        let shifts: Vec<f32> = (0..40).map(|f| p[f * 6] + 0.02 * f as f32).collect();
        assert!(shifts.windows(2).all(|w| w[1] >= w[0] - 1e-6), "{shifts:?}");
    }

    /// A 22-joint chunk whose pelvis walks back along −X from the origin at `height`.
    fn body_chunk(frames: usize, height: f32) -> Vec<f32> {
        (0..frames)
            .flat_map(|f| {
                let x = -0.02 * f as f32;
                (0..NUM_JOINTS).flat_map(move |j| [x, 0.0, height + 0.01 * j as f32])
            })
            .collect()
    }

    #[test]
    fn only_a_seated_chunk_joins_the_refined_frame_before() {
        let limits = RootLimits {
            max_shift: 2.0,
            max_rise: 0.0,
        };
        // Standing (walking up, turning on the spot), the chunk starts where the raw motion
        // does, whatever offset the frame before carried; seated, it starts from the frame
        // before. Both end on the target.
        for (height, first) in [(0.9, 0.0), (0.5, 0.3)] {
            let mut p = body_chunk(40, height);
            let at = [0.3, 0.0, height];
            refine_root(&mut p, 40, at, limits, Some(at));
            assert!(
                (p[0] - first).abs() < 1e-6,
                "{height}: first pelvis at {}",
                p[0]
            );
            let last = 39 * NUM_JOINTS * 3;
            assert!(
                (p[last] - 0.3).abs() < 1e-5,
                "{height}: last pelvis at {}",
                p[last]
            );
        }
    }

    #[test]
    fn regression_each_chunk_jumped_back_to_where_the_executor_sat_down() {
        // The raw chunk walks 0.78 m back from x = 0; the refined frame before it had the
        // pelvis at x = 0.3 (on the target). The chunk starts there and ends on the target.
        let mut p = chunk(40);
        let end = shift_to_pelvis_target(&mut p, 40, 2, [0.3, 0.0], Some([0.3, 0.0]), 2.0);
        assert!((p[0] - 0.3).abs() < 1e-6, "first pelvis at {}", p[0]);
        assert!(
            (p[39 * 6] - 0.3).abs() < 1e-5,
            "last pelvis at {}",
            p[39 * 6]
        );
        assert!((end[0] - 1.08).abs() < 1e-5, "{end:?}");
        // With the end offset capped, the start still joins the frame before.
        let mut q = chunk(40);
        shift_to_pelvis_target(&mut q, 40, 2, [0.3, 0.0], Some([0.3, 0.0]), 0.5);
        assert!((q[0] - 0.3).abs() < 1e-6);
        assert!((q[39 * 6] - (-0.78 + 0.5)).abs() < 1e-5, "capped at 0.5 m");
    }
}
