//! HumanML3D's `uniform_skeleton` step: every motion is rebuilt on one reference body
//! before its features are computed, so that the features of different subjects share one
//! set of bone lengths.
//!
//! HumanML3D does it by rotation IK, replacing the offsets and FK; since its IK maps each
//! unit rest offset exactly onto the observed bone direction, that equals rebuilding each
//! bone along its observed direction with the reference's length, which is what this does.
//! The root trajectory is scaled by the ratio of the reference's to the source's right-leg
//! length (thigh + shin, from frame 0), as HumanML3D does.

use bibo_core::skeleton::{Joint, NUM_JOINTS, PARENTS};

use crate::features::Pose;

/// Why a motion could not be put on the reference skeleton.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum UniformSkeletonError {
    /// A bone has zero length, so it has no direction to keep.
    #[error("frame {frame}: the bone ending at joint {joint} has zero length")]
    DegenerateBone {
        /// Frame index.
        frame: usize,
        /// The bone's child joint.
        joint: usize,
    },
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn length(v: [f32; 3]) -> f32 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

/// Length of the bone ending at each joint (0 for the root).
pub fn bone_lengths(pose: &Pose) -> [f32; NUM_JOINTS] {
    let mut out = [0.0; NUM_JOINTS];
    for (j, parent) in PARENTS.iter().enumerate() {
        if let Some(p) = parent {
            out[j] = length(sub(pose[j], pose[*p]));
        }
    }
    out
}

fn leg_length(bones: &[f32; NUM_JOINTS]) -> f32 {
    bones[Joint::RightKnee as usize] + bones[Joint::RightAnkle as usize]
}

/// Rebuilds `frames` on the bone lengths of `reference` (e.g. frame 0 of HumanML3D's
/// reference motion `000021`), keeping every bone's direction.
pub fn uniform_skeleton(
    frames: &[Pose],
    reference: &Pose,
) -> Result<Vec<Pose>, UniformSkeletonError> {
    let Some(first) = frames.first() else {
        return Ok(Vec::new());
    };
    let target = bone_lengths(reference);
    let scale = leg_length(&target) / leg_length(&bone_lengths(first)).max(f32::MIN_POSITIVE);
    frames
        .iter()
        .enumerate()
        .map(|(f, pose)| {
            let mut out = [[0.0f32; 3]; NUM_JOINTS];
            out[0] = pose[0].map(|c| c * scale);
            // PARENTS lists every parent before its children.
            for (j, parent) in PARENTS.iter().enumerate() {
                if let Some(p) = *parent {
                    let bone = sub(pose[j], pose[p]);
                    let len = length(bone);
                    if len <= 1e-9 {
                        return Err(UniformSkeletonError::DegenerateBone { frame: f, joint: j });
                    }
                    let k = target[j] / len;
                    out[j] = [
                        out[p][0] + bone[0] * k,
                        out[p][1] + bone[1] * k,
                        out[p][2] + bone[2] * k,
                    ];
                }
            }
            Ok(out)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::corpus::generate_clip;

    #[test]
    fn output_has_the_reference_bones_and_the_source_directions() {
        let source = generate_clip(2, 0, 5).joints;
        let reference = generate_clip(2, 1, 5).joints[0];
        let out = uniform_skeleton(&source, &reference).unwrap();
        let want = bone_lengths(&reference);
        for (f, pose) in out.iter().enumerate() {
            let got = bone_lengths(pose);
            for j in 1..NUM_JOINTS {
                assert!((got[j] - want[j]).abs() < 1e-5, "frame {f} joint {j}");
                let p = PARENTS[j].unwrap();
                let (a, b) = (sub(pose[j], pose[p]), sub(source[f][j], source[f][p]));
                let cos = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (length(a) * length(b));
                assert!(cos > 1.0 - 1e-6, "frame {f} joint {j}: direction changed");
            }
        }
        let scale = leg_length(&want) / leg_length(&bone_lengths(&source[0]));
        let root = source.last().unwrap()[0];
        let got = out.last().unwrap()[0];
        assert!((0..3).all(|c| (got[c] - root[c] * scale).abs() < 1e-5));
    }

    #[test]
    fn zero_length_bones_are_an_error() {
        let mut pose = generate_clip(2, 0, 5).joints[0];
        pose[Joint::Head as usize] = pose[Joint::Neck as usize];
        let err = uniform_skeleton(&[pose], &pose).unwrap_err();
        assert_eq!(
            err,
            UniformSkeletonError::DegenerateBone {
                frame: 0,
                joint: Joint::Head as usize
            }
        );
    }
}
