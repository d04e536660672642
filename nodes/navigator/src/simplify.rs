//! Dense cell path → sparse waypoints: Ramer–Douglas–Peucker, then shortcuts that keep a
//! clearance from obstacles (paper C.4).

use geo::{Coord, LineString, Simplify};

use crate::astar::CostGrid;
use crate::mapping::ObstacleMap;
use crate::segment::{segment_is_free, segment_keeps_clearance};

/// Sparse waypoints (continuous grid coordinates) along a dense cell path.
///
/// 1. RDP with `tolerance_cells`; a kept segment that would touch an obstacle gets its
///    dense points back, so every segment stays collision-free.
/// 2. From each waypoint, jump to the farthest later waypoint whose straight segment keeps
///    `clearance_m` from every obstacle; where none does, keep the next waypoint.
pub fn simplify_path(
    cells: &[usize],
    map: &ObstacleMap,
    grid: &CostGrid,
    tolerance_cells: f64,
    clearance_m: f32,
) -> Vec<[f64; 2]> {
    let frame = map.frame();
    let dense: Vec<[f64; 2]> = cells.iter().map(|&c| frame.cell_center_grid(c)).collect();
    if dense.len() <= 2 {
        return dense;
    }
    let line = LineString::new(dense.iter().map(|&[x, y]| Coord { x, y }).collect());
    let kept = line.simplify_idx(tolerance_cells);
    let mut rdp = vec![dense[0]];
    for pair in kept.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        if segment_is_free(grid, dense[a], dense[b]) {
            rdp.push(dense[b]);
        } else {
            rdp.extend_from_slice(&dense[a + 1..=b]);
        }
    }

    let mut waypoints = vec![rdp[0]];
    let mut i = 0;
    while i + 1 < rdp.len() {
        let next = (i + 2..rdp.len())
            .rev()
            .find(|&j| segment_keeps_clearance(map, grid, rdp[i], rdp[j], clearance_m))
            .unwrap_or(i + 1);
        waypoints.push(rdp[next]);
        i = next;
    }
    waypoints
}
