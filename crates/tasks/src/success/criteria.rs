//! The paper's per-frame success criteria for each interaction type (section 4.1).

use super::state::FrameState;
use crate::geometry::{angle, box_distance, cross, parts_distance, sub, Pose};
use crate::model::{Hand, InteractionType};
use bibo_core::scene::{BoxPart, SceneObject};
use bibo_core::skeleton::{contact_point, Joint};
use std::f32::consts::{FRAC_PI_4, FRAC_PI_6};

/// Thresholds of the criteria; the defaults are the paper's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criteria {
    /// Reach: pelvis within this horizontal distance of the target's footprint, m.
    pub reach_distance: f32,
    /// Watch: largest angle between the facing and the direction to the target, rad.
    pub watch_angle: f32,
    /// Sit, sleep, touch: joints within this distance of the target area, m.
    pub near: f32,
    /// Sit, sleep: largest angular error of the torso and of the force direction, rad.
    pub pose_angle: f32,
    /// Lift: lowest point of the object above this height, m.
    pub lift_height: f32,
    /// Smallest force that counts as "subject to force", N.
    pub min_force: f32,
    /// Frames a criterion must hold without a break.
    pub hold_frames: u32,
}

impl Default for Criteria {
    fn default() -> Self {
        Self {
            reach_distance: 0.5,
            watch_angle: FRAC_PI_6,
            near: 0.1,
            pose_angle: FRAC_PI_4,
            lift_height: 0.25,
            min_force: 1.0,
            hold_frames: 30,
        }
    }
}

const UP: [f32; 3] = [0.0, 0.0, 1.0];
const HIPS: [Joint; 3] = [Joint::Pelvis, Joint::LeftHip, Joint::RightHip];
const SLEEP_JOINTS: [Joint; 12] = [
    Joint::LeftKnee,
    Joint::RightKnee,
    Joint::LeftAnkle,
    Joint::RightAnkle,
    Joint::LeftElbow,
    Joint::RightElbow,
    Joint::LeftWrist,
    Joint::RightWrist,
    Joint::Pelvis,
    Joint::Spine1,
    Joint::Spine2,
    Joint::Spine3,
];

fn joint(f: &FrameState, j: Joint) -> [f32; 3] {
    f.joints[j as usize]
}

fn flat(v: [f32; 3]) -> [f32; 3] {
    [v[0], v[1], 0.0]
}

/// Vector from the body's right side to its left, from hips and shoulders.
fn across(f: &FrameState) -> [f32; 3] {
    let hips = sub(joint(f, Joint::LeftHip), joint(f, Joint::RightHip));
    let shoulders = sub(
        joint(f, Joint::LeftShoulder),
        joint(f, Joint::RightShoulder),
    );
    [
        hips[0] + shoulders[0],
        hips[1] + shoulders[1],
        hips[2] + shoulders[2],
    ]
}

/// The horizontal direction the body faces.
pub fn facing(f: &FrameState) -> [f32; 3] {
    flat(cross(across(f), UP))
}

/// The normal of the torso's front (chest direction); points up for a person lying on the back.
pub fn torso_front(f: &FrameState) -> [f32; 3] {
    cross(
        across(f),
        sub(joint(f, Joint::Neck), joint(f, Joint::Pelvis)),
    )
}

/// Where the target stands in this frame.
fn pose_of(o: &SceneObject, f: &FrameState) -> Pose {
    f.object(&o.name)
        .map(|s| Pose {
            position: s.position,
            orientation: s.orientation,
        })
        .unwrap_or_else(|| Pose::of_placement(o))
}

/// The parts to sit or lie on: the seat or mattress (and pillows) where the object has them,
/// the whole object otherwise.
fn support_parts(o: &SceneObject, lying: bool) -> Vec<&BoxPart> {
    let named: Vec<&BoxPart> = o
        .parts
        .iter()
        .filter(|p| {
            p.name == "seat" || p.name == "mattress" || (lying && p.name.contains("pillow"))
        })
        .collect();
    if named.is_empty() {
        o.parts.iter().collect()
    } else {
        named
    }
}

/// Sum of the forces `target` exerts on the given bodies, and how many contacts gave it.
fn force_on(f: &FrameState, target: &SceneObject, bodies: Option<&[Joint]>) -> ([f32; 3], usize) {
    let mut sum = [0.0f32; 3];
    let mut n = 0;
    for c in &f.contacts {
        let on_body = bodies.is_none_or(|b| b.iter().any(|&j| j as usize == c.body));
        if on_body && c.object.as_deref() == Some(target.name.as_str()) {
            sum = crate::geometry::add(sum, c.force);
            n += 1;
        }
    }
    (sum, n)
}

fn norm(v: [f32; 3]) -> f32 {
    crate::geometry::norm(v)
}

/// How a measured value must compare with its limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// `value <= limit`.
    AtMost,
    /// `value < limit`.
    Below,
    /// `value >= limit`.
    AtLeast,
    /// `value > limit`.
    Above,
}

/// One measured condition of a criterion in one frame, e.g. "hips to the seat 0.14 m, at most
/// 0.10 m": what a failed episode reports as unmet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// What was measured.
    pub what: &'static str,
    /// The measurement.
    pub value: f32,
    /// The criterion's limit.
    pub limit: f32,
    /// How the value must compare with the limit.
    pub bound: Bound,
    /// Unit of value and limit: "m", "N" or "°" (values in radians are shown in degrees).
    pub unit: &'static str,
}

impl Check {
    fn new(what: &'static str, value: f32, bound: Bound, limit: f32, unit: &'static str) -> Self {
        Self {
            what,
            value,
            limit,
            bound,
            unit,
        }
    }

    fn angle(what: &'static str, value: f32, limit: f32) -> Self {
        Self::new(what, value, Bound::Below, limit, "°")
    }

    /// Whether the measurement meets the limit.
    pub fn passes(&self) -> bool {
        match self.bound {
            Bound::AtMost => self.value <= self.limit,
            Bound::Below => self.value < self.limit,
            Bound::AtLeast => self.value >= self.limit,
            Bound::Above => self.value > self.limit,
        }
    }
}

impl std::fmt::Display for Check {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let shown = |v: f32| match self.unit {
            "°" => format!("{:.0}°", v.to_degrees()),
            "N" => format!("{v:.0} N"),
            unit => format!("{v:.2} {unit}"),
        };
        let bound = match self.bound {
            Bound::AtMost => "at most",
            Bound::Below => "under",
            Bound::AtLeast => "at least",
            Bound::Above => "over",
        };
        write!(
            f,
            "{} {} ({bound} {})",
            self.what,
            shown(self.value),
            shown(self.limit)
        )
    }
}

/// Whether `kind` with `target` holds in frame `f`.
pub fn holds(
    kind: InteractionType,
    hand: Option<Hand>,
    target: &SceneObject,
    f: &FrameState,
    c: &Criteria,
) -> bool {
    checks(kind, hand, target, f, c).iter().all(Check::passes)
}

/// The measured conditions of `kind` with `target` in frame `f`; the criterion holds when
/// every one passes.
pub fn checks(
    kind: InteractionType,
    hand: Option<Hand>,
    target: &SceneObject,
    f: &FrameState,
    c: &Criteria,
) -> Vec<Check> {
    let pose = pose_of(target, f);
    match kind {
        InteractionType::Reach => reach(target, &pose, f, c),
        InteractionType::Watch => watch(target, &pose, f, c),
        InteractionType::Sit => sit(target, &pose, f, c),
        InteractionType::Sleep => sleep(target, &pose, f, c),
        InteractionType::Touch => touch(hand, target, &pose, f, c),
        InteractionType::Lift => lift(target, &pose, c),
    }
}

/// The pelvis is within reach distance of the target's footprint, horizontally.
fn reach(o: &SceneObject, pose: &Pose, f: &FrameState, c: &Criteria) -> Vec<Check> {
    let p = pose.to_local(joint(f, Joint::Pelvis));
    let distance = box_distance(
        [p[0], p[1], 0.0],
        [0.0, 0.0, 0.0],
        [o.size[0], o.size[1], 0.0],
    );
    vec![Check::new(
        "pelvis to the footprint",
        distance,
        Bound::AtMost,
        c.reach_distance,
        "m",
    )]
}

/// The pelvis is in front of the target's front face and the body faces the target.
fn watch(o: &SceneObject, pose: &Pose, f: &FrameState, c: &Criteria) -> Vec<Check> {
    let pelvis = joint(f, Joint::Pelvis);
    let centre = pose.to_world([0.0, 0.0, o.size[2] / 2.0]);
    vec![
        Check::new(
            "pelvis ahead of the front face",
            pose.to_local(pelvis)[0] - o.size[0] / 2.0,
            Bound::Above,
            0.0,
            "m",
        ),
        Check::angle(
            "facing to the target",
            angle(facing(f), flat(sub(centre, pelvis))),
            c.watch_angle,
        ),
    ]
}

/// Hips on the seat, pushed up by it, torso facing the seat's front.
///
/// "Hips" are the two hip joints, as the paper says, not the pelvis root: a seated body's
/// pelvis joint rests about 0.16 m above a rigid seat (it sits 0.09 m above the hip joints
/// in the HumanML3D skeleton), while its hip joints rest well within 0.1 m of it.
fn sit(o: &SceneObject, pose: &Pose, f: &FrameState, c: &Criteria) -> Vec<Check> {
    let seat = support_parts(o, false);
    let hips = [Joint::LeftHip, Joint::RightHip]
        .iter()
        .map(|&j| parts_distance(joint(f, j), pose, &seat))
        .fold(0.0, f32::max);
    let (force, _) = force_on(f, o, Some(&HIPS));
    vec![
        Check::new("farther hip to the seat", hips, Bound::AtMost, c.near, "m"),
        Check::new(
            "force on the hips",
            norm(force),
            Bound::AtLeast,
            c.min_force,
            "N",
        ),
        Check::angle("hip force to up", angle(force, UP), c.pose_angle),
        Check::angle(
            "torso to the seat's front",
            angle(flat(torso_front(f)), flat(pose.rotate([1.0, 0.0, 0.0]))),
            c.pose_angle,
        ),
    ]
}

/// Legs, arms and torso on the bed, mean force up, torso facing up.
fn sleep(o: &SceneObject, pose: &Pose, f: &FrameState, c: &Criteria) -> Vec<Check> {
    let area = support_parts(o, true);
    let farthest = SLEEP_JOINTS
        .iter()
        .map(|&j| parts_distance(joint(f, j), pose, &area))
        .fold(0.0, f32::max);
    let (sum, n) = force_on(f, o, None);
    let mean = sum.map(|v| v / n.max(1) as f32);
    vec![
        Check::new(
            "farthest body joint to the bed",
            farthest,
            Bound::AtMost,
            c.near,
            "m",
        ),
        Check::new(
            "force on the body",
            norm(sum),
            Bound::AtLeast,
            c.min_force,
            "N",
        ),
        Check::angle("mean force to up", angle(mean, UP), c.pose_angle),
        Check::angle("torso front to up", angle(torso_front(f), UP), c.pose_angle),
    ]
}

/// The right hand (either if unspecified) is near the target and under force from it; with
/// either hand, the checks of the hand that meets the criterion, else of the nearer one.
/// "The hand" is its centre past the wrist (`bibo_core::skeleton::contact_point`): a hand
/// whose fingertips rest on a surface has its wrist 0.16 m off it.
fn touch(
    hand: Option<Hand>,
    o: &SceneObject,
    pose: &Pose,
    f: &FrameState,
    c: &Criteria,
) -> Vec<Check> {
    let hands: &[Joint] = match hand {
        Some(Hand::Left) => &[Joint::LeftWrist],
        Some(Hand::Right) => &[Joint::RightWrist],
        None => &[Joint::LeftWrist, Joint::RightWrist],
    };
    let parts: Vec<&BoxPart> = o.parts.iter().collect();
    let per_hand = hands.iter().map(|&h| {
        let (force, _) = force_on(f, o, Some(&[h]));
        vec![
            Check::new(
                "hand to the target",
                parts_distance(contact_point(&f.joints, h), pose, &parts),
                Bound::AtMost,
                c.near,
                "m",
            ),
            Check::new(
                "force on the hand",
                norm(force),
                Bound::AtLeast,
                c.min_force,
                "N",
            ),
        ]
    });
    per_hand
        .min_by(|a, b| {
            let key = |cs: &[Check]| (!cs.iter().all(Check::passes), cs[0].value);
            key(a)
                .partial_cmp(&key(b))
                .unwrap_or(std::cmp::Ordering::Equal)
        })
        .unwrap_or_default()
}

/// The lowest corner of the target's bounding box is above the lift height.
fn lift(o: &SceneObject, pose: &Pose, c: &Criteria) -> Vec<Check> {
    let [sx, sy, sz] = o.size;
    let lowest = (0..8)
        .map(|i| {
            let corner = [
                if i & 1 == 0 { -sx / 2.0 } else { sx / 2.0 },
                if i & 2 == 0 { -sy / 2.0 } else { sy / 2.0 },
                if i & 4 == 0 { 0.0 } else { sz },
            ];
            pose.to_world(corner)[2]
        })
        .fold(f32::INFINITY, f32::min);
    vec![Check::new(
        "object's lowest point",
        lowest,
        Bound::Above,
        c.lift_height,
        "m",
    )]
}
