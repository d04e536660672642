//! The physics humanoid's layout on the HumanML3D skeleton: the rest pose, the 17 rigid
//! links (one per joint that moves a bone; toes, head top and wrists ride on their parent
//! link) and each link's collision shapes and mass (about 70 kg in all).
//!
//! Every link's frame has its origin at its joint and is aligned with the world axes in
//! the rest pose (a T-pose facing +X, left +Y, Z up), so a link's world rotation maps rest
//! offsets to posed offsets and joint rotations are plain relative rotations.

use bibo_core::skeleton::{Joint, HAND_BEYOND_WRIST, NUM_JOINTS};

/// Number of rigid links in the humanoid.
pub const NUM_LINKS: usize = 17;

/// One rigid link of the humanoid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkSpec {
    /// Name used in feedback, e.g. `left_thigh`.
    pub name: &'static str,
    /// The joint at the link's origin.
    pub joint: Joint,
    /// The parent link's index; `None` for the pelvis (the multibody root).
    pub parent: Option<usize>,
    /// The collision shapes on this link.
    pub shapes: &'static [ShapeSpec],
}

/// A collision shape on a link, in the link frame at rest (world-aligned).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeSpec {
    /// Body-part name reported with contacts, e.g. `left_hand`.
    pub part: &'static str,
    /// The geometry.
    pub geometry: Geometry,
    /// Mass in kilograms.
    pub mass: f32,
}

/// Collision geometry relative to the link origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Geometry {
    /// A capsule between two points with a radius.
    Capsule {
        /// First end.
        a: [f32; 3],
        /// Second end.
        b: [f32; 3],
        /// Radius.
        radius: f32,
    },
    /// A box with a centre and half extents.
    Cuboid {
        /// Centre.
        center: [f32; 3],
        /// Half extents.
        half: [f32; 3],
    },
}

/// Rest offset of each joint from its parent joint (world frame, metres, T-pose).
const REST_OFFSETS: [[f32; 3]; NUM_JOINTS] = [
    [0.0, 0.0, 0.0],     // pelvis
    [0.0, 0.07, -0.09],  // left_hip
    [0.0, -0.07, -0.09], // right_hip
    [-0.01, 0.0, 0.11],  // spine1
    [0.0, 0.01, -0.38],  // left_knee
    [0.0, -0.01, -0.38], // right_knee
    [0.01, 0.0, 0.135],  // spine2
    [-0.02, 0.0, -0.40], // left_ankle
    [-0.02, 0.0, -0.40], // right_ankle
    [0.0, 0.0, 0.055],   // spine3
    [0.13, 0.0, -0.06],  // left_foot (toe)
    [0.13, 0.0, -0.06],  // right_foot (toe)
    [-0.01, 0.0, 0.21],  // neck
    [0.0, 0.08, 0.12],   // left_collar
    [0.0, -0.08, 0.12],  // right_collar
    [0.05, 0.0, 0.09],   // head
    [0.0, 0.11, 0.03],   // left_shoulder
    [0.0, -0.11, 0.03],  // right_shoulder
    [0.0, 0.26, 0.0],    // left_elbow
    [0.0, -0.26, 0.0],   // right_elbow
    [0.0, 0.25, 0.0],    // left_wrist
    [0.0, -0.25, 0.0],   // right_wrist
];

/// Height of the ankle joints above the sole of the foot box.
pub const ANKLE_HEIGHT: f32 = 0.09;

/// Half the hand box's length along the forearm, metres.
pub const HAND_HALF_LENGTH: f32 = 0.08;

/// Pelvis height above the floor when standing straight in the rest pose.
pub fn standing_pelvis_height() -> f32 {
    -rest_position(Joint::LeftAnkle)[2] + ANKLE_HEIGHT
}

/// A joint's rest position relative to the pelvis (world axes, T-pose).
pub fn rest_position(joint: Joint) -> [f32; 3] {
    let mut p = [0.0; 3];
    let mut j = Some(joint);
    while let Some(k) = j {
        let o = REST_OFFSETS[k as usize];
        p = [p[0] + o[0], p[1] + o[1], p[2] + o[2]];
        j = k.parent();
    }
    p
}

/// A joint's rest offset relative to another joint (its link's origin).
pub fn rest_offset(joint: Joint, from: Joint) -> [f32; 3] {
    let (a, b) = (rest_position(joint), rest_position(from));
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

const fn cap(part: &'static str, a: [f32; 3], b: [f32; 3], radius: f32, mass: f32) -> ShapeSpec {
    ShapeSpec {
        part,
        geometry: Geometry::Capsule { a, b, radius },
        mass,
    }
}

const fn cuboid(part: &'static str, center: [f32; 3], half: [f32; 3], mass: f32) -> ShapeSpec {
    ShapeSpec {
        part,
        geometry: Geometry::Cuboid { center, half },
        mass,
    }
}

// Shapes are written in each link's frame (origin at its joint); bone ends follow REST_OFFSETS.
// The trunk's capsules sit 2-5.5 cm in front of their joints: a person's spine runs near
// the back, not through the middle of the trunk. Centred on the joints, the back lay
// 0.10-0.11 m behind the spine, and a body lying on a mattress held its spine joints just
// over the sleep criterion's 0.1 m (`a_scripted_lie_down_on_a_generated_bed_satisfies_sleep_...`).
const PELVIS: &[ShapeSpec] = &[cap(
    "pelvis",
    [0.02, 0.075, -0.06],
    [0.02, -0.075, -0.06],
    0.10,
    10.0,
)];
const LEFT_THIGH: &[ShapeSpec] = &[cap(
    "left_thigh",
    [0.0, 0.0, -0.05],
    [0.0, 0.01, -0.33],
    0.07,
    8.5,
)];
const RIGHT_THIGH: &[ShapeSpec] = &[cap(
    "right_thigh",
    [0.0, 0.0, -0.05],
    [0.0, -0.01, -0.33],
    0.07,
    8.5,
)];
const LEFT_SHIN: &[ShapeSpec] = &[cap(
    "left_shin",
    [0.0, 0.0, -0.05],
    [-0.02, 0.0, -0.34],
    0.05,
    3.8,
)];
const RIGHT_SHIN: &[ShapeSpec] = &[cap(
    "right_shin",
    [0.0, 0.0, -0.05],
    [-0.02, 0.0, -0.34],
    0.05,
    3.8,
)];
const LEFT_FOOT: &[ShapeSpec] = &[cuboid(
    "left_foot",
    [0.05, 0.0, -0.06],
    [0.11, 0.045, 0.03],
    1.2,
)];
const RIGHT_FOOT: &[ShapeSpec] = &[cuboid(
    "right_foot",
    [0.05, 0.0, -0.06],
    [0.11, 0.045, 0.03],
    1.2,
)];
const SPINE1: &[ShapeSpec] = &[cap(
    "abdomen",
    [0.03, 0.05, 0.07],
    [0.03, -0.05, 0.07],
    0.10,
    5.0,
)];
const SPINE2: &[ShapeSpec] = &[cap(
    "lower_chest",
    [0.05, 0.06, 0.04],
    [0.05, -0.06, 0.04],
    0.10,
    5.0,
)];
const CHEST: &[ShapeSpec] = &[cap(
    "chest",
    [0.055, 0.07, 0.10],
    [0.055, -0.07, 0.10],
    0.11,
    9.0,
)];
const HEAD: &[ShapeSpec] = &[
    cap("neck", [0.0, 0.0, 0.0], [0.02, 0.0, 0.06], 0.05, 1.0),
    cap("head", [0.04, 0.0, 0.09], [0.04, 0.0, 0.14], 0.095, 4.0),
];
const LEFT_COLLAR: &[ShapeSpec] = &[cap(
    "left_collar",
    [0.0, 0.02, 0.0],
    [0.0, 0.09, 0.02],
    0.05,
    1.0,
)];
const RIGHT_COLLAR: &[ShapeSpec] = &[cap(
    "right_collar",
    [0.0, -0.02, 0.0],
    [0.0, -0.09, 0.02],
    0.05,
    1.0,
)];
const LEFT_UPPER_ARM: &[ShapeSpec] = &[cap(
    "left_upper_arm",
    [0.0, 0.03, 0.0],
    [0.0, 0.23, 0.0],
    0.045,
    2.0,
)];
const RIGHT_UPPER_ARM: &[ShapeSpec] = &[cap(
    "right_upper_arm",
    [0.0, -0.03, 0.0],
    [0.0, -0.23, 0.0],
    0.045,
    2.0,
)];
const LEFT_FOREARM: &[ShapeSpec] = &[
    cap(
        "left_forearm",
        [0.0, 0.03, 0.0],
        [0.0, 0.22, 0.0],
        0.04,
        1.2,
    ),
    cuboid(
        "left_hand",
        [0.0, 0.25 + HAND_BEYOND_WRIST, 0.0],
        [0.045, HAND_HALF_LENGTH, 0.02],
        0.5,
    ),
];
const RIGHT_FOREARM: &[ShapeSpec] = &[
    cap(
        "right_forearm",
        [0.0, -0.03, 0.0],
        [0.0, -0.22, 0.0],
        0.04,
        1.2,
    ),
    cuboid(
        "right_hand",
        [0.0, -0.25 - HAND_BEYOND_WRIST, 0.0],
        [0.045, HAND_HALF_LENGTH, 0.02],
        0.5,
    ),
];

/// The links in multibody order (every parent before its children).
pub const LINKS: [LinkSpec; NUM_LINKS] = [
    LinkSpec {
        name: "pelvis",
        joint: Joint::Pelvis,
        parent: None,
        shapes: PELVIS,
    },
    LinkSpec {
        name: "left_thigh",
        joint: Joint::LeftHip,
        parent: Some(0),
        shapes: LEFT_THIGH,
    },
    LinkSpec {
        name: "right_thigh",
        joint: Joint::RightHip,
        parent: Some(0),
        shapes: RIGHT_THIGH,
    },
    LinkSpec {
        name: "abdomen",
        joint: Joint::Spine1,
        parent: Some(0),
        shapes: SPINE1,
    },
    LinkSpec {
        name: "left_shin",
        joint: Joint::LeftKnee,
        parent: Some(1),
        shapes: LEFT_SHIN,
    },
    LinkSpec {
        name: "right_shin",
        joint: Joint::RightKnee,
        parent: Some(2),
        shapes: RIGHT_SHIN,
    },
    LinkSpec {
        name: "lower_chest",
        joint: Joint::Spine2,
        parent: Some(3),
        shapes: SPINE2,
    },
    LinkSpec {
        name: "left_foot",
        joint: Joint::LeftAnkle,
        parent: Some(4),
        shapes: LEFT_FOOT,
    },
    LinkSpec {
        name: "right_foot",
        joint: Joint::RightAnkle,
        parent: Some(5),
        shapes: RIGHT_FOOT,
    },
    LinkSpec {
        name: "chest",
        joint: Joint::Spine3,
        parent: Some(6),
        shapes: CHEST,
    },
    LinkSpec {
        name: "head",
        joint: Joint::Neck,
        parent: Some(9),
        shapes: HEAD,
    },
    LinkSpec {
        name: "left_collar",
        joint: Joint::LeftCollar,
        parent: Some(9),
        shapes: LEFT_COLLAR,
    },
    LinkSpec {
        name: "right_collar",
        joint: Joint::RightCollar,
        parent: Some(9),
        shapes: RIGHT_COLLAR,
    },
    LinkSpec {
        name: "left_upper_arm",
        joint: Joint::LeftShoulder,
        parent: Some(11),
        shapes: LEFT_UPPER_ARM,
    },
    LinkSpec {
        name: "right_upper_arm",
        joint: Joint::RightShoulder,
        parent: Some(12),
        shapes: RIGHT_UPPER_ARM,
    },
    LinkSpec {
        name: "left_forearm",
        joint: Joint::LeftElbow,
        parent: Some(13),
        shapes: LEFT_FOREARM,
    },
    LinkSpec {
        name: "right_forearm",
        joint: Joint::RightElbow,
        parent: Some(14),
        shapes: RIGHT_FOREARM,
    },
];

/// The link that carries each of the 22 joints (a joint without its own link rides on its
/// parent joint's link).
pub fn link_of_joint(joint: Joint) -> usize {
    let mut j = joint;
    loop {
        if let Some(i) = LINKS.iter().position(|l| l.joint == j) {
            return i;
        }
        j = j.parent().expect("the pelvis has a link");
    }
}

/// Total mass of the humanoid in kilograms.
pub fn total_mass() -> f32 {
    LINKS.iter().flat_map(|l| l.shapes).map(|s| s.mass).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_list_parents_first_and_match_the_skeleton_tree() {
        for (i, link) in LINKS.iter().enumerate() {
            match link.parent {
                None => assert_eq!(link.joint, Joint::Pelvis),
                Some(p) => {
                    assert!(p < i, "link {} listed before its parent", link.name);
                    let parent_joint = link.joint.parent().unwrap();
                    assert_eq!(link_of_joint(parent_joint), p, "link {}", link.name);
                }
            }
        }
    }

    #[test]
    fn humanoid_weighs_about_70_kg_and_stands_about_1_7_m() {
        assert!((total_mass() - 70.0).abs() < 2.0, "mass {}", total_mass());
        let head_top = rest_position(Joint::Head)[2] + standing_pelvis_height() + 0.1;
        assert!((1.6..1.85).contains(&head_top), "height {head_top}");
    }

    #[test]
    fn leaf_joints_ride_on_their_parent_link() {
        assert_eq!(LINKS[link_of_joint(Joint::LeftFoot)].name, "left_foot");
        assert_eq!(LINKS[link_of_joint(Joint::Head)].name, "head");
        assert_eq!(
            LINKS[link_of_joint(Joint::RightWrist)].name,
            "right_forearm"
        );
    }
}
