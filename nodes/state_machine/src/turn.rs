//! Turning in place as commands the executor can follow: at most `turn_step_deg` ahead of
//! the current facing, always the same way round, at the spot where the turn began. An
//! intermediate facing is held until the body is halfway there, so the command does not
//! move with every degree turned (each change makes the executor generate again).
//!
//! With the final facing as the target, a turn of about 180° is ambiguous: the generated
//! motion started one way, the target crossed to the other side as the body drifted, and it
//! turned back (in `bibo run "have a rest"` a 180° turn took 18 s and drifted 1.5 m, since
//! the location target followed the body).

use std::f32::consts::{PI, TAU};

/// A turn in place in progress.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnInPlace {
    /// Where the turn began: its location target.
    pub anchor: [f32; 2],
    /// +1 counter-clockwise (to the left), −1 clockwise.
    pub sense: f32,
    /// The intermediate facing being commanded, if any.
    pub waypoint: Option<[f32; 2]>,
}

/// Signed angle from floor direction `a` to `b`, radians in (−π, π].
pub fn signed_angle(a: [f32; 2], b: [f32; 2]) -> f32 {
    let cross = a[0] * b[1] - a[1] * b[0];
    let dot = a[0] * b[0] + a[1] * b[1];
    cross.atan2(dot)
}

/// `v` rotated by `angle` radians about +Z.
pub fn rotated(v: [f32; 2], angle: f32) -> [f32; 2] {
    let (s, c) = angle.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

impl TurnInPlace {
    /// Begins a turn at `agent` from `facing` towards `goal`, the shorter way round.
    pub fn begin(agent: [f32; 2], facing: [f32; 2], goal: [f32; 2]) -> TurnInPlace {
        let sense = if signed_angle(facing, goal) >= 0.0 {
            1.0
        } else {
            -1.0
        };
        TurnInPlace {
            anchor: agent,
            sense,
            waypoint: None,
        }
    }

    /// The facing to command now: `goal` once within `max_step` radians, else an
    /// intermediate facing `max_step` ahead in the turn's sense, renewed once the body is
    /// within half a step of it. Past the goal by less than a right angle (an overshoot) it
    /// turns back; farther round it keeps its sense.
    pub fn command_facing(&mut self, facing: [f32; 2], goal: [f32; 2], max_step: f32) -> [f32; 2] {
        let mut angle = signed_angle(facing, goal);
        if angle * self.sense < 0.0 && angle.abs() > PI / 2.0 {
            angle += self.sense * TAU;
        }
        if angle.abs() <= max_step {
            self.waypoint = None;
            return goal;
        }
        let reached = |w: [f32; 2]| signed_angle(facing, w).abs() <= max_step / 2.0;
        match self.waypoint {
            Some(w) if !reached(w) => w,
            _ => {
                let w = rotated(facing, angle.clamp(-max_step, max_step));
                self.waypoint = Some(w);
                w
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(deg: f32) -> [f32; 2] {
        let r = deg.to_radians();
        [r.cos(), r.sin()]
    }

    fn deg_of(v: [f32; 2]) -> f32 {
        v[1].atan2(v[0]).to_degrees()
    }

    #[test]
    fn a_half_turn_goes_on_the_same_way_round_when_the_goal_crosses_behind() {
        // Facing 0°, goal 170°: counter-clockwise, 90° at a time.
        let step = 90f32.to_radians();
        let mut turn = TurnInPlace::begin([1.0, 2.0], dir(0.0), dir(170.0));
        assert_eq!(turn.sense, 1.0);
        let mut at =
            |facing: f32, goal: f32| deg_of(turn.command_facing(dir(facing), dir(goal), step));
        assert!((at(0.0, 170.0) - 90.0).abs() < 1e-3);
        // Held while the body turns towards it ...
        assert!((at(30.0, 170.0) - 90.0).abs() < 1e-3);
        // ... renewed from the facing once within half a step.
        assert!((at(50.0, 175.0) - 140.0).abs() < 1e-3);
        // The body drifted back and the goal is now at −170° from a facing of 5°: still to
        // the left.
        let mut turn = TurnInPlace::begin([1.0, 2.0], dir(0.0), dir(170.0));
        let c = turn.command_facing(dir(5.0), dir(-170.0), step);
        assert!((deg_of(c) - 95.0).abs() < 1e-3, "{}", deg_of(c));
    }

    #[test]
    fn within_a_step_the_goal_itself_is_commanded_and_an_overshoot_turns_back() {
        let mut turn = TurnInPlace::begin([0.0, 0.0], dir(0.0), dir(120.0));
        let step = 90f32.to_radians();
        assert_eq!(turn.command_facing(dir(60.0), dir(120.0), step), dir(120.0));
        // Past the goal by 30°: back to it, not on round the long way.
        assert_eq!(
            turn.command_facing(dir(150.0), dir(120.0), step),
            dir(120.0)
        );
    }

    #[test]
    fn signed_angles_and_rotation_agree() {
        for (a, b) in [(10.0, 80.0), (80.0, 10.0), (170.0, -170.0), (-90.0, 90.0)] {
            let s = signed_angle(dir(a), dir(b));
            let r = rotated(dir(a), s);
            assert!((r[0] - dir(b)[0]).abs() < 1e-5 && (r[1] - dir(b)[1]).abs() < 1e-5);
            assert!(s > -PI - 1e-6 && s <= PI + 1e-6);
        }
    }
}
