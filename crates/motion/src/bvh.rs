//! BVH motion capture (CMU, Mixamo-style and Biovision-style rigs) retargeted onto the
//! 22-joint HumanML3D skeleton at 20 fps.
//!
//! Parsing is done by [`crate::bvh_parse`]. Forward kinematics applies each joint's rotation
//! channels in the order the file lists them (`Zrotation Yrotation Xrotation` gives
//! `Rz·Ry·Rx`), the root's position channels add to its offset. The motion is resampled to
//! 20 fps by interpolating channel values (rotations the short way round), so bones stay
//! rigid. Each of the 22 joints is taken from a source joint of the rig, or from a point
//! part-way along one rigid source bone ([`Source::Between`]); positions are scaled to
//! metres and turned into the HumanML3D frame (Y up). The unit is detected from the rest
//! pose's leg length (the rig's usual unit, centimetres, inches or metres) unless given.

use std::path::{Path, PathBuf};

use crate::bvh_parse::{parse, BvhJoint, Channel};
use bibo_core::skeleton::{Joint, NUM_JOINTS};

use crate::features::{Pose, FPS};
use crate::quat::{add, axis_angle, lerp, qmul, qrot, Quat, IDENTITY, V3};

/// Where one HumanML3D joint comes from in a rig.
#[derive(Debug, Clone, Copy)]
pub enum Source {
    /// A rig joint's position.
    Joint(&'static str),
    /// The point a fraction of the way from the first joint to the second (its child).
    Between(&'static str, &'static str, f64),
    /// The point a fraction of the way from a joint to its end site.
    TowardsEndSite(&'static str, f64),
}

/// A rig's joint-name mapping onto the 22 joints and its length unit.
#[derive(Debug, Clone)]
pub struct Rig {
    /// Rig name for messages.
    pub name: &'static str,
    /// Metres per file unit.
    pub metres_per_unit: f64,
    /// Source of each HumanML3D joint, in HumanML3D order.
    pub sources: [Source; NUM_JOINTS],
}

use Source::{Between, Joint as J, TowardsEndSite};

/// The CMU mocap rig as converted to BVH by cgspeed (1 file unit = 0.056444 m).
pub const CMU: Rig = Rig {
    name: "CMU",
    metres_per_unit: 0.056444,
    sources: [
        J("Hips"),
        J("LeftUpLeg"),
        J("RightUpLeg"),
        J("Spine"),
        J("LeftLeg"),
        J("RightLeg"),
        Between("Spine", "Spine1", 0.5),
        J("LeftFoot"),
        J("RightFoot"),
        // The clavicles pivot at Spine1: taking it as spine3 keeps spine3–collar rigid.
        J("Spine1"),
        J("LeftToeBase"),
        J("RightToeBase"),
        J("Neck1"),
        Between("LeftShoulder", "LeftArm", 0.45),
        Between("RightShoulder", "RightArm", 0.45),
        TowardsEndSite("Head", 0.3),
        J("LeftArm"),
        J("RightArm"),
        J("LeftForeArm"),
        J("RightForeArm"),
        J("LeftHand"),
        J("RightHand"),
    ],
};

/// Mixamo-style rigs (names with or without a `mixamorig:` prefix; centimetres).
pub const MIXAMO: Rig = Rig {
    name: "Mixamo",
    metres_per_unit: 0.01,
    sources: [
        J("Hips"),
        J("LeftUpLeg"),
        J("RightUpLeg"),
        J("Spine"),
        J("LeftLeg"),
        J("RightLeg"),
        J("Spine1"),
        J("LeftFoot"),
        J("RightFoot"),
        J("Spine2"),
        J("LeftToeBase"),
        J("RightToeBase"),
        J("Neck"),
        J("LeftShoulder"),
        J("RightShoulder"),
        J("Head"),
        J("LeftArm"),
        J("RightArm"),
        J("LeftForeArm"),
        J("RightForeArm"),
        J("LeftHand"),
        J("RightHand"),
    ],
};

/// Biovision-style rigs (`Chest`, `LeftCollar`, `LeftHip`, ...; inches).
pub const BIOVISION: Rig = Rig {
    name: "Biovision",
    metres_per_unit: 0.0254,
    sources: [
        J("Hips"),
        J("LeftHip"),
        J("RightHip"),
        Between("Hips", "Chest", 0.4),
        J("LeftKnee"),
        J("RightKnee"),
        Between("Hips", "Chest", 0.8),
        J("LeftAnkle"),
        J("RightAnkle"),
        J("Chest"),
        J("LeftToes"),
        J("RightToes"),
        J("Neck"),
        J("LeftCollar"),
        J("RightCollar"),
        J("Head"),
        J("LeftShoulder"),
        J("RightShoulder"),
        J("LeftElbow"),
        J("RightElbow"),
        J("LeftWrist"),
        J("RightWrist"),
    ],
};

/// The rigs [`load_bvh`] recognises, tried in order.
pub const RIGS: [&Rig; 3] = [&CMU, &MIXAMO, &BIOVISION];

/// Which axis of the file points up.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UpAxis {
    /// Y up (CMU, Mixamo, most BVH): used as is.
    Y,
    /// Z up: rotated −90° about X so that +Z becomes +Y.
    Z,
}

/// Options of [`load_bvh`].
#[derive(Debug, Clone, Copy)]
pub struct BvhOptions {
    /// Metres per file unit; `None` detects it from the rest pose (see [`load_bvh`]).
    pub metres_per_unit: Option<f64>,
    /// The file's up axis.
    pub up: UpAxis,
}

impl Default for BvhOptions {
    fn default() -> BvhOptions {
        BvhOptions {
            metres_per_unit: None,
            up: UpAxis::Y,
        }
    }
}

/// Why a BVH file could not be retargeted.
#[derive(Debug, thiserror::Error)]
pub enum BvhError {
    /// The file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The file is not valid BVH.
    #[error("{path}: not a valid BVH file: {reason}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// No known rig's joint names are all present.
    #[error(
        "{path}: joint names match no known rig (CMU, Mixamo, Biovision); missing e.g. {missing}"
    )]
    UnknownRig {
        /// The file.
        path: PathBuf,
        /// A joint the closest rig needs.
        missing: String,
    },
    /// The file has no motion frames.
    #[error("{path}: no motion frames (frame time {frame_time} s)")]
    NoMotion {
        /// The file.
        path: PathBuf,
        /// Its frame time.
        frame_time: f64,
    },
}

/// A BVH clip retargeted to the 22 joints.
#[derive(Debug, Clone)]
pub struct Retargeted {
    /// The rig that was recognised.
    pub rig: &'static str,
    /// Frame rate of the file.
    pub source_fps: f64,
    /// Joint positions at 20 fps (metres, HumanML3D frame: Y up).
    pub frames: Vec<Pose>,
}

/// Reads a BVH file and retargets it to the 22 joints at 20 fps.
pub fn load_bvh(path: &Path, opts: &BvhOptions) -> Result<Retargeted, BvhError> {
    let bytes = std::fs::read(path).map_err(|source| BvhError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let text = String::from_utf8_lossy(&bytes);
    let bvh = parse(&text).map_err(|reason| BvhError::Parse {
        path: path.to_path_buf(),
        reason,
    })?;
    // Mixamo exports prefix every name with `mixamorig:`; match on the bare name.
    let bare: Vec<&str> = bvh
        .joints
        .iter()
        .map(|j| j.name.rsplit(':').next().unwrap_or(&j.name))
        .collect();
    let joints = &bvh.joints;
    let index_of = |name: &str| bare.iter().position(|n| *n == name);
    let mut missing = String::new();
    let mut chosen = None;
    for rig in RIGS {
        let needed: Vec<&str> = rig
            .sources
            .iter()
            .flat_map(|s| match *s {
                J(a) | TowardsEndSite(a, _) => vec![a],
                Between(a, b, _) => vec![a, b],
            })
            .collect();
        match needed.iter().find(|n| index_of(n).is_none()) {
            None => {
                chosen = Some(rig);
                break;
            }
            Some(m) if missing.is_empty() => missing = m.to_string(),
            Some(_) => {}
        }
    }
    let rig = chosen.ok_or_else(|| BvhError::UnknownRig {
        path: path.to_path_buf(),
        missing,
    })?;
    let frame_time = bvh.frame_time;
    let frames = &bvh.frames;
    if frames.is_empty() {
        return Err(BvhError::NoMotion {
            path: path.to_path_buf(),
            frame_time,
        });
    }
    let scale = match opts.metres_per_unit {
        Some(scale) => scale,
        None => detect_unit(rig, joints, &index_of),
    };
    let duration = (frames.len() - 1) as f64 * frame_time;
    let out_frames = (duration * FPS as f64).floor() as usize + 1;
    let mut out = Vec::with_capacity(out_frames);
    for k in 0..out_frames {
        let x = k as f64 / FPS as f64 / frame_time;
        let (i, t) = (x.floor() as usize, x.fract());
        let (a, b) = (
            &frames[i.min(frames.len() - 1)],
            &frames[(i + 1).min(frames.len() - 1)],
        );
        let values: Vec<f64> = a
            .iter()
            .zip(b)
            .map(|(&va, &vb)| {
                // Angles interpolate the short way round; positions never jump by 180 units
                // between frames, so the same rule is harmless for them.
                let d = (vb - va + 180.0).rem_euclid(360.0) - 180.0;
                va + d * t
            })
            .collect();
        let (pos, rot) = forward_kinematics(joints, &values);
        let point = |name: &str| pos[index_of(name).expect("rig checked")];
        let mut pose = [[0.0f32; 3]; NUM_JOINTS];
        for (j, source) in rig.sources.iter().enumerate() {
            let p = match *source {
                J(a) => point(a),
                Between(a, b, f) => lerp(point(a), point(b), f),
                TowardsEndSite(a, f) => {
                    let i = index_of(a).expect("rig checked");
                    let end = joints[i].end_site.unwrap_or([0.0; 3]);
                    add(pos[i], qrot(rot[i], crate::quat::scale(end, f)))
                }
            };
            let p = crate::quat::scale(p, scale);
            let p = match opts.up {
                UpAxis::Y => p,
                UpAxis::Z => [p[0], p[2], -p[1]],
            };
            pose[j] = p.map(|c| c as f32);
        }
        out.push(pose);
    }
    debug_assert_eq!(Joint::ALL.len(), NUM_JOINTS);
    Ok(Retargeted {
        rig: rig.name,
        source_fps: 1.0 / frame_time,
        frames: out,
    })
}

/// Length units BVH files come in: the rig's own, centimetres, inches, metres.
const UNIT_CANDIDATES: [f64; 3] = [0.01, 0.0254, 1.0];

/// A typical adult hip-to-ankle length (m), to tell the file's unit from its rest pose.
const TYPICAL_LEG: f64 = 0.85;

/// Picks the unit (the rig's first, then [`UNIT_CANDIDATES`]) that makes the rest pose's
/// left leg (hip → knee → ankle) closest to a typical adult's, on a log scale. Rigs of one
/// name come in different units (Biovision-style files in inches or centimetres), and
/// the candidates are a factor of 2.2 or more apart, so a human leg picks one reliably.
fn detect_unit(rig: &Rig, joints: &[BvhJoint], index_of: &dyn Fn(&str) -> Option<usize>) -> f64 {
    let values = vec![0.0; joints.iter().map(|j| j.channels.len()).sum::<usize>()];
    let (rest, _) = forward_kinematics(joints, &values);
    let at = |k: usize| match rig.sources[k] {
        J(a) | TowardsEndSite(a, _) => index_of(a).map(|i| rest[i]),
        Between(a, b, f) => Some(lerp(rest[index_of(a)?], rest[index_of(b)?], f)),
    };
    let (Some(hip), Some(knee), Some(ankle)) = (
        at(Joint::LeftHip as usize),
        at(Joint::LeftKnee as usize),
        at(Joint::LeftAnkle as usize),
    ) else {
        return rig.metres_per_unit;
    };
    let leg = crate::quat::norm(crate::quat::sub(knee, hip))
        + crate::quat::norm(crate::quat::sub(ankle, knee));
    std::iter::once(rig.metres_per_unit)
        .chain(UNIT_CANDIDATES)
        .min_by(|a, b| {
            let miss = |u: f64| (leg * u / TYPICAL_LEG).ln().abs();
            miss(*a).total_cmp(&miss(*b))
        })
        .unwrap_or(rig.metres_per_unit)
}

/// Global joint positions and rotations of the rig for one frame of channel values.
fn forward_kinematics(joints: &[BvhJoint], values: &[f64]) -> (Vec<V3>, Vec<Quat>) {
    let mut pos = vec![[0.0; 3]; joints.len()];
    let mut rot = vec![IDENTITY; joints.len()];
    for (i, j) in joints.iter().enumerate() {
        let mut local = IDENTITY;
        let mut translation = [0.0; 3];
        for &(ty, idx) in &j.channels {
            let v = values[idx];
            match ty {
                Channel::RotationX => {
                    local = qmul(local, axis_angle([1.0, 0.0, 0.0], v.to_radians()))
                }
                Channel::RotationY => {
                    local = qmul(local, axis_angle([0.0, 1.0, 0.0], v.to_radians()))
                }
                Channel::RotationZ => {
                    local = qmul(local, axis_angle([0.0, 0.0, 1.0], v.to_radians()))
                }
                Channel::PositionX => translation[0] = v,
                Channel::PositionY => translation[1] = v,
                Channel::PositionZ => translation[2] = v,
            }
        }
        match j.parent {
            None => {
                pos[i] = add(j.offset, translation);
                rot[i] = local;
            }
            Some(p) => {
                pos[i] = add(pos[p], qrot(rot[p], add(j.offset, translation)));
                rot[i] = qmul(rot[p], local);
            }
        }
    }
    (pos, rot)
}
