//! The motion pieces a clip is assembled from. Each piece animates a [`Script`] from a start
//! time, returns when it ends, and describes itself for the captions.

use std::f64::consts::{FRAC_PI_2, PI};

use super::body::{shoulders, Body, PoseSpec};
use super::captions::Phrase;
use super::gait::{Anchor, Gait};
use super::rng::Rng;
use super::script::Script;
use crate::features::FPS;
use crate::quat::{add, qrot, sub, yaw_quat, V3};
use crate::track::{ease, Track};

/// Frame index of time `t`.
pub fn frame(t: f64) -> usize {
    (t * FPS as f64).round() as usize
}

/// Animates `channel` from its value at `t0` through `keys` (offset from `t0`, value),
/// holding the last value to the end of the clip.
pub fn animate<T: crate::track::Blend>(channel: &mut [T], t0: f64, keys: &[(f64, T)]) {
    let f0 = frame(t0).min(channel.len().saturating_sub(1));
    let mut track = Track::constant(channel[f0]);
    track.push(t0, channel[f0]);
    for &(dt, v) in keys {
        track.push(t0 + dt, v);
    }
    Script::fill(channel, f0, |t| track.at(t));
}

/// A 0→1→0 envelope: rises over `[a, a + rin]`, falls over `[b − rout, b]`.
pub fn envelope(t: f64, a: f64, b: f64, rin: f64, rout: f64) -> f64 {
    if t <= a || t >= b {
        0.0
    } else {
        ease((t - a) / rin).min(ease((b - t) / rout))
    }
}

/// Moves the anchor from `t0` for `duration` s with body-frame velocity `vel(τ)` (x left,
/// z forward, m/s) and turn rate `turn(τ)` (rad/s), τ measured from `t0`; holds after.
pub fn drive(
    s: &mut Script,
    t0: f64,
    duration: f64,
    vel: impl Fn(f64) -> (f64, f64),
    turn: impl Fn(f64) -> f64,
) {
    let dt = 1.0 / FPS as f64;
    let (f0, f1) = (frame(t0), frame(t0 + duration).min(s.len() - 1));
    let mut a = s.anchor[f0];
    for f in f0 + 1..s.len() {
        if f <= f1 {
            let tau = (f - f0) as f64 * dt;
            let (vx, vz) = vel(tau);
            let step = qrot(yaw_quat(a.yaw), [vx * dt, 0.0, vz * dt]);
            a = Anchor {
                ground: add(a.ground, step),
                yaw: a.yaw + turn(tau) * dt,
            };
        }
        s.anchor[f] = a;
    }
}

/// Sets the gait from `t0` on.
pub fn set_gait(s: &mut Script, t0: f64, gait: Gait, lead: usize) {
    let f0 = frame(t0).min(s.len() - 1);
    Script::fill(&mut s.gait, f0, |_| gait);
    Script::fill(&mut s.lead, f0, |_| lead);
}

fn speed_word(v: f64) -> &'static str {
    if v < 0.7 {
        "slowly"
    } else if v > 1.25 {
        "quickly"
    } else {
        ""
    }
}

/// The body-frame shoulder positions of `body` standing upright at the anchor.
fn standing_shoulders(body: &Body) -> [V3; 2] {
    let spec = standing_spec(body, 0.0, 0.0);
    shoulders(body, &spec)
}

fn standing_spec(body: &Body, drop: f64, pitch: f64) -> PoseSpec {
    PoseSpec {
        pelvis: [0.0, body.standing_pelvis_height() - drop, 0.0],
        yaw: 0.0,
        pelvis_pitch: 0.4 * pitch,
        trunk_pitch: 0.6 * pitch,
        trunk_roll: 0.0,
        trunk_twist: 0.0,
        head_pitch: 0.0,
        ankles: [[0.0; 3]; 2],
        foot_yaw: [0.0; 2],
        foot_pitch: [0.0; 2],
        wrists: [[0.0; 3]; 2],
    }
}

/// Standing still with small breathing and weight-shift motion.
pub fn idle(s: &mut Script, rng: &mut Rng, t0: f64, duration: f64) -> (f64, Phrase) {
    let (amp, freq, phase) = (
        rng.range(0.004, 0.015),
        rng.range(0.15, 0.35),
        rng.range(0.0, PI),
    );
    let f0 = frame(t0);
    let base = s.pelvis_offset[f0];
    let end = t0 + duration;
    for f in f0..s.len().min(frame(end) + 1) {
        let t = Script::time(f) - t0;
        let w = envelope(t, 0.0, duration, 0.5, 0.5);
        s.pelvis_offset[f] = add(
            base,
            [w * amp * (2.0 * PI * freq * t + phase).sin(), 0.0, 0.0],
        );
        s.trunk_pitch[f] = 0.03 + w * 0.01 * (2.0 * PI * 0.25 * t).sin();
    }
    (end, Phrase::Idle)
}

/// Walking forward, straight, curved or turning on the way; `stop` ends standing.
pub fn walk(s: &mut Script, rng: &mut Rng, t0: f64, duration: f64, stop: bool) -> (f64, Phrase) {
    let v = rng.range(0.3, 1.6);
    let style = rng.below(3);
    let turn_dir = rng.sign();
    let curve = rng.range(0.25, 0.6) * turn_dir;
    let turn_total = rng.range(1.0, 2.0) * turn_dir;
    let ramp = 0.6 + 0.3 * v;
    set_gait(s, t0, Gait::walk(v), rng.below(2));
    let vel = move |tau: f64| {
        let w = envelope(
            tau,
            0.0,
            if stop { duration } else { duration + 10.0 },
            ramp,
            ramp,
        );
        (0.0, v * w)
    };
    let turn = move |tau: f64| match style {
        1 => {
            curve
                * envelope(
                    tau,
                    0.0,
                    duration + if stop { 0.0 } else { 10.0 },
                    ramp,
                    ramp,
                )
        }
        2 => {
            let (a, b) = (0.35 * duration, 0.75 * duration);
            let w = envelope(tau, a, b, 0.4 * (b - a), 0.4 * (b - a));
            turn_total / (0.6 * (b - a)) * w
        }
        _ => 0.0,
    };
    drive(s, t0, duration, vel, turn);
    let f0 = frame(t0);
    Script::fill(&mut s.trunk_pitch, f0, |t| {
        0.03 + 0.05 * v * envelope(t - t0, 0.0, if stop { duration } else { 1e3 }, ramp, ramp)
    });
    let path = match style {
        1 => super::captions::Path::Curve(turn_dir),
        2 => super::captions::Path::TurnOnTheWay(turn_dir),
        _ => super::captions::Path::Straight,
    };
    (
        t0 + duration,
        Phrase::Walk {
            speed: speed_word(v),
            path,
        },
    )
}

/// Walking backwards or sideways (`dir`: 0 back, 1 left, 2 right).
pub fn step_away(
    s: &mut Script,
    rng: &mut Rng,
    t0: f64,
    duration: f64,
    dir: usize,
) -> (f64, Phrase) {
    let v = rng.range(0.3, 0.75);
    let (vx, vz, lead) = match dir {
        0 => (0.0, -v, rng.below(2)),
        1 => (v, 0.0, 0),
        _ => (-v, 0.0, 1),
    };
    let mut gait = Gait::walk(v);
    if dir > 0 {
        gait.step_period = rng.range(0.55, 0.7);
        gait.swing = 0.75 * gait.step_period;
    }
    set_gait(s, t0, gait, lead);
    drive(
        s,
        t0,
        duration,
        move |tau| {
            let w = envelope(tau, 0.0, duration, 0.6, 0.6);
            (vx * w, vz * w)
        },
        |_| 0.0,
    );
    s.arm_swing[frame(t0)..].iter_mut().for_each(|g| *g = 0.4);
    let phrase = match dir {
        0 => Phrase::Backward {
            speed: speed_word(v + 0.3),
        },
        1 => Phrase::Sideways { left: true },
        _ => Phrase::Sideways { left: false },
    };
    (t0 + duration, phrase)
}

/// Running forward (speed scaled with leg length, so short bodies take no longer strides
/// than their legs allow).
pub fn run(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64, duration: f64) -> (f64, Phrase) {
    let v = rng.range(1.8, 3.0) * body.leg() / 0.81;
    set_gait(s, t0, Gait::run(v), rng.below(2));
    let ramp = 1.0;
    drive(
        s,
        t0,
        duration,
        move |tau| (0.0, v * envelope(tau, 0.0, duration, ramp, ramp)),
        |_| 0.0,
    );
    let f0 = frame(t0);
    let pitch = rng.range(0.12, 0.22);
    Script::fill(&mut s.trunk_pitch, f0, |t| {
        0.03 + pitch * envelope(t - t0, 0.0, duration, ramp, ramp)
    });
    Script::fill(&mut s.arm_swing, f0, |t| {
        1.0 + 0.8 * envelope(t - t0, 0.0, duration, ramp, ramp)
    });
    Script::fill(&mut s.pelvis_offset, f0, |t| {
        [
            0.0,
            -0.04 * envelope(t - t0, 0.0, duration, ramp, ramp),
            0.0,
        ]
    });
    (t0 + duration, Phrase::Run { fast: v > 2.6 })
}

/// Turning in place by `angle` radians (positive: to the left).
pub fn turn(s: &mut Script, rng: &mut Rng, t0: f64, angle: f64, fast: bool) -> (f64, Phrase) {
    let peak = if fast {
        rng.range(2.5, 3.5)
    } else {
        rng.range(1.0, 1.6)
    };
    // The eased profile averages half its peak rate.
    let duration = (angle.abs() / (0.5 * peak)).max(0.6);
    let mut gait = Gait::walk(0.6);
    gait.step_period = if fast { 0.4 } else { rng.range(0.5, 0.6) };
    gait.swing = 0.8 * gait.step_period;
    gait.clearance = 0.06;
    set_gait(s, t0, gait, if angle > 0.0 { 0 } else { 1 });
    let rate = angle / (0.5 * duration);
    drive(
        s,
        t0,
        duration,
        |_| (0.0, 0.0),
        move |tau| rate * envelope(tau, 0.0, duration, 0.5 * duration, 0.5 * duration),
    );
    s.arm_swing[frame(t0)..].iter_mut().for_each(|g| *g = 0.3);
    (
        t0 + duration,
        Phrase::Turn {
            left: angle > 0.0,
            fast,
            around: angle.abs() > 2.5,
        },
    )
}

/// Sitting down onto a seat of height `seat` behind the body.
pub fn sit_down(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64, seat: f64) -> (f64, Phrase) {
    let h0 = body.standing_pelvis_height();
    let dur = rng.range(1.3, 1.9);
    let back = rng.range(0.22, 0.3) + 0.25 * body.thigh;
    let seated = [0.0, seat + 0.09 - h0, -back];
    animate(
        &mut s.pelvis_offset,
        t0,
        &[(0.35 * dur, [0.0, -0.08, -0.05]), (dur, seated)],
    );
    animate(
        &mut s.trunk_pitch,
        t0,
        &[(0.5 * dur, rng.range(0.45, 0.65)), (dur, 0.15)],
    );
    animate(&mut s.pelvis_pitch, t0, &[(0.5 * dur, 0.25), (dur, 0.05)]);
    for (side, sign) in [(0usize, 1.0f64), (1, -1.0)] {
        let rest = [sign * 0.13, seat + 0.2, -back + 0.38];
        animate(&mut s.wrist_target[side], t0, &[(0.0, rest), (dur, rest)]);
        animate(
            &mut s.wrist_weight[side],
            t0,
            &[(0.4 * dur, 0.0), (dur, 0.85)],
        );
    }
    s.key_frames.push(frame(t0 + dur));
    (t0 + dur, Phrase::SitDown { low: seat < 0.43 })
}

/// Standing up from a seat (the reverse of [`sit_down`]).
pub fn stand_up(s: &mut Script, rng: &mut Rng, t0: f64) -> (f64, Phrase) {
    let dur = rng.range(1.2, 1.7);
    let f0 = frame(t0).min(s.len() - 1);
    let seated = s.pelvis_offset[f0];
    animate(
        &mut s.pelvis_offset,
        t0,
        &[
            (0.45 * dur, add(seated, [0.0, 0.04, 0.12])),
            (dur, [0.0, 0.0, 0.0]),
        ],
    );
    animate(
        &mut s.trunk_pitch,
        t0,
        &[(0.4 * dur, rng.range(0.5, 0.7)), (dur, 0.03)],
    );
    animate(&mut s.pelvis_pitch, t0, &[(0.4 * dur, 0.25), (dur, 0.0)]);
    for side in 0..2 {
        animate(&mut s.wrist_weight[side], t0, &[(0.5 * dur, 0.0)]);
    }
    (t0 + dur, Phrase::StandUp)
}

/// Lying down on a bed of height `bed` (sitting on its edge first), head towards `head`
/// (+1 left, −1 right).
pub fn lie_down(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64, bed: f64) -> (f64, Phrase) {
    let (t1, _) = sit_down(s, body, rng, t0, bed);
    s.key_frames.pop();
    let d = rng.sign();
    let h0 = body.standing_pelvis_height();
    let dur = rng.range(1.8, 2.4);
    let t = t1 + 0.2;
    let lying = [0.0, bed + 0.1 - h0, -0.55];
    animate(
        &mut s.pelvis_offset,
        t,
        &[(0.5 * dur, [0.0, bed + 0.1 - h0, -0.45]), (dur, lying)],
    );
    animate(&mut s.yaw_offset, t, &[(dur, -d * FRAC_PI_2)]);
    animate(&mut s.pelvis_pitch, t, &[(0.3 * dur, 0.0), (dur, -1.45)]);
    animate(&mut s.trunk_pitch, t, &[(0.4 * dur, 0.2), (dur, 0.05)]);
    animate(&mut s.head_pitch, t, &[(dur, 0.35)]);
    let pelvis = [lying[0], bed + 0.1, lying[2]];
    let leg = 0.97 * (body.leg() + body.hip_drop);
    for (side, sign) in [(0usize, 1.0f64), (1, -1.0)] {
        let start = [
            sign * (body.hip_half_width + 0.01),
            body.ankle_height,
            -0.03,
        ];
        let knee_up = [sign * body.hip_half_width - d * 0.2, bed + 0.3, 0.1];
        // Lying, the body's left axis is +d·Z in the anchor frame and its feet point −d·X.
        let end = add(
            pelvis,
            [-d * leg, -0.03, sign * d * (body.hip_half_width + 0.03)],
        );
        animate(
            &mut s.ankle_target[side],
            t,
            &[(0.0, start), (0.55 * dur, knee_up), (dur, end)],
        );
        animate(&mut s.ankle_weight[side], t, &[(0.25 * dur, 1.0)]);
        let hand = add(pelvis, [-d * 0.12, -0.02, sign * d * 0.25]);
        animate(&mut s.wrist_target[side], t, &[(dur, hand)]);
        animate(&mut s.wrist_weight[side], t, &[(dur, 1.0)]);
    }
    s.key_frames.push(frame(t + dur));
    (t + dur, Phrase::LieDown)
}

/// Getting up from lying (reverse of [`lie_down`] back to standing).
pub fn get_up(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64) -> (f64, Phrase) {
    let dur = rng.range(1.8, 2.4);
    let f0 = frame(t0).min(s.len() - 1);
    let seated = [0.0, s.pelvis_offset[f0][1] - 0.01, -0.2 - 0.25 * body.thigh];
    animate(&mut s.pelvis_offset, t0, &[(dur, seated)]);
    animate(&mut s.yaw_offset, t0, &[(dur, 0.0)]);
    animate(&mut s.pelvis_pitch, t0, &[(0.7 * dur, 0.0), (dur, 0.1)]);
    animate(&mut s.trunk_pitch, t0, &[(dur, 0.35)]);
    animate(&mut s.head_pitch, t0, &[(dur, 0.0)]);
    for (side, sign) in [(0usize, 1.0f64), (1, -1.0)] {
        let floor = [
            sign * (body.hip_half_width + 0.01),
            body.ankle_height,
            -0.03,
        ];
        let raised = add(floor, [0.0, 0.25, 0.05]);
        animate(
            &mut s.ankle_target[side],
            t0,
            &[(0.5 * dur, raised), (dur, floor)],
        );
        animate(
            &mut s.ankle_weight[side],
            t0,
            &[(0.85 * dur, 1.0), (dur, 0.0)],
        );
        animate(&mut s.wrist_weight[side], t0, &[(dur, 0.3)]);
    }
    let (t1, _) = stand_up(s, rng, t0 + dur);
    (t1, Phrase::GetUp)
}

/// Which hands act.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hands {
    /// Left hand.
    Left,
    /// Right hand.
    Right,
    /// Both hands.
    Both,
}

impl Hands {
    fn sample(rng: &mut Rng, both: bool) -> Hands {
        match rng.below(if both { 3 } else { 2 }) {
            0 => Hands::Left,
            1 => Hands::Right,
            _ => Hands::Both,
        }
    }

    fn sides(self) -> &'static [usize] {
        match self {
            Hands::Left => &[0],
            Hands::Right => &[1],
            Hands::Both => &[0, 1],
        }
    }
}

/// Bends (pelvis drop and trunk pitch) until the shoulders come within reach of targets.
fn lean_for(body: &Body, targets: &[(usize, V3)]) -> (f64, f64) {
    for step in 0..=24 {
        let pitch = step as f64 * 0.05;
        let lowest = targets.iter().map(|t| t.1[1]).fold(f64::INFINITY, f64::min);
        let drop = (0.75 - lowest).clamp(0.0, 0.45) * (step as f64 / 24.0).sqrt();
        let sh = shoulders(body, &standing_spec(body, drop, pitch));
        if targets
            .iter()
            .all(|(side, t)| crate::quat::norm(sub(*t, sh[*side])) < 0.93 * body.arm())
        {
            return (drop, pitch);
        }
    }
    (0.45, 1.2)
}

/// Reaching out and touching a target with one or both hands, then returning.
pub fn reach(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64) -> (f64, Phrase) {
    let hands = Hands::sample(rng, true);
    let height = rng.range(0.35, 1.75) * body.standing_pelvis_height() / 0.97;
    let dist = rng.range(0.3, 0.65);
    let targets: Vec<(usize, V3)> = hands
        .sides()
        .iter()
        .map(|&side| {
            let sign = if side == 0 { 1.0 } else { -1.0 };
            let lateral = if hands == Hands::Both {
                0.15
            } else {
                rng.range(0.05, 0.35)
            };
            (side, [sign * lateral, height, dist])
        })
        .collect();
    let (drop, pitch) = lean_for(body, &targets);
    let (go, hold, back) = (
        rng.range(0.8, 1.2),
        rng.range(0.5, 1.0),
        rng.range(0.8, 1.2),
    );
    animate(
        &mut s.pelvis_offset,
        t0,
        &[
            (go, [0.0, -drop, -0.3 * drop]),
            (go + hold, [0.0, -drop, -0.3 * drop]),
            (go + hold + back, [0.0; 3]),
        ],
    );
    animate(
        &mut s.pelvis_pitch,
        t0,
        &[
            (go, 0.4 * pitch),
            (go + hold, 0.4 * pitch),
            (go + hold + back, 0.0),
        ],
    );
    animate(
        &mut s.trunk_pitch,
        t0,
        &[
            (go, 0.6 * pitch + 0.03),
            (go + hold, 0.6 * pitch + 0.03),
            (go + hold + back, 0.03),
        ],
    );
    for &(side, target) in &targets {
        animate(&mut s.wrist_target[side], t0, &[(0.0, target)]);
        animate(
            &mut s.wrist_weight[side],
            t0,
            &[(go, 1.0), (go + hold, 1.0), (go + hold + back, 0.0)],
        );
    }
    s.key_frames.push(frame(t0 + go + 0.5 * hold));
    let level = if height < 0.6 {
        "low"
    } else if height > 1.45 {
        "high"
    } else {
        "middle"
    };
    (t0 + go + hold + back, Phrase::Reach { hands, level })
}

/// Picking an object up with both hands and lifting it to the chest; optionally carrying it
/// forward.
pub fn pick_up(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64, carry: bool) -> (f64, Phrase) {
    let height = rng.range(0.05, 0.7);
    let width = rng.range(0.2, 0.34);
    let dist = rng.range(0.35, 0.5);
    let grasp = |sign: f64| [sign * width * 0.5, height + 0.08, dist];
    let targets = [(0usize, grasp(1.0)), (1usize, grasp(-1.0))];
    let (drop, pitch) = lean_for(body, &targets);
    let (down, grip, up) = (rng.range(0.9, 1.3), 0.3, rng.range(0.9, 1.3));
    let chest = body.standing_pelvis_height() + 0.2;
    animate(
        &mut s.pelvis_offset,
        t0,
        &[
            (down, [0.0, -drop, -0.35 * drop]),
            (down + grip, [0.0, -drop, -0.35 * drop]),
            (down + grip + up, [0.0; 3]),
        ],
    );
    animate(
        &mut s.pelvis_pitch,
        t0,
        &[
            (down, 0.4 * pitch),
            (down + grip, 0.4 * pitch),
            (down + grip + up, 0.0),
        ],
    );
    animate(
        &mut s.trunk_pitch,
        t0,
        &[
            (down, 0.6 * pitch + 0.03),
            (down + grip, 0.6 * pitch + 0.03),
            (down + grip + up, 0.06),
        ],
    );
    for (side, target) in targets {
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let held = [sign * width * 0.5, chest, 0.3];
        animate(
            &mut s.wrist_target[side],
            t0,
            &[
                (0.0, target),
                (down + grip, target),
                (down + grip + up, held),
            ],
        );
        animate(&mut s.wrist_weight[side], t0, &[(down, 1.0)]);
    }
    s.key_frames.push(frame(t0 + down + 0.5 * grip));
    let mut end = t0 + down + grip + up;
    if carry {
        let v = rng.range(0.4, 1.0);
        let dur = rng.range(2.0, 3.5);
        set_gait(s, end, Gait::walk(v), rng.below(2));
        drive(
            s,
            end,
            dur,
            move |tau| (0.0, v * envelope(tau, 0.0, dur, 0.7, 0.7)),
            |_| 0.0,
        );
        end += dur;
    }
    s.key_frames.push(frame(end));
    let object = *rng.pick(&["box", "bag", "basket", "package", "crate"]);
    (
        end,
        Phrase::PickUp {
            object,
            carry,
            from_floor: height < 0.3,
        },
    )
}

/// Waving one hand.
pub fn wave(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64, seated: bool) -> (f64, Phrase) {
    let side = rng.below(2);
    let sign = if side == 0 { 1.0 } else { -1.0 };
    let sh = standing_shoulders(body)[side];
    let f0 = frame(t0).min(s.len() - 1);
    let lift = s.pelvis_offset[f0][1];
    let base = add(
        sh,
        [sign * 0.22, 0.33 + lift, 0.12 + s.pelvis_offset[f0][2]],
    );
    let (freq, amp, dur) = (
        rng.range(1.4, 2.4),
        rng.range(0.08, 0.14),
        rng.range(1.6, 3.0),
    );
    let start_weight = s.wrist_weight[side][f0];
    for f in f0..s.len() {
        let t = Script::time(f) - t0;
        let w = envelope(t, 0.0, dur, 0.5, 0.5);
        let osc = amp * (2.0 * PI * freq * t).sin() * envelope(t, 0.2, dur - 0.2, 0.3, 0.3);
        let rest = s.wrist_target[side][f];
        s.wrist_target[side][f] = crate::quat::lerp(rest, add(base, [osc, 0.0, 0.0]), w);
        s.wrist_weight[side][f] = start_weight + (1.0 - start_weight) * w;
    }
    s.key_frames.push(frame(t0 + 0.5 * dur));
    (
        t0 + dur,
        Phrase::Wave {
            left: side == 0,
            seated,
        },
    )
}

/// Pointing with one arm towards a direction (0 forward, 1 its own side, 2 up-forward).
pub fn point(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64) -> (f64, Phrase) {
    let side = rng.below(2);
    let sign = if side == 0 { 1.0 } else { -1.0 };
    let dir_kind = rng.below(3);
    let dir = match dir_kind {
        0 => crate::quat::normalize([sign * 0.15, 0.05, 1.0]),
        1 => crate::quat::normalize([sign * 1.0, 0.05, 0.35]),
        _ => crate::quat::normalize([sign * 0.1, 0.8, 0.7]),
    };
    let sh = standing_shoulders(body)[side];
    let target = add(sh, crate::quat::scale(dir, 0.97 * body.arm()));
    let (go, hold, back) = (
        rng.range(0.5, 0.8),
        rng.range(0.8, 1.8),
        rng.range(0.6, 0.9),
    );
    animate(&mut s.wrist_target[side], t0, &[(0.0, target)]);
    animate(
        &mut s.wrist_weight[side],
        t0,
        &[(go, 1.0), (go + hold, 1.0), (go + hold + back, 0.0)],
    );
    animate(
        &mut s.trunk_twist,
        t0,
        &[
            (go, sign * 0.1 * dir_kind.min(1) as f64),
            (go + hold, sign * 0.1 * dir_kind.min(1) as f64),
            (go + hold + back, 0.0),
        ],
    );
    s.key_frames.push(frame(t0 + go + 0.5 * hold));
    let towards = match dir_kind {
        0 => "forward",
        1 => {
            if side == 0 {
                "to the left"
            } else {
                "to the right"
            }
        }
        _ => "upwards",
    };
    (
        t0 + go + hold + back,
        Phrase::Point {
            left: side == 0,
            towards,
        },
    )
}

/// Raising one or both hands above the head.
pub fn raise_hands(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64) -> (f64, Phrase) {
    let hands = Hands::sample(rng, true);
    let sh = standing_shoulders(body);
    let (go, hold, back) = (
        rng.range(0.6, 1.0),
        rng.range(0.8, 1.6),
        rng.range(0.6, 1.0),
    );
    for &side in hands.sides() {
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let target = add(
            sh[side],
            [sign * rng.range(0.05, 0.2), 0.93 * body.arm(), 0.06],
        );
        animate(&mut s.wrist_target[side], t0, &[(0.0, target)]);
        animate(
            &mut s.wrist_weight[side],
            t0,
            &[(go, 1.0), (go + hold, 1.0), (go + hold + back, 0.0)],
        );
    }
    s.key_frames.push(frame(t0 + go + 0.5 * hold));
    (t0 + go + hold + back, Phrase::RaiseHands { hands })
}

/// Squatting down and back up, `reps` times.
pub fn squat(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64, reps: usize) -> (f64, Phrase) {
    let depth = rng.range(0.3, 0.45) * body.leg() / 0.81;
    let sh = standing_shoulders(body);
    let mut t = t0;
    for _ in 0..reps {
        let (down, hold, up) = (
            rng.range(0.8, 1.2),
            rng.range(0.2, 0.6),
            rng.range(0.8, 1.1),
        );
        animate(
            &mut s.pelvis_offset,
            t,
            &[
                (down, [0.0, -depth, -0.3 * depth]),
                (down + hold, [0.0, -depth, -0.3 * depth]),
                (down + hold + up, [0.0; 3]),
            ],
        );
        animate(
            &mut s.pelvis_pitch,
            t,
            &[(down, 0.35), (down + hold, 0.35), (down + hold + up, 0.0)],
        );
        animate(
            &mut s.trunk_pitch,
            t,
            &[(down, 0.3), (down + hold, 0.3), (down + hold + up, 0.03)],
        );
        for (side, sign) in [(0usize, 1.0f64), (1, -1.0)] {
            let forward = [sh[side][0] - sign * 0.05, sh[side][1] - depth - 0.05, 0.5];
            animate(&mut s.wrist_target[side], t, &[(0.0, forward)]);
            animate(
                &mut s.wrist_weight[side],
                t,
                &[(down, 0.9), (down + hold, 0.9), (down + hold + up, 0.0)],
            );
        }
        s.key_frames.push(frame(t + down + 0.5 * hold));
        t += down + hold + up;
    }
    (t, Phrase::Squat { reps })
}

/// Jumping in place: crouch, push off, flight, landing.
pub fn jump(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64) -> (f64, Phrase) {
    const G: f64 = 9.81;
    let height = rng.range(0.1, 0.35);
    let v0 = (2.0 * G * height).sqrt();
    let flight = 2.0 * v0 / G;
    let (crouch, push, land) = (rng.range(0.4, 0.6), 0.22, 0.3);
    let depth = rng.range(0.12, 0.2);
    let ext = 0.012 * body.leg() / 0.81;
    // Cubic Hermite from (p0, m0) to (p1, m1) over duration d at τ.
    let hermite = |p0: f64, m0: f64, p1: f64, m1: f64, d: f64, tau: f64| {
        let u = (tau / d).clamp(0.0, 1.0);
        let (u2, u3) = (u * u, u * u * u);
        (2.0 * u3 - 3.0 * u2 + 1.0) * p0
            + (u3 - 2.0 * u2 + u) * d * m0
            + (-2.0 * u3 + 3.0 * u2) * p1
            + (u3 - u2) * d * m1
    };
    let lift_of = move |tau: f64| -> f64 {
        let t1 = crouch;
        let t2 = t1 + push;
        let t3 = t2 + flight;
        let t4 = t3 + land;
        if tau < t1 {
            -depth * ease(tau / crouch)
        } else if tau < t2 {
            hermite(-depth, 0.0, ext, v0, push, tau - t1)
        } else if tau < t3 {
            let x = tau - t2;
            ext + v0 * x - 0.5 * G * x * x
        } else if tau < t4 {
            hermite(ext, -v0, -0.6 * depth, 0.0, land, tau - t3)
        } else {
            -0.6 * depth * (1.0 - ease((tau - t4) / 0.5))
        }
    };
    let f0 = frame(t0);
    let end = t0 + crouch + push + flight + land + 0.5;
    for f in f0..s.len() {
        let tau = Script::time(f) - t0;
        let y = lift_of(tau);
        s.pelvis_offset[f] = [0.0, y, 0.0];
        let bend = (-y / depth).clamp(0.0, 1.0);
        s.pelvis_pitch[f] = 0.35 * bend;
        s.trunk_pitch[f] = 0.03 + 0.25 * bend;
        for (side, sign) in [(0usize, 1.0f64), (1, -1.0)] {
            let floor = [
                sign * (body.hip_half_width + 0.01),
                body.ankle_height,
                -0.03,
            ];
            s.ankle_target[side][f] = add(floor, [0.0, (y - ext).max(0.0), 0.0]);
            s.ankle_weight[side][f] = if tau < crouch + push + flight + land {
                1.0
            } else {
                0.0
            };
        }
        s.arm_swing[f] = 1.0 - bend;
    }
    s.key_frames.push(frame(t0 + crouch + push + 0.5 * flight));
    (
        end,
        Phrase::Jump {
            high: height > 0.25,
        },
    )
}

/// Kicking forward with one leg.
pub fn kick(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64) -> (f64, Phrase) {
    let side = rng.below(2);
    let sign = if side == 0 { 1.0 } else { -1.0 };
    let (shift, out, back) = (
        rng.range(0.35, 0.5),
        rng.range(0.25, 0.4),
        rng.range(0.35, 0.5),
    );
    let height = rng.range(0.3, 0.75) * body.leg() / 0.81;
    let support_shift = [-sign * 0.75 * body.hip_half_width, -0.02, 0.0];
    animate(
        &mut s.pelvis_offset,
        t0,
        &[
            (shift, support_shift),
            (shift + out + back, support_shift),
            (shift + out + back + 0.5, [0.0; 3]),
        ],
    );
    let floor = [
        sign * (body.hip_half_width + 0.01),
        body.ankle_height,
        -0.03,
    ];
    let kick_to = [sign * 0.08, height, 0.55 * body.leg() / 0.81];
    animate(
        &mut s.ankle_target[side],
        t0,
        &[
            (0.0, floor),
            (shift, floor),
            (shift + 0.5 * out, [sign * 0.1, 0.35, -0.15]),
            (shift + out, kick_to),
            (shift + out + back, floor),
        ],
    );
    animate(
        &mut s.ankle_weight[side],
        t0,
        &[
            (shift, 1.0),
            (shift + out + back, 1.0),
            (shift + out + back + 0.1, 0.0),
        ],
    );
    animate(
        &mut s.trunk_pitch,
        t0,
        &[(shift + out, -0.15), (shift + out + back, 0.03)],
    );
    s.key_frames.push(frame(t0 + shift + out));
    (
        t0 + shift + out + back + 0.5,
        Phrase::Kick { left: side == 0 },
    )
}

/// Punching forward from a guard, `count` times alternating hands.
pub fn punch(s: &mut Script, body: &Body, rng: &mut Rng, t0: f64, count: usize) -> (f64, Phrase) {
    let sh = standing_shoulders(body);
    let guard = |side: usize| {
        let sign = if side == 0 { 1.0 } else { -1.0 };
        [sh[side][0] - sign * 0.06, sh[side][1] - 0.12, 0.22]
    };
    let lead = rng.below(2);
    for side in 0..2 {
        animate(&mut s.wrist_target[side], t0, &[(0.0, guard(side))]);
        animate(&mut s.wrist_weight[side], t0, &[(0.5, 1.0)]);
    }
    let mut t = t0 + 0.6;
    for k in 0..count {
        let side = (lead + k) % 2;
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let (out, back) = (rng.range(0.18, 0.26), rng.range(0.25, 0.35));
        let hit = [
            sh[side][0] - sign * 0.12,
            sh[side][1] - 0.02,
            0.93 * body.arm() + 0.05,
        ];
        animate(
            &mut s.wrist_target[side],
            t,
            &[(out, hit), (out + back, guard(side))],
        );
        animate(
            &mut s.trunk_twist,
            t,
            &[(out, -sign * 0.25), (out + back, 0.0)],
        );
        s.key_frames.push(frame(t + out));
        t += out + back + rng.range(0.0, 0.2);
    }
    for side in 0..2 {
        animate(&mut s.wrist_weight[side], t, &[(0.6, 0.0)]);
    }
    (t + 0.6, Phrase::Punch { count })
}
