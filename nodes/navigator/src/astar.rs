//! 8-connected A* over a grid of per-cell step costs.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// Per-cell cost of stepping into a cell; `f32::INFINITY` marks an obstacle.
#[derive(Debug, Clone, PartialEq)]
pub struct CostGrid {
    /// Cells per side (the grid is square).
    pub side: usize,
    /// Row-major costs, `side × side`.
    pub cost: Vec<f32>,
}

impl CostGrid {
    /// Whether a cell can be entered.
    pub fn is_free(&self, index: usize) -> bool {
        self.cost[index].is_finite()
    }
}

/// A heap entry: estimated total cost `f`, cost so far `g`, cell.
#[derive(Clone, Copy)]
struct Open {
    f: f32,
    g: f32,
    cell: u32,
}

impl PartialEq for Open {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Open {
    // BinaryHeap is a max-heap: smallest f first, and among equal f the larger g (closer
    // to the goal) first, which expands far fewer ties on open floor.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .f
            .total_cmp(&self.f)
            .then_with(|| self.g.total_cmp(&other.g))
    }
}

const SQRT_2: f32 = std::f32::consts::SQRT_2;

/// Octile distance between cells at (row, col) positions, in cells.
fn octile(a: (usize, usize), b: (usize, usize)) -> f32 {
    let dx = a.1.abs_diff(b.1) as f32;
    let dy = a.0.abs_diff(b.0) as f32;
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    hi + (SQRT_2 - 1.0) * lo
}

/// Cheapest 8-connected path from `start` to `goal`, as cell indices from start to goal.
///
/// A step costs the entered cell's cost times the step length (1, or √2 diagonally);
/// diagonal steps may not cut the corner of an obstacle. `heuristic_scale` multiplies the
/// octile distance; the result is optimal when it does not exceed the smallest cell cost.
/// Every cell is closed at most once, so the search ends after at most `side²` expansions.
/// Returns `None` when start or goal is blocked or no path exists.
pub fn astar(
    grid: &CostGrid,
    start: usize,
    goal: usize,
    heuristic_scale: f32,
) -> Option<Vec<usize>> {
    let side = grid.side;
    let n = side * side;
    if start >= n || goal >= n || !grid.is_free(start) || !grid.is_free(goal) {
        return None;
    }
    let mut g_cost = vec![f32::INFINITY; n];
    let mut parent = vec![u32::MAX; n];
    let mut closed = vec![false; n];
    let mut open = BinaryHeap::new();
    let goal_rc = (goal / side, goal % side);
    g_cost[start] = 0.0;
    open.push(Open {
        f: heuristic_scale * octile((start / side, start % side), goal_rc),
        g: 0.0,
        cell: start as u32,
    });
    while let Some(Open { g, cell, .. }) = open.pop() {
        let cell = cell as usize;
        if closed[cell] {
            continue;
        }
        closed[cell] = true;
        if cell == goal {
            return Some(reconstruct(&parent, start, goal));
        }
        let (row, col) = (cell / side, cell % side);
        let mut relax = |next: usize, r: usize, c: usize, step: f32| {
            if closed[next] {
                return;
            }
            let g_next = g + grid.cost[next] * step;
            if g_next < g_cost[next] {
                g_cost[next] = g_next;
                parent[next] = cell as u32;
                open.push(Open {
                    f: g_next + heuristic_scale * octile((r, c), goal_rc),
                    g: g_next,
                    cell: next as u32,
                });
            }
        };
        // Orthogonal neighbours that exist and are free; a diagonal step needs both of its
        // orthogonal neighbours free (no corner cutting), which also keeps it on the grid.
        let east = col + 1 < side && grid.is_free(cell + 1);
        let west = col > 0 && grid.is_free(cell - 1);
        let north = row + 1 < side && grid.is_free(cell + side);
        let south = row > 0 && grid.is_free(cell - side);
        if east {
            relax(cell + 1, row, col + 1, 1.0);
        }
        if west {
            relax(cell - 1, row, col - 1, 1.0);
        }
        if north {
            relax(cell + side, row + 1, col, 1.0);
        }
        if south {
            relax(cell - side, row - 1, col, 1.0);
        }
        if north && east && grid.is_free(cell + side + 1) {
            relax(cell + side + 1, row + 1, col + 1, SQRT_2);
        }
        if north && west && grid.is_free(cell + side - 1) {
            relax(cell + side - 1, row + 1, col - 1, SQRT_2);
        }
        if south && east && grid.is_free(cell - side + 1) {
            relax(cell - side + 1, row - 1, col + 1, SQRT_2);
        }
        if south && west && grid.is_free(cell - side - 1) {
            relax(cell - side - 1, row - 1, col - 1, SQRT_2);
        }
    }
    None
}

/// Follows parent pointers back from the goal.
fn reconstruct(parent: &[u32], start: usize, goal: usize) -> Vec<usize> {
    let mut path = vec![goal];
    let mut cell = goal;
    while cell != start {
        cell = parent[cell] as usize;
        path.push(cell);
    }
    path.reverse();
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid_from(rows: &[&str]) -> CostGrid {
        let side = rows.len();
        let cost = rows
            .iter()
            .flat_map(|r| r.chars())
            .map(|ch| if ch == '#' { f32::INFINITY } else { 1.0 })
            .collect();
        CostGrid { side, cost }
    }

    fn cost_of(grid: &CostGrid, path: &[usize]) -> f32 {
        path.windows(2)
            .map(|w| {
                let diagonal =
                    w[0] % grid.side != w[1] % grid.side && w[0] / grid.side != w[1] / grid.side;
                grid.cost[w[1]] * if diagonal { SQRT_2 } else { 1.0 }
            })
            .sum()
    }

    #[test]
    fn open_grid_path_is_the_octile_distance() {
        let grid = grid_from(&["....."; 5]);
        let path = astar(&grid, 0, 4 * 5 + 2, 1.0).unwrap();
        assert!((cost_of(&grid, &path) - (2.0 + 2.0 * SQRT_2)).abs() < 1e-5);
    }

    #[test]
    fn wall_forces_a_detour_through_the_gap() {
        let grid = grid_from(&[".....", "####.", ".....", ".####", "....."]);
        let path = astar(&grid, 0, 20, 1.0).unwrap();
        assert!(path.iter().all(|&c| grid.is_free(c)));
        assert!(path.contains(&9) && path.contains(&15), "{path:?}");
    }

    #[test]
    fn diagonal_steps_do_not_squeeze_between_touching_corners() {
        let grid = grid_from(&["#..", ".#.", "..."]);
        // 3 -> 1 would be a corner cut between cells 0 and 4.
        let path = astar(&grid, 3, 1, 1.0);
        let path = path.unwrap();
        assert!(
            path.windows(2).all(|w| !(w[0] == 3 && w[1] == 1)),
            "{path:?}"
        );
        assert!(path.len() > 2);
    }

    #[test]
    fn enclosed_goal_is_unreachable() {
        let grid = grid_from(&[".....", ".###.", ".#.#.", ".###.", "....."]);
        assert_eq!(astar(&grid, 0, 12, 1.0), None);
    }

    #[test]
    fn expensive_cells_are_avoided_when_a_cheaper_detour_exists() {
        let mut grid = grid_from(&["....."; 5]);
        for row in 0..4 {
            grid.cost[row * 5 + 2] = 50.0;
        }
        let path = astar(&grid, 0, 4, 1.0).unwrap();
        assert!(path.contains(&22), "{path:?}");
    }
}
