//! The Navigation state's rule (paper C.3): follow the planned path towards the next waypoint
//! more than 0.5 m ahead, turning in place first when facing too far away from it.

use crate::geometry::{angle_between, distance2, normalize2};
use crate::params::StateMachineParams;

/// What the agent should do next while navigating.
#[derive(Debug, Clone, PartialEq)]
pub struct NavStep {
    /// Turn in place (true) or walk (false).
    pub turn_in_place: bool,
    /// Target root location on the floor: the waypoint, or the current position when turning.
    pub location: [f32; 2],
    /// Target facing: towards the waypoint.
    pub facing: [f32; 2],
    /// Target speed, m/s (0 when turning).
    pub speed: f32,
    /// The waypoint steered to.
    pub waypoint: [f32; 2],
}

/// Speed for a distance to the waypoint: full beyond `slow_down_distance`, falling linearly to
/// 0 at `stop_distance`.
pub fn approach_speed(distance: f32, params: &StateMachineParams) -> f32 {
    let span = params.slow_down_distance - params.stop_distance;
    let fraction = ((distance - params.stop_distance) / span).clamp(0.0, 1.0);
    params.walk_speed * fraction
}

/// The point of the polyline nearest to `p`, and the index of the segment it lies on.
fn closest_on_path(path: &[[f32; 2]], p: [f32; 2]) -> ([f32; 2], usize) {
    if path.len() == 1 {
        return (path[0], 0);
    }
    let mut best = (path[0], 0, f32::INFINITY);
    for (i, w) in path.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let len2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if len2 > 0.0 {
            (((p[0] - a[0]) * ab[0] + (p[1] - a[1]) * ab[1]) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
        let d = distance2(p, q);
        if d < best.2 {
            best = (q, i, d);
        }
    }
    (best.0, best.1)
}

/// The length of the way to the end of `path` from `p`: to the path's nearest point, then
/// along the path.
pub fn remaining_length(path: &[[f32; 2]], p: [f32; 2]) -> f32 {
    if path.is_empty() {
        return 0.0;
    }
    let (start, segment) = closest_on_path(path, p);
    let mut length = distance2(p, start);
    let mut at = start;
    for &w in &path[segment + 1..] {
        length += distance2(at, w);
        at = w;
    }
    length
}

/// The waypoint to steer to: after the path point closest to the agent, the first waypoint
/// farther than `waypoint_min_distance` from that point; the goal when none is.
pub fn next_waypoint(
    path: &[[f32; 2]],
    agent: [f32; 2],
    params: &StateMachineParams,
) -> Option<[f32; 2]> {
    let goal = *path.last()?;
    let (start, segment) = closest_on_path(path, agent);
    Some(
        path[segment + 1..]
            .iter()
            .copied()
            .find(|w| distance2(*w, start) > params.waypoint_min_distance)
            .unwrap_or(goal),
    )
}

/// One navigation step along `path` for an agent at `agent` facing `facing`; `None` for an
/// empty path. `turning`: the previous step turned in place, so turning goes on down to
/// `turn_resume_deg` rather than stopping at `turn_in_place_deg`.
pub fn navigation_step(
    path: &[[f32; 2]],
    agent: [f32; 2],
    facing: [f32; 2],
    turning: bool,
    params: &StateMachineParams,
) -> Option<NavStep> {
    let waypoint = next_waypoint(path, agent, params)?;
    let to_waypoint = [waypoint[0] - agent[0], waypoint[1] - agent[1]];
    let heading = normalize2(to_waypoint).unwrap_or(facing);
    let threshold = if turning {
        params.turn_resume_deg
    } else {
        params.turn_in_place_deg
    };
    let turn_in_place = angle_between(facing, heading) > threshold.to_radians();
    Some(if turn_in_place {
        NavStep {
            turn_in_place,
            location: agent,
            facing: heading,
            speed: 0.0,
            waypoint,
        }
    } else {
        NavStep {
            turn_in_place,
            location: waypoint,
            facing: heading,
            speed: approach_speed(distance2(agent, waypoint), params),
            waypoint,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> StateMachineParams {
        StateMachineParams::default()
    }

    #[test]
    fn speed_is_full_beyond_1_2_m_and_falls_linearly_to_zero_at_0_2_m() {
        let p = params();
        assert_eq!(approach_speed(3.0, &p), 1.0);
        assert_eq!(approach_speed(1.2, &p), 1.0);
        assert!((approach_speed(0.7, &p) - 0.5).abs() < 1e-6);
        assert_eq!(approach_speed(0.2, &p), 0.0);
        assert_eq!(approach_speed(0.05, &p), 0.0);
    }

    #[test]
    fn waypoint_is_the_first_more_than_half_a_metre_past_the_closest_point() {
        let p = params();
        let path = [[0.0, 0.0], [1.0, 0.0], [1.3, 0.0], [1.3, 2.0]];
        // Closest point (0.9, 0): (1,0) is 0.1 m and (1.3,0) 0.4 m ahead, so (1.3, 2) is next.
        assert_eq!(next_waypoint(&path, [0.9, 0.05], &p), Some([1.3, 2.0]));
        // At the start: (1, 0) is 1 m ahead.
        assert_eq!(next_waypoint(&path, [0.0, -0.1], &p), Some([1.0, 0.0]));
        // Near the goal with nothing beyond: the goal.
        assert_eq!(next_waypoint(&path, [1.3, 1.9], &p), Some([1.3, 2.0]));
    }

    #[test]
    fn remaining_length_goes_to_the_path_then_along_it() {
        let path = [[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]];
        // 0.5 m to (1, 0), then 1 m and 2 m.
        assert!((remaining_length(&path, [1.0, 0.5]) - 3.5).abs() < 1e-6);
        assert!((remaining_length(&path, [2.0, 2.0])).abs() < 1e-6);
        assert!((remaining_length(&[[1.0, 1.0]], [1.0, 0.0]) - 1.0).abs() < 1e-6);
        assert_eq!(remaining_length(&[], [1.0, 0.0]), 0.0);
    }

    #[test]
    fn facing_off_by_more_than_45_degrees_turns_in_place_at_the_current_location() {
        let p = params();
        let path = [[0.0, 0.0], [0.0, 3.0]];
        let step = navigation_step(&path, [0.0, 0.0], [1.0, 0.0], false, &p).unwrap();
        assert!(step.turn_in_place);
        assert_eq!(step.location, [0.0, 0.0]);
        assert_eq!(step.speed, 0.0);
        assert!((step.facing[1] - 1.0).abs() < 1e-6);
        // 40° off: walk, at full speed (3 m away).
        let f = 40f32.to_radians();
        let step = navigation_step(&path, [0.0, 0.0], [f.sin(), f.cos()], false, &p).unwrap();
        assert!(!step.turn_in_place);
        assert_eq!(step.location, [0.0, 3.0]);
        assert_eq!(step.speed, 1.0);
    }

    #[test]
    fn once_turning_it_turns_on_below_45_degrees_until_under_20() {
        let p = params();
        let path = [[0.0, 0.0], [0.0, 3.0]];
        let off = |deg: f32| [deg.to_radians().sin(), deg.to_radians().cos()];
        let turning = |deg, was| {
            navigation_step(&path, [0.0, 0.0], off(deg), was, &p)
                .unwrap()
                .turn_in_place
        };
        assert!(turning(30.0, true), "30° off while turning: go on turning");
        assert!(!turning(30.0, false), "30° off while walking: walk on");
        assert!(!turning(15.0, true), "15° off: the turn is done");
    }
}
