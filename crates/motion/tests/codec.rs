//! Codec behaviour on synthetic motion: round trips, causality, contacts and conventions.

use bibo_core::skeleton::{NUM_JOINTS, PARENTS};
use bibo_motion::codec::{encode, recover_from_ric, CodecError, CodecMode};
use bibo_motion::features::{layout, Pose};
use bibo_motion::quat::{add, axis_angle, qmul, qrot, yaw_quat, Quat, IDENTITY, V3};

/// Rough SMPL rest offsets (metres, parent to child, Y up, facing +Z, left = +X).
const REST: [V3; NUM_JOINTS] = [
    [0.0, 0.95, 0.0],
    [0.09, -0.08, 0.0],
    [-0.09, -0.08, 0.0],
    [0.0, 0.11, 0.0],
    [0.0, -0.40, 0.0],
    [0.0, -0.40, 0.0],
    [0.0, 0.13, 0.0],
    [0.0, -0.41, -0.03],
    [0.0, -0.41, -0.03],
    [0.0, 0.05, 0.02],
    [0.0, -0.05, 0.12],
    [0.0, -0.05, 0.12],
    [0.0, 0.21, -0.02],
    [0.07, 0.12, 0.0],
    [-0.07, 0.12, 0.0],
    [0.0, 0.09, 0.04],
    [0.11, 0.03, 0.0],
    [-0.11, 0.03, 0.0],
    [0.0, -0.26, 0.0],
    [0.0, -0.26, 0.0],
    [0.0, -0.25, 0.0],
    [0.0, -0.25, 0.0],
];

/// A walk along a curve with swinging limbs and a body that turns as it goes.
fn synthetic_walk(frames: usize, turn_per_frame: f64) -> Vec<Pose> {
    (0..frames)
        .map(|t| {
            let tf = t as f64;
            let yaw = 0.4 + turn_per_frame * tf;
            let phase = tf * 0.6;
            let mut local = [IDENTITY; NUM_JOINTS];
            let x = [1.0, 0.0, 0.0];
            local[1] = axis_angle(x, 0.4 * phase.sin());
            local[2] = axis_angle(x, -0.4 * phase.sin());
            local[4] = axis_angle(x, 0.5 * (1.0 + phase.cos()));
            local[5] = axis_angle(x, 0.5 * (1.0 - phase.cos()));
            local[16] = axis_angle([0.0, 0.0, 1.0], 0.3 + 0.1 * phase.sin());
            local[18] = axis_angle(x, -0.6 - 0.3 * phase.cos());
            local[3] = axis_angle([0.0, 1.0, 0.0], 0.1 * phase.sin());
            let root_rot = yaw_quat(yaw);
            let root = [0.7 * (0.05 * tf).sin(), 0.02 * phase.cos(), 0.04 * tf];
            let mut global_rot: [Quat; NUM_JOINTS] = [IDENTITY; NUM_JOINTS];
            let mut pos = [[0.0f64; 3]; NUM_JOINTS];
            for j in 0..NUM_JOINTS {
                match PARENTS[j] {
                    None => {
                        global_rot[j] = qmul(root_rot, local[j]);
                        pos[j] = add(root, REST[0]);
                    }
                    Some(p) => {
                        pos[j] = add(pos[p], qrot(global_rot[p], REST[j]));
                        global_rot[j] = qmul(global_rot[p], local[j]);
                    }
                }
            }
            pos.map(|v| v.map(|c| c as f32))
        })
        .collect()
}

fn max_error(a: &[Pose], b: &[Pose]) -> f32 {
    a.iter()
        .zip(b)
        .flat_map(|(pa, pb)| pa.iter().zip(pb.iter()))
        .map(|(u, v)| {
            ((u[0] - v[0]).powi(2) + (u[1] - v[1]).powi(2) + (u[2] - v[2]).powi(2)).sqrt()
        })
        .fold(0.0, f32::max)
}

fn round_trip_error(mode: CodecMode) -> f32 {
    let frames = synthetic_walk(120, 0.03);
    let encoded = encode(&frames, mode).unwrap();
    assert_eq!(encoded.features.rows(), 119);
    let recovered = recover_from_ric(&encoded.features);
    max_error(&recovered, &encoded.canonical[..119])
}

#[test]
fn dataset_exact_round_trip_within_1e5_m() {
    let err = round_trip_error(CodecMode::DatasetExact);
    assert!(err < 1e-5, "max error {err} m");
}

#[test]
fn causal_round_trip_within_1e5_m() {
    let err = round_trip_error(CodecMode::Causal { floor_height: 0.0 });
    assert!(err < 1e-5, "max error {err} m");
}

#[test]
fn canonical_frame_starts_at_origin_facing_z_on_the_floor() {
    let frames = synthetic_walk(60, 0.02);
    let enc = encode(&frames, CodecMode::DatasetExact).unwrap();
    let p0 = enc.canonical[0];
    assert!(p0[0][0].abs() < 1e-6 && p0[0][2].abs() < 1e-6);
    let lowest = enc
        .canonical
        .iter()
        .flat_map(|p| p.iter().map(|v| v[1]))
        .fold(f32::INFINITY, f32::min);
    assert!(lowest.abs() < 1e-6, "floor at {lowest}");
    // Facing +Z: the left hip lies towards +X of the right hip.
    assert!(p0[1][0] > p0[2][0]);
    assert!((p0[1][2] - p0[2][2]).abs() < 1e-5);
}

#[test]
fn causal_rows_ignore_frames_after_the_next() {
    let frames = synthetic_walk(80, 0.03);
    let mode = CodecMode::Causal { floor_height: 0.0 };
    let base = encode(&frames, mode).unwrap().features;
    for t in [0usize, 10, 40, 77] {
        let mut changed = frames.clone();
        for frame in &mut changed[t + 2..] {
            for v in frame.iter_mut() {
                v[0] += 0.3;
                v[2] -= 0.2;
            }
            frame[20][1] += 0.4;
        }
        let feats = encode(&changed, mode).unwrap().features;
        for row in 0..=t {
            assert_eq!(
                feats.row(row),
                base.row(row),
                "row {row} changed by frames >= {}",
                t + 2
            );
        }
        // Frame t + 1 itself does matter to row t (velocities), so the check above can fail.
        let mut next_changed = frames.clone();
        next_changed[t + 1][20][1] += 0.4;
        let feats = encode(&next_changed, mode).unwrap().features;
        assert_ne!(feats.row(t), base.row(t));
    }
}

#[test]
fn dataset_exact_smoothing_looks_ahead() {
    // The Gaussian-smoothed facing makes early rows depend on later frames: the reason the
    // causal mode exists.
    let frames = synthetic_walk(80, 0.0);
    let base = encode(&frames, CodecMode::DatasetExact).unwrap().features;
    let mut turned = frames.clone();
    for frame in &mut turned[40..] {
        for v in frame.iter_mut() {
            let r = qrot(yaw_quat(0.8), [v[0] as f64, v[1] as f64, v[2] as f64]);
            *v = r.map(|c| c as f32);
        }
    }
    let feats = encode(&turned, CodecMode::DatasetExact).unwrap().features;
    assert_ne!(feats.row(5)[layout::RIC], base.row(5)[layout::RIC]);
}

#[test]
fn yaw_velocity_is_minus_half_the_turn_per_frame() {
    // A rigid body turning in place by +0.05 rad per frame (counter-clockwise seen from
    // above): the heading that undoes it turns by -0.05, and HumanML3D stores asin(q_y) of
    // that step, -0.025.
    let rest = synthetic_walk(1, 0.0)[0];
    let frames: Vec<Pose> = (0..30)
        .map(|t| {
            rest.map(|v| {
                let r = qrot(
                    yaw_quat(0.05 * t as f64),
                    [v[0] as f64, v[1] as f64, v[2] as f64],
                );
                r.map(|c| c as f32)
            })
        })
        .collect();
    let feats = encode(&frames, CodecMode::Causal { floor_height: 0.0 })
        .unwrap()
        .features;
    for t in 0..feats.rows() {
        let w = feats.row(t)[layout::ROOT_YAW_VEL];
        assert!((w + 0.025).abs() < 1e-5, "row {t}: {w}");
    }
}

#[test]
fn still_feet_are_in_contact_and_fast_feet_are_not() {
    let mut frames = vec![synthetic_walk(1, 0.0)[0]; 10];
    for (t, frame) in frames.iter_mut().enumerate() {
        // Left ankle and foot move 0.1 m per frame (0.01 m² > 0.002); the right foot stays.
        frame[7][2] += 0.1 * t as f32;
        frame[10][2] += 0.1 * t as f32;
    }
    let feats = encode(&frames, CodecMode::Causal { floor_height: 0.0 })
        .unwrap()
        .features;
    for t in 0..feats.rows() {
        assert_eq!(&feats.row(t)[layout::FOOT_CONTACT], &[0.0, 0.0, 1.0, 1.0]);
    }
}

#[test]
fn too_short_and_non_finite_input_are_errors() {
    let one = synthetic_walk(1, 0.0);
    assert_eq!(
        encode(&one, CodecMode::DatasetExact).unwrap_err(),
        CodecError::TooShort(1)
    );
    let mut bad = synthetic_walk(5, 0.0);
    bad[3][12][1] = f32::NAN;
    assert_eq!(
        encode(&bad, CodecMode::DatasetExact).unwrap_err(),
        CodecError::NotFinite {
            frame: 3,
            joint: 12
        }
    );
}
