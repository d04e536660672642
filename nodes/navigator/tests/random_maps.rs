//! Property test: on random rooms, every returned path is collision-free on the map, and
//! the planner fails exactly when start and goal are disconnected.

mod scenes;

use std::collections::VecDeque;

use bibo_navigator::{NavError, Navigator, NavigatorParams};
use proptest::prelude::*;
use scenes::{block, rectangle, scene};

/// Whether two free cells are connected through free cells (4-connected: the planner's
/// 8-connected moves never cut corners, so the connectivity is the same).
fn connected(nav: &Navigator, a: usize, b: usize) -> bool {
    let side = nav.map().frame().side;
    let mut seen = vec![false; side * side];
    let mut queue = VecDeque::from([a]);
    seen[a] = true;
    while let Some(c) = queue.pop_front() {
        if c == b {
            return true;
        }
        let (r, col) = (c / side, c % side);
        let mut next = Vec::with_capacity(4);
        if col + 1 < side {
            next.push(c + 1);
        }
        if col > 0 {
            next.push(c - 1);
        }
        if r + 1 < side {
            next.push(c + side);
        }
        if r > 0 {
            next.push(c - side);
        }
        for n in next {
            if !seen[n] && !nav.map().is_obstacle(n) {
                seen[n] = true;
                queue.push_back(n);
            }
        }
    }
    false
}

/// A box as (x, y) position fractions of the room, yaw, and floor size (x, y).
type RandomBox = (f32, f32, f32, f32, f32);

/// Room width, depth and its boxes.
fn room_strategy() -> impl Strategy<Value = (f32, f32, Vec<RandomBox>)> {
    (
        3.0f32..8.0,
        3.0f32..8.0,
        proptest::collection::vec(
            (
                -0.5f32..0.5,
                -0.5f32..0.5,
                0.0f32..3.2,
                0.2f32..2.5,
                0.2f32..1.5,
            ),
            0..8,
        ),
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
    #[test]
    fn returned_paths_are_collision_free_and_errors_mean_disconnected(
        (width, depth, boxes) in room_strategy(),
        start_frac in (0.0f32..1.0, 0.0f32..1.0),
        goal_frac in (0.0f32..1.0, 0.0f32..1.0),
    ) {
        let objects = boxes
            .iter()
            .enumerate()
            .map(|(i, &(fx, fy, yaw, sx, sy))| {
                block(i as u32 + 1, &format!("box{i}"), [fx * width, fy * depth, 0.0], yaw, [sx, sy, 0.8])
            })
            .collect();
        let room = scene("random", rectangle(width, depth), objects);
        let params = NavigatorParams { map_resolution: 160, ..NavigatorParams::default() };
        let nav = match Navigator::new(&room, &params) {
            Ok(nav) => nav,
            Err(NavError::NoFreeSpace { .. }) => return Ok(()),
            Err(e) => panic!("unexpected map error: {e}"),
        };
        let at = |(u, v): (f32, f32)| [(u - 0.5) * width * 0.98, (v - 0.5) * depth * 0.98];
        let (start, goal) = (at(start_frac), at(goal_frac));
        prop_assume!(nav.map().is_free_at(start) && nav.map().is_free_at(goal));
        let frame = *nav.map().frame();
        let (a, b) = (frame.cell_at(start).unwrap(), frame.cell_at(goal).unwrap());
        match nav.plan(start, goal, None) {
            Ok(path) => {
                prop_assert!(connected(&nav, a, b));
                prop_assert!(!path.start_cleared && !path.goal_moved);
                let step = frame.cell_size as f32 / 20.0;
                for w in path.waypoints.windows(2) {
                    let len = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
                    let n = (len / step).ceil().max(1.0) as usize;
                    for k in 0..=n {
                        let t = k as f32 / n as f32;
                        let p = [w[0][0] + t * (w[1][0] - w[0][0]), w[0][1] + t * (w[1][1] - w[0][1])];
                        prop_assert!(nav.map().is_free_at(p), "segment {:?} hits an obstacle at {:?}", w, p);
                    }
                }
            }
            Err(NavError::Unreachable { .. }) => prop_assert!(!connected(&nav, a, b)),
            Err(e) => panic!("unexpected plan error: {e}"),
        }
    }
}
