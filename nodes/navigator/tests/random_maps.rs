//! Property tests on random rooms: every returned path is collision-free on the map, the
//! planner fails exactly when start and goal are disconnected, and its A* finds paths as
//! cheap as a plain reference Dijkstra.

mod scenes;

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

use bibo_navigator::astar::{astar, CostGrid};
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

/// The 160² navigator of a random room, or `None` when the boxes leave no free cell.
fn random_navigator(width: f32, depth: f32, boxes: &[RandomBox]) -> Option<Navigator> {
    let objects = boxes
        .iter()
        .enumerate()
        .map(|(i, &(fx, fy, yaw, sx, sy))| {
            block(
                i as u32 + 1,
                &format!("box{i}"),
                [fx * width, fy * depth, 0.0],
                yaw,
                [sx, sy, 0.8],
            )
        })
        .collect();
    let room = scene("random", rectangle(width, depth), objects);
    let params = NavigatorParams {
        map_resolution: 160,
        ..NavigatorParams::default()
    };
    match Navigator::new(&room, &params) {
        Ok(nav) => Some(nav),
        Err(NavError::NoFreeSpace { .. }) => None,
        Err(e) => panic!("unexpected map error: {e}"),
    }
}

/// A point of the room from fractions of its width and depth, kept off the walls.
fn room_point(width: f32, depth: f32, (u, v): (f32, f32)) -> [f32; 2] {
    [(u - 0.5) * width * 0.98, (v - 0.5) * depth * 0.98]
}

/// The crate's cost model, written out plainly: a step costs the entered cell's cost times
/// its length, 8-connected, a diagonal needs both orthogonal neighbours free. Moves from
/// `cell` as (next cell, step cost).
fn moves(grid: &CostGrid, cell: usize) -> Vec<(usize, f64)> {
    let side = grid.side as i64;
    let (row, col) = (cell as i64 / side, cell as i64 % side);
    let free = |r: i64, c: i64| {
        r >= 0 && c >= 0 && r < side && c < side && grid.is_free((r * side + c) as usize)
    };
    let mut out = Vec::new();
    for dr in -1..=1 {
        for dc in -1..=1 {
            let (r, c) = (row + dr, col + dc);
            let diagonal = dr != 0 && dc != 0;
            if (dr, dc) == (0, 0) || !free(r, c) {
                continue;
            }
            if diagonal && !(free(row + dr, col) && free(row, col + dc)) {
                continue;
            }
            let next = (r * side + c) as usize;
            let length = if diagonal { 2f64.sqrt() } else { 1.0 };
            out.push((next, grid.cost[next] as f64 * length));
        }
    }
    out
}

/// Cheapest cost from `a` to `b` by Dijkstra in f64, `None` when disconnected.
fn reference_cost(grid: &CostGrid, a: usize, b: usize) -> Option<f64> {
    let mut best = vec![f64::INFINITY; grid.cost.len()];
    let mut queue = BinaryHeap::from([Reverse((0u64, a))]);
    best[a] = 0.0;
    while let Some(Reverse((bits, cell))) = queue.pop() {
        let g = f64::from_bits(bits);
        if g > best[cell] {
            continue;
        }
        if cell == b {
            return Some(g);
        }
        for (next, step) in moves(grid, cell) {
            if g + step < best[next] {
                best[next] = g + step;
                // Non-negative f64s order like their bits.
                queue.push(Reverse(((g + step).to_bits(), next)));
            }
        }
    }
    None
}

/// Cost of a cell path under the same model; panics on a move the model does not allow.
fn path_cost(grid: &CostGrid, path: &[usize]) -> f64 {
    path.windows(2)
        .map(|w| {
            moves(grid, w[0])
                .into_iter()
                .find(|&(next, _)| next == w[1])
                .unwrap_or_else(|| panic!("{} -> {} is not a move", w[0], w[1]))
                .1
        })
        .sum()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
    #[test]
    fn returned_paths_are_collision_free_and_errors_mean_disconnected(
        (width, depth, boxes) in room_strategy(),
        start_frac in (0.0f32..1.0, 0.0f32..1.0),
        goal_frac in (0.0f32..1.0, 0.0f32..1.0),
    ) {
        let Some(nav) = random_navigator(width, depth, &boxes) else { return Ok(()) };
        let (start, goal) = (room_point(width, depth, start_frac), room_point(width, depth, goal_frac));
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

    /// The planner's search (landmarks, reused buffers) and the one-off `astar` both find
    /// paths exactly as cheap as the reference, up to float rounding: the search sums f32
    /// costs over a few hundred steps, so 1e-4 relative, where one needless step costs
    /// about 1e-2 of a path across these rooms. Several queries per room.
    #[test]
    fn searches_cost_the_same_as_a_reference_dijkstra(
        (width, depth, boxes) in room_strategy(),
        queries in proptest::collection::vec(
            ((0.0f32..1.0, 0.0f32..1.0), (0.0f32..1.0, 0.0f32..1.0)),
            4,
        ),
    ) {
        let Some(nav) = random_navigator(width, depth, &boxes) else { return Ok(()) };
        let frame = *nav.map().frame();
        let grid = nav.cost_grid();
        let alpha = nav.params().repulsion_ratio;
        for (s, g) in queries {
            let (start, goal) = (room_point(width, depth, s), room_point(width, depth, g));
            if !(nav.map().is_free_at(start) && nav.map().is_free_at(goal)) {
                continue;
            }
            let (a, b) = (frame.cell_at(start).unwrap(), frame.cell_at(goal).unwrap());
            let reference = reference_cost(grid, a, b);
            let planned = nav.search_grid().astar(a, b, alpha);
            let one_off = astar(grid, a, b, alpha);
            for path in [&planned, &one_off] {
                match (path, reference) {
                    (Some(path), Some(best)) => {
                        prop_assert_eq!((path[0], path[path.len() - 1]), (a, b));
                        let cost = path_cost(grid, path);
                        prop_assert!(
                            (cost - best).abs() <= 1e-4 * best.max(1.0),
                            "{} vs optimum {}", cost, best
                        );
                    }
                    (None, None) => {}
                    (path, best) => {
                        prop_assert!(false, "found {:?}, optimum {:?}", path.is_some(), best)
                    }
                }
            }
            if let Ok(path) = nav.plan(start, goal, None) {
                prop_assert_eq!(Some(path.dense_cells), planned.as_ref().map(Vec::len));
            }
        }
    }
}
