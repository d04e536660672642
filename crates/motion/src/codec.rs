//! The HumanML3D 263-dim motion representation: features from joint positions
//! ([`encode`]) and joint positions from features ([`recover_from_ric`]).
//!
//! Row `t` (of `T − 1` rows for `T` frames) holds, in [`layout`] order: root yaw velocity,
//! root XZ velocity in the heading frame, root height, 21 heading-aligned root-relative joint
//! positions ("ric"), 21 local joint rotations as continuous 6D, 22 joint velocities in the
//! heading frame and 4 foot contacts.
//!
//! Conventions kept from HumanML3D's `process_file` / `recover_from_ric` (both modes):
//! * the clip is moved so that frame 0's pelvis is above the origin and frame 0 faces +Z
//!   (facing from `(r_hip − l_hip) + (r_shoulder − l_shoulder)` crossed with up);
//! * the per-frame heading `r_rot[t]` is the yaw taking the body's facing to +Z; it comes
//!   from the rotation IK, whose facing vector is `(l_hip − r_hip) + (r_shoulder −
//!   l_shoulder)` (HumanML3D's IK unpacks its index list in the other hip order; kept
//!   because trained models expect it), and `r_rot[0]` is forced to the identity;
//! * column 0 is `asin(q_y)` of `r_rot[t+1] · r_rot[t]⁻¹`, i.e. **minus half** the body's yaw change per
//!   frame; recovery integrates it as a quaternion angle, so it round-trips;
//! * the root XZ velocity of row `t` is `r_rot[t+1]` applied to `root[t+1] − root[t]`;
//!   joint velocities are `r_rot[t]` applied to `p[t+1] − p[t]`;
//! * the local rotations come from a swing-only IK over the kinematic chains with
//!   HumanML3D's unit rest offsets; arm chains start from the root rotation (not the
//!   spine's), as in HumanML3D; signs are made continuous over time (`qfix`);
//! * a foot joint is in contact in row `t` when its squared displacement from frame `t` to
//!   `t+1` is below 0.002 m² (HumanML3D's `feet_thre`; heights are not used).
//!
//! The two [`CodecMode`]s differ only where HumanML3D looks ahead:
//! * [`CodecMode::DatasetExact`]: the floor is the lowest joint over the whole clip, and the
//!   IK's facing is smoothed over time with a Gaussian (σ = 20 frames, radius 80, edge
//!   values repeated: scipy's `gaussian_filter1d(..., 20, mode="nearest")`).
//! * [`CodecMode::Causal`]: the floor height is given (the world floor for executed motion)
//!   and the facing is not smoothed. Row `t` then depends only on frames `0`, `t` and
//!   `t + 1` (frame 0 fixes the canonical origin and facing; quaternion sign continuity
//!   looks only backwards and does not change any feature value), so appending or changing
//!   frames `≥ t + 2` leaves rows `0..=t` bit-identical.
//!
//! HumanML3D first rebuilds every subject on one reference body (`uniform_skeleton`);
//! [`encode`] does not, so that motion keeps its own proportions. For features comparable
//! with HumanML3D's, pass the frames through
//! [`crate::uniform_skeleton::uniform_skeleton`] with the dataset's reference pose first.

use bibo_core::skeleton::{KINEMATIC_CHAIN, NUM_JOINTS};

use crate::features::{layout, Features, Pose, FEATURE_DIM};
use crate::quat::{
    add, cont6d, cross, normalize, qbetween, qdot, qinv, qmul, qrot, sub, Quat, IDENTITY, V3,
};

/// HumanML3D's squared per-frame displacement below which a foot joint is in contact.
pub const FOOT_CONTACT_THRESHOLD: f64 = 0.002;
/// The foot joints whose contacts are stored: left ankle, left foot, right ankle, right foot.
pub const CONTACT_JOINTS: [usize; 4] = [7, 10, 8, 11];
/// σ (frames) of the Gaussian that smooths the facing in dataset-exact mode.
pub const FACING_SMOOTH_SIGMA: f64 = 20.0;

/// Unit rest-pose bone directions of HumanML3D's IK (`t2m_raw_offsets`).
const RAW_OFFSETS: [V3; NUM_JOINTS] = [
    [0.0, 0.0, 0.0],
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, 1.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, 0.0, 1.0],
    [0.0, 1.0, 0.0],
    [1.0, 0.0, 0.0],
    [-1.0, 0.0, 0.0],
    [0.0, 0.0, 1.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
    [0.0, -1.0, 0.0],
];

const L_HIP: usize = 1;
const R_HIP: usize = 2;
const L_SHOULDER: usize = 16;
const R_SHOULDER: usize = 17;
const UP: V3 = [0.0, 1.0, 0.0];
const FORWARD: V3 = [0.0, 0.0, 1.0];

/// How [`encode`] treats the parts of HumanML3D's processing that look ahead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CodecMode {
    /// HumanML3D's own processing: floor from the whole clip, facing smoothed over time.
    DatasetExact,
    /// Online processing of executed motion: no look-ahead (see the module docs).
    Causal {
        /// Height of the floor in the input's Y coordinate.
        floor_height: f32,
    },
}

/// Why a motion could not be encoded.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CodecError {
    /// Velocities need two frames.
    #[error("a motion needs at least 2 frames to encode, got {0}")]
    TooShort(usize),
    /// A coordinate is NaN or infinite.
    #[error("frame {frame}, joint {joint}: coordinate is not finite")]
    NotFinite {
        /// Frame index.
        frame: usize,
        /// Joint index.
        joint: usize,
    },
    /// Hips and shoulders give no horizontal facing (e.g. lying exactly on the side).
    #[error("frame {0}: hips and shoulders give no horizontal facing direction")]
    NoFacing(usize),
}

/// The result of [`encode`].
#[derive(Debug, Clone)]
pub struct Encoded {
    /// `T − 1` feature rows.
    pub features: Features,
    /// The `T` input frames moved onto the floor, to the origin and to face +Z at frame 0:
    /// what [`recover_from_ric`] reproduces (its first `T − 1` frames).
    pub canonical: Vec<Pose>,
}

/// Computes the 263-dim features of `frames` (joint positions in the HumanML3D frame).
pub fn encode(frames: &[Pose], mode: CodecMode) -> Result<Encoded, CodecError> {
    let t_len = frames.len();
    if t_len < 2 {
        return Err(CodecError::TooShort(t_len));
    }
    let mut pos: Vec<[V3; NUM_JOINTS]> = Vec::with_capacity(t_len);
    for (f, frame) in frames.iter().enumerate() {
        let mut p = [[0.0; 3]; NUM_JOINTS];
        for (j, xyz) in frame.iter().enumerate() {
            if xyz.iter().any(|v| !v.is_finite()) {
                return Err(CodecError::NotFinite { frame: f, joint: j });
            }
            p[j] = [xyz[0] as f64, xyz[1] as f64, xyz[2] as f64];
        }
        pos.push(p);
    }

    // Floor, origin, initial facing.
    let floor = match mode {
        CodecMode::DatasetExact => pos
            .iter()
            .flat_map(|p| p.iter().map(|v| v[1]))
            .fold(f64::INFINITY, f64::min),
        CodecMode::Causal { floor_height } => floor_height as f64,
    };
    let origin = [pos[0][0][0], floor, pos[0][0][2]];
    for p in &mut pos {
        for v in p.iter_mut() {
            *v = sub(*v, origin);
        }
    }
    let p0 = pos[0];
    let across0 = add(
        sub(p0[R_HIP], p0[L_HIP]),
        sub(p0[R_SHOULDER], p0[L_SHOULDER]),
    );
    let forward0 = horizontal_facing(across0).ok_or(CodecError::NoFacing(0))?;
    let align = qbetween(forward0, FORWARD);
    for p in &mut pos {
        for v in p.iter_mut() {
            *v = qrot(align, *v);
        }
    }
    let global = pos;

    // Rotation IK: per-frame heading and local joint rotations.
    let headings = ik_headings(&global, mode)?;
    let mut quats: Vec<[Quat; NUM_JOINTS]> = global
        .iter()
        .zip(&headings)
        .map(|(p, &root)| chain_ik(p, root))
        .collect();
    fix_quaternion_signs(&mut quats);
    let r_rot: Vec<Quat> = quats.iter().map(|q| q[0]).collect();

    let mut data = Vec::with_capacity((t_len - 1) * FEATURE_DIM);
    for t in 0..t_len - 1 {
        let (p, next) = (&global[t], &global[t + 1]);
        let root_vel = qrot(r_rot[t + 1], sub(next[0], p[0]));
        let yaw_step = qmul(r_rot[t + 1], qinv(r_rot[t]));
        data.push(yaw_step[2].clamp(-1.0, 1.0).asin() as f32);
        data.push(root_vel[0] as f32);
        data.push(root_vel[2] as f32);
        data.push(p[0][1] as f32);
        for v in &p[1..] {
            let rel = qrot(r_rot[t], [v[0] - p[0][0], v[1], v[2] - p[0][2]]);
            data.extend(rel.iter().map(|&c| c as f32));
        }
        for q in &quats[t][1..] {
            data.extend(cont6d(*q).iter().map(|&c| c as f32));
        }
        for j in 0..NUM_JOINTS {
            let vel = qrot(r_rot[t], sub(next[j], p[j]));
            data.extend(vel.iter().map(|&c| c as f32));
        }
        for &j in &CONTACT_JOINTS {
            let d = sub(next[j], p[j]);
            let moving = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] >= FOOT_CONTACT_THRESHOLD;
            data.push(if moving { 0.0 } else { 1.0 });
        }
    }
    debug_assert_eq!(layout::FOOT_CONTACT.end, FEATURE_DIM);
    let canonical = global
        .iter()
        .map(|p| p.map(|v| [v[0] as f32, v[1] as f32, v[2] as f32]))
        .collect();
    Ok(Encoded {
        features: Features::from_flat(data).expect("rows are FEATURE_DIM wide"),
        canonical,
    })
}

/// Unit horizontal facing `up × across`; `None` when `across` is (nearly) vertical.
fn horizontal_facing(across: V3) -> Option<V3> {
    let f = cross(UP, normalize(across));
    let n = (f[0] * f[0] + f[2] * f[2]).sqrt();
    (n > 1e-9).then(|| [f[0] / n, 0.0, f[2] / n])
}

/// The root rotation per frame: the yaw taking the (optionally smoothed) IK facing to +Z,
/// with frame 0 forced to the identity as HumanML3D does.
fn ik_headings(global: &[[V3; NUM_JOINTS]], mode: CodecMode) -> Result<Vec<Quat>, CodecError> {
    let mut forward = Vec::with_capacity(global.len());
    for (t, p) in global.iter().enumerate() {
        let across = add(sub(p[L_HIP], p[R_HIP]), sub(p[R_SHOULDER], p[L_SHOULDER]));
        let a = normalize(across);
        if a.iter().any(|v| !v.is_finite()) || crate::quat::norm(across) == 0.0 {
            return Err(CodecError::NoFacing(t));
        }
        forward.push(cross(UP, a));
    }
    if mode == CodecMode::DatasetExact {
        forward = gaussian_smooth_nearest(&forward, FACING_SMOOTH_SIGMA);
    }
    let mut headings = Vec::with_capacity(forward.len());
    for (t, f) in forward.iter().enumerate() {
        let f = normalize(*f);
        if (f[0] * f[0] + f[2] * f[2]).sqrt() < 1e-9 {
            return Err(CodecError::NoFacing(t));
        }
        headings.push(if t == 0 {
            IDENTITY
        } else {
            qbetween(f, FORWARD)
        });
    }
    Ok(headings)
}

/// scipy's `gaussian_filter1d(x, sigma, axis=0, mode="nearest")` (truncate 4σ) per column.
fn gaussian_smooth_nearest(x: &[V3], sigma: f64) -> Vec<V3> {
    let radius = (4.0 * sigma + 0.5) as isize;
    let mut kernel: Vec<f64> = (-radius..=radius)
        .map(|i| (-0.5 * (i * i) as f64 / (sigma * sigma)).exp())
        .collect();
    let total: f64 = kernel.iter().sum();
    kernel.iter_mut().for_each(|k| *k /= total);
    let last = x.len() as isize - 1;
    (0..x.len() as isize)
        .map(|t| {
            let mut acc = [0.0; 3];
            for (k, w) in kernel.iter().enumerate() {
                let src = (t + k as isize - radius).clamp(0, last) as usize;
                acc = add(acc, crate::quat::scale(x[src], *w));
            }
            acc
        })
        .collect()
}

/// Swing-only IK over HumanML3D's chains: each joint's local rotation takes its unit rest
/// offset onto the observed bone direction, relative to the accumulated chain rotation.
fn chain_ik(p: &[V3; NUM_JOINTS], root: Quat) -> [Quat; NUM_JOINTS] {
    let mut q = [IDENTITY; NUM_JOINTS];
    q[0] = root;
    for chain in KINEMATIC_CHAIN {
        let mut acc = root;
        for pair in chain.windows(2) {
            let (parent, child) = (pair[0], pair[1]);
            let bone = normalize(sub(p[child], p[parent]));
            let swing = qbetween(RAW_OFFSETS[child], bone);
            let local = qmul(qinv(acc), swing);
            q[child] = local;
            acc = qmul(acc, local);
        }
    }
    q
}

/// HumanML3D's `qfix`: flips signs so consecutive quaternions of a joint have a
/// non-negative dot product.
fn fix_quaternion_signs(quats: &mut [[Quat; NUM_JOINTS]]) {
    for t in 1..quats.len() {
        let (done, rest) = quats.split_at_mut(t);
        for (q, prev) in rest[0].iter_mut().zip(&done[t - 1]) {
            if qdot(*q, *prev) < 0.0 {
                *q = q.map(|c| -c);
            }
        }
    }
}

/// Integrates the root rotation and position from feature rows (HumanML3D's
/// `recover_root_rot_pos`): per-row heading quaternions and root positions.
pub fn recover_root(features: &Features) -> (Vec<Quat>, Vec<V3>) {
    let rows = features.rows();
    let mut rot = Vec::with_capacity(rows);
    let mut pos = Vec::with_capacity(rows);
    let (mut angle, mut xz) = (0.0f64, [0.0f64; 3]);
    for t in 0..rows {
        if t > 0 {
            let prev = features.row(t - 1);
            angle += prev[layout::ROOT_YAW_VEL] as f64;
            let q = [angle.cos(), 0.0, angle.sin(), 0.0];
            let step = [
                prev[layout::ROOT_XZ_VEL.start] as f64,
                0.0,
                prev[layout::ROOT_XZ_VEL.start + 1] as f64,
            ];
            xz = add(xz, qrot(qinv(q), step));
        }
        let q = [angle.cos(), 0.0, angle.sin(), 0.0];
        rot.push(q);
        pos.push([xz[0], features.row(t)[layout::ROOT_HEIGHT] as f64, xz[2]]);
    }
    (rot, pos)
}

/// Joint positions from feature rows (HumanML3D's `recover_from_ric`): one pose per row,
/// in the canonical frame of [`Encoded::canonical`].
pub fn recover_from_ric(features: &Features) -> Vec<Pose> {
    let (rot, root) = recover_root(features);
    (0..features.rows())
        .map(|t| {
            let row = features.row(t);
            let inv = qinv(rot[t]);
            let mut pose = [[0.0f32; 3]; NUM_JOINTS];
            pose[0] = root[t].map(|c| c as f32);
            for (j, slot) in pose.iter_mut().enumerate().skip(1) {
                let c = layout::RIC.start + (j - 1) * 3;
                let local = [row[c] as f64, row[c + 1] as f64, row[c + 2] as f64];
                let v = qrot(inv, local);
                *slot = [
                    (v[0] + root[t][0]) as f32,
                    v[1] as f32,
                    (v[2] + root[t][2]) as f32,
                ];
            }
            pose
        })
        .collect()
}
