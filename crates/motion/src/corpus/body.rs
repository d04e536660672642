//! A body with sampled proportions on the 22-joint skeleton, and the pose solver that turns
//! a [`PoseSpec`] (pelvis, trunk angles, hand and foot targets) into joint positions.

use bibo_core::skeleton::{Joint, NUM_JOINTS};

use super::ik::two_bone;
use super::rng::Rng;
use crate::features::Pose;
use crate::quat::{add, axis_angle, normalize, qmul, qrot, sub, yaw_quat, Quat, V3};

const X: V3 = [1.0, 0.0, 0.0];
const Y: V3 = [0.0, 1.0, 0.0];
const Z: V3 = [0.0, 0.0, 1.0];

/// Segment lengths and widths of one body (metres).
#[derive(Debug, Clone)]
pub struct Body {
    /// Half the distance between the hip joints.
    pub hip_half_width: f64,
    /// Drop from the pelvis joint to the hip joints.
    pub hip_drop: f64,
    /// Hip to knee.
    pub thigh: f64,
    /// Knee to ankle.
    pub shin: f64,
    /// Ankle height above the floor when the foot is flat.
    pub ankle_height: f64,
    /// Horizontal ankle-to-toe length.
    pub foot_length: f64,
    /// Pelvis → spine1, spine1 → spine2, spine2 → spine3, spine3 → neck.
    pub spine: [f64; 4],
    /// Neck to head.
    pub head: f64,
    /// Lateral and vertical offset of the collars from spine3.
    pub collar: [f64; 2],
    /// Lateral and vertical offset of the shoulders from spine3.
    pub shoulder: [f64; 2],
    /// Shoulder to elbow.
    pub upper_arm: f64,
    /// Elbow to wrist.
    pub forearm: f64,
}

impl Body {
    /// A body of standing height about 1.5–1.95 m with per-segment variation.
    pub fn sample(rng: &mut Rng) -> Body {
        let s = rng.range(0.88, 1.15);
        let mut v = |base: f64, sd: f64| {
            base * s * rng.normal(1.0, sd).clamp(1.0 - 2.5 * sd, 1.0 + 2.5 * sd)
        };
        Body {
            hip_half_width: v(0.09, 0.08),
            hip_drop: v(0.08, 0.05),
            thigh: v(0.40, 0.04),
            shin: v(0.41, 0.04),
            ankle_height: v(0.08, 0.05),
            foot_length: v(0.13, 0.05),
            spine: [v(0.11, 0.05), v(0.13, 0.05), v(0.055, 0.05), v(0.21, 0.05)],
            head: v(0.10, 0.05),
            collar: [v(0.075, 0.06), v(0.12, 0.05)],
            shoulder: [v(0.17, 0.06), v(0.135, 0.05)],
            upper_arm: v(0.27, 0.04),
            forearm: v(0.25, 0.04),
        }
    }

    /// Leg length hip to ankle.
    pub fn leg(&self) -> f64 {
        self.thigh + self.shin
    }

    /// Arm length shoulder to wrist.
    pub fn arm(&self) -> f64 {
        self.upper_arm + self.forearm
    }

    /// Pelvis height when standing relaxed (knees slightly bent).
    pub fn standing_pelvis_height(&self) -> f64 {
        self.ankle_height + self.hip_drop + 0.985 * self.leg()
    }
}

/// What the pose solver needs for one frame (HumanML3D frame: Y up; yaw 0 faces +Z).
#[derive(Debug, Clone, Copy)]
pub struct PoseSpec {
    /// Pelvis joint position.
    pub pelvis: V3,
    /// Heading of the pelvis (radians about +Y).
    pub yaw: f64,
    /// Forward tilt of the whole pelvis (radians; negative leans back, −π/2 lies supine).
    pub pelvis_pitch: f64,
    /// Extra forward bend of the spine, spread over its joints.
    pub trunk_pitch: f64,
    /// Sideways bend of the spine towards the left (+) or right (−).
    pub trunk_roll: f64,
    /// Twist of the chest relative to the pelvis (radians about the spine).
    pub trunk_twist: f64,
    /// Forward nod of the head.
    pub head_pitch: f64,
    /// Ankle targets, left then right.
    pub ankles: [V3; 2],
    /// Foot headings (radians about +Y), left then right.
    pub foot_yaw: [f64; 2],
    /// Foot pitch (positive points the toes down), left then right.
    pub foot_pitch: [f64; 2],
    /// Wrist targets, left then right.
    pub wrists: [V3; 2],
}

impl PoseSpec {
    /// The pelvis orientation.
    pub fn pelvis_rotation(&self) -> Quat {
        qmul(yaw_quat(self.yaw), axis_angle(X, self.pelvis_pitch))
    }

    /// The orientation of spine segment `k` of 4 (fraction `k/4` of the trunk bend).
    fn spine_rotation(&self, k: f64) -> Quat {
        let f = k / 4.0;
        let bend = qmul(
            axis_angle(Y, self.trunk_twist * f),
            qmul(
                axis_angle(X, self.trunk_pitch * f),
                axis_angle(Z, -self.trunk_roll * f),
            ),
        );
        qmul(self.pelvis_rotation(), bend)
    }

    /// The chest (spine3) orientation, in which shoulders and arm targets are placed.
    pub fn chest_rotation(&self) -> Quat {
        self.spine_rotation(3.0)
    }
}

/// Shoulder positions of `spec` on `body` (left, right): for building arm targets.
pub fn shoulders(body: &Body, spec: &PoseSpec) -> [V3; 2] {
    let spine3 = spine_points(body, spec)[2];
    let chest = spec.chest_rotation();
    [
        add(
            spine3,
            qrot(chest, [body.shoulder[0], body.shoulder[1], 0.0]),
        ),
        add(
            spine3,
            qrot(chest, [-body.shoulder[0], body.shoulder[1], 0.0]),
        ),
    ]
}

/// Hip positions of `spec` on `body` (left, right).
pub fn hips(body: &Body, spec: &PoseSpec) -> [V3; 2] {
    let r = spec.pelvis_rotation();
    [
        add(
            spec.pelvis,
            qrot(r, [body.hip_half_width, -body.hip_drop, 0.0]),
        ),
        add(
            spec.pelvis,
            qrot(r, [-body.hip_half_width, -body.hip_drop, 0.0]),
        ),
    ]
}

/// spine1, spine2, spine3, neck.
fn spine_points(body: &Body, spec: &PoseSpec) -> [V3; 4] {
    let mut p = spec.pelvis;
    let mut out = [[0.0; 3]; 4];
    // Small forward offsets give the spine its natural S shape.
    let forward = [-0.01, 0.0, 0.015, -0.01];
    for k in 0..4 {
        let r = spec.spine_rotation(k as f64 + 1.0);
        p = add(p, qrot(r, [0.0, body.spine[k], forward[k]]));
        out[k] = p;
    }
    out
}

/// Solves the full pose: FK for pelvis, spine and head, two-bone IK for legs and arms.
pub fn solve(body: &Body, spec: &PoseSpec) -> Pose {
    let mut p = [[0.0f64; 3]; NUM_JOINTS];
    p[Joint::Pelvis as usize] = spec.pelvis;
    let pelvis_rot = spec.pelvis_rotation();
    let [l_hip, r_hip] = hips(body, spec);
    p[Joint::LeftHip as usize] = l_hip;
    p[Joint::RightHip as usize] = r_hip;
    let spine = spine_points(body, spec);
    p[Joint::Spine1 as usize] = spine[0];
    p[Joint::Spine2 as usize] = spine[1];
    p[Joint::Spine3 as usize] = spine[2];
    p[Joint::Neck as usize] = spine[3];
    let neck_rot = qmul(spec.spine_rotation(4.0), axis_angle(X, spec.head_pitch));
    p[Joint::Head as usize] = add(spine[3], qrot(neck_rot, [0.0, body.head, 0.03]));
    let chest = spec.chest_rotation();
    for (side, sign) in [(0usize, 1.0f64), (1, -1.0)] {
        let collar = add(
            spine[2],
            qrot(chest, [sign * body.collar[0], body.collar[1], 0.0]),
        );
        let shoulder = add(
            spine[2],
            qrot(chest, [sign * body.shoulder[0], body.shoulder[1], 0.0]),
        );
        // Elbows bend backwards and a little outwards.
        let elbow_pole = qrot(chest, [sign * 0.4, -0.2, -1.0]);
        let (elbow, wrist) = two_bone(
            shoulder,
            spec.wrists[side],
            body.upper_arm,
            body.forearm,
            elbow_pole,
        );
        let hip = [l_hip, r_hip][side];
        // Knees point where the foot points, tilted with the pelvis.
        let knee_pole = add(qrot(yaw_quat(spec.foot_yaw[side]), Z), qrot(pelvis_rot, Z));
        let (knee, ankle) = two_bone(
            hip,
            spec.ankles[side],
            body.thigh,
            body.shin,
            normalize(knee_pole),
        );
        let foot_rot = qmul(
            yaw_quat(spec.foot_yaw[side]),
            axis_angle(X, spec.foot_pitch[side]),
        );
        let toe = add(
            ankle,
            qrot(
                foot_rot,
                [0.0, -(body.ankle_height - 0.02), body.foot_length],
            ),
        );
        let (c, s, e, w, k, a, f) = if side == 0 {
            (
                Joint::LeftCollar,
                Joint::LeftShoulder,
                Joint::LeftElbow,
                Joint::LeftWrist,
                Joint::LeftKnee,
                Joint::LeftAnkle,
                Joint::LeftFoot,
            )
        } else {
            (
                Joint::RightCollar,
                Joint::RightShoulder,
                Joint::RightElbow,
                Joint::RightWrist,
                Joint::RightKnee,
                Joint::RightAnkle,
                Joint::RightFoot,
            )
        };
        p[c as usize] = collar;
        p[s as usize] = shoulder;
        p[e as usize] = elbow;
        p[w as usize] = wrist;
        p[k as usize] = knee;
        p[a as usize] = ankle;
        p[f as usize] = toe;
    }
    p.map(|v| v.map(|c| c as f32))
}

/// The unit vector `v` (body frame: x left, y up, z forward) in the world, for heading `yaw`.
pub fn body_to_world(yaw: f64, v: V3) -> V3 {
    qrot(yaw_quat(yaw), v)
}

/// `p` expressed in the body frame at `origin` with heading `yaw`.
pub fn world_to_body(origin: V3, yaw: f64, p: V3) -> V3 {
    qrot(yaw_quat(-yaw), sub(p, origin))
}
