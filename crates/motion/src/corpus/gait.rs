//! Footstep planning: planted feet that step along a root path without sliding.
//!
//! The path (ground point and heading per frame) is split into windows where it moves.
//! In a window, steps alternate every `step_period`; each swing lasts `swing` of it and
//! lands the foot where it will sit under the hip at the middle of its coming stance (the
//! path looked ahead by half a stance). After the window the feet take their last steps
//! to the final standing positions. Between swings a foot does not move at all.

use crate::quat::{add, lerp, sub, V3};
use crate::track::ease;

use super::body::{body_to_world, world_to_body, Body};

/// A ground point (y = 0) and heading of the body at one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    /// Ground projection of the body's root.
    pub ground: V3,
    /// Heading (radians about +Y, 0 faces +Z).
    pub yaw: f64,
}

/// Stepping style.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gait {
    /// Time between successive steps (left to right), seconds.
    pub step_period: f64,
    /// Swing duration in seconds (above `step_period` gives a flight phase: running).
    pub swing: f64,
    /// Peak height of the swinging ankle above its stance height.
    pub clearance: f64,
}

impl Gait {
    /// A walking gait for speed `v` m/s (cadence rising with speed).
    pub fn walk(v: f64) -> Gait {
        let cadence = 1.5 + 0.45 * v.abs().min(1.8);
        let step_period = 1.0 / cadence;
        Gait {
            step_period,
            swing: 0.8 * step_period,
            clearance: 0.07 + 0.02 * v.abs().min(1.6),
        }
    }

    /// A running gait (flight phase between stances).
    pub fn run(v: f64) -> Gait {
        let step_period = 1.0 / (2.55 + 0.1 * v.min(4.0));
        Gait {
            step_period,
            swing: 1.4 * step_period,
            clearance: 0.14,
        }
    }
}

/// Foot placement per frame.
#[derive(Debug, Clone)]
pub struct FootPlan {
    /// Ankle positions per frame, left then right.
    pub ankles: Vec<[V3; 2]>,
    /// Foot headings per frame.
    pub foot_yaw: Vec<[f64; 2]>,
    /// Foot pitch per frame (positive: toes down).
    pub foot_pitch: Vec<[f64; 2]>,
    /// Whether each foot is planted per frame.
    pub planted: Vec<[bool; 2]>,
}

#[derive(Debug, Clone, Copy)]
struct Swing {
    start: f64,
    end: f64,
    from: V3,
    to: V3,
    yaw_from: f64,
    yaw_to: f64,
    clearance: f64,
    /// The swing's ends in the body frame of the path at its start and end times.
    rel_from: V3,
    rel_to: V3,
}

/// Toe-out of each foot (radians), left then right.
const TOE_OUT: [f64; 2] = [0.08, -0.08];

fn neutral(body: &Body, a: &Anchor, foot: usize) -> (V3, f64) {
    let side = if foot == 0 { 1.0 } else { -1.0 };
    let local = [
        side * (body.hip_half_width + 0.01),
        body.ankle_height,
        -0.03,
    ];
    (
        add(a.ground, body_to_world(a.yaw, local)),
        a.yaw + TOE_OUT[foot],
    )
}

fn moved(a: &Anchor, b: &Anchor) -> bool {
    let d = sub(a.ground, b.ground);
    (d[0] * d[0] + d[2] * d[2]).sqrt() > 1e-4 || (a.yaw - b.yaw).abs() > 1e-4
}

/// Plans the feet for `path` (one anchor per frame at `fps`) with gait `gait[f]` per frame.
/// `lead[f]` picks the foot that steps first in a window starting at frame `f`.
pub fn plan_feet(
    body: &Body,
    path: &[Anchor],
    gait: &[Gait],
    lead: &[usize],
    fps: f64,
) -> FootPlan {
    let n = path.len();
    let at = |t: f64| path[((t * fps).round() as usize).min(n - 1)];
    // The path between frames, for body-relative swing paths.
    let at_exact = |t: f64| {
        let x = (t * fps).clamp(0.0, (n - 1) as f64);
        let (i, u) = (x.floor() as usize, x.fract());
        let (a, b) = (path[i], path[(i + 1).min(n - 1)]);
        Anchor {
            ground: lerp(a.ground, b.ground, u),
            yaw: a.yaw + (b.yaw - a.yaw) * u,
        }
    };
    // Windows of motion, merged across short pauses.
    let mut windows: Vec<(usize, usize)> = Vec::new();
    for f in 1..n {
        if moved(&path[f - 1], &path[f]) {
            match windows.last_mut() {
                Some(w) if f - w.1 <= (1.2 * fps) as usize => w.1 = f,
                _ => windows.push((f - 1, f)),
            }
        }
    }
    let mut pos = [neutral(body, &path[0], 0), neutral(body, &path[0], 1)];
    let mut swings: [Vec<Swing>; 2] = [Vec::new(), Vec::new()];
    for &(ws, we) in &windows {
        let (t_start, t_end) = (ws as f64 / fps, we as f64 / fps);
        let mut t = t_start.max(swings.iter().flatten().map(|s| s.end).fold(0.0, f64::max));
        let mut foot = lead[ws];
        for _ in 0..400 {
            let g = gait[((t * fps) as usize).min(n - 1)];
            let stance = (2.0 * g.step_period - g.swing).max(0.05);
            let look = (t + g.swing + 0.5 * stance).min(t_end);
            let target = neutral(body, &at(look), foot);
            let offset = sub(target.0, pos[foot].0);
            let settled = (offset[0].powi(2) + offset[2].powi(2)).sqrt() < 0.02
                && (target.1 - pos[foot].1).abs() < 0.05;
            if t >= t_end && settled {
                let other = 1 - foot;
                let other_target = neutral(body, &at(t_end), other);
                let d = sub(other_target.0, pos[other].0);
                if (d[0].powi(2) + d[2].powi(2)).sqrt() < 0.02
                    && (other_target.1 - pos[other].1).abs() < 0.05
                {
                    break;
                }
            } else {
                let (a0, a1) = (at_exact(t), at_exact(t + g.swing));
                swings[foot].push(Swing {
                    rel_from: world_to_body(a0.ground, a0.yaw, pos[foot].0),
                    rel_to: world_to_body(a1.ground, a1.yaw, target.0),
                    start: t,
                    end: t + g.swing,
                    from: pos[foot].0,
                    to: target.0,
                    yaw_from: pos[foot].1,
                    yaw_to: target.1,
                    clearance: g.clearance,
                });
                pos[foot] = target;
            }
            t += g.step_period;
            foot = 1 - foot;
        }
    }
    let start = [neutral(body, &path[0], 0), neutral(body, &path[0], 1)];
    let mut plan = FootPlan {
        ankles: Vec::with_capacity(n),
        foot_yaw: Vec::with_capacity(n),
        foot_pitch: Vec::with_capacity(n),
        planted: Vec::with_capacity(n),
    };
    for f in 0..n {
        let t = f as f64 / fps;
        let mut ankles = [[0.0; 3]; 2];
        let mut yaw = [0.0; 2];
        let mut pitch = [0.0; 2];
        let mut planted = [true; 2];
        for foot in 0..2 {
            let (mut p, mut y) = start[foot];
            for s in &swings[foot] {
                if t >= s.end {
                    p = s.to;
                    y = s.yaw_to;
                } else if t > s.start {
                    let u = (t - s.start) / (s.end - s.start);
                    // The foot lifts before it travels and lands after: no sliding at
                    // ground level.
                    let h = ease((u - 0.12) / 0.76);
                    // Mid-swing the foot follows the body (a fast body would otherwise
                    // leave a world-space swing far behind); at lift-off and touch-down it
                    // is exactly where it stood.
                    let a = at_exact(t);
                    let carried = add(
                        a.ground,
                        body_to_world(a.yaw, lerp(s.rel_from, s.rel_to, h)),
                    );
                    let follow = (std::f64::consts::PI * u).sin().powi(2);
                    p = lerp(lerp(s.from, s.to, h), carried, follow);
                    p[1] += s.clearance * (std::f64::consts::PI * u).sin();
                    y = s.yaw_from + (s.yaw_to - s.yaw_from) * h;
                    pitch[foot] = -0.25 * (std::f64::consts::PI * u).sin().powi(2);
                    planted[foot] = false;
                    break;
                } else {
                    break;
                }
            }
            ankles[foot] = p;
            yaw[foot] = y;
        }
        plan.ankles.push(ankles);
        plan.foot_yaw.push(yaw);
        plan.foot_pitch.push(pitch);
        plan.planted.push(planted);
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::corpus::rng::Rng;

    #[test]
    fn planted_feet_do_not_move_and_steps_alternate() {
        let body = Body::sample(&mut Rng::new(1, 1));
        let fps = 20.0;
        // Stand 1 s, walk 3 s forward at 1 m/s, stand 2 s.
        let path: Vec<Anchor> = (0..120)
            .map(|f| {
                let t = (f as f64 / fps - 1.0).clamp(0.0, 3.0);
                Anchor {
                    ground: [0.0, 0.0, t],
                    yaw: 0.0,
                }
            })
            .collect();
        let gait = vec![Gait::walk(1.0); path.len()];
        let plan = plan_feet(&body, &path, &gait, &vec![0; path.len()], fps);
        let mut swings = Vec::new();
        for f in 1..path.len() {
            for foot in 0..2 {
                if plan.planted[f][foot] && plan.planted[f - 1][foot] {
                    assert_eq!(
                        plan.ankles[f][foot],
                        plan.ankles[f - 1][foot],
                        "frame {f} foot {foot} slid"
                    );
                }
                if plan.planted[f - 1][foot] && !plan.planted[f][foot] {
                    swings.push(foot);
                }
            }
        }
        assert!(swings.len() >= 6, "{swings:?}");
        assert!(
            swings.windows(2).all(|w| w[0] != w[1]),
            "steps alternate: {swings:?}"
        );
        // Both feet end beside the final root position, planted.
        let last = plan.ankles.last().unwrap();
        for (foot, ankle) in last.iter().enumerate() {
            assert!(plan.planted.last().unwrap()[foot]);
            assert!(
                (ankle[2] - 3.0).abs() < 0.1,
                "foot {foot} ends at z {}",
                ankle[2]
            );
        }
    }
}
