//! Turns reference joint positions into link rotations for the physics humanoid.
//!
//! Each link's world rotation is fitted from bone directions. Bones fix only two of a
//! rotation's three degrees of freedom, so the twist is defined explicitly:
//! - pelvis: from the hip line (right hip → left hip) and the pelvis → spine1 direction;
//! - chest: from the collar line (right collar → left collar) and the spine3 → neck direction;
//! - every other link (thighs, shins, feet, spine, head, collars, arms, forearms with the
//!   hands): the smallest rotation from its parent link that turns the rest bone onto the
//!   posed bone, so the head's twist follows the chest's forward and a hand's twist follows
//!   its forearm.

use bibo_core::skeleton::{Joint, NUM_JOINTS};
use rapier3d::math::{Mat3, Rot3, Vec3};

use crate::body::{rest_offset, ANKLE_HEIGHT, LINKS, NUM_LINKS};
use crate::error::SimError;

/// One frame of joint positions: 22 joints × (x, y, z) in the Z-up world, HumanML3D order.
pub type JointPositions = [[f32; 3]; NUM_JOINTS];

/// A humanoid pose in link space: root position and every link's world rotation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPose {
    /// World position of the pelvis joint (the multibody root's origin).
    pub root: Vec3,
    /// World rotation of each link, in [`LINKS`] order.
    pub rotations: [Rot3; NUM_LINKS],
}

impl LinkPose {
    /// The rotation of link `i` relative to its parent link (the root's is its world rotation).
    pub fn relative(&self, i: usize) -> Rot3 {
        match LINKS[i].parent {
            Some(p) => self.rotations[p].inverse() * self.rotations[i],
            None => self.rotations[i],
        }
    }

    /// Interpolates between two poses: linear root, spherical rotations.
    pub fn lerp(&self, other: &LinkPose, t: f32) -> LinkPose {
        let mut rotations = self.rotations;
        for (r, o) in rotations.iter_mut().zip(other.rotations.iter()) {
            *r = r.slerp(*o, t).normalize();
        }
        LinkPose {
            root: self.root.lerp(other.root, t),
            rotations,
        }
    }
}

/// Checks that every coordinate of a reference frame is finite.
pub fn validate_frame(frame: &JointPositions) -> Result<(), SimError> {
    for (j, p) in frame.iter().enumerate() {
        for (axis, &value) in p.iter().enumerate() {
            if !value.is_finite() {
                return Err(SimError::NonFiniteReference {
                    joint: Joint::ALL[j].name(),
                    axis,
                    value,
                });
            }
        }
    }
    Ok(())
}

fn at(frame: &JointPositions, j: Joint) -> Vec3 {
    Vec3::from_array(frame[j as usize])
}

fn rest(j: Joint, from: Joint) -> Vec3 {
    Vec3::from_array(rest_offset(j, from))
}

/// An orthonormal frame whose Y axis is `lateral` and whose Z axis is `up` made orthogonal to it.
fn frame_from(lateral: Vec3, up: Vec3, what: &'static str) -> Result<Mat3, SimError> {
    let y = lateral
        .try_normalize()
        .ok_or(SimError::DegenerateReference { what })?;
    let z = (up - y * up.dot(y))
        .try_normalize()
        .ok_or(SimError::DegenerateReference { what })?;
    Ok(Mat3::from_cols(y.cross(z), y, z))
}

/// The world rotation taking a rest frame built from rest vectors to the posed frame.
fn frame_rotation(
    frame: &JointPositions,
    lateral: (Joint, Joint),
    up: (Joint, Joint),
    what: &'static str,
) -> Result<Rot3, SimError> {
    let posed = frame_from(
        at(frame, lateral.1) - at(frame, lateral.0),
        at(frame, up.1) - at(frame, up.0),
        what,
    )?;
    let rest_frame = frame_from(rest(lateral.1, lateral.0), rest(up.1, up.0), what)?;
    Ok(Rot3::from_mat3(&(posed * rest_frame.transpose())).normalize())
}

/// The child bone each swing-fitted link follows (from its own joint).
fn bone_end(link: usize) -> Joint {
    match LINKS[link].joint {
        Joint::LeftHip => Joint::LeftKnee,
        Joint::RightHip => Joint::RightKnee,
        Joint::LeftKnee => Joint::LeftAnkle,
        Joint::RightKnee => Joint::RightAnkle,
        Joint::LeftAnkle => Joint::LeftFoot,
        Joint::RightAnkle => Joint::RightFoot,
        Joint::Spine1 => Joint::Spine2,
        Joint::Spine2 => Joint::Spine3,
        Joint::Neck => Joint::Head,
        Joint::LeftCollar => Joint::LeftShoulder,
        Joint::RightCollar => Joint::RightShoulder,
        Joint::LeftShoulder => Joint::LeftElbow,
        Joint::RightShoulder => Joint::RightElbow,
        Joint::LeftElbow => Joint::LeftWrist,
        Joint::RightElbow => Joint::RightWrist,
        // The pelvis and chest are fitted from frames, never from one bone.
        Joint::Pelvis => Joint::Spine1,
        _ => Joint::Neck,
    }
}

/// Fits link rotations to a frame of reference joint positions.
pub fn retarget(frame: &JointPositions) -> Result<LinkPose, SimError> {
    validate_frame(frame)?;
    let mut rotations = [Rot3::IDENTITY; NUM_LINKS];
    for (i, link) in LINKS.iter().enumerate() {
        rotations[i] = match link.joint {
            // Up is pelvis → spine2, not the 9 cm pelvis → spine1 bone: in generated motion
            // that bone shrinks to 2 cm and points sideways for a frame, which flipped the
            // pelvis target by 90–180° and threw the body (a turn in place, 23 Dec).
            Joint::Pelvis => frame_rotation(
                frame,
                (Joint::RightHip, Joint::LeftHip),
                (Joint::Pelvis, Joint::Spine2),
                "pelvis frame",
            )?,
            Joint::Spine3 => frame_rotation(
                frame,
                (Joint::RightCollar, Joint::LeftCollar),
                (Joint::Spine3, Joint::Neck),
                "chest frame",
            )?,
            _ => {
                let parent = rotations[link.parent.expect("only the pelvis is a root")];
                let end = bone_end(i);
                let posed = (at(frame, end) - at(frame, link.joint))
                    .try_normalize()
                    .ok_or(SimError::DegenerateReference { what: link.name })?;
                let rest_dir = rest(end, link.joint).normalize();
                let local = parent.inverse() * posed;
                parent * Rot3::from_rotation_arc(rest_dir, local)
            }
        };
    }
    Ok(LinkPose {
        root: at(frame, Joint::Pelvis),
        rotations,
    })
}

/// Fits link rotations to a frame, then shifts the root vertically so the simulator's lower
/// ankle is as high as the reference's lower ankle, and higher where that would put an
/// ankle or a toe below its height over the sole (into the floor).
///
/// Rotations carry over between skeletons but the pelvis height does not: a reference
/// skeleton with longer legs would otherwise hold our feet in the air (and shorter legs push
/// them into the floor). Matching the lower ankle keeps feet on the floor standing, walking
/// and sitting; on our own skeleton the shift is zero. Generated motion sags its feet into
/// the floor (ankles at 1–8 cm instead of 9, toes pointed 8 cm deep); followed there, the
/// feet fought the floor contact until the body jumped and fell, so the reference is lifted
/// onto the floor.
pub fn retarget_grounded(frame: &JointPositions) -> Result<LinkPose, SimError> {
    let mut pose = retarget(frame)?;
    let ours = joint_positions(&pose);
    let lower =
        |f: &JointPositions| f[Joint::LeftAnkle as usize][2].min(f[Joint::RightAnkle as usize][2]);
    let shift = lower(frame) - lower(&ours);
    pose.root.z += shift;
    let toe_height = ANKLE_HEIGHT + rest_offset(Joint::LeftFoot, Joint::LeftAnkle)[2];
    let clearance = [
        (Joint::LeftAnkle, ANKLE_HEIGHT),
        (Joint::RightAnkle, ANKLE_HEIGHT),
        (Joint::LeftFoot, toe_height),
        (Joint::RightFoot, toe_height),
    ]
    .iter()
    .map(|&(j, height)| ours[j as usize][2] + shift - height)
    .fold(f32::INFINITY, f32::min);
    pose.root.z -= clearance.min(0.0);
    Ok(pose)
}

/// Forward kinematics on the simulator's skeleton: the 22 joint positions of a link pose.
pub fn joint_positions(pose: &LinkPose) -> JointPositions {
    let mut out = [[0.0; 3]; NUM_JOINTS];
    let mut origins = [Vec3::ZERO; NUM_LINKS];
    for (i, link) in LINKS.iter().enumerate() {
        origins[i] = match link.parent {
            None => pose.root,
            Some(p) => origins[p] + pose.rotations[p] * rest(link.joint, LINKS[p].joint),
        };
    }
    for j in Joint::ALL {
        let l = crate::body::link_of_joint(j);
        let p = origins[l] + pose.rotations[l] * rest(j, LINKS[l].joint);
        out[j as usize] = p.to_array();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::rest_position;

    fn rest_frame(offset: Vec3, yaw: f32) -> JointPositions {
        let r = Rot3::from_rotation_z(yaw);
        Joint::ALL.map(|j| (offset + r * Vec3::from_array(rest_position(j))).to_array())
    }

    #[test]
    fn rest_pose_retargets_to_identity_rotations() {
        let pose = retarget(&rest_frame(Vec3::new(1.0, 2.0, 0.96), 0.0)).unwrap();
        for r in pose.rotations {
            assert!(r.angle_between(Rot3::IDENTITY) < 1e-4, "{r:?}");
        }
    }

    #[test]
    fn a_turned_rest_pose_turns_every_link_by_the_yaw() {
        let yaw = 2.0;
        let pose = retarget(&rest_frame(Vec3::ZERO, yaw)).unwrap();
        for r in pose.rotations {
            assert!(r.angle_between(Rot3::from_rotation_z(yaw)) < 1e-3, "{r:?}");
        }
    }

    #[test]
    fn forward_kinematics_reproduces_the_bone_directions() {
        // Bend the rest pose: raise the left arm forward and bend the right knee.
        let mut frame = rest_frame(Vec3::ZERO, 0.3);
        let shoulder = Vec3::from_array(frame[Joint::LeftShoulder as usize]);
        frame[Joint::LeftElbow as usize] = (shoulder + Vec3::new(0.2, 0.1, 0.1)).to_array();
        frame[Joint::LeftWrist as usize] = (shoulder + Vec3::new(0.4, 0.1, 0.3)).to_array();
        let knee = Vec3::from_array(frame[Joint::RightKnee as usize]);
        frame[Joint::RightAnkle as usize] = (knee + Vec3::new(-0.3, 0.0, -0.25)).to_array();
        let pose = retarget(&frame).unwrap();
        let fk = joint_positions(&pose);
        for (a, b) in [
            (Joint::LeftShoulder, Joint::LeftElbow),
            (Joint::LeftElbow, Joint::LeftWrist),
            (Joint::RightKnee, Joint::RightAnkle),
        ] {
            let want = (Vec3::from_array(frame[b as usize]) - Vec3::from_array(frame[a as usize]))
                .normalize();
            let got =
                (Vec3::from_array(fk[b as usize]) - Vec3::from_array(fk[a as usize])).normalize();
            assert!(want.dot(got) > 0.9999, "{a:?}->{b:?}: {want} vs {got}");
        }
    }

    /// Regression: a generated walk with its ankles 7 cm in the floor (or a toe pointed
    /// into it) drove our feet into it; the body jumped off the floor contact and fell
    /// (`bibo run "have a rest"`, frames 143 and 331).
    #[test]
    fn a_reference_with_its_feet_in_the_floor_is_lifted_onto_it() {
        let frame = rest_frame(Vec3::new(0.0, 0.0, 0.96 - 0.07), 0.0);
        let pose = retarget_grounded(&frame).unwrap();
        let ours = joint_positions(&pose);
        for ankle in [Joint::LeftAnkle, Joint::RightAnkle] {
            assert!((ours[ankle as usize][2] - ANKLE_HEIGHT).abs() < 1e-4);
        }
        assert!((pose.root.z - 0.96).abs() < 1e-4, "{}", pose.root.z);
        // The right toe 5 cm lower than at rest (foot pitched down): lifted until it is at
        // its rest height over the sole, the ankles then above theirs.
        let mut frame = rest_frame(Vec3::new(0.0, 0.0, 0.96), 0.0);
        frame[Joint::RightFoot as usize][2] -= 0.05;
        let ours = joint_positions(&retarget_grounded(&frame).unwrap());
        let toe_rest = ANKLE_HEIGHT + rest_offset(Joint::RightFoot, Joint::RightAnkle)[2];
        assert!((ours[Joint::RightFoot as usize][2] - toe_rest).abs() < 1e-3);
        assert!(ours[Joint::LeftAnkle as usize][2] > ANKLE_HEIGHT + 0.01);
    }

    #[test]
    fn grounding_puts_our_ankles_at_a_longer_legged_references_ankle_height() {
        // A reference 15 % taller, scaled about the floor point under the pelvis.
        let mut frame = rest_frame(Vec3::new(0.0, 0.0, 0.96), 0.0);
        for p in frame.iter_mut() {
            *p = [p[0] * 1.15, p[1] * 1.15, p[2] * 1.15];
        }
        let pose = retarget_grounded(&frame).unwrap();
        let ours = joint_positions(&pose);
        let ankle = Joint::LeftAnkle as usize;
        assert!((ours[ankle][2] - frame[ankle][2]).abs() < 1e-4);
        // The pelvis drops by the leg length difference instead of floating.
        assert!(pose.root.z < frame[Joint::Pelvis as usize][2] - 0.1);
        // On our own skeleton it changes nothing.
        let own = rest_frame(Vec3::new(0.3, 0.2, 0.96), 1.0);
        assert!((retarget_grounded(&own).unwrap().root.z - 0.96).abs() < 1e-5);
    }

    /// Frame 41 of a generated half turn (livingroom_0009, touch-10 of the 23 Dec gt run):
    /// spine1 sat 1.7 cm from the pelvis, beside it rather than above, and the pelvis
    /// target flipped by 86° within a frame; the body was thrown and fell.
    #[test]
    fn regression_a_short_sideways_pelvis_to_spine1_bone_flipped_the_pelvis_target() {
        let yaw = 0.6;
        let mut frame = rest_frame(Vec3::new(0.0, 0.0, 0.9), yaw);
        let pelvis = Vec3::from_array(frame[Joint::Pelvis as usize]);
        let left = Vec3::from_array(frame[Joint::LeftHip as usize]) - pelvis;
        frame[Joint::Spine1 as usize] =
            (pelvis + left.normalize() * 0.016 - Vec3::Z * 0.003).to_array();
        let pose = retarget(&frame).unwrap();
        let turned = Rot3::from_rotation_z(yaw);
        let off = pose.rotations[0].angle_between(turned).to_degrees();
        assert!(
            off < 5.0,
            "the pelvis target is {off:.0}° off the turned rest pose"
        );
    }

    #[test]
    fn nan_in_reference_names_the_joint() {
        let mut frame = rest_frame(Vec3::ZERO, 0.0);
        frame[Joint::RightWrist as usize][1] = f32::NAN;
        let err = retarget(&frame).unwrap_err();
        assert!(matches!(
            err,
            SimError::NonFiniteReference {
                joint: "right_wrist",
                axis: 1,
                ..
            }
        ));
    }

    #[test]
    fn coincident_hips_are_a_degenerate_reference() {
        let mut frame = rest_frame(Vec3::ZERO, 0.0);
        frame[Joint::LeftHip as usize] = frame[Joint::RightHip as usize];
        assert_eq!(
            retarget(&frame).unwrap_err(),
            SimError::DegenerateReference {
                what: "pelvis frame"
            }
        );
    }
}
