//! PNG rendering of an obstacle map, its repulsion costs and a path, for docs and debugging.

use std::path::Path as FsPath;

use image::{Rgb, RgbImage};

use crate::astar::CostGrid;
use crate::mapping::ObstacleMap;
use crate::segment::for_each_cell_on_segment;
use crate::{NavError, Path};

/// Draws the map (walls and outside dark, objects grey, free space shaded from white far
/// from obstacles to blue near them), the path in red, its waypoints in black, the start in
/// green and the goal in magenta. World +y points up in the image.
pub fn render_map(map: &ObstacleMap, cost: &CostGrid, path: Option<&Path>) -> RgbImage {
    let frame = map.frame();
    let side = frame.side as u32;
    let mut img = RgbImage::new(side, side);
    let (lo, hi) = cost
        .cost
        .iter()
        .filter(|c| c.is_finite())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &c| {
            (lo.min(c), hi.max(c))
        });
    let span = (hi - lo).max(1e-6);
    for i in 0..frame.len() {
        let colour = if !map.cell_inside_floor(i) {
            Rgb([40, 40, 40])
        } else if map.is_obstacle(i) {
            Rgb([130, 130, 130])
        } else {
            let t = (cost.cost[i] - lo) / span;
            Rgb([(255.0 - 155.0 * t) as u8, (255.0 - 95.0 * t) as u8, 255])
        };
        put(&mut img, frame.side, i, colour);
    }
    if let Some(path) = path {
        let grid_points: Vec<[f64; 2]> = path
            .waypoints
            .iter()
            .map(|&p| frame.world_to_grid(p))
            .collect();
        for w in grid_points.windows(2) {
            for_each_cell_on_segment(frame.side, w[0], w[1], |i| {
                put(&mut img, frame.side, i, Rgb([220, 0, 0]));
                true
            });
        }
        let last = grid_points.len().saturating_sub(1);
        for (k, g) in grid_points.iter().enumerate() {
            let colour = match k {
                0 => Rgb([0, 170, 0]),
                k if k == last => Rgb([200, 0, 200]),
                _ => Rgb([0, 0, 0]),
            };
            let radius = if k == 0 || k == last { 4 } else { 2 };
            dot(&mut img, frame.side, *g, radius, colour);
        }
    }
    img
}

/// Renders like [`render_map`] and writes a PNG file.
pub fn write_png(
    map: &ObstacleMap,
    cost: &CostGrid,
    path: Option<&Path>,
    file: &FsPath,
) -> Result<(), NavError> {
    render_map(map, cost, path)
        .save(file)
        .map_err(|e| NavError::Render {
            path: file.display().to_string(),
            reason: e.to_string(),
        })
}

/// Colours one cell, flipping rows so that world +y is up.
fn put(img: &mut RgbImage, side: usize, index: usize, colour: Rgb<u8>) {
    let (row, col) = (index / side, index % side);
    img.put_pixel(col as u32, (side - 1 - row) as u32, colour);
}

/// A filled square marker of half-width `radius` cells around grid point `g`.
fn dot(img: &mut RgbImage, side: usize, g: [f64; 2], radius: i64, colour: Rgb<u8>) {
    let (cx, cy) = (g[0].floor() as i64, g[1].floor() as i64);
    for y in cy - radius..=cy + radius {
        for x in cx - radius..=cx + radius {
            if x >= 0 && y >= 0 && (x as usize) < side && (y as usize) < side {
                put(img, side, y as usize * side + x as usize, colour);
            }
        }
    }
}
