//! A clip script: per-frame channels (root path, gait, trunk angles, hand and foot
//! targets) that the motion kinds fill, and their evaluation into joint positions.

use super::body::{body_to_world, shoulders, solve, Body, PoseSpec};
use super::gait::{plan_feet, Anchor, Gait};
use crate::features::{Pose, FPS};
use crate::quat::{add, lerp, qrot, sub, V3};

/// Per-frame channels of one clip. Targets are in the anchor's body frame (x left, y up,
/// z forward, origin on the ground under the root), so stationary actions stay put.
#[derive(Debug, Clone)]
pub struct Script {
    /// The root path.
    pub anchor: Vec<Anchor>,
    /// Stepping style per frame.
    pub gait: Vec<Gait>,
    /// Foot that leads a stepping window starting at each frame.
    pub lead: Vec<usize>,
    /// Pelvis offset from its standing position (body frame).
    pub pelvis_offset: Vec<V3>,
    /// Heading of the body relative to the anchor's.
    pub yaw_offset: Vec<f64>,
    /// See [`PoseSpec::pelvis_pitch`].
    pub pelvis_pitch: Vec<f64>,
    /// See [`PoseSpec::trunk_pitch`].
    pub trunk_pitch: Vec<f64>,
    /// See [`PoseSpec::trunk_roll`].
    pub trunk_roll: Vec<f64>,
    /// See [`PoseSpec::trunk_twist`].
    pub trunk_twist: Vec<f64>,
    /// See [`PoseSpec::head_pitch`].
    pub head_pitch: Vec<f64>,
    /// Wrist targets (body frame), left then right.
    pub wrist_target: [Vec<V3>; 2],
    /// Blend from the swinging arm (0) to the wrist target (1).
    pub wrist_weight: [Vec<f64>; 2],
    /// Ankle targets (body frame), left then right.
    pub ankle_target: [Vec<V3>; 2],
    /// Blend from the planned foot (0) to the ankle target (1).
    pub ankle_weight: [Vec<f64>; 2],
    /// Arm swing gain (1 for walking).
    pub arm_swing: Vec<f64>,
    /// Frames whose key-joint positions become control labels.
    pub key_frames: Vec<usize>,
}

impl Script {
    /// A script of `frames` frames standing still at the origin, facing `yaw`.
    pub fn standing(frames: usize, yaw: f64) -> Script {
        let anchor = Anchor {
            ground: [0.0; 3],
            yaw,
        };
        let zeros = vec![0.0; frames];
        let zero3 = vec![[0.0; 3]; frames];
        Script {
            anchor: vec![anchor; frames],
            gait: vec![Gait::walk(1.0); frames],
            lead: vec![0; frames],
            pelvis_offset: zero3.clone(),
            yaw_offset: zeros.clone(),
            pelvis_pitch: zeros.clone(),
            trunk_pitch: vec![0.03; frames],
            trunk_roll: zeros.clone(),
            trunk_twist: zeros.clone(),
            head_pitch: zeros.clone(),
            wrist_target: [zero3.clone(), zero3.clone()],
            wrist_weight: [zeros.clone(), zeros.clone()],
            ankle_target: [zero3.clone(), zero3],
            ankle_weight: [zeros.clone(), zeros],
            arm_swing: vec![1.0; frames],
            key_frames: Vec::new(),
        }
    }

    /// Drops frames from `frames` on.
    pub fn truncate(&mut self, frames: usize) {
        self.anchor.truncate(frames);
        self.gait.truncate(frames);
        self.lead.truncate(frames);
        self.pelvis_offset.truncate(frames);
        for channel in [
            &mut self.yaw_offset,
            &mut self.pelvis_pitch,
            &mut self.trunk_pitch,
            &mut self.trunk_roll,
            &mut self.trunk_twist,
            &mut self.head_pitch,
            &mut self.arm_swing,
        ] {
            channel.truncate(frames);
        }
        for side in 0..2 {
            self.wrist_target[side].truncate(frames);
            self.wrist_weight[side].truncate(frames);
            self.ankle_target[side].truncate(frames);
            self.ankle_weight[side].truncate(frames);
        }
        self.key_frames.retain(|&f| f < frames);
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.anchor.len()
    }

    /// Whether the script has no frames.
    pub fn is_empty(&self) -> bool {
        self.anchor.is_empty()
    }

    /// Time of frame `f` in seconds.
    pub fn time(f: usize) -> f64 {
        f as f64 / FPS as f64
    }

    /// Sets `channel[f] = value(t)` for frames from `from` on.
    pub fn fill<T>(channel: &mut [T], from: usize, value: impl Fn(f64) -> T) {
        for (f, slot) in channel.iter_mut().enumerate().skip(from) {
            *slot = value(Script::time(f));
        }
    }

    /// Evaluates the script on `body` into joint positions.
    pub fn evaluate(&self, body: &Body) -> Vec<Pose> {
        let n = self.len();
        let fps = FPS as f64;
        let feet = plan_feet(body, &self.anchor, &self.gait, &self.lead, fps);
        let h0 = body.standing_pelvis_height();
        let sway = support_sway(&self.anchor, &feet.ankles, &feet.planted);
        let mut specs: Vec<PoseSpec> = (0..n)
            .map(|f| {
                let a = self.anchor[f];
                let world = |v: V3| add(a.ground, body_to_world(a.yaw, v));
                let mut ankles = feet.ankles[f];
                let mut foot_yaw = feet.foot_yaw[f];
                for side in 0..2 {
                    let w = self.ankle_weight[side][f];
                    if w > 0.0 {
                        ankles[side] = lerp(ankles[side], world(self.ankle_target[side][f]), w);
                        let own = a.yaw + self.yaw_offset[f];
                        foot_yaw[side] += (own - foot_yaw[side]) * w;
                    }
                }
                let mut offset = self.pelvis_offset[f];
                offset[1] += h0;
                PoseSpec {
                    pelvis: add(world(offset), sway[f]),
                    yaw: a.yaw + self.yaw_offset[f],
                    pelvis_pitch: self.pelvis_pitch[f],
                    trunk_pitch: self.trunk_pitch[f],
                    trunk_roll: self.trunk_roll[f],
                    trunk_twist: self.trunk_twist[f],
                    head_pitch: self.head_pitch[f],
                    ankles,
                    foot_yaw,
                    foot_pitch: feet.foot_pitch[f],
                    wrists: [[0.0; 3]; 2],
                }
            })
            .collect();
        // Planted and scripted feet must be reached; a swinging foot may fall short of its
        // path (the IK stretches towards it) rather than drag the pelvis down.
        let bearing: Vec<[bool; 2]> = (0..n)
            .map(|f| [0, 1].map(|side| feet.planted[f][side] || self.ankle_weight[side][f] > 0.0))
            .collect();
        keep_legs_reachable(body, &mut specs, &bearing);
        for (f, spec) in specs.iter_mut().enumerate() {
            let a = self.anchor[f];
            let sh = shoulders(body, spec);
            let chest = spec.chest_rotation();
            for side in 0..2 {
                // The arm swings against the opposite leg.
                let other = spec.ankles[1 - side];
                let ahead = crate::quat::dot(
                    sub(other, spec.pelvis),
                    body_to_world(spec.yaw, [0.0, 0.0, 1.0]),
                );
                let angle = (1.1 * ahead * self.arm_swing[f]).clamp(-0.7, 0.9);
                let bend = 0.15 + 0.6 * (self.arm_swing[f] - 1.0).max(0.0);
                let sign = if side == 0 { 1.0 } else { -1.0 };
                let reach = body.arm() * (0.97 - 0.12 * bend);
                let hang = qrot(
                    chest,
                    [
                        sign * 0.06,
                        -reach * angle.cos(),
                        reach * angle.sin() + bend * 0.1,
                    ],
                );
                let target = add(a.ground, body_to_world(a.yaw, self.wrist_target[side][f]));
                let forward = body_to_world(spec.yaw, [0.0, 0.0, 1.0]);
                spec.wrists[side] = add(
                    sh[side],
                    arc_blend(
                        hang,
                        sub(target, sh[side]),
                        self.wrist_weight[side][f],
                        forward,
                    ),
                );
            }
        }
        specs.iter().map(|s| solve(body, s)).collect()
    }
}

/// Blends two shoulder-to-wrist vectors by direction and length separately, so a hand
/// moving from hanging to overhead sweeps round in front of the body instead of folding
/// the arm through the shoulder.
fn arc_blend(from: V3, to: V3, w: f64, forward: V3) -> V3 {
    use crate::quat::{dot, norm, normalize, scale};
    let (d0, d1) = (normalize(from), normalize(to));
    let opposition = 0.5 * (1.0 - dot(d0, d1));
    let bulge = scale(forward, opposition * (std::f64::consts::PI * w).sin());
    let dir = normalize(add(lerp(d0, d1, w), bulge));
    scale(dir, norm(from) + (norm(to) - norm(from)) * w)
}

/// Lateral shift of the pelvis towards the supporting feet (centre of mass over support),
/// smoothed over time.
fn support_sway(anchor: &[Anchor], ankles: &[[V3; 2]], planted: &[[bool; 2]]) -> Vec<V3> {
    let n = anchor.len();
    let mut raw = vec![[0.0; 3]; n];
    let mut last = [0.0; 3];
    for f in 0..n {
        let feet: Vec<V3> = (0..2)
            .filter(|&s| planted[f][s])
            .map(|s| ankles[f][s])
            .collect();
        if !feet.is_empty() {
            let mut c = [0.0; 3];
            for p in &feet {
                c = add(c, *p);
            }
            c = crate::quat::scale(c, 1.0 / feet.len() as f64);
            let d = sub(c, anchor[f].ground);
            let left = body_to_world(anchor[f].yaw, [1.0, 0.0, 0.0]);
            let lateral = crate::quat::dot(d, left);
            last = crate::quat::scale(left, 0.35 * lateral);
        }
        raw[f] = last;
    }
    gaussian_blur3(&raw, 3.0)
}

fn gaussian_blur3(x: &[V3], sigma: f64) -> Vec<V3> {
    let radius = (3.0 * sigma).ceil() as isize;
    let last = x.len() as isize - 1;
    (0..x.len() as isize)
        .map(|t| {
            let (mut acc, mut total) = ([0.0; 3], 0.0);
            for k in -radius..=radius {
                let w = (-0.5 * (k * k) as f64 / (sigma * sigma)).exp();
                acc = add(
                    acc,
                    crate::quat::scale(x[(t + k).clamp(0, last) as usize], w),
                );
                total += w;
            }
            crate::quat::scale(acc, 1.0 / total)
        })
        .collect()
}

/// Lowers the pelvis where a bearing leg could not reach its ankle target, smoothly: the allowed
/// height (the scripted one, capped by reach) is eroded over ±3 frames and then blurred over
/// the same radius, so the result is smooth and never exceeds the allowed height.
fn keep_legs_reachable(body: &Body, specs: &mut [PoseSpec], bearing: &[[bool; 2]]) {
    let reach = 0.985 * body.leg();
    let allowed: Vec<f64> = specs
        .iter()
        .zip(bearing)
        .map(|(s, bearing)| {
            let hips = super::body::hips(body, s);
            let mut y = s.pelvis[1];
            for side in (0..2).filter(|&side| bearing[side]) {
                let d = sub(s.ankles[side], hips[side]);
                let horizontal = (d[0] * d[0] + d[2] * d[2]).sqrt();
                if horizontal < reach {
                    let max_drop = (reach * reach - horizontal * horizontal).sqrt();
                    let max_y = s.pelvis[1] - (hips[side][1] - s.ankles[side][1]) + max_drop;
                    y = y.min(max_y);
                }
            }
            y
        })
        .collect();
    let n = specs.len() as isize;
    let r = 3isize;
    let eroded: Vec<f64> = (0..n)
        .map(|t| {
            (t - r..=t + r)
                .map(|k| allowed[k.clamp(0, n - 1) as usize])
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    for t in 0..n {
        let (mut acc, mut total) = (0.0, 0.0);
        for k in -r..=r {
            let w = (-0.5 * (k * k) as f64 / 2.25).exp();
            acc += w * eroded[(t + k).clamp(0, n - 1) as usize];
            total += w;
        }
        specs[t as usize].pelvis[1] = acc / total;
    }
}
