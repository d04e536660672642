//! 8-connected A* over a grid of per-cell step costs.
//!
//! [`SearchGrid`] holds what does not depend on the query, built once per scene: the costs
//! on a grid padded with a ring of obstacles, so that no neighbour needs a bounds test.
//! Each thread keeps its own per-query buffers, stamped with a query number so that a new
//! query does not have to clear them, which keeps a shared planner `Sync` without locks.

use std::cell::Cell;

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

const SQRT_2: f32 = std::f32::consts::SQRT_2;

/// Cheapest 8-connected path from `start` to `goal`, as cell indices from start to goal.
///
/// One-off form of [`SearchGrid::astar`]; it pads the grid first, which costs a pass over
/// it, so a planner answering many queries on one grid keeps a [`SearchGrid`] instead.
pub fn astar(
    grid: &CostGrid,
    start: usize,
    goal: usize,
    heuristic_scale: f32,
) -> Option<Vec<usize>> {
    SearchGrid::new(grid).astar(start, goal, heuristic_scale)
}

/// A [`CostGrid`] prepared for repeated searches.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchGrid {
    /// Cells per side of the original grid.
    side: usize,
    /// Cells per row of the padded grid, `side + 2`.
    stride: usize,
    /// Costs of the padded grid, row-major, infinite on the border ring.
    cost: Vec<f32>,
}

impl SearchGrid {
    /// Pads `grid` with one obstacle cell on every side. Cells missing from a cost vector
    /// shorter than `side²`, and non-finite costs, are obstacles.
    pub fn new(grid: &CostGrid) -> SearchGrid {
        let (side, stride) = (grid.side, grid.side + 2);
        let mut cost = vec![f32::INFINITY; stride * stride];
        for (row, costs) in grid.cost.chunks(side.max(1)).take(side).enumerate() {
            let from = (row + 1) * stride + 1;
            cost[from..from + costs.len()].copy_from_slice(costs);
        }
        for c in &mut cost {
            if !c.is_finite() {
                *c = f32::INFINITY;
            }
        }
        SearchGrid { side, stride, cost }
    }

    /// Cells per side of the grid searched.
    pub fn side(&self) -> usize {
        self.side
    }

    /// Cheapest 8-connected path from `start` to `goal`, as cell indices from start to goal.
    ///
    /// A step costs the entered cell's cost times the step length (1, or √2 diagonally);
    /// diagonal steps may not cut the corner of an obstacle. `heuristic_scale` multiplies
    /// the octile distance; the result is optimal when it does not exceed the smallest cell
    /// cost. Every cell is closed at most once, so the search ends after at most `side²`
    /// expansions. Returns `None` when start or goal is off the grid or blocked, when no
    /// path exists, or when the padded grid has more than `u32::MAX` cells.
    pub fn astar(&self, start: usize, goal: usize, heuristic_scale: f32) -> Option<Vec<usize>> {
        let n = self.side * self.side;
        if start >= n || goal >= n || u32::try_from(self.cost.len()).is_err() {
            return None;
        }
        let (start, goal) = (self.padded(start), self.padded(goal));
        if !self.cost[start].is_finite() || !self.cost[goal].is_finite() {
            return None;
        }
        let path = with_scratch(|scratch| self.search(scratch, start, goal, heuristic_scale))?;
        Some(path.into_iter().map(|p| self.unpadded(p)).collect())
    }

    /// Index in the padded grid of an original cell.
    fn padded(&self, index: usize) -> usize {
        (index / self.side + 1) * self.stride + index % self.side + 1
    }

    /// Original index of an interior cell of the padded grid.
    fn unpadded(&self, padded: usize) -> usize {
        (padded / self.stride - 1) * self.side + padded % self.stride - 1
    }

    /// A* between two free cells of the padded grid; the path in padded indices.
    fn search(
        &self,
        scratch: &mut Scratch,
        start: usize,
        goal: usize,
        heuristic_scale: f32,
    ) -> Option<Vec<usize>> {
        let stride = self.stride;
        let cost = &self.cost[..];
        let open_stamp = scratch.begin(cost.len());
        let closed_stamp = open_stamp + 1;
        let Scratch {
            nodes,
            parent,
            open,
            ..
        } = scratch;
        let (goal_row, goal_col) = (goal / stride, goal % stride);
        let h = |row: usize, col: usize| {
            let dx = col.abs_diff(goal_col) as f32;
            let dy = row.abs_diff(goal_row) as f32;
            heuristic_scale * (dx.max(dy) + (SQRT_2 - 1.0) * dx.min(dy))
        };
        nodes[start] = Node {
            g: 0.0,
            stamp: open_stamp,
        };
        open.push(order_key(h(start / stride, start % stride)), start as u32);
        while let Some(cell) = open.pop() {
            let cell = cell as usize;
            let Node { g, stamp } = nodes[cell];
            // Already closed through an earlier, cheaper entry.
            if stamp != open_stamp {
                continue;
            }
            nodes[cell].stamp = closed_stamp;
            if cell == goal {
                return Some(reconstruct(parent, start, goal));
            }
            let (row, col) = (cell / stride, cell % stride);
            let mut relax = |next: usize, row: usize, col: usize, step_cost: f32| {
                let g_next = g + step_cost;
                let node = &mut nodes[next];
                let better =
                    node.stamp < open_stamp || (node.stamp == open_stamp && g_next < node.g);
                if better {
                    *node = Node {
                        g: g_next,
                        stamp: open_stamp,
                    };
                    parent[next] = cell as u32;
                    open.push(order_key(g_next + h(row, col)), next as u32);
                }
            };
            // The border ring is infinite, so every neighbour of a free cell exists. A
            // diagonal step needs both of its orthogonal neighbours free (no corner cutting).
            let east = cost[cell + 1];
            let west = cost[cell - 1];
            let north = cost[cell + stride];
            let south = cost[cell - stride];
            if east.is_finite() {
                relax(cell + 1, row, col + 1, east);
            }
            if west.is_finite() {
                relax(cell - 1, row, col - 1, west);
            }
            if north.is_finite() {
                relax(cell + stride, row + 1, col, north);
                let north_east = cost[cell + stride + 1];
                if east.is_finite() && north_east.is_finite() {
                    relax(cell + stride + 1, row + 1, col + 1, north_east * SQRT_2);
                }
                let north_west = cost[cell + stride - 1];
                if west.is_finite() && north_west.is_finite() {
                    relax(cell + stride - 1, row + 1, col - 1, north_west * SQRT_2);
                }
            }
            if south.is_finite() {
                relax(cell - stride, row - 1, col, south);
                let south_east = cost[cell - stride + 1];
                if east.is_finite() && south_east.is_finite() {
                    relax(cell - stride + 1, row - 1, col + 1, south_east * SQRT_2);
                }
                let south_west = cost[cell - stride - 1];
                if west.is_finite() && south_west.is_finite() {
                    relax(cell - stride - 1, row - 1, col - 1, south_west * SQRT_2);
                }
            }
        }
        None
    }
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

/// A key whose unsigned order is the numeric order of `f` (sign bit flipped for positive
/// values, all bits for negative ones), so the open list compares plain integers.
fn order_key(f: f32) -> u32 {
    let bits = f.to_bits();
    if bits >> 31 == 0 {
        bits | 1 << 31
    } else {
        !bits
    }
}

/// A cell's search state; `stamp` says which query wrote it and whether it is closed.
#[derive(Clone, Copy, Default)]
struct Node {
    g: f32,
    stamp: u32,
}

/// Per-thread search buffers, reused across queries.
#[derive(Default)]
struct Scratch {
    nodes: Vec<Node>,
    parent: Vec<u32>,
    /// Stamp of the current query's open cells; its closed cells carry `generation + 1`,
    /// and anything lower is left over from earlier queries (unseen).
    generation: u32,
    open: RadixHeap,
}

impl Scratch {
    /// Prepares for a query over `len` cells and returns its open stamp.
    fn begin(&mut self, len: usize) -> u32 {
        if self.nodes.len() < len {
            self.nodes.resize(len, Node::default());
            self.parent.resize(len, u32::MAX);
        }
        if self.generation >= u32::MAX - 2 {
            // Stamps would wrap: forget every earlier query, once in 2³¹ queries.
            self.nodes.iter_mut().for_each(|n| n.stamp = 0);
            self.generation = 0;
        }
        self.generation += 2;
        self.open.clear();
        self.generation
    }
}

thread_local! {
    static SCRATCH: Cell<Scratch> = Cell::new(Scratch::default());
}

/// Runs `f` with this thread's buffers. They are moved out for the call, so a nested call
/// or one during thread teardown gets fresh buffers instead of failing.
fn with_scratch<R>(f: impl FnOnce(&mut Scratch) -> R) -> R {
    let mut scratch = SCRATCH.try_with(Cell::take).unwrap_or_default();
    let result = f(&mut scratch);
    // Fails only during thread teardown, when the buffers are simply dropped.
    let _ = SCRATCH.try_with(|cell| cell.set(scratch));
    result
}

/// Monotone priority queue of cells keyed by `u32` (a radix heap): every key pushed must
/// be at least the last key popped, which a consistent A* heuristic guarantees up to float
/// rounding; a key below it (by rounding) is raised to it. Bucket `b > 0` holds keys whose
/// highest bit differing from the last popped key is bit `b - 1`; bucket 0 holds keys equal
/// to it and pops last-in first-out, so among equal estimates the most recently reached
/// cell, usually the deepest, goes first.
struct RadixHeap {
    last: u32,
    buckets: [Vec<(u32, u32)>; 33],
}

impl Default for RadixHeap {
    fn default() -> RadixHeap {
        RadixHeap {
            last: 0,
            buckets: std::array::from_fn(|_| Vec::new()),
        }
    }
}

impl RadixHeap {
    fn clear(&mut self) {
        self.last = 0;
        self.buckets.iter_mut().for_each(Vec::clear);
    }

    fn bucket(&self, key: u32) -> usize {
        (32 - (key ^ self.last).leading_zeros()) as usize
    }

    fn push(&mut self, key: u32, item: u32) {
        let key = key.max(self.last);
        let b = self.bucket(key);
        self.buckets[b].push((key, item));
    }

    fn pop(&mut self) -> Option<u32> {
        if self.buckets[0].is_empty() {
            let b = self.buckets.iter().position(|b| !b.is_empty())?;
            let mut moved = std::mem::take(&mut self.buckets[b]);
            self.last = moved.iter().map(|&(k, _)| k).min()?;
            // Every key in bucket b shares the bits above b - 1 with the new minimum, so
            // each lands in a lower bucket; `moved` keeps its capacity in bucket b.
            for &(key, item) in &moved {
                let to = self.bucket(key);
                self.buckets[to].push((key, item));
            }
            moved.clear();
            self.buckets[b] = moved;
        }
        self.buckets[0].pop().map(|(_, item)| item)
    }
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
