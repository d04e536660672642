//! Plausibility measures of a motion: foot skate, joint speed and acceleration, bone length
//! constancy. Used to compare the procedural corpus with real mocap.

use bibo_core::skeleton::{Joint, NUM_JOINTS, PARENTS};
use serde::Serialize;

use crate::features::{Pose, FPS};

/// A toe joint within this height of the clip's floor counts as on the ground.
pub const CONTACT_HEIGHT: f32 = 0.05;
/// Horizontal toe speed above which a grounded frame counts as skating (m/s).
pub const SKATE_SPEED: f32 = 0.5;

/// Plausibility figures of one or more clips.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MotionStats {
    /// Frames (pairs of consecutive frames) measured.
    pub frames: usize,
    /// Fraction of grounded toe frames whose horizontal speed exceeds [`SKATE_SPEED`].
    pub skate_ratio: f32,
    /// Mean horizontal speed of grounded toes (m/s): 0 for perfectly planted feet.
    pub grounded_toe_speed: f32,
    /// Mean joint speed over all joints and frames (m/s).
    pub mean_joint_speed: f32,
    /// 95th percentile of joint speed (m/s).
    pub p95_joint_speed: f32,
    /// Mean joint acceleration magnitude (m/s²).
    pub mean_joint_accel: f32,
    /// 95th percentile of joint acceleration magnitude (m/s²).
    pub p95_joint_accel: f32,
    /// Largest relative spread `(max − min) / mean` of any bone's length.
    pub max_bone_spread: f32,
    /// Mean horizontal pelvis speed (m/s).
    pub mean_root_speed: f32,
}

fn dist(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

fn percentile(values: &mut [f32], q: f32) -> f32 {
    if values.is_empty() {
        return 0.0;
    }
    values.sort_by(|a, b| a.total_cmp(b));
    values[((values.len() - 1) as f32 * q).round() as usize]
}

/// Measures `clips` (each at 20 fps, Y up) together.
pub fn measure(clips: &[&[Pose]]) -> MotionStats {
    let dt = 1.0 / FPS;
    let (mut grounded, mut skating, mut toe_speed_sum) = (0usize, 0usize, 0.0f32);
    let (mut speeds, mut accels) = (Vec::new(), Vec::new());
    let (mut root_path, mut root_time) = (0.0f32, 0.0f32);
    let mut max_bone_spread = 0.0f32;
    let mut frames = 0usize;
    for clip in clips {
        if clip.len() < 3 {
            continue;
        }
        let floor = clip
            .iter()
            .flat_map(|p| p.iter().map(|v| v[1]))
            .fold(f32::INFINITY, f32::min);
        for w in clip.windows(2) {
            frames += 1;
            for toe in [Joint::LeftFoot as usize, Joint::RightFoot as usize] {
                let (a, b) = (w[0][toe], w[1][toe]);
                if a[1] - floor < CONTACT_HEIGHT && b[1] - floor < CONTACT_HEIGHT {
                    let v = ((b[0] - a[0]).powi(2) + (b[2] - a[2]).powi(2)).sqrt() / dt;
                    grounded += 1;
                    toe_speed_sum += v;
                    if v > SKATE_SPEED {
                        skating += 1;
                    }
                }
            }
            speeds.extend(w[0].iter().zip(&w[1]).map(|(a, b)| dist(*a, *b) / dt));
            let (a, b) = (w[0][0], w[1][0]);
            root_path += ((b[0] - a[0]).powi(2) + (b[2] - a[2]).powi(2)).sqrt();
            root_time += dt;
        }
        for w in clip.windows(3) {
            for ((a, b), c) in w[0].iter().zip(&w[1]).zip(&w[2]) {
                let acc = [0, 1, 2].map(|k| (c[k] - 2.0 * b[k] + a[k]) / (dt * dt));
                accels.push((acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2]).sqrt());
            }
        }
        for (j, parent) in PARENTS.iter().enumerate() {
            if let Some(p) = parent {
                let lengths: Vec<f32> = clip.iter().map(|pose| dist(pose[j], pose[*p])).collect();
                let mean = lengths.iter().sum::<f32>() / lengths.len() as f32;
                let (lo, hi) = lengths
                    .iter()
                    .fold((f32::INFINITY, 0.0f32), |(lo, hi), &l| {
                        (lo.min(l), hi.max(l))
                    });
                if mean > 1e-6 {
                    max_bone_spread = max_bone_spread.max((hi - lo) / mean);
                }
            }
        }
    }
    let mean = |v: &[f32]| {
        if v.is_empty() {
            0.0
        } else {
            v.iter().sum::<f32>() / v.len() as f32
        }
    };
    MotionStats {
        frames,
        skate_ratio: if grounded > 0 {
            skating as f32 / grounded as f32
        } else {
            0.0
        },
        grounded_toe_speed: if grounded > 0 {
            toe_speed_sum / grounded as f32
        } else {
            0.0
        },
        mean_joint_speed: mean(&speeds),
        p95_joint_speed: percentile(&mut speeds, 0.95),
        mean_joint_accel: mean(&accels),
        p95_joint_accel: percentile(&mut accels, 0.95),
        max_bone_spread,
        mean_root_speed: if root_time > 0.0 {
            root_path / root_time
        } else {
            0.0
        },
    }
}

/// Balance and joint-range figures of one or more clips.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PostureStats {
    /// Frames with at least one grounded foot.
    pub grounded_frames: usize,
    /// Mean horizontal distance of the centre of mass (mean of the joints) outside the
    /// support polygon of the grounded feet (0 when inside).
    pub mean_com_outside: f32,
    /// 95th percentile of that distance.
    pub p95_com_outside: f32,
    /// Largest knee flexion (degrees, 0 = straight).
    pub max_knee_flexion: f32,
    /// Largest elbow flexion (degrees).
    pub max_elbow_flexion: f32,
    /// Frames where a bent knee points backwards (against its foot's direction).
    pub backward_knee_frames: usize,
}

type P2 = [f32; 2];

fn cross2(o: P2, a: P2, b: P2) -> f32 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Convex hull (counter-clockwise) of a few points, by the monotone chain.
fn hull(mut pts: Vec<P2>) -> Vec<P2> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let mut out: Vec<P2> = Vec::new();
    for pass in 0..2 {
        let start = out.len();
        let iter: Box<dyn Iterator<Item = &P2>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while out.len() >= start + 2 && cross2(out[out.len() - 2], out[out.len() - 1], p) <= 0.0
            {
                out.pop();
            }
            out.push(p);
        }
        out.pop();
    }
    out
}

fn segment_distance(p: P2, a: P2, b: P2) -> f32 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}

/// Distance of `p` outside the convex polygon `poly` (0 inside).
fn outside_distance(p: P2, poly: &[P2]) -> f32 {
    match poly.len() {
        0 => f32::INFINITY,
        1 => ((p[0] - poly[0][0]).powi(2) + (p[1] - poly[0][1]).powi(2)).sqrt(),
        n => {
            let inside = n >= 3 && (0..n).all(|i| cross2(poly[i], poly[(i + 1) % n], p) >= 0.0);
            if inside {
                0.0
            } else {
                (0..n)
                    .map(|i| segment_distance(p, poly[i], poly[(i + 1) % n]))
                    .fold(f32::INFINITY, f32::min)
            }
        }
    }
}

fn flexion(a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> f32 {
    let u = [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
    let v = [c[0] - b[0], c[1] - b[1], c[2] - b[2]];
    let cos = (u[0] * v[0] + u[1] * v[1] + u[2] * v[2]) / (dist(a, b) * dist(c, b)).max(1e-9);
    180.0 - cos.clamp(-1.0, 1.0).acos().to_degrees()
}

/// Measures balance over the grounded feet and the knee/elbow ranges of `clips`.
pub fn posture(clips: &[&[Pose]]) -> PostureStats {
    let legs = [
        (
            Joint::LeftHip,
            Joint::LeftKnee,
            Joint::LeftAnkle,
            Joint::LeftFoot,
        ),
        (
            Joint::RightHip,
            Joint::RightKnee,
            Joint::RightAnkle,
            Joint::RightFoot,
        ),
    ];
    let arms = [
        (Joint::LeftShoulder, Joint::LeftElbow, Joint::LeftWrist),
        (Joint::RightShoulder, Joint::RightElbow, Joint::RightWrist),
    ];
    let mut outside = Vec::new();
    let (mut knee_max, mut elbow_max, mut backward) = (0.0f32, 0.0f32, 0usize);
    for clip in clips {
        let floor = clip
            .iter()
            .flat_map(|p| p.iter().map(|v| v[1]))
            .fold(f32::INFINITY, f32::min);
        for pose in clip.iter() {
            let mut support = Vec::new();
            for &(hip, knee, ankle, toe) in &legs {
                let (h, k, a, t) = (
                    pose[hip as usize],
                    pose[knee as usize],
                    pose[ankle as usize],
                    pose[toe as usize],
                );
                let bend = flexion(h, k, a);
                knee_max = knee_max.max(bend);
                // The knee's offset from the hip–ankle line, against the foot's direction.
                let along = [a[0] - h[0], a[1] - h[1], a[2] - h[2]];
                let l2 =
                    (along[0] * along[0] + along[1] * along[1] + along[2] * along[2]).max(1e-9);
                let s = ((k[0] - h[0]) * along[0]
                    + (k[1] - h[1]) * along[1]
                    + (k[2] - h[2]) * along[2])
                    / l2;
                let off = [k[0] - h[0] - s * along[0], k[2] - h[2] - s * along[2]];
                let foot = [t[0] - a[0], t[2] - a[2]];
                if bend > 15.0 && off[0] * foot[0] + off[1] * foot[1] < -0.01 {
                    backward += 1;
                }
                if t[1] - floor < CONTACT_HEIGHT {
                    support.push([a[0], a[2]]);
                    support.push([t[0], t[2]]);
                }
            }
            for &(s, e, w) in &arms {
                elbow_max = elbow_max.max(flexion(
                    pose[s as usize],
                    pose[e as usize],
                    pose[w as usize],
                ));
            }
            if !support.is_empty() {
                let n = NUM_JOINTS as f32;
                let com = [
                    pose.iter().map(|v| v[0]).sum::<f32>() / n,
                    pose.iter().map(|v| v[2]).sum::<f32>() / n,
                ];
                outside.push(outside_distance(com, &hull(support)));
            }
        }
    }
    let grounded_frames = outside.len();
    let mean = if outside.is_empty() {
        0.0
    } else {
        outside.iter().sum::<f32>() / outside.len() as f32
    };
    PostureStats {
        grounded_frames,
        mean_com_outside: mean,
        p95_com_outside: percentile(&mut outside, 0.95),
        max_knee_flexion: knee_max,
        max_elbow_flexion: elbow_max,
        backward_knee_frames: backward,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_outside_a_square_support() {
        let square = hull(vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
        ]);
        assert_eq!(square.len(), 4);
        assert_eq!(outside_distance([0.5, 0.5], &square), 0.0);
        assert!((outside_distance([1.5, 0.5], &square) - 0.5).abs() < 1e-6);
        assert!(
            (outside_distance([0.5, 0.0], &hull(vec![[0.0, 1.0], [1.0, 1.0]])) - 1.0).abs() < 1e-6
        );
    }

    #[test]
    fn flexion_of_straight_and_right_angles() {
        assert!(flexion([0.0, 1.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.0, 0.0]).abs() < 1e-3);
        assert!((flexion([0.0, 1.0, 0.0], [0.0, 0.5, 0.0], [0.0, 0.5, 0.5]) - 90.0).abs() < 1e-3);
    }
}
