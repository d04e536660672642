//! The HumanML3D 22-joint skeleton and the frame conventions used across bibo.
//!
//! Motion data (HumanML3D features, the executor's output) lives in the HumanML3D frame:
//! Y up, the body facing +Z at rest. The simulator and the scene use a Z-up world
//! (ROS convention: X forward, Y left, Z up). [`hml_to_world`] and [`world_to_hml`] are the
//! one conversion between the two: HumanML3D (x, y, z) maps to world (z, x, y), so
//! HumanML3D's facing +Z becomes world +X and its up +Y becomes world +Z. The map is a
//! proper rotation (determinant +1), so handedness is preserved.

/// Number of joints in the HumanML3D skeleton.
pub const NUM_JOINTS: usize = 22;

/// Joint names in HumanML3D order.
pub const JOINT_NAMES: [&str; NUM_JOINTS] = [
    "pelvis",
    "left_hip",
    "right_hip",
    "spine1",
    "left_knee",
    "right_knee",
    "spine2",
    "left_ankle",
    "right_ankle",
    "spine3",
    "left_foot",
    "right_foot",
    "neck",
    "left_collar",
    "right_collar",
    "head",
    "left_shoulder",
    "right_shoulder",
    "left_elbow",
    "right_elbow",
    "left_wrist",
    "right_wrist",
];

/// Joint indices by name, so code reads `Joint::LeftWrist as usize` instead of `20`.
#[allow(missing_docs)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(usize)]
pub enum Joint {
    Pelvis = 0,
    LeftHip,
    RightHip,
    Spine1,
    LeftKnee,
    RightKnee,
    Spine2,
    LeftAnkle,
    RightAnkle,
    Spine3,
    LeftFoot,
    RightFoot,
    Neck,
    LeftCollar,
    RightCollar,
    Head,
    LeftShoulder,
    RightShoulder,
    LeftElbow,
    RightElbow,
    LeftWrist,
    RightWrist,
}

impl Joint {
    /// All joints in HumanML3D order.
    pub const ALL: [Joint; NUM_JOINTS] = [
        Joint::Pelvis,
        Joint::LeftHip,
        Joint::RightHip,
        Joint::Spine1,
        Joint::LeftKnee,
        Joint::RightKnee,
        Joint::Spine2,
        Joint::LeftAnkle,
        Joint::RightAnkle,
        Joint::Spine3,
        Joint::LeftFoot,
        Joint::RightFoot,
        Joint::Neck,
        Joint::LeftCollar,
        Joint::RightCollar,
        Joint::Head,
        Joint::LeftShoulder,
        Joint::RightShoulder,
        Joint::LeftElbow,
        Joint::RightElbow,
        Joint::LeftWrist,
        Joint::RightWrist,
    ];

    /// The joint's HumanML3D name.
    pub fn name(self) -> &'static str {
        JOINT_NAMES[self as usize]
    }

    /// Looks a joint up by its HumanML3D name.
    pub fn from_name(name: &str) -> Option<Joint> {
        JOINT_NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Joint::ALL[i])
    }

    /// The parent joint in the kinematic tree; `None` for the pelvis (the root).
    pub fn parent(self) -> Option<Joint> {
        PARENTS[self as usize].map(|p| Joint::ALL[p])
    }
}

/// HumanML3D's kinematic chain: right leg, left leg, spine to head, right arm, left arm.
pub const KINEMATIC_CHAIN: [&[usize]; 5] = [
    &[0, 2, 5, 8, 11],
    &[0, 1, 4, 7, 10],
    &[0, 3, 6, 9, 12, 15],
    &[9, 14, 17, 19, 21],
    &[9, 13, 16, 18, 20],
];

/// Parent index of each joint, derived from [`KINEMATIC_CHAIN`].
pub const PARENTS: [Option<usize>; NUM_JOINTS] = [
    None,
    Some(0),
    Some(0),
    Some(0),
    Some(1),
    Some(2),
    Some(3),
    Some(4),
    Some(5),
    Some(6),
    Some(7),
    Some(8),
    Some(9),
    Some(9),
    Some(9),
    Some(12),
    Some(13),
    Some(14),
    Some(16),
    Some(17),
    Some(18),
    Some(19),
];

/// The key joints that controls and interaction targets name.
pub const KEY_JOINTS: [Joint; 6] = [
    Joint::Pelvis,
    Joint::Head,
    Joint::LeftWrist,
    Joint::RightWrist,
    Joint::LeftFoot,
    Joint::RightFoot,
];

/// How far the hand's centre lies beyond the wrist along the forearm, metres. HumanML3D's
/// pose ends at the wrists, but a hand touches with the hand: the paper's touch ("the hand
/// within 0.1 m of the target") reads SMPL's hand joint, and the simulated hand box is
/// centred here.
pub const HAND_BEYOND_WRIST: f32 = 0.08;

/// Where `joint` of the pose `joints` touches things: for a wrist the hand's centre, on the
/// forearm continued past the wrist; for any other joint its own position.
pub fn contact_point(joints: &[[f32; 3]; NUM_JOINTS], joint: Joint) -> [f32; 3] {
    let at = joints[joint as usize];
    if !matches!(joint, Joint::LeftWrist | Joint::RightWrist) {
        return at;
    }
    let elbow = joints[joint.parent().expect("a wrist has an elbow") as usize];
    let forearm = [at[0] - elbow[0], at[1] - elbow[1], at[2] - elbow[2]];
    let length = forearm.iter().map(|c| c * c).sum::<f32>().sqrt();
    if length <= f32::EPSILON {
        return at;
    }
    let s = HAND_BEYOND_WRIST / length;
    [
        at[0] + forearm[0] * s,
        at[1] + forearm[1] * s,
        at[2] + forearm[2] * s,
    ]
}

/// Converts a point from the HumanML3D frame (Y up, facing +Z) to the Z-up world frame.
pub fn hml_to_world(p: [f32; 3]) -> [f32; 3] {
    [p[2], p[0], p[1]]
}

/// Converts a point from the Z-up world frame to the HumanML3D frame.
pub fn world_to_hml(p: [f32; 3]) -> [f32; 3] {
    [p[1], p[2], p[0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_hand_touches_past_its_wrist_and_other_joints_at_themselves() {
        let mut joints = [[0.0; 3]; NUM_JOINTS];
        joints[Joint::RightElbow as usize] = [0.0, -0.25, 1.2];
        joints[Joint::RightWrist as usize] = [0.25, -0.25, 1.2];
        joints[Joint::LeftKnee as usize] = [0.1, 0.1, 0.5];
        let hand = contact_point(&joints, Joint::RightWrist);
        assert!(
            (hand[0] - (0.25 + HAND_BEYOND_WRIST)).abs() < 1e-6,
            "{hand:?}"
        );
        assert_eq!([hand[1], hand[2]], [-0.25, 1.2]);
        assert_eq!(contact_point(&joints, Joint::LeftKnee), [0.1, 0.1, 0.5]);
        // A degenerate forearm (elbow on the wrist) leaves the wrist.
        assert_eq!(contact_point(&joints, Joint::LeftWrist), [0.0; 3]);
    }

    #[test]
    fn parents_agree_with_the_kinematic_chain() {
        for chain in KINEMATIC_CHAIN {
            for pair in chain.windows(2) {
                assert_eq!(PARENTS[pair[1]], Some(pair[0]), "joint {}", pair[1]);
            }
        }
        let listed: std::collections::BTreeSet<usize> = KINEMATIC_CHAIN
            .iter()
            .flat_map(|c| c.iter().copied())
            .collect();
        assert_eq!(listed.len(), NUM_JOINTS);
    }

    #[test]
    fn names_round_trip() {
        for j in Joint::ALL {
            assert_eq!(Joint::from_name(j.name()), Some(j));
        }
        assert_eq!(Joint::LeftWrist as usize, 20);
        assert_eq!(Joint::Head.parent(), Some(Joint::Neck));
    }

    #[test]
    fn frame_conversion_is_a_rotation_and_inverts() {
        let p = [0.1, 0.2, 0.3];
        assert_eq!(world_to_hml(hml_to_world(p)), p);
        // HumanML3D facing +Z is world +X; up +Y is world +Z.
        assert_eq!(hml_to_world([0.0, 0.0, 1.0]), [1.0, 0.0, 0.0]);
        assert_eq!(hml_to_world([0.0, 1.0, 0.0]), [0.0, 0.0, 1.0]);
        // HumanML3D +X (the body's left) is world +Y (left in ROS): right-handed both.
        assert_eq!(hml_to_world([1.0, 0.0, 0.0]), [0.0, 1.0, 0.0]);
    }
}
