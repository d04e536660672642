//! 8-connected A* over a grid of per-cell step costs.
//!
//! [`SearchGrid`] holds what does not depend on the query, built once per scene: the costs
//! on a grid padded with a ring of obstacles, so that no neighbour needs a bounds test, and
//! optionally the landmark costs of an admissible heuristic much tighter than the octile
//! distance on repulsion costs. Each thread keeps its own per-query buffers, stamped with a
//! query number so that a new query does not have to clear them, which keeps a shared
//! planner `Sync` without locks.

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

/// The eight moves as (row, column) offsets: orthogonal first, then diagonal.
const MOVES: [(isize, isize); 8] = [
    (0, 1),
    (0, -1),
    (1, 0),
    (-1, 0),
    (1, 1),
    (1, -1),
    (-1, 1),
    (-1, -1),
];

/// Number of landmarks of [`SearchGrid::with_landmarks`].
const LANDMARKS: usize = 4;

/// A [`CostGrid`] prepared for repeated searches.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchGrid {
    /// Cells per side of the original grid.
    side: usize,
    /// Cells per row of the padded grid, `side + 2`.
    stride: usize,
    /// Costs of the padded grid, row-major, infinite on the border ring.
    cost: Vec<f32>,
    /// Per padded cell, the cheapest cost from each landmark on the symmetric lower-bound
    /// graph (see [`SearchGrid::with_landmarks`]); empty without landmarks.
    landmarks: Vec<[f32; LANDMARKS]>,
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
        SearchGrid {
            side,
            stride,
            cost,
            landmarks: Vec::new(),
        }
    }

    /// Like [`SearchGrid::new`], and precomputes a landmark (ALT) heuristic for every
    /// query on this grid, at the price of four full Dijkstra searches here.
    ///
    /// A step `u → v` costs `c(v)·len`; on the symmetric graph where it costs
    /// `min(c(u), c(v))·len` instead, no path is dearer, so with `D` the cheapest costs from
    /// a landmark there, `|D(goal) − D(v)| ≤ cost(v → goal)` by the triangle inequality.
    /// That bound is consistent and, unlike the octile one, sees the repulsion costs and
    /// the walls; an infinite bound means `v` and the goal are not connected. The first
    /// landmark is the last free cell in row-major order (top row, rightmost), each further
    /// one the free cell farthest from those chosen, so they spread to the ends of the free
    /// space. Cells not connected to the first landmark get the octile bound only.
    pub fn with_landmarks(grid: &CostGrid) -> SearchGrid {
        let mut search = SearchGrid::new(grid);
        let len = search.cost.len();
        let Some(first) = (0..len).rev().find(|&c| search.cost[c].is_finite()) else {
            return search;
        };
        let mut costs: Vec<Vec<f32>> = Vec::with_capacity(LANDMARKS);
        // Smallest cost from the landmarks so far: the next landmark maximises it.
        let mut nearest = vec![f32::INFINITY; len];
        let mut landmark = first;
        while costs.len() < LANDMARKS {
            let from = search.costs_from(landmark);
            nearest
                .iter_mut()
                .zip(&from)
                .for_each(|(n, &c)| *n = n.min(c));
            costs.push(from);
            landmark = (0..len)
                .filter(|&c| nearest[c].is_finite())
                .max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]))
                .unwrap_or(first);
        }
        search.landmarks = (0..len)
            .map(|cell| std::array::from_fn(|k| costs[k][cell]))
            .collect();
        search
    }

    /// Cheapest costs from `source` to every padded cell on the symmetric lower-bound
    /// graph, infinite where unreachable.
    fn costs_from(&self, source: usize) -> Vec<f32> {
        let finite = self.cost.iter().filter(|c| c.is_finite());
        let cheapest = finite.clone().fold(f32::INFINITY, |a, &c| a.min(c));
        let dearest = finite.fold(0.0f32, |a, &c| a.max(c)) * SQRT_2;
        with_scratch(|scratch| {
            let Scratch { cells, radix } = scratch;
            match BucketQueue::new(cheapest, dearest) {
                Some(mut buckets) => {
                    self.search::<true>(cells, &mut buckets, source, None, |_, _| 0.0)
                }
                None => self.search::<true>(cells, radix, source, None, |_, _| 0.0),
            };
            let open_stamp = cells.generation;
            cells.nodes[..self.cost.len()]
                .iter()
                .map(|n| {
                    if n.stamp >= open_stamp {
                        n.g
                    } else {
                        f32::INFINITY
                    }
                })
                .collect()
        })
    }

    /// Cells per side of the grid searched.
    pub fn side(&self) -> usize {
        self.side
    }

    /// Cheapest 8-connected path from `start` to `goal`, as cell indices from start to goal.
    ///
    /// A step costs the entered cell's cost times the step length (1, or √2 diagonally);
    /// diagonal steps may not cut the corner of an obstacle. The heuristic is
    /// `heuristic_scale` times the octile distance, or the landmark bound where that is
    /// larger; the result is optimal when `heuristic_scale` does not exceed the smallest
    /// cell cost. Every cell is closed at most once, so the search ends after at most
    /// `side²` expansions. Returns `None` when start or goal is off the grid or blocked,
    /// when no path exists, or when the padded grid has more than `u32::MAX` cells.
    pub fn astar(&self, start: usize, goal: usize, heuristic_scale: f32) -> Option<Vec<usize>> {
        let n = self.side * self.side;
        if start >= n || goal >= n || u32::try_from(self.cost.len()).is_err() {
            return None;
        }
        let (start, goal) = (self.padded(start), self.padded(goal));
        if !self.cost[start].is_finite() || !self.cost[goal].is_finite() {
            return None;
        }
        let stride = self.stride;
        let (goal_row, goal_col) = (goal / stride, goal % stride);
        let octile = |row: usize, col: usize| {
            let dx = col.abs_diff(goal_col) as f32;
            let dy = row.abs_diff(goal_row) as f32;
            heuristic_scale * (dx.max(dy) + (SQRT_2 - 1.0) * dx.min(dy))
        };
        let found = with_scratch(|scratch| {
            let Scratch { cells, radix } = scratch;
            let found = match self.landmarks.get(goal) {
                None => self.search::<false>(cells, radix, start, Some(goal), |_, (row, col)| {
                    octile(row, col)
                }),
                Some(&at_goal) => {
                    self.search::<false>(cells, radix, start, Some(goal), |c, (row, col)| {
                        let to = &self.landmarks[c];
                        // NaN (neither connected to the landmark) is ignored by max.
                        (0..LANDMARKS)
                            .fold(octile(row, col), |h, k| h.max((at_goal[k] - to[k]).abs()))
                    })
                }
            };
            found.then(|| reconstruct(&cells.parent, start, goal))
        })?;
        Some(found.into_iter().map(|p| self.unpadded(p)).collect())
    }

    /// Index in the padded grid of an original cell.
    fn padded(&self, index: usize) -> usize {
        (index / self.side + 1) * self.stride + index % self.side + 1
    }

    /// Original index of an interior cell of the padded grid.
    fn unpadded(&self, padded: usize) -> usize {
        (padded / self.stride - 1) * self.side + padded % self.stride - 1
    }

    /// A* from a free cell of the padded grid until `goal` is closed (returns whether it
    /// was), or until every reachable cell is when there is none. `heuristic` gets a cell
    /// and its (row, col); an infinite value means the goal cannot be reached from there.
    /// `SYMMETRIC` charges `min(c(u), c(v))·len` for a step instead of `c(v)·len`. The
    /// costs and parents are left in `cells`.
    fn search<const SYMMETRIC: bool>(
        &self,
        cells: &mut CellBuffers,
        open: &mut impl OpenList,
        start: usize,
        goal: Option<usize>,
        heuristic: impl Fn(usize, (usize, usize)) -> f32,
    ) -> bool {
        let stride = self.stride;
        let cost = &self.cost[..];
        let open_stamp = cells.begin(cost.len());
        let closed_stamp = open_stamp + 1;
        open.clear();
        let CellBuffers { nodes, parent, .. } = cells;
        let h_start = heuristic(start, (start / stride, start % stride));
        if !h_start.is_finite() {
            return false;
        }
        nodes[start] = Node {
            g: 0.0,
            stamp: open_stamp,
        };
        open.push(h_start, start as u32);
        while let Some(cell) = open.pop() {
            let cell = cell as usize;
            let Node { g, stamp } = nodes[cell];
            // Already closed through an earlier, cheaper entry.
            if stamp != open_stamp {
                continue;
            }
            nodes[cell].stamp = closed_stamp;
            if Some(cell) == goal {
                return true;
            }
            let (row, col) = (cell / stride, cell % stride);
            let here = cost[cell];
            // The border ring is infinite, so every neighbour of a free cell exists. A
            // diagonal step needs both of its orthogonal neighbours free (no corner cutting).
            let free = |c: usize| cost[c].is_finite();
            let (east, west) = (free(cell + 1), free(cell - 1));
            let (north, south) = (free(cell + stride), free(cell - stride));
            let allowed = [
                east,
                west,
                north,
                south,
                north && east,
                north && west,
                south && east,
                south && west,
            ];
            // One loop body for the eight moves rather than a closure called eight times: the
            // closure was not inlined and took a third of the search time.
            for (k, &allowed) in allowed.iter().enumerate() {
                let (dr, dc) = MOVES[k];
                let next = (cell as isize + dr * stride as isize + dc) as usize;
                let entered = cost[next];
                if !allowed || !entered.is_finite() {
                    continue;
                }
                let step = if SYMMETRIC {
                    entered.min(here)
                } else {
                    entered
                };
                let g_next = g + step * if k < 4 { 1.0 } else { SQRT_2 };
                let node = &mut nodes[next];
                let better =
                    node.stamp < open_stamp || (node.stamp == open_stamp && g_next < node.g);
                if better {
                    *node = Node {
                        g: g_next,
                        stamp: open_stamp,
                    };
                    parent[next] = cell as u32;
                    let next_rc = ((row as isize + dr) as usize, (col as isize + dc) as usize);
                    let h = heuristic(next, next_rc);
                    if h.is_finite() {
                        open.push(g_next + h, next as u32);
                    }
                }
            }
        }
        false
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
    cells: CellBuffers,
    radix: RadixHeap,
}

/// Per-cell search state.
#[derive(Default)]
struct CellBuffers {
    nodes: Vec<Node>,
    parent: Vec<u32>,
    /// Stamp of the current query's open cells; its closed cells carry `generation + 1`,
    /// and anything lower is left over from earlier queries (unseen).
    generation: u32,
}

impl CellBuffers {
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

/// What the search needs of its open list: cells by estimated total cost, cheapest first.
trait OpenList {
    fn clear(&mut self);
    fn push(&mut self, f: f32, cell: u32);
    fn pop(&mut self) -> Option<u32>;
}

impl OpenList for RadixHeap {
    fn clear(&mut self) {
        RadixHeap::clear(self)
    }

    fn push(&mut self, f: f32, cell: u32) {
        self.push_key(order_key(f), cell)
    }

    fn pop(&mut self) -> Option<u32> {
        RadixHeap::pop(self)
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

    fn push_key(&mut self, key: u32, item: u32) {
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

/// Exact open list for Dijkstra (no heuristic) when every step costs at least `cheapest`:
/// with buckets narrower than that, no cell of the lowest bucket can improve another of it,
/// so a bucket pops in any order (last-in first-out here) and a sweep over the buckets
/// replaces the heap (Dial's algorithm). Live costs span at most the dearest step, so the
/// buckets are reused circularly.
struct BucketQueue {
    width: f32,
    /// Absolute number of the bucket being emptied.
    current: usize,
    slots: Vec<Vec<u32>>,
    len: usize,
}

impl BucketQueue {
    /// `None` when the step costs are too spread out (or not positive) for 2¹⁶ buckets.
    fn new(cheapest: f32, dearest: f32) -> Option<BucketQueue> {
        // A little narrower than the cheapest step, so that rounding in g / width cannot
        // put two cells a step apart into one bucket.
        let width = cheapest * (1.0 - 1e-3);
        let slots = (dearest / width).ceil() + 2.0;
        if !(width > 0.0 && slots <= 65536.0) {
            return None;
        }
        Some(BucketQueue {
            width,
            current: 0,
            slots: vec![Vec::new(); slots as usize],
            len: 0,
        })
    }
}

impl OpenList for BucketQueue {
    fn clear(&mut self) {
        self.current = 0;
        self.len = 0;
        self.slots.iter_mut().for_each(Vec::clear);
    }

    fn push(&mut self, f: f32, cell: u32) {
        let bucket = ((f / self.width) as usize).max(self.current);
        let n = self.slots.len();
        self.slots[bucket % n].push(cell);
        self.len += 1;
    }

    fn pop(&mut self) -> Option<u32> {
        if self.len == 0 {
            return None;
        }
        let n = self.slots.len();
        loop {
            if let Some(cell) = self.slots[self.current % n].pop() {
                self.len -= 1;
                return Some(cell);
            }
            self.current += 1;
        }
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

    #[test]
    fn order_keys_sort_like_the_floats() {
        let values = [
            f32::NEG_INFINITY,
            -3.5,
            -0.0,
            0.0,
            1e-30,
            0.2,
            1.0,
            25.0,
            f32::INFINITY,
        ];
        for w in values.windows(2) {
            assert!(order_key(w[0]) <= order_key(w[1]), "{} vs {}", w[0], w[1]);
        }
        assert!(order_key(0.2) < order_key(0.2f32.next_up()));
    }

    /// A grid with a few walls and varying costs, the kind where a weak heuristic and an
    /// overestimating one give different paths.
    fn varied_grid() -> CostGrid {
        let mut grid = grid_from(&[
            "..........",
            "..#####...",
            "......#...",
            ".####.#.##",
            "......#...",
            "..........",
            "##.######.",
            "..........",
            ".#######..",
            "..........",
        ]);
        for (i, c) in grid.cost.iter_mut().enumerate() {
            if c.is_finite() {
                *c = 0.25 + (i * 7 % 10) as f32 / 10.0;
            }
        }
        grid
    }

    #[test]
    fn landmarks_keep_the_optimal_cost_and_report_disconnection_at_once() {
        let grid = varied_grid();
        let plain = SearchGrid::new(&grid);
        let landmarks = SearchGrid::with_landmarks(&grid);
        let n = grid.side * grid.side;
        for start in (0..n).filter(|&c| grid.is_free(c)) {
            for goal in (0..n).filter(|&c| grid.is_free(c)).step_by(3) {
                let a = plain.astar(start, goal, 0.25).map(|p| cost_of(&grid, &p));
                let b = landmarks
                    .astar(start, goal, 0.25)
                    .map(|p| cost_of(&grid, &p));
                match (a, b) {
                    (Some(a), Some(b)) => assert!((a - b).abs() < 1e-5, "{start}->{goal}"),
                    (a, b) => assert_eq!(a, b, "{start}->{goal}"),
                }
            }
        }
        // The centre is walled in orthogonally; its diagonals would cut corners.
        let walled = grid_from(&[".....", "..#..", ".#.#.", "..#..", "....."]);
        assert_eq!(SearchGrid::with_landmarks(&walled).astar(0, 12, 1.0), None);
    }

    #[test]
    fn reused_buffers_give_the_same_paths_across_grids_and_stamp_wraps() {
        let small = SearchGrid::with_landmarks(&varied_grid());
        let large = SearchGrid::new(&grid_from(&["...................."; 20]));
        let expected = (small.astar(0, 99, 0.25), large.astar(399, 0, 1.0));
        for _ in 0..3 {
            assert_eq!(small.astar(0, 99, 0.25), expected.0);
            assert_eq!(large.astar(399, 0, 1.0), expected.1);
        }
        with_scratch(|scratch| scratch.cells.generation = u32::MAX - 3);
        for _ in 0..3 {
            assert_eq!(small.astar(0, 99, 0.25), expected.0);
        }
        assert!(with_scratch(|scratch| scratch.cells.generation) < 10);
    }

    #[test]
    fn radix_heap_pops_in_key_order_and_raises_keys_below_the_last_pop() {
        let mut heap = RadixHeap::default();
        let mut popped = Vec::new();
        let mut next = 7u32;
        for round in 0..200u32 {
            // Monotone: pushes only above what has been popped.
            let base = popped.last().copied().unwrap_or(0);
            for _ in 0..3 {
                next = next.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                heap.push_key(base + next % 5000, round);
            }
            let last = heap.last;
            heap.push_key(last.saturating_sub(1), round);
            heap.pop().expect("pushed");
            popped.push(heap.last);
        }
        while heap.pop().is_some() {
            popped.push(heap.last);
        }
        assert!(popped.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(popped.len(), 800);
    }

    #[test]
    fn bucket_queue_dijkstra_matches_the_radix_heap() {
        let grid = SearchGrid::new(&varied_grid());
        let source = grid.padded(0);
        let costs = |use_buckets: bool| {
            let mut cells = CellBuffers::default();
            if use_buckets {
                let mut open = BucketQueue::new(0.25, 1.15 * SQRT_2).expect("narrow range");
                grid.search::<true>(&mut cells, &mut open, source, None, |_, _| 0.0);
            } else {
                grid.search::<true>(
                    &mut cells,
                    &mut RadixHeap::default(),
                    source,
                    None,
                    |_, _| 0.0,
                );
            }
            let stamp = cells.generation;
            (cells.nodes.iter())
                .map(|n| if n.stamp >= stamp { n.g } else { f32::INFINITY })
                .collect::<Vec<_>>()
        };
        let (buckets, radix) = (costs(true), costs(false));
        assert!(buckets.iter().filter(|g| g.is_finite()).count() > 50);
        for (a, b) in buckets.iter().zip(&radix) {
            assert!(a == b || (a - b).abs() < 1e-5, "{a} vs {b}");
        }
        assert!(BucketQueue::new(1e-6, 10.0).is_none());
    }
}
