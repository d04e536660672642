//! Synthetic body poses: the 22 joints of an adult-sized person standing, sitting or lying,
//! placed anywhere. For tests of the success criteria and for debugging consumers of
//! [`FrameState`](super::FrameState) without a simulator.

use bibo_core::skeleton::{Joint, NUM_JOINTS};

/// Joints of a standing body, pelvis at the origin, facing +X, left +Y.
fn standing_body() -> [[f32; 3]; NUM_JOINTS] {
    let mut j = [[0.0; 3]; NUM_JOINTS];
    let set = |j: &mut [[f32; 3]; NUM_JOINTS], k: Joint, p: [f32; 3]| j[k as usize] = p;
    for (side, s) in [(0usize, 1.0f32), (1, -1.0)] {
        let pick = |l: Joint, r: Joint| if side == 0 { l } else { r };
        set(
            &mut j,
            pick(Joint::LeftHip, Joint::RightHip),
            [0.0, 0.1 * s, -0.05],
        );
        set(
            &mut j,
            pick(Joint::LeftKnee, Joint::RightKnee),
            [0.0, 0.1 * s, -0.45],
        );
        set(
            &mut j,
            pick(Joint::LeftAnkle, Joint::RightAnkle),
            [0.0, 0.1 * s, -0.85],
        );
        set(
            &mut j,
            pick(Joint::LeftFoot, Joint::RightFoot),
            [0.12, 0.1 * s, -0.9],
        );
        set(
            &mut j,
            pick(Joint::LeftCollar, Joint::RightCollar),
            [0.0, 0.08 * s, 0.45],
        );
        set(
            &mut j,
            pick(Joint::LeftShoulder, Joint::RightShoulder),
            [0.0, 0.18 * s, 0.45],
        );
        set(
            &mut j,
            pick(Joint::LeftElbow, Joint::RightElbow),
            [0.0, 0.22 * s, 0.2],
        );
        set(
            &mut j,
            pick(Joint::LeftWrist, Joint::RightWrist),
            [0.0, 0.24 * s, 0.0],
        );
    }
    set(&mut j, Joint::Spine1, [0.0, 0.0, 0.1]);
    set(&mut j, Joint::Spine2, [0.0, 0.0, 0.25]);
    set(&mut j, Joint::Spine3, [0.0, 0.0, 0.35]);
    set(&mut j, Joint::Neck, [0.0, 0.0, 0.5]);
    set(&mut j, Joint::Head, [0.0, 0.0, 0.65]);
    j
}

/// The standing body with thighs forward and shins down.
fn sitting_body() -> [[f32; 3]; NUM_JOINTS] {
    let mut j = standing_body();
    for (knee, ankle, foot, s) in [
        (Joint::LeftKnee, Joint::LeftAnkle, Joint::LeftFoot, 1.0),
        (Joint::RightKnee, Joint::RightAnkle, Joint::RightFoot, -1.0),
    ] {
        j[knee as usize] = [0.45, 0.1 * s, -0.05];
        j[ankle as usize] = [0.45, 0.1 * s, -0.45];
        j[foot as usize] = [0.55, 0.1 * s, -0.5];
    }
    j
}

/// Places a body: its +X along `fwd`, +Y along `left`, +Z along `up`, pelvis at `at`.
fn pose(
    body: [[f32; 3]; NUM_JOINTS],
    at: [f32; 3],
    fwd: [f32; 3],
    left: [f32; 3],
    up: [f32; 3],
) -> [[f32; 3]; NUM_JOINTS] {
    body.map(|v| std::array::from_fn(|k| at[k] + v[0] * fwd[k] + v[1] * left[k] + v[2] * up[k]))
}

fn upright(body: [[f32; 3]; NUM_JOINTS], at: [f32; 3], yaw: f32) -> [[f32; 3]; NUM_JOINTS] {
    let (s, c) = yaw.sin_cos();
    pose(body, at, [c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0])
}

/// A person standing upright, pelvis at `pelvis`, facing `yaw` (radians from world +X).
pub fn standing(pelvis: [f32; 3], yaw: f32) -> [[f32; 3]; NUM_JOINTS] {
    upright(standing_body(), pelvis, yaw)
}

/// A person sitting upright (thighs level, shins down), pelvis at `pelvis`, facing `yaw`.
pub fn sitting(pelvis: [f32; 3], yaw: f32) -> [[f32; 3]; NUM_JOINTS] {
    upright(sitting_body(), pelvis, yaw)
}

/// A person lying straight, pelvis at `pelvis`, head towards the horizontal direction `head`
/// (unit vector), face up or face down.
pub fn lying(pelvis: [f32; 3], head: [f32; 2], face_up: bool) -> [[f32; 3]; NUM_JOINTS] {
    let up_axis = [head[0], head[1], 0.0];
    let chest = if face_up {
        [0.0, 0.0, 1.0]
    } else {
        [0.0, 0.0, -1.0]
    };
    // Right-handed body frame: left = up_axis × chest.
    let left = crate::geometry::cross(up_axis, chest);
    pose(standing_body(), pelvis, chest, left, up_axis)
}
