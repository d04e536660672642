//! IK refinement of motion chunks: targets met, untouched arms and frames left alone,
//! smooth blending in and out across chunks, and clear errors for bad chunks.

use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_ik::{HandSpeed, RefineParams, Refiner};
use bibo_msgs::geometry_msgs::Point;
use bibo_msgs::{JointTarget, MotionChunk};

const STRIDE: usize = NUM_JOINTS * 3;

fn standing_chunk(start: u32, frames: u32, target: Option<[f32; 3]>, use_ik: bool) -> MotionChunk {
    let pose = bibo_sim::poses::standing_frame([0.0, 0.0], 0.0);
    MotionChunk {
        start_frame: start,
        fps: 20.0,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        num_frames: frames,
        positions: (0..frames)
            .flat_map(|_| pose.iter().flatten().copied().collect::<Vec<_>>())
            .collect(),
        joint_targets: target
            .map(|p| JointTarget {
                joint: Joint::RightWrist as u8,
                position: Point::from_f32(p),
                exert_force: true,
                object: "lamp1".into(),
            })
            .into_iter()
            .collect(),
        use_ik,
        ..Default::default()
    }
}

fn joint(chunk: &MotionChunk, frame: usize, j: Joint) -> [f32; 3] {
    let o = frame * STRIDE + j as usize * 3;
    [
        chunk.positions[o],
        chunk.positions[o + 1],
        chunk.positions[o + 2],
    ]
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// The paper's arm: solved for the wrist, and onto the target at once.
fn at_once() -> RefineParams {
    RefineParams {
        hand_speed: HandSpeed::OFF,
        force_targets_hand: false,
        ..RefineParams::default()
    }
}

/// The paper's IK: [`at_once`], and the arm alone (no bend, no crouch).
fn paper_ik() -> RefineParams {
    RefineParams {
        reach: bibo_ik::reach::ReachLimits {
            max_bend: 0.0,
            max_crouch: 0.0,
        },
        ..at_once()
    }
}

/// A book on a low table: 0.45 m ahead of the pelvis, 0.8 m under the right shoulder.
fn low_table_target() -> [f32; 3] {
    let pose = bibo_sim::poses::standing_frame([0.0, 0.0], 0.0);
    let (pelvis, shoulder) = (
        pose[Joint::Pelvis as usize],
        pose[Joint::RightShoulder as usize],
    );
    [pelvis[0] + 0.45, shoulder[1], shoulder[2] - 0.8]
}

/// The hand: 0.08 m past the wrist along the forearm.
fn hand(chunk: &MotionChunk, frame: usize) -> [f32; 3] {
    let (w, e) = (
        joint(chunk, frame, Joint::RightWrist),
        joint(chunk, frame, Joint::RightElbow),
    );
    let d = dist(w, e);
    [0, 1, 2].map(|k| w[k] + (w[k] - e[k]) / d * 0.08)
}

/// A point in front of the right shoulder, within reach.
fn reachable_target() -> [f32; 3] {
    let pose = bibo_sim::poses::standing_frame([0.0, 0.0], 0.0);
    let s = pose[Joint::RightShoulder as usize];
    [s[0] + 0.35, s[1], s[2] - 0.2]
}

#[test]
fn wrist_reaches_its_target_after_blending_and_nothing_else_moves() {
    let input = standing_chunk(0, 40, Some(reachable_target()), true);
    let out = Refiner::new(at_once()).refine(&input).unwrap();
    let blend = at_once().blend_frames as usize;
    for f in blend..40 {
        assert!(
            dist(joint(&out, f, Joint::RightWrist), reachable_target()) <= 1e-3,
            "frame {f}"
        );
    }
    for f in 0..40 {
        for j in Joint::ALL {
            if j != Joint::RightWrist && j != Joint::RightElbow {
                assert_eq!(
                    joint(&out, f, j),
                    joint(&input, f, j),
                    "{j:?} moved at frame {f}"
                );
            }
        }
    }
}

/// livingroom_0009/touch-10 of the benchmark: solved straight onto its target, the hand
/// crossed 0.45 m to a cup in 5 frames and knocked it off the coffee table. The point the
/// arm is solved towards moves at most 1 m/s, 0.2 m/s within 0.15 m of the target, and
/// reaches it; a target the hand presses on is for the hand, not the wrist.
#[test]
fn regression_a_hand_solved_straight_onto_a_cup_struck_it_at_2_m_s() {
    let target = reachable_target();
    let input = standing_chunk(0, 60, Some(target), true);
    let params = RefineParams::default();
    let out = Refiner::new(params).refine(&input).unwrap();
    let dt = 1.0 / input.fps;
    for f in 1..60 {
        let step = dist(hand(&out, f), hand(&out, f - 1));
        let near = dist(hand(&out, f - 1), target) <= params.hand_speed.contact_distance;
        let limit = if near {
            params.hand_speed.contact
        } else {
            params.hand_speed.max
        } * dt;
        assert!(step <= limit + 2e-3, "frame {f}: {step} m, limit {limit}");
    }
    let last = hand(&out, 59);
    assert!(
        dist(last, target) <= 2e-3,
        "hand {last:?}, target {target:?}"
    );
    // The paper's arm was there, wrist first, within the blend's 6 frames.
    let paper = Refiner::new(at_once()).refine(&input).unwrap();
    assert!(dist(joint(&paper, 6, Joint::RightWrist), target) <= 1e-3);
    assert!(dist(hand(&out, 6), target) > 0.1);
}

/// A target with no force (a two-hand lift's) is for the wrist, as in the paper, and not
/// slowed: slowed, lifting hands trailed their rising targets and left 5 of 27 plant
/// containers and boxes under the criterion's 0.25 m.
#[test]
fn a_target_the_hand_does_not_press_on_is_for_the_wrist_and_not_slowed() {
    let mut input = standing_chunk(0, 60, Some(reachable_target()), true);
    input.joint_targets[0].exert_force = false;
    let out = Refiner::new(RefineParams::default())
        .refine(&input)
        .unwrap();
    let blend = RefineParams::default().blend_frames as usize;
    for f in blend..60 {
        let wrist = joint(&out, f, Joint::RightWrist);
        assert!(
            dist(wrist, reachable_target()) <= 1e-3,
            "frame {f}: {wrist:?}"
        );
    }
}

#[test]
fn without_the_ik_flag_the_chunk_is_unchanged() {
    let input = standing_chunk(0, 20, Some(reachable_target()), false);
    let out = Refiner::new(RefineParams::default())
        .refine(&input)
        .unwrap();
    assert_eq!(out.positions, input.positions);
}

#[test]
fn ik_blends_in_and_then_out_across_chunks_without_jumps() {
    let mut refiner = Refiner::new(at_once());
    let on = refiner
        .refine(&standing_chunk(0, 20, Some(reachable_target()), true))
        .unwrap();
    // The next chunk overlaps the last 5 frames and drops the target: IK blends out.
    let off = refiner.refine(&standing_chunk(15, 20, None, true)).unwrap();
    let rest = joint(&standing_chunk(0, 1, None, false), 0, Joint::RightWrist);
    let offsets: Vec<f32> = (0..15)
        .map(|f| dist(joint(&on, f, Joint::RightWrist), rest))
        .chain((0..20).map(|f| dist(joint(&off, f, Joint::RightWrist), rest)))
        .collect();
    let full = dist(reachable_target(), rest);
    let blend = at_once().blend_frames as f32;
    for w in offsets.windows(2) {
        assert!((w[1] - w[0]).abs() <= full / blend + 1e-3, "jump {w:?}");
    }
    assert!(
        offsets[..6].windows(2).all(|w| w[1] > w[0]),
        "not blending in: {offsets:?}"
    );
    assert!(offsets[14] > 0.99 * full);
    assert!(
        offsets.last().unwrap().abs() < 1e-6,
        "not blended out: {offsets:?}"
    );
}

#[test]
fn malformed_chunks_and_targets_are_errors() {
    let mut r = Refiner::new(RefineParams::default());
    let mut short = standing_chunk(0, 4, None, true);
    short.positions.pop();
    assert!(r
        .refine(&short)
        .unwrap_err()
        .to_string()
        .contains("positions"));
    let mut nan = standing_chunk(0, 4, Some([f32::NAN, 0.0, 1.0]), true);
    nan.use_ik = true;
    assert!(r
        .refine(&nan)
        .unwrap_err()
        .to_string()
        .contains("joint_targets[0]"));
    let mut names = standing_chunk(0, 4, None, true);
    names.joint_names.swap(0, 1);
    assert!(r
        .refine(&names)
        .unwrap_err()
        .to_string()
        .contains("joint_names"));
}

/// A standing chunk carrying a low pelvis target (a seat at 0.45 m).
fn seat_chunk(start: u32) -> MotionChunk {
    let mut chunk = standing_chunk(start, 40, None, false);
    chunk.joint_targets.push(JointTarget {
        joint: Joint::Pelvis as u8,
        position: Point::from_f32([-0.3, 0.2, 0.45]),
        exert_force: false,
        object: "sofa1".into(),
    });
    chunk
}

#[test]
fn regression_answers_to_frames_inside_a_chunk_reset_the_seat_ceiling_of_the_next() {
    let mut r = Refiner::new(RefineParams::default());
    r.refine(&seat_chunk(10)).unwrap();
    // The executor answers every frame executed meanwhile; an answer passes unchanged.
    for frame in 10..30 {
        let answer = MotionChunk::answer(frame, 1, 20.0, Default::default());
        assert_eq!(r.refine(&answer).unwrap(), answer);
    }
    // The next chunk starts inside the first; it continues that chunk's refined height
    // rather than standing up to its own first frame's.
    let next = r.refine(&seat_chunk(30)).unwrap();
    let first = r.refine(&seat_chunk(10)).unwrap();
    let at_29 = joint(&first, 19, Joint::Pelvis)[2];
    let standing = joint(&seat_chunk(30), 0, Joint::Pelvis)[2];
    assert!(at_29 < standing - 0.1, "{at_29} vs {standing}");
    assert!(
        (joint(&next, 0, Joint::Pelvis)[2] - at_29).abs() < 0.02,
        "starts at {} after {at_29}",
        joint(&next, 0, Joint::Pelvis)[2]
    );
}

#[test]
fn a_pelvis_target_moves_the_chunk_so_its_last_pelvis_is_on_it() {
    let mut chunk = standing_chunk(10, 40, None, false);
    let hips = JointTarget {
        joint: Joint::Pelvis as u8,
        position: Point::from_f32([-0.3, 0.2, 0.45]),
        exert_force: false,
        object: "sofa1".into(),
    };
    chunk.joint_targets.push(hips);
    let mut r = Refiner::new(RefineParams::default());
    let out = r.refine(&chunk).unwrap();
    let last = joint(&out, 39, Joint::Pelvis);
    assert!(
        dist([last[0], last[1], 0.0], [-0.3, 0.2, 0.0]) < 1e-5,
        "{last:?}"
    );
    // The standing pelvis sinks towards the seat target; the first frame joins the motion
    // already executed.
    let ceiling = 0.45 + RefineParams::default().pelvis_max_rise;
    assert!((last[2] - ceiling).abs() < 1e-5, "{last:?}");
    assert_eq!(&out.positions[..STRIDE], &chunk.positions[..STRIDE]);
    // The next chunk, from the standing height again (the executor's own reference), starts
    // where this one ended, not back up.
    let mut next = standing_chunk(50, 40, None, false);
    next.joint_targets = chunk.joint_targets.clone();
    let next = r.refine(&next).unwrap();
    assert!((joint(&next, 0, Joint::Pelvis)[2] - ceiling).abs() < 1e-5);
    // Switched off, nothing moves; a non-finite target is an error naming it.
    let mut off = Refiner::new(RefineParams {
        pelvis_max_shift: 0.0,
        ..RefineParams::default()
    });
    assert_eq!(off.refine(&chunk).unwrap().positions, chunk.positions);
    let mut nan = chunk.clone();
    nan.joint_targets[0].position = Point::from_f32([f32::NAN, 0.0, 0.45]);
    assert!(r
        .refine(&nan)
        .unwrap_err()
        .to_string()
        .contains("joint_targets[0]"));
}

/// The executor keeps standing whatever the target: a book on a low table, 0.8 m under the
/// shoulder, lay past the straight arm, and the hand hung 0.3 m above it.
#[test]
fn regression_a_target_on_a_low_table_lay_below_the_straight_arm() {
    let target = low_table_target();
    let input = standing_chunk(0, 40, Some(target), true);
    let last = 39;
    let out = Refiner::new(at_once()).refine(&input).unwrap();
    let wrist = joint(&out, last, Joint::RightWrist);
    assert!(
        dist(wrist, target) < 0.01,
        "wrist {wrist:?}, target {target:?}"
    );
    // The body bent forward towards it: the neck ahead of the pelvis, and down.
    let (neck_before, neck) = (
        joint(&input, last, Joint::Neck),
        joint(&out, last, Joint::Neck),
    );
    assert!(
        neck[0] - joint(&out, last, Joint::Pelvis)[0] > 0.1,
        "neck {neck:?}"
    );
    assert!(neck[2] < neck_before[2] - 0.05, "neck {neck:?}");
    // Within the crouch's limit, and the feet where they were.
    let limits = RefineParams::default().reach;
    assert!(joint(&out, last, Joint::Pelvis)[2] >= 0.93 - limits.max_crouch - 1e-4);
    for foot in [
        Joint::LeftFoot,
        Joint::RightFoot,
        Joint::LeftAnkle,
        Joint::RightAnkle,
    ] {
        assert_eq!(
            joint(&out, last, foot),
            joint(&input, last, foot),
            "{foot:?}"
        );
    }
    // The arm alone (the paper's IK) stays short of it.
    let arm_only = Refiner::new(paper_ik()).refine(&input).unwrap();
    assert!(dist(joint(&arm_only, last, Joint::RightWrist), target) > 0.2);
}

/// bedroom_0000/touch-8 of the benchmark: bent forward towards a book stack on a table, the
/// free left arm hung ahead of the body and its hand pressed the stack with 53 N until it
/// shot off the table. While the body reaches down, the free hand goes beside its hip.
#[test]
fn regression_the_free_hand_bent_forward_with_the_torso_into_the_table() {
    let target = low_table_target();
    let input = standing_chunk(0, 60, Some(target), true);
    let out = Refiner::new(RefineParams::default())
        .refine(&input)
        .unwrap();
    let last = 59;
    let (hip, wrist) = (
        joint(&out, last, Joint::LeftHip),
        joint(&out, last, Joint::LeftWrist),
    );
    assert!(dist(wrist, hip) < 0.2, "left wrist {wrist:?}, hip {hip:?}");
    // Not ahead of the hip, where the table is.
    assert!(
        wrist[0] - hip[0] < 0.05,
        "left wrist {wrist:?}, hip {hip:?}"
    );
    // The paper's IK (no bend, no crouch) leaves the free arm as the executor made it.
    let paper = Refiner::new(paper_ik()).refine(&input).unwrap();
    assert_eq!(
        joint(&paper, last, Joint::LeftWrist),
        joint(&input, last, Joint::LeftWrist)
    );
}

/// A target the arm reaches as it stands leaves the body upright.
#[test]
fn a_target_within_reach_bends_nothing_but_the_arm() {
    let input = standing_chunk(0, 40, Some(reachable_target()), true);
    let out = Refiner::new(RefineParams::default())
        .refine(&input)
        .unwrap();
    for j in [Joint::Pelvis, Joint::Neck, Joint::Head, Joint::LeftShoulder] {
        assert_eq!(joint(&out, 39, j), joint(&input, 39, j), "{j:?}");
    }
}

/// A pelvis target on no object (the state machine's hold over where the body closed in
/// for a touch or a lift) keeps the body there and still lets it bend and crouch for a low
/// hand target; a seat's pelvis target owns the posture and it does not.
#[test]
fn a_floor_hold_keeps_the_reach_down_a_seat_does_not() {
    let pose = bibo_sim::poses::standing_frame([0.0, 0.0], 0.0);
    let pelvis = pose[Joint::Pelvis as usize];
    let shoulder = pose[Joint::RightShoulder as usize];
    let target = [pelvis[0] + 0.45, shoulder[1], shoulder[2] - 0.8];
    let held = |object: &str| {
        let mut chunk = standing_chunk(0, 40, Some(target), true);
        chunk.joint_targets.push(JointTarget {
            joint: Joint::Pelvis as u8,
            position: Point::from_f32([pelvis[0] + 0.1, pelvis[1], pelvis[2]]),
            exert_force: false,
            object: object.into(),
        });
        Refiner::new(at_once()).refine(&chunk).unwrap()
    };
    let last = 39;
    let hold = held("");
    let wrist = joint(&hold, last, Joint::RightWrist);
    assert!(
        dist(wrist, target) < 0.01,
        "held: wrist {wrist:?}, target {target:?}"
    );
    let p = joint(&hold, last, Joint::Pelvis);
    assert!((p[0] - (pelvis[0] + 0.1)).abs() < 1e-3, "held pelvis {p:?}");
    let seat = held("sofa1");
    let wrist = joint(&seat, last, Joint::RightWrist);
    assert!(
        dist(wrist, target) > 0.2,
        "seat: wrist {wrist:?} reached down"
    );
}

/// The planner's sleep targets: the pelvis on the mattress and the head on the pillow, both
/// on `bed1`; `object` names the head target's object.
fn lying_chunk(start: u32, frames: u32, object: &str) -> MotionChunk {
    let mut chunk = standing_chunk(start, frames, None, false);
    let target = |joint: Joint, p: [f32; 3], object: &str| JointTarget {
        joint: joint as u8,
        position: Point::from_f32(p),
        exert_force: false,
        object: object.into(),
    };
    chunk.joint_targets = vec![
        target(Joint::Pelvis, [0.0, 0.0, 0.55], "bed1"),
        target(Joint::Head, [0.0, 0.6, 0.67], object),
    ];
    chunk
}

#[test]
fn a_pelvis_and_a_head_target_on_one_bed_lay_the_body_down_over_lie_frames() {
    let params = RefineParams::default();
    let n = params.lie_frames;
    let mut refiner = Refiner::new(params);
    // Two chunks in a row: the way down goes on from the first into the second.
    let first = refiner.refine(&lying_chunk(100, n / 2, "bed1")).unwrap();
    let second = refiner
        .refine(&lying_chunk(100 + n / 2, n, "bed1"))
        .unwrap();
    let (p0, h0) = (
        joint(&first, 0, Joint::Pelvis),
        joint(&first, 0, Joint::Head),
    );
    assert!(h0[2] - p0[2] > 0.5, "upright at the start: {h0:?}");
    let last = n as usize - 1;
    let (p, h) = (
        joint(&second, last, Joint::Pelvis),
        joint(&second, last, Joint::Head),
    );
    assert!((p[2] - 0.55).abs() < 1e-4, "pelvis on the mattress: {p:?}");
    assert!(
        h[1] - p[1] > 0.5 && (0.05..0.12).contains(&(h[2] - p[2])),
        "lying towards the pillow, head raised onto it: {h:?} from {p:?}"
    );
    let ankle = joint(&second, last, Joint::LeftAnkle);
    assert!(ankle[1] < p[1] - 0.6, "legs along the bed: {ankle:?}");

    // A head target on another object than the pelvis's, or `lie_frames` 0, leaves the
    // body upright (lowered onto the seat by the root refinement alone).
    let other = Refiner::new(RefineParams::default())
        .refine(&lying_chunk(0, n, "pillow1"))
        .unwrap();
    let off = Refiner::new(RefineParams {
        lie_frames: 0,
        ..RefineParams::default()
    })
    .refine(&lying_chunk(0, n, "bed1"))
    .unwrap();
    for chunk in [&other, &off] {
        let (p, h) = (
            joint(chunk, last, Joint::Pelvis),
            joint(chunk, last, Joint::Head),
        );
        assert!(h[2] - p[2] > 0.5, "{h:?} over {p:?}");
    }
}

/// The heading of frame `i` (radians about +Z), from its hips' line.
fn heading(chunk: &MotionChunk, i: usize) -> f32 {
    let (l, r) = (
        joint(chunk, i, Joint::LeftHip),
        joint(chunk, i, Joint::RightHip),
    );
    (r[0] - l[0]).atan2(l[1] - r[1])
}

/// A body that sat down facing +Y beside its seat: standing for `standing` frames, then
/// lowered 0.4 m; a pelvis target on `chair1` and knee targets ahead of it along +X, as the
/// planner gives a sit from beside.
fn sat_from_beside(start: u32, frames: u32, standing: u32) -> MotionChunk {
    let stand = bibo_sim::poses::standing_frame([0.0, 0.0], std::f32::consts::FRAC_PI_2);
    let mut chunk = standing_chunk(start, frames, None, false);
    chunk.positions = (0..frames)
        .flat_map(|i| {
            let down = if i < standing { 0.0 } else { 0.4 };
            stand
                .iter()
                .flat_map(move |p| [p[0], p[1], p[2] - down])
                .collect::<Vec<_>>()
        })
        .collect();
    let pelvis = stand[Joint::Pelvis as usize];
    let target = |joint: Joint, p: [f32; 3]| JointTarget {
        joint: joint as u8,
        position: Point::from_f32(p),
        exert_force: false,
        object: "chair1".into(),
    };
    chunk.joint_targets = vec![
        target(Joint::Pelvis, [pelvis[0], pelvis[1], pelvis[2] - 0.4]),
        target(Joint::LeftKnee, [pelvis[0] + 0.42, pelvis[1] + 0.1, 0.5]),
        target(Joint::RightKnee, [pelvis[0] + 0.42, pelvis[1] - 0.1, 0.5]),
    ];
    chunk
}

#[test]
fn a_body_seated_from_beside_turns_on_the_seat_to_its_knee_targets_once_down() {
    let params = RefineParams::default();
    let n = params.swivel_frames;
    let standing = 10;
    let mut refiner = Refiner::new(params);
    // Two chunks in a row: the turn goes on from the first into the second.
    let first = refiner
        .refine(&sat_from_beside(0, standing + n / 2, standing))
        .unwrap();
    let second = refiner
        .refine(&sat_from_beside(standing + n / 2, n, 0))
        .unwrap();
    let quarter = std::f32::consts::FRAC_PI_2;
    for i in 0..standing as usize {
        assert!(
            (heading(&first, i) - quarter).abs() < 1e-3,
            "standing frame {i} turned: {}",
            heading(&first, i)
        );
    }
    let midway = heading(&first, (standing + n / 2 - 1) as usize);
    assert!(
        (0.3..quarter - 0.3).contains(&midway),
        "half way through, half turned: {midway}"
    );
    let last = n as usize - 1;
    assert!(
        heading(&second, last).abs() < 1e-3,
        "facing the knee targets (+X): {}",
        heading(&second, last)
    );
    // About the pelvis: it stays where the frames put it.
    let p = joint(&second, last, Joint::Pelvis);
    let unturned = Refiner::new(RefineParams {
        swivel_frames: 0,
        ..RefineParams::default()
    })
    .refine(&sat_from_beside(standing + n / 2, n, 0))
    .unwrap();
    assert!(dist(p, joint(&unturned, last, Joint::Pelvis)) < 1e-4);
    assert!(
        (heading(&unturned, last) - quarter).abs() < 1e-3,
        "swivel_frames 0 turns nothing"
    );
    // Without knee targets, nothing turns.
    let mut plain = sat_from_beside(0, n, 0);
    plain.joint_targets.truncate(1);
    let plain = Refiner::new(RefineParams::default())
        .refine(&plain)
        .unwrap();
    assert!((heading(&plain, last) - quarter).abs() < 1e-3);
}
