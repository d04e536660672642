//! The hand's approach to its target, speed-limited: the point the arm is solved towards
//! starts where the executor's hand is when IK takes the arm over and moves towards the
//! target at most `max` m/s, and at most `contact` m/s within `contact_distance` of it.
//!
//! Why: solved straight onto the target, the hand crossed the 0.45 m from its swing to a
//! cup in 5 frames (2 m/s); it struck the cup's side before pressing on its top, and the
//! 0.03 kg cup flew off the coffee table (livingroom_0009/touch-10). A 1 N sideways push
//! slides any object under 0.11 kg at the scenes' friction, so a hand must arrive slowly.
//! One of the IK node's extras beyond the paper, off with `hand_speed: 0`.

use crate::fabrik::{add_scaled, distance, sub};

/// How fast the solved-for point may move.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandSpeed {
    /// Largest speed, m/s; infinite: no limit.
    pub max: f32,
    /// Largest speed within `contact_distance` of the target, m/s.
    pub contact: f32,
    /// Distance to the target under which `contact` applies, metres.
    pub contact_distance: f32,
}

impl HandSpeed {
    /// No limit: the arm is solved onto its target at once (the paper).
    pub const OFF: HandSpeed = HandSpeed {
        max: f32::INFINITY,
        contact: f32::INFINITY,
        contact_distance: 0.0,
    };

    /// The point `dt` seconds on from `from` towards `target`.
    pub fn step(&self, from: [f32; 3], target: [f32; 3], dt: f32) -> [f32; 3] {
        let left = distance(from, target);
        let speed = if left <= self.contact_distance {
            self.contact
        } else {
            self.max
        };
        let length = speed * dt;
        if length >= left {
            return target;
        }
        // Far off, a step may end inside the contact zone; from there on it is slow.
        add_scaled(from, sub(target, from), length / left)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMIT: HandSpeed = HandSpeed {
        max: 1.0,
        contact: 0.2,
        contact_distance: 0.15,
    };

    #[test]
    fn far_from_the_target_the_point_moves_at_the_top_speed() {
        let p = LIMIT.step([0.0; 3], [1.0, 0.0, 0.0], 0.05);
        assert!(
            (p[0] - 0.05).abs() < 1e-6 && p[1] == 0.0 && p[2] == 0.0,
            "{p:?}"
        );
    }

    #[test]
    fn near_the_target_it_slows_and_then_stops_on_it() {
        let p = LIMIT.step([0.0; 3], [0.1, 0.0, 0.0], 0.05);
        assert!((p[0] - 0.01).abs() < 1e-6, "{p:?}");
        assert_eq!(
            LIMIT.step([0.095, 0.0, 0.0], [0.1, 0.0, 0.0], 0.05),
            [0.1, 0.0, 0.0]
        );
    }

    #[test]
    fn off_reaches_the_target_at_once() {
        assert_eq!(
            HandSpeed::OFF.step([0.0; 3], [5.0, 1.0, 2.0], 0.05),
            [5.0, 1.0, 2.0]
        );
    }
}
