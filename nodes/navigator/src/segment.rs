//! The grid cells a straight segment passes through, and what the map says about them.

use crate::astar::CostGrid;
use crate::mapping::ObstacleMap;

/// Visits every cell that the segment `a → b` (continuous grid coordinates) touches, in
/// order, including both neighbours where it passes exactly through a cell corner.
/// Stops early and returns `false` when `visit` does, or when the segment leaves the grid.
pub fn for_each_cell_on_segment(
    side: usize,
    a: [f64; 2],
    b: [f64; 2],
    mut visit: impl FnMut(usize) -> bool,
) -> bool {
    const TIE: f64 = 1e-9;
    let n = side as i64;
    let mut cell =
        |x: i64, y: i64| x >= 0 && y >= 0 && x < n && y < n && visit((y * n + x) as usize);
    let (mut x, mut y) = (a[0].floor() as i64, a[1].floor() as i64);
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let axis = |d: f64, p: f64, c: i64| -> (i64, f64, f64) {
        if d > 0.0 {
            (1, ((c + 1) as f64 - p) / d, 1.0 / d)
        } else if d < 0.0 {
            (-1, (p - c as f64) / -d, -1.0 / d)
        } else {
            (0, f64::INFINITY, f64::INFINITY)
        }
    };
    let (step_x, mut t_x, delta_x) = axis(dx, a[0], x);
    let (step_y, mut t_y, delta_y) = axis(dy, a[1], y);
    if !cell(x, y) {
        return false;
    }
    while t_x.min(t_y) < 1.0 - TIE {
        if (t_x - t_y).abs() < TIE {
            // Through a corner: both side cells touch the segment's closure.
            if !cell(x + step_x, y) || !cell(x, y + step_y) {
                return false;
            }
            x += step_x;
            y += step_y;
            t_x += delta_x;
            t_y += delta_y;
        } else if t_x < t_y {
            x += step_x;
            t_x += delta_x;
        } else {
            y += step_y;
            t_y += delta_y;
        }
        if !cell(x, y) {
            return false;
        }
    }
    true
}

/// Whether every cell the segment touches can be entered.
pub fn segment_is_free(grid: &CostGrid, a: [f64; 2], b: [f64; 2]) -> bool {
    for_each_cell_on_segment(grid.side, a, b, |i| grid.is_free(i))
}

/// Whether every cell the segment touches is at least `clearance_m` from obstacles.
pub fn segment_keeps_clearance(
    map: &ObstacleMap,
    grid: &CostGrid,
    a: [f64; 2],
    b: [f64; 2],
    clearance_m: f32,
) -> bool {
    for_each_cell_on_segment(grid.side, a, b, |i| {
        grid.is_free(i) && map.distance_m(i) >= clearance_m
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(side: usize, a: [f64; 2], b: [f64; 2]) -> Vec<usize> {
        let mut out = Vec::new();
        assert!(for_each_cell_on_segment(side, a, b, |i| {
            out.push(i);
            true
        }));
        out
    }

    #[test]
    fn horizontal_segment_visits_its_row() {
        assert_eq!(cells(5, [0.5, 1.5], [3.5, 1.5]), vec![5, 6, 7, 8]);
    }

    #[test]
    fn diagonal_through_corners_visits_both_side_cells() {
        assert_eq!(cells(3, [0.5, 0.5], [2.5, 2.5]), vec![0, 1, 3, 4, 5, 7, 8]);
    }

    #[test]
    fn shallow_segment_touches_every_crossed_cell() {
        // From (0.5,0.5) to (4.5,1.5): rises into row 1 halfway along, inside column 2.
        let visited = cells(5, [0.5, 0.5], [4.5, 1.5]);
        assert_eq!(visited.first(), Some(&0));
        assert_eq!(visited.last(), Some(&9));
        for c in [1, 2, 7, 8] {
            assert!(visited.contains(&c), "{visited:?}");
        }
    }

    #[test]
    fn segment_leaving_the_grid_reports_false() {
        assert!(!for_each_cell_on_segment(3, [0.5, 0.5], [3.5, 0.5], |_| {
            true
        }));
    }
}
