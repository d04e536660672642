//! The square map grid: cell indexing and conversions between world metres and cells.

/// Placement of a square grid over the floor.
///
/// Continuous grid coordinates `(x, y)` put cell `(row, col)` on `[col, col+1] × [row, row+1]`;
/// row 0 is at the smallest world y, column 0 at the smallest world x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridFrame {
    /// World position of the grid's lower-left corner, metres.
    pub origin: [f64; 2],
    /// Side of one cell, metres.
    pub cell_size: f64,
    /// Cells per side.
    pub side: usize,
}

impl GridFrame {
    /// Number of cells in the grid.
    pub fn len(&self) -> usize {
        self.side * self.side
    }

    /// Whether the grid has no cells.
    pub fn is_empty(&self) -> bool {
        self.side == 0
    }

    /// Flat index of a cell.
    pub fn index(&self, row: usize, col: usize) -> usize {
        row * self.side + col
    }

    /// Row and column of a flat index.
    pub fn row_col(&self, index: usize) -> (usize, usize) {
        (index / self.side, index % self.side)
    }

    /// Continuous grid coordinates of a world point.
    pub fn world_to_grid(&self, p: [f32; 2]) -> [f64; 2] {
        [
            (p[0] as f64 - self.origin[0]) / self.cell_size,
            (p[1] as f64 - self.origin[1]) / self.cell_size,
        ]
    }

    /// World point of continuous grid coordinates.
    pub fn grid_to_world(&self, g: [f64; 2]) -> [f32; 2] {
        [
            (self.origin[0] + g[0] * self.cell_size) as f32,
            (self.origin[1] + g[1] * self.cell_size) as f32,
        ]
    }

    /// The cell holding continuous grid coordinates, if inside the grid.
    pub fn cell_at_grid(&self, g: [f64; 2]) -> Option<usize> {
        let (x, y) = (g[0].floor(), g[1].floor());
        let n = self.side as f64;
        if x >= 0.0 && y >= 0.0 && x < n && y < n {
            Some(self.index(y as usize, x as usize))
        } else {
            None
        }
    }

    /// The cell holding a world point, if inside the grid.
    pub fn cell_at(&self, p: [f32; 2]) -> Option<usize> {
        self.cell_at_grid(self.world_to_grid(p))
    }

    /// Continuous grid coordinates of a cell's centre.
    pub fn cell_center_grid(&self, index: usize) -> [f64; 2] {
        let (row, col) = self.row_col(index);
        [col as f64 + 0.5, row as f64 + 0.5]
    }

    /// World position of a cell's centre.
    pub fn cell_center(&self, index: usize) -> [f32; 2] {
        self.grid_to_world(self.cell_center_grid(index))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn world_and_cell_conversions_agree() {
        let f = GridFrame {
            origin: [-2.0, 1.0],
            cell_size: 0.25,
            side: 16,
        };
        let c = f.cell_at([-1.9, 1.6]).unwrap();
        assert_eq!(f.row_col(c), (2, 0));
        let centre = f.cell_center(c);
        assert!((centre[0] + 1.875).abs() < 1e-6 && (centre[1] - 1.625).abs() < 1e-6);
        assert_eq!(f.cell_at(centre), Some(c));
        assert_eq!(f.cell_at([-2.1, 1.5]), None);
        assert_eq!(f.cell_at([2.0, 1.5]), None);
    }
}
