//! Scripted scenes and kinematic reference motion for tests, benchmarks and demos: a stand
//! pose, a linear walk with leg swing, a squat onto a seat and arm reaches by two-bone IK.
//! These are hand-built references, not generated motion.

use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_core::skeleton::{Joint, NUM_JOINTS};
use rapier3d::math::{Rot3, Vec3};

use crate::body::{HAND_CENTER_BEYOND_WRIST, HAND_HALF_LENGTH};
use crate::poses::standing_frame;
use crate::retarget::JointPositions;

/// A rectangular room `width × depth` metres centred on the origin, with no objects.
pub fn empty_room(width: f32, depth: f32) -> Scene {
    let (hx, hy) = (width / 2.0, depth / 2.0);
    Scene {
        name: "test_room".into(),
        room_type: RoomType::LivingRoom,
        floor: vec![[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]],
        wall_height: 2.5,
        objects: Vec::new(),
    }
}

/// A single-box object.
pub fn box_object(
    id: u32,
    name: &str,
    position: [f32; 3],
    yaw: f32,
    size: [f32; 3],
    dynamic: bool,
) -> SceneObject {
    SceneObject {
        id,
        name: name.into(),
        category: name.trim_end_matches(|c: char| c.is_ascii_digit()).into(),
        placement: Placement { position, yaw },
        size,
        parts: vec![BoxPart {
            name: "body".into(),
            center: [0.0, 0.0, size[2] / 2.0],
            size,
        }],
        dynamic,
        parent: None,
    }
}

/// A static sofa facing `yaw` (its front, the seat side, is +X of its frame): a seat box
/// 0.45 m high and a backrest behind it.
pub fn sofa(id: u32, name: &str, position: [f32; 3], yaw: f32) -> SceneObject {
    SceneObject {
        id,
        name: name.into(),
        category: "sofa".into(),
        placement: Placement { position, yaw },
        size: [0.9, 2.0, 0.9],
        parts: vec![
            BoxPart {
                name: "seat".into(),
                center: [0.1, 0.0, 0.225],
                size: [0.7, 2.0, 0.45],
            },
            BoxPart {
                name: "backrest".into(),
                center: [-0.35, 0.0, 0.45],
                size: [0.2, 2.0, 0.9],
            },
        ],
        dynamic: false,
        parent: None,
    }
}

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

/// Longest step (one foot passing the other), metres.
const MAX_STEP: f32 = 0.5;

/// Fraction of its share of the path during which a foot swings (the rest is double support).
const SWING: f32 = 0.8;

/// Peak height a swinging foot is lifted, metres.
const FOOT_LIFT: f32 = 0.1;

/// How much the pelvis lowers while walking (slightly bent knees), metres.
const WALK_CROUCH: f32 = 0.04;

/// A footstep plan along a straight path of `distance` metres: the right foot steps first,
/// feet leapfrog by equal steps, and the last step brings the trailing foot alongside.
/// Step `i` happens while the pelvis covers the middle of the `i`-th of `count` equal
/// shares of the path, so a planted foot never slides.
struct Footsteps {
    distance: f32,
    count: usize,
}

impl Footsteps {
    fn new(distance: f32) -> Footsteps {
        let count = (distance / MAX_STEP).ceil() as usize + 1;
        Footsteps { distance, count }
    }

    /// Where step `i` puts its foot along the path.
    fn target(&self, i: usize) -> f32 {
        let step = self.distance / (self.count - 1) as f32;
        ((i + 1) as f32 * step).min(self.distance)
    }

    /// Position along the path and lift of a foot when the pelvis has `travelled` metres.
    fn foot(&self, right: bool, travelled: f32) -> (f32, f32) {
        let share = self.distance / self.count as f32;
        let mut at = 0.0;
        for i in (if right { 0 } else { 1 }..self.count).step_by(2) {
            let start = (i as f32 + (1.0 - SWING) / 2.0) * share;
            let end = start + SWING * share;
            let target = self.target(i);
            if travelled >= end {
                at = target;
            } else if travelled > start {
                let progress = (travelled - start) / (end - start);
                // The lift follows linear progress, the forward move a smoothstep: the foot
                // leaves the floor before it moves forward, so a lagging tracker does not drag it.
                let lift = FOOT_LIFT * (std::f32::consts::PI * progress).sin();
                return (at + (target - at) * smoothstep(progress), lift);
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
    let turn = Rot3::from_rotation_z(yaw);
    let standing = standing_local();
    let pelvis_start = standing[Joint::Pelvis as usize];
    // Seat point in the figure-local frame.
    let seat_world = Vec3::new(
        seat_pelvis[0] - feet[0],
        seat_pelvis[1] - feet[1],
        seat_pelvis[2],
    );
    let seat_local = turn.inverse() * seat_world;
    let forward_local = Vec3::X;
    (1..=frames)
        .map(|k| {
            let s = smoothstep(k as f32 / frames as f32);
            let mut pose = standing;
            let pelvis = pelvis_start.lerp(seat_local, s);
            let shift = pelvis - pelvis_start;
            move_all_but_legs(&mut pose, shift);
            let lean = 0.5 * (std::f32::consts::PI * s).sin();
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
                    forward_local + Vec3::Z * 0.2,
                );
                pose[knee as usize] = k;
            }
            place(&pose, feet, yaw)
        })
        .collect()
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
        let (e, w) = two_bone_ik(s, target - direction * HAND_CENTER_BEYOND_WRIST, a, b, pole);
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

/// A 12 × 10 m room with `statics` fixed boxes on a grid (leaving a 3 m wide aisle along
/// y = 0 free for walking) and `dynamics` light boxes resting on the first of them: the
/// benchmark scene.
pub fn cluttered_room(statics: usize, dynamics: usize) -> Scene {
    let mut scene = empty_room(12.0, 10.0);
    let columns = 10;
    for i in 0..statics {
        let (col, row) = (i % columns, i / columns);
        // Rows alternate on both sides of the aisle.
        let side = if row % 2 == 0 { 1.0 } else { -1.0 };
        let y = side * (1.8 + (row / 2) as f32 * 1.1);
        let x = -5.0 + col as f32 * 1.1;
        let size = [0.6, 0.5, 0.4 + 0.05 * (i % 7) as f32];
        scene.objects.push(box_object(
            i as u32,
            &format!("crate{i}"),
            [x, y, 0.0],
            0.1 * (i % 5) as f32,
            size,
            false,
        ));
    }
    for k in 0..dynamics {
        let support = scene.objects[k % statics.max(1)].clone();
        let top = support.size[2];
        let p = support.placement.position;
        scene.objects.push(box_object(
            (statics + k) as u32,
            &format!("book{k}"),
            [p[0], p[1], top],
            0.0,
            [0.2, 0.15, 0.05],
            true,
        ));
    }
    scene
}
