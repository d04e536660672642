//! Moving a start or goal that lies in an obstacle to a free cell (paper C.4).

use crate::mapping::ObstacleMap;

/// A free cell reached from a blocked one, and the blocked cells walked through.
#[derive(Debug, Clone, PartialEq)]
pub struct Escape {
    /// The free cell.
    pub cell: usize,
    /// The obstacle cells between the original cell and `cell` (the original included).
    pub crossed: Vec<usize>,
}

/// The nearest free cell along the four axis directions from `cell`, walking only through
/// cells inside the floor (`cell` itself may be outside, for a point right at a wall).
/// Ties go to the first of +x, -x, +y, -y.
pub fn nearest_free_on_axes(map: &ObstacleMap, cell: usize) -> Option<Escape> {
    let frame = map.frame();
    let (row, col) = frame.row_col(cell);
    let side = frame.side as isize;
    let mut best: Option<Escape> = None;
    for (dr, dc) in [(0isize, 1isize), (0, -1), (1, 0), (-1, 0)] {
        let mut crossed = vec![cell];
        let (mut r, mut c) = (row as isize, col as isize);
        loop {
            r += dr;
            c += dc;
            if r < 0 || c < 0 || r >= side || c >= side {
                break;
            }
            let next = frame.index(r as usize, c as usize);
            if !map.cell_inside_floor(next) {
                break;
            }
            if !map.is_obstacle(next) {
                if best
                    .as_ref()
                    .is_none_or(|b| crossed.len() < b.crossed.len())
                {
                    best = Some(Escape {
                        cell: next,
                        crossed,
                    });
                }
                break;
            }
            crossed.push(next);
        }
    }
    best
}

/// The first free cell met when walking from `point` along `direction` (world metres,
/// any length), in half-cell steps while staying inside the floor polygon.
pub fn first_free_along(map: &ObstacleMap, point: [f32; 2], direction: [f32; 2]) -> Option<usize> {
    let frame = map.frame();
    let norm = (direction[0] as f64).hypot(direction[1] as f64);
    let step = [
        direction[0] as f64 / norm * 0.5,
        direction[1] as f64 / norm * 0.5,
    ];
    let start = frame.world_to_grid(point);
    let max_steps = 4 * frame.side;
    (1..=max_steps)
        .map(|k| [start[0] + step[0] * k as f64, start[1] + step[1] * k as f64])
        .map_while(|g| {
            frame
                .cell_at_grid(g)
                .filter(|_| map.floor_contains(frame.grid_to_world(g)))
        })
        .find(|&i| !map.is_obstacle(i))
}
