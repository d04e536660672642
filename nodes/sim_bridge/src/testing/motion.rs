//! Kinematic reference motion on the simulator's skeleton: stand, a straight walk with
//! planted footsteps, turning in place, a squat onto a seat and arm reaches by two-bone IK.

use bibo_core::skeleton::{Joint, HAND_BEYOND_WRIST, NUM_JOINTS};
use std::f32::consts::{FRAC_PI_2, PI};

use rapier3d::math::{Rot3, Vec3};

use crate::body::HAND_HALF_LENGTH;
use crate::poses::standing_frame;
use crate::retarget::JointPositions;

/// The joint positions, in a figure-local frame (facing +X, pelvis above the origin).
type Local = [Vec3; NUM_JOINTS];

fn standing_local() -> Local {
    standing_frame([0.0, 0.0], 0.0).map(Vec3::from_array)
}

/// Places a figure-local pose at floor point `xy` facing `yaw`.
fn place(local: &Local, xy: [f32; 2], yaw: f32) -> JointPositions {
    let turn = Rot3::from_rotation_z(yaw);
    let base = Vec3::new(xy[0], xy[1], 0.0);
    local.map(|p| (base + turn * p).to_array())
}

/// Rotates `joints` about the position of `pivot` (world-aligned rotation).
fn rotate_about(pose: &mut Local, pivot: Joint, joints: &[Joint], rotation: Rot3) {
    let c = pose[pivot as usize];
    for &j in joints {
        pose[j as usize] = c + rotation * (pose[j as usize] - c);
    }
}

const LEFT_LEG: [Joint; 3] = [Joint::LeftKnee, Joint::LeftAnkle, Joint::LeftFoot];
const RIGHT_LEG: [Joint; 3] = [Joint::RightKnee, Joint::RightAnkle, Joint::RightFoot];
const UPPER_BODY: [Joint; 13] = [
    Joint::Spine1,
    Joint::Spine2,
    Joint::Spine3,
    Joint::Neck,
    Joint::Head,
    Joint::LeftCollar,
    Joint::RightCollar,
    Joint::LeftShoulder,
    Joint::RightShoulder,
    Joint::LeftElbow,
    Joint::RightElbow,
    Joint::LeftWrist,
    Joint::RightWrist,
];

/// Moves the pelvis, hips and upper body by `shift`, leaving knees, ankles and toes in place.
fn move_all_but_legs(pose: &mut Local, shift: Vec3) {
    for j in Joint::ALL {
        if !LEFT_LEG.contains(&j) && !RIGHT_LEG.contains(&j) {
            pose[j as usize] += shift;
        }
    }
}

fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// `frames` copies of the standing pose at `xy` facing `yaw`.
pub fn stand(xy: [f32; 2], yaw: f32, frames: usize) -> Vec<JointPositions> {
    vec![standing_frame(xy, yaw); frames]
}

/// Longest half step (how far one foot lands ahead of the other), metres.
const MAX_STEP: f32 = 0.4;

/// How far the pelvis passes a planted foot on either side, as a fraction of the half step
/// (over 1/2, so both feet are down for a while between swings).
const STANCE_REACH: f32 = 0.625;

/// Peak height a swinging foot is lifted, metres.
const FOOT_LIFT: f32 = 0.1;

/// How much the pelvis lowers while walking (bent knees let a planted foot reach further
/// behind), metres.
const WALK_CROUCH: f32 = 0.06;

/// One foot's move from one plant to the next while the pelvis covers `start..end` of the path.
struct Step {
    right: bool,
    from: f32,
    to: f32,
    start: f32,
    end: f32,
}

/// A footstep plan along a straight path of `distance` metres. Both feet start side by side
/// at 0; the right foot makes a half step, then the feet leapfrog, each planted foot staying
/// put while the pelvis passes from `STANCE_REACH` half steps behind it to as far ahead, and
/// the last step brings the trailing foot alongside at the goal.
struct Footsteps {
    steps: Vec<Step>,
}

impl Footsteps {
    fn new(distance: f32) -> Footsteps {
        let halves = (distance / MAX_STEP).ceil().max(1.0) as usize;
        let h = distance / halves as f32;
        let reach = STANCE_REACH * h;
        let mut steps = vec![Step {
            right: true,
            from: 0.0,
            to: h,
            start: 0.0,
            end: h / 2.0,
        }];
        for j in 2..=halves {
            let (from, to) = ((j - 2) as f32 * h, j as f32 * h);
            steps.push(Step {
                right: j % 2 == 1,
                from,
                to,
                start: from + reach,
                end: to - reach,
            });
        }
        // The foot that did not make the last leap comes alongside.
        let trailing_right = halves.is_multiple_of(2);
        steps.push(Step {
            right: trailing_right,
            from: (halves - 1) as f32 * h,
            to: distance,
            start: distance - h / 2.0,
            end: distance,
        });
        Footsteps { steps }
    }

    /// Position along the path and lift of a foot when the pelvis has `travelled` metres.
    fn foot(&self, right: bool, travelled: f32) -> (f32, f32) {
        let mut at = 0.0;
        for step in self.steps.iter().filter(|s| s.right == right) {
            if travelled >= step.end {
                at = step.to;
            } else if travelled > step.start {
                let progress = (travelled - step.start) / (step.end - step.start);
                // The lift follows linear progress, the forward move a smoothstep: the foot
                // leaves the floor before it moves forward, so a lagging tracker does not drag it.
                let lift = FOOT_LIFT * (std::f32::consts::PI * progress).sin();
                return (
                    step.from + (step.to - step.from) * smoothstep(progress),
                    lift,
                );
            } else {
                break;
            }
        }
        (at, 0.0)
    }
}

/// A walking pose after `travelled` metres of `plan`: planted feet stay fixed on the floor,
/// the swinging foot steps forward, the knees follow by leg IK and the arms swing opposite.
/// `effort` (0..1, follows the speed) sets how much the knees bend.
fn walking_local(plan: &Footsteps, travelled: f32, effort: f32) -> Local {
    let standing = standing_local();
    let mut pose = standing;
    move_all_but_legs(&mut pose, Vec3::new(0.0, 0.0, -WALK_CROUCH * effort));
    for (leg, hip, right) in [
        (LEFT_LEG, Joint::LeftHip, false),
        (RIGHT_LEG, Joint::RightHip, true),
    ] {
        let [knee, ankle, toe] = leg;
        let (along, lift) = plan.foot(right, travelled);
        let shift = Vec3::new(along - travelled, 0.0, lift);
        let ankle_at = standing[ankle as usize] + shift;
        let (a, b) = (bone(&standing, hip, knee), bone(&standing, knee, ankle));
        let (k, w) = two_bone_ik(pose[hip as usize], ankle_at, a, b, Vec3::X);
        pose[knee as usize] = k;
        pose[ankle as usize] = w;
        pose[toe as usize] = w + (standing[toe as usize] - standing[ankle as usize]);
        // The arm on the other side swings with this leg.
        let (shoulder, elbow, wrist) = if right {
            (Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist)
        } else {
            (Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist)
        };
        rotate_about(
            &mut pose,
            shoulder,
            &[elbow, wrist],
            Rot3::from_rotation_y(-0.8 * shift.x),
        );
    }
    pose
}

/// A straight walk from `from` to `to` (floor points) at up to `speed` m/s, facing the
/// direction of travel, with a trapezoidal speed profile (0.5 s ramps) and planted footsteps.
pub fn walk(from: [f32; 2], to: [f32; 2], speed: f32) -> Vec<JointPositions> {
    let fps = 20.0;
    let d = Vec3::new(to[0] - from[0], to[1] - from[1], 0.0);
    let distance = d.length();
    let yaw = d.y.atan2(d.x);
    let ramp = 0.5;
    let duration = distance / speed + ramp;
    let n = (duration * fps).ceil() as usize;
    let profile: Vec<f32> = (1..=n)
        .map(|k| {
            let t = k as f32 / fps;
            (t / ramp).min((duration - t) / ramp).clamp(0.0, 1.0)
        })
        .collect();
    let total: f32 = profile.iter().sum();
    let plan = Footsteps::new(distance);
    let mut travelled = 0.0;
    profile
        .iter()
        .map(|v| {
            travelled += v / total * distance;
            let local = walking_local(&plan, travelled, *v);
            let at = Vec3::new(from[0], from[1], 0.0) + d.normalize_or_zero() * travelled;
            place(&local, [at.x, at.y], yaw)
        })
        .collect()
}

/// Turns in place at `xy` from `from_yaw` to `to_yaw` over `frames` frames.
pub fn turn(xy: [f32; 2], from_yaw: f32, to_yaw: f32, frames: usize) -> Vec<JointPositions> {
    (1..=frames)
        .map(|k| {
            let s = smoothstep(k as f32 / frames as f32);
            standing_frame(xy, from_yaw + (to_yaw - from_yaw) * s)
        })
        .collect()
}

/// Two-bone IK: the middle joint for a chain `root → mid → end` of lengths `a`, `b`
/// reaching for `target`, bending towards `pole`. Returns (mid, end); an unreachable
/// target is approached along the straight line.
pub fn two_bone_ik(root: Vec3, target: Vec3, a: f32, b: f32, pole: Vec3) -> (Vec3, Vec3) {
    let to = target - root;
    let d = to.length().clamp((a - b).abs() + 1e-4, a + b - 1e-4);
    let u = to.normalize_or_zero();
    let v = (pole - u * pole.dot(u)).normalize_or_zero();
    let cos_a = ((a * a + d * d - b * b) / (2.0 * a * d)).clamp(-1.0, 1.0);
    let sin_a = (1.0 - cos_a * cos_a).sqrt();
    (root + (u * cos_a + v * sin_a) * a, root + u * d)
}

fn bone(pose: &Local, a: Joint, b: Joint) -> f32 {
    (pose[b as usize] - pose[a as usize]).length()
}

/// A squat from standing with the ankles at `feet` (facing `yaw`, back to the seat) down to
/// sitting with the pelvis joint at `seat_pelvis`: the pelvis moves along a smooth path,
/// the torso leans forward mid-way, the feet stay put and the knees follow by leg IK.
pub fn sit_down(
    feet: [f32; 2],
    yaw: f32,
    seat_pelvis: [f32; 3],
    frames: usize,
) -> Vec<JointPositions> {
    (1..=frames)
        .map(|k| {
            let s = smoothstep(k as f32 / frames as f32);
            squat_pose(
                feet,
                yaw,
                seat_pelvis,
                s,
                0.5 * (std::f32::consts::PI * s).sin(),
            )
        })
        .collect()
}

/// A standing-to-squatting pose `s` (0–1) of the way from standing to the pelvis joint at
/// `pelvis`, the upper body leaning `lean` radians forward about the pelvis, the arms swung
/// forward by `0.9·s` rad, the feet at `feet` and the knees by leg IK.
fn squat_pose(feet: [f32; 2], yaw: f32, pelvis: [f32; 3], s: f32, lean: f32) -> JointPositions {
    let turn = Rot3::from_rotation_z(yaw);
    let standing = standing_local();
    let pelvis_start = standing[Joint::Pelvis as usize];
    // The pelvis target in the figure-local frame.
    let target_local =
        turn.inverse() * Vec3::new(pelvis[0] - feet[0], pelvis[1] - feet[1], pelvis[2]);
    let mut pose = standing;
    let shift = pelvis_start.lerp(target_local, s) - pelvis_start;
    move_all_but_legs(&mut pose, shift);
    // Arms swing forward so the hands come to rest on the lap, not on the seat.
    for (shoulder, arm) in [
        (Joint::LeftShoulder, [Joint::LeftElbow, Joint::LeftWrist]),
        (Joint::RightShoulder, [Joint::RightElbow, Joint::RightWrist]),
    ] {
        rotate_about(&mut pose, shoulder, &arm, Rot3::from_rotation_y(-0.9 * s));
    }
    rotate_about(
        &mut pose,
        Joint::Pelvis,
        &UPPER_BODY,
        Rot3::from_rotation_y(lean),
    );
    for (hip, knee, ankle) in [
        (Joint::LeftHip, Joint::LeftKnee, Joint::LeftAnkle),
        (Joint::RightHip, Joint::RightKnee, Joint::RightAnkle),
    ] {
        let (a, b) = (bone(&standing, hip, knee), bone(&standing, knee, ankle));
        let (k, _) = two_bone_ik(
            pose[hip as usize],
            pose[ankle as usize],
            a,
            b,
            Vec3::X + Vec3::Z * 0.2,
        );
        pose[knee as usize] = k;
    }
    place(&pose, feet, yaw)
}

/// Lying down on a bed from sitting on its edge, in two halves of `frames`: first the legs
/// come up onto the mattress as the body turns on its seat from `sit_yaw` to `lying_yaw`
/// and slides to `lying_pelvis` (feet towards `lying_yaw`), then the upper body lies back
/// onto the mattress, arms along its sides, the pelvis coming down to `lying_pelvis`.
/// `seated` is the last frame of [`sit_down`] (its pelvis at the seat, facing `sit_yaw`);
/// `head_rise` lifts the head and neck that far above the back's line, onto a pillow.
pub fn lie_down(
    seated: &JointPositions,
    sit_yaw: f32,
    lying_pelvis: [f32; 3],
    lying_yaw: f32,
    head_rise: f32,
    frames: usize,
) -> Vec<JointPositions> {
    // The seated pose about its pelvis, facing +X.
    let seat_pelvis = Vec3::from_array(seated[Joint::Pelvis as usize]);
    let unturn = Rot3::from_rotation_z(-sit_yaw);
    let sitting: Local = seated.map(|p| unturn * (Vec3::from_array(p) - seat_pelvis));
    let lying_pelvis = Vec3::from_array(lying_pelvis);
    let half = (frames / 2).max(1);
    // Shortest way round from the sitting to the lying heading.
    let turn_by = (lying_yaw - sit_yaw + PI).rem_euclid(2.0 * PI) - PI;
    let legs_up = |u: f32| {
        let mut pose = sitting;
        for (knee, lower) in [
            (Joint::LeftKnee, [Joint::LeftAnkle, Joint::LeftFoot]),
            (Joint::RightKnee, [Joint::RightAnkle, Joint::RightFoot]),
        ] {
            rotate_about(
                &mut pose,
                knee,
                &lower,
                Rot3::from_rotation_y(-FRAC_PI_2 * u),
            );
        }
        pose
    };
    let at = |pose: &Local, pelvis: Vec3, yaw: f32| -> JointPositions {
        let turn = Rot3::from_rotation_z(yaw);
        pose.map(|p| (pelvis + turn * p).to_array())
    };
    // On the mattress at the seat's height, then down to the lying height.
    let long_sit = Vec3::new(lying_pelvis.x, lying_pelvis.y, seat_pelvis.z);
    let mut out = Vec::with_capacity(2 * half);
    for k in 1..=half {
        let u = smoothstep(k as f32 / half as f32);
        out.push(at(
            &legs_up(u),
            seat_pelvis.lerp(long_sit, u),
            sit_yaw + turn_by * u,
        ));
    }
    let extended = legs_up(1.0);
    // Lying straight on the back: the standing pose turned back a quarter about the
    // pelvis, legs along the mattress from the hips, arms along the sides, facing up.
    let mut straight = standing_local();
    let pelvis0 = straight[Joint::Pelvis as usize];
    for p in &mut straight {
        *p = Rot3::from_rotation_y(-FRAC_PI_2) * (*p - pelvis0);
    }
    // The head on its pillow: neck and head turned up about the upper spine, so that the
    // back lies on the mattress; straight, the body was a plank from the heels to the
    // pillow, the torso off the mattress.
    let spine3 = straight[Joint::Spine3 as usize];
    let reach = (straight[Joint::Head as usize] - spine3).length();
    let lift = (head_rise / reach).clamp(-1.0, 1.0).asin();
    rotate_about(
        &mut straight,
        Joint::Spine3,
        &[Joint::Neck, Joint::Head],
        Rot3::from_rotation_y(lift),
    );
    // The arms down off the shoulders onto the mattress beside the hips: straight along
    // the sides the elbows hung 0.11 m over it.
    for (shoulder, arm) in [
        (Joint::LeftShoulder, [Joint::LeftElbow, Joint::LeftWrist]),
        (Joint::RightShoulder, [Joint::RightElbow, Joint::RightWrist]),
    ] {
        rotate_about(&mut straight, shoulder, &arm, Rot3::from_rotation_y(0.2));
    }
    let lying = at(&straight, lying_pelvis, lying_yaw);
    for k in 1..=half {
        let v = smoothstep(k as f32 / half as f32);
        let mut pose = extended;
        // The arms, swung onto the lap by the sit, go back along the sides...
        for (shoulder, arm) in [
            (Joint::LeftShoulder, [Joint::LeftElbow, Joint::LeftWrist]),
            (Joint::RightShoulder, [Joint::RightElbow, Joint::RightWrist]),
        ] {
            rotate_about(&mut pose, shoulder, &arm, Rot3::from_rotation_y(0.9 * v));
        }
        // ...as the upper body lies back about the pelvis and the legs straighten.
        rotate_about(
            &mut pose,
            Joint::Pelvis,
            &UPPER_BODY,
            Rot3::from_rotation_y(-FRAC_PI_2 * v),
        );
        let leaning = at(&pose, long_sit.lerp(lying_pelvis, v), lying_yaw);
        out.push(blend(&leaning, &lying, v));
    }
    out
}

/// A bent-over pose for picking something up: the feet at `feet` facing `yaw`, the pelvis
/// joint at `pelvis` (behind and below standing), the upper body leaning `lean` radians
/// forward, the knees by leg IK.
pub fn bend_over(feet: [f32; 2], yaw: f32, pelvis: [f32; 3], lean: f32) -> JointPositions {
    squat_pose(feet, yaw, pelvis, 1.0, lean)
}

/// Which hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The left hand.
    Left,
    /// The right hand.
    Right,
}

impl Side {
    fn joints(self) -> (Joint, Joint, Joint) {
        match self {
            Side::Left => (Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist),
            Side::Right => (Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist),
        }
    }
}

/// Bends one arm by two-bone IK so the centre of its hand box lands on `hand_center`
/// (the hand extends along the forearm), the elbow bending towards `pole`.
pub fn reach(
    frame: &JointPositions,
    side: Side,
    hand_center: [f32; 3],
    pole: [f32; 3],
) -> JointPositions {
    let (shoulder, elbow, wrist) = side.joints();
    let mut pose = frame.map(Vec3::from_array);
    let rest = standing_local();
    let (a, b) = (bone(&rest, shoulder, elbow), bone(&rest, elbow, wrist));
    let (target, pole) = (Vec3::from_array(hand_center), Vec3::from_array(pole));
    let s = pose[shoulder as usize];
    let mut direction = (target - s).normalize_or_zero();
    // The wrist sits behind the hand centre along the forearm, whose direction depends on
    // the solution: a few fixed-point rounds settle it.
    for _ in 0..4 {
        let (e, w) = two_bone_ik(s, target - direction * HAND_BEYOND_WRIST, a, b, pole);
        pose[elbow as usize] = e;
        pose[wrist as usize] = w;
        direction = (w - e).normalize_or_zero();
    }
    pose.map(|p| p.to_array())
}

/// The hand-box centre that puts the fingertips (the far end of the hand box) at `tip`
/// when the forearm points along `direction`.
pub fn hand_center_for_tip(tip: [f32; 3], direction: [f32; 3]) -> [f32; 3] {
    (Vec3::from_array(tip) - Vec3::from_array(direction).normalize_or_zero() * HAND_HALF_LENGTH)
        .to_array()
}

/// Blends two frames joint by joint (`t` = 0 gives `a`).
pub fn blend(a: &JointPositions, b: &JointPositions, t: f32) -> JointPositions {
    std::array::from_fn(|j| {
        Vec3::from_array(a[j])
            .lerp(Vec3::from_array(b[j]), t)
            .to_array()
    })
}

/// `frames` frames moving smoothly from `a` to `b` (excluding `a`, ending on `b`).
pub fn transition(a: &JointPositions, b: &JointPositions, frames: usize) -> Vec<JointPositions> {
    (1..=frames)
        .map(|k| blend(a, b, smoothstep(k as f32 / frames as f32)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::ANKLE_HEIGHT;

    fn v(p: [f32; 3]) -> Vec3 {
        Vec3::from_array(p)
    }

    #[test]
    fn planted_feet_do_not_slide_during_a_walk() {
        // Regression: a sine leg swing let the stance foot slide 0.3 m per step.
        let motion = walk([0.0, 0.0], [3.0, 1.0], 1.0);
        for pair in motion.windows(2) {
            for ankle in [Joint::LeftAnkle, Joint::RightAnkle] {
                let (a, b) = (v(pair[0][ankle as usize]), v(pair[1][ankle as usize]));
                let planted =
                    (a.z - ANKLE_HEIGHT).abs() < 1e-4 && (b.z - ANKLE_HEIGHT).abs() < 1e-4;
                if planted {
                    assert!(
                        (b - a).length() < 2e-3,
                        "{ankle:?} slid {} m",
                        (b - a).length()
                    );
                }
            }
        }
        // It ends standing at the goal with both feet down.
        let last = motion.last().unwrap();
        let pelvis = v(last[Joint::Pelvis as usize]);
        assert!(
            (pelvis.x - 3.0).abs() < 0.05 && (pelvis.y - 1.0).abs() < 0.05,
            "{pelvis}"
        );
        for ankle in [Joint::LeftAnkle, Joint::RightAnkle] {
            assert!((last[ankle as usize][2] - ANKLE_HEIGHT).abs() < 1e-3);
        }
    }

    #[test]
    fn walk_keeps_one_foot_down_and_lifts_the_other() {
        let motion = walk([0.0, 0.0], [2.0, 0.0], 1.0);
        let mut lifted = 0;
        for f in &motion {
            let (l, r) = (
                f[Joint::LeftAnkle as usize][2],
                f[Joint::RightAnkle as usize][2],
            );
            assert!(
                l.min(r) < ANKLE_HEIGHT + 1e-3,
                "both feet in the air: {l} {r} pelvis {:?} L {:?} R {:?}",
                f[0],
                f[Joint::LeftAnkle as usize],
                f[Joint::RightAnkle as usize]
            );
            if l.max(r) > ANKLE_HEIGHT + 0.05 {
                lifted += 1;
            }
        }
        assert!(lifted > 5, "feet lifted in only {lifted} frames");
    }

    #[test]
    fn two_bone_ik_keeps_bone_lengths_and_reaches_reachable_targets() {
        let root = Vec3::new(0.0, 0.2, 1.4);
        let target = Vec3::new(0.35, 0.3, 1.1);
        let (mid, end) = two_bone_ik(root, target, 0.26, 0.25, Vec3::new(0.0, 0.0, -1.0));
        assert!(((mid - root).length() - 0.26).abs() < 1e-4);
        assert!(((end - mid).length() - 0.25).abs() < 1e-4);
        assert!((end - target).length() < 1e-4);
        // The elbow bends towards the pole (down), not up.
        assert!(mid.z < (root.z + target.z) / 2.0);
        // Out of reach: straight towards the target, lengths kept.
        let far = Vec3::new(2.0, 0.2, 1.4);
        let (mid, end) = two_bone_ik(root, far, 0.26, 0.25, Vec3::Z);
        assert!(((end - root).length() - 0.51).abs() < 1e-3);
        assert!((end - root).normalize().dot((far - root).normalize()) > 0.9999);
        assert!(((mid - root).length() - 0.26).abs() < 1e-4);
    }

    #[test]
    fn reach_puts_the_hand_centre_on_the_target() {
        let standing = stand([0.0, 0.0], 0.0, 1)[0];
        let target = [0.4, -0.2, 1.1];
        let frame = reach(&standing, Side::Right, target, [0.0, -1.0, -1.0]);
        let (e, w) = (
            v(frame[Joint::RightElbow as usize]),
            v(frame[Joint::RightWrist as usize]),
        );
        let hand = w + (w - e).normalize() * HAND_BEYOND_WRIST;
        assert!((hand - v(target)).length() < 5e-3, "hand at {hand}");
        // The other arm is untouched.
        assert_eq!(
            frame[Joint::LeftWrist as usize],
            standing[Joint::LeftWrist as usize]
        );
    }

    #[test]
    fn sit_down_ends_on_the_seat_point_with_the_feet_in_place() {
        let motion = sit_down([1.0, 0.5], 0.3, [0.6, 0.4, 0.6], 30);
        let (first, last) = (stand([1.0, 0.5], 0.3, 1)[0], motion.last().unwrap());
        assert!((v(last[Joint::Pelvis as usize]) - Vec3::new(0.6, 0.4, 0.6)).length() < 1e-4);
        for j in [
            Joint::LeftAnkle,
            Joint::RightAnkle,
            Joint::LeftFoot,
            Joint::RightFoot,
        ] {
            assert!(
                (v(last[j as usize]) - v(first[j as usize])).length() < 1e-4,
                "{j:?} moved"
            );
        }
        // Thigh and shin keep their lengths through the squat.
        let thigh = |f: &JointPositions| {
            (v(f[Joint::LeftKnee as usize]) - v(f[Joint::LeftHip as usize])).length()
        };
        for f in &motion {
            assert!((thigh(f) - thigh(&first)).abs() < 1e-3);
        }
    }
}
