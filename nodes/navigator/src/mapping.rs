//! The obstacle map of a scene: floor polygon minus padded object footprints, rasterised
//! onto a square grid, with its obstacle distance map.
//!
//! Which objects block:
//! - objects with a `parent` (a book on a table) add nothing: their parent's footprint
//!   already covers them;
//! - objects whose bottom is at least `hanging_min_bottom` above the floor hang (wall
//!   paintings, wall shelves, ceiling lamps) and do not block; a person walks under or
//!   beside them, and any such object on a wall sits outside the floor polygon anyway;
//! - every other object blocks with the floor projection of each of its box parts (the
//!   analogue of the paper's convex decomposition), or of its bounding box when it has no
//!   parts, padded by `object_padding`.

use bibo_core::scene::{Scene, SceneObject};
use geo::{
    Area, BoundingRect, Buffer, Contains, Coord, Intersects, LineString, MultiPolygon, Point,
    Polygon, Validation,
};

use crate::distance::distance_transform;
use crate::grid::GridFrame;
use crate::{NavError, NavigatorParams};

/// A rasterised obstacle map with its distance map.
#[derive(Debug, Clone)]
pub struct ObstacleMap {
    frame: GridFrame,
    floor: Polygon<f64>,
    inside_floor: Vec<bool>,
    obstacle: Vec<bool>,
    distance_cells: Vec<f32>,
}

impl ObstacleMap {
    /// Builds the map of `scene` with the grid size and padding of `params`.
    pub fn build(scene: &Scene, params: &NavigatorParams) -> Result<Self, NavError> {
        params.validate()?;
        let invalid = |reason: String| NavError::InvalidScene {
            scene: scene.name.clone(),
            reason,
        };
        let floor = floor_polygon(scene).map_err(invalid)?;
        let rect = floor
            .bounding_rect()
            .ok_or_else(|| invalid("floor has no extent".into()))?;
        let longest = rect.width().max(rect.height());
        // One cell of border on each side keeps the walls inside the grid, so the distance
        // transform sees them.
        let side = params.map_resolution;
        let cell_size = longest / (side - 2) as f64;
        let centre = rect.center();
        let half = cell_size * side as f64 / 2.0;
        let frame = GridFrame {
            origin: [centre.x - half, centre.y - half],
            cell_size,
            side,
        };

        // Contains rather than Intersects for the floor: cells centred on a wall are outside.
        let inside_floor: Vec<bool> = (0..frame.len())
            .map(|i| floor.contains(&centre_point(&frame, i)))
            .collect();
        let mut obstacle: Vec<bool> = inside_floor.iter().map(|inside| !inside).collect();
        for object in blocking_objects(scene, params).map_err(invalid)? {
            for footprint in object_footprints(object) {
                let shape = footprint.buffer(params.object_padding as f64);
                rasterise(&frame, &shape, |i| obstacle[i] = true);
            }
        }
        if obstacle.iter().all(|&o| o) {
            return Err(NavError::NoFreeSpace {
                scene: scene.name.clone(),
            });
        }
        let distance_cells = distance_transform(&obstacle, side);
        Ok(Self {
            frame,
            floor,
            inside_floor,
            obstacle,
            distance_cells,
        })
    }

    /// The grid placement.
    pub fn frame(&self) -> &GridFrame {
        &self.frame
    }

    /// Whether a world point lies strictly inside the floor polygon.
    pub fn floor_contains(&self, p: [f32; 2]) -> bool {
        self.floor.contains(&Point::new(p[0] as f64, p[1] as f64))
    }

    /// Whether a cell's centre lies inside the floor polygon.
    pub fn cell_inside_floor(&self, index: usize) -> bool {
        self.inside_floor[index]
    }

    /// Whether a cell is an obstacle (outside the floor or covered by a padded object).
    pub fn is_obstacle(&self, index: usize) -> bool {
        self.obstacle[index]
    }

    /// Whether the cell holding a world point is free; points off the grid are not.
    pub fn is_free_at(&self, p: [f32; 2]) -> bool {
        self.frame.cell_at(p).is_some_and(|i| !self.obstacle[i])
    }

    /// Distance from a cell's centre to the nearest obstacle cell centre, in cells.
    pub fn distance_cells(&self, index: usize) -> f32 {
        self.distance_cells[index]
    }

    /// Distance from a cell's centre to the nearest obstacle cell centre, in metres.
    pub fn distance_m(&self, index: usize) -> f32 {
        self.distance_cells[index] * self.frame.cell_size as f32
    }

    /// Number of free cells.
    pub fn free_cell_count(&self) -> usize {
        self.obstacle.iter().filter(|&&o| !o).count()
    }
}

/// The floor as a valid, non-degenerate polygon.
fn floor_polygon(scene: &Scene) -> Result<Polygon<f64>, String> {
    if scene.floor.len() < 3 {
        return Err(format!(
            "floor has {} vertices, needs at least 3",
            scene.floor.len()
        ));
    }
    if let Some(i) = scene
        .floor
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(format!(
            "floor vertex {i} is not finite: {:?}",
            scene.floor[i]
        ));
    }
    let ring: Vec<Coord<f64>> = scene
        .floor
        .iter()
        .map(|p| Coord {
            x: p[0] as f64,
            y: p[1] as f64,
        })
        .collect();
    let polygon = Polygon::new(LineString::new(ring), vec![]);
    if let Err(e) = polygon.check_validation() {
        return Err(format!("floor polygon is invalid: {e}"));
    }
    if polygon.unsigned_area() < 1e-6 {
        return Err("floor polygon has zero area".into());
    }
    Ok(polygon)
}

/// The objects that block walking (see the module doc for the rule).
fn blocking_objects<'a>(
    scene: &'a Scene,
    params: &NavigatorParams,
) -> Result<Vec<&'a SceneObject>, String> {
    let mut blocking = Vec::new();
    for object in &scene.objects {
        let yaw = [object.placement.yaw];
        let mut numbers = object
            .placement
            .position
            .iter()
            .chain(&yaw)
            .chain(&object.size)
            .chain(
                object
                    .parts
                    .iter()
                    .flat_map(|p| p.center.iter().chain(&p.size)),
            );
        if numbers.any(|v| !v.is_finite()) {
            return Err(format!(
                "object `{}` has a non-finite placement or size",
                object.name
            ));
        }
        let sizes = object.parts.iter().map(|p| (p.name.as_str(), p.size));
        if let Some((part, size)) = std::iter::once(("bounding box", object.size))
            .chain(sizes)
            .find(|(_, size)| size.iter().any(|&v| v < 0.0))
        {
            return Err(format!(
                "object `{}`: {part} has a negative size {size:?}",
                object.name
            ));
        }
        if let Some(parent) = object.parent {
            if scene.object_by_id(parent).is_none() {
                return Err(format!(
                    "object `{}` names parent id {parent}, which is not in the scene",
                    object.name
                ));
            }
            continue;
        }
        if object_bottom(object) >= params.hanging_min_bottom {
            continue;
        }
        blocking.push(object);
    }
    Ok(blocking)
}

/// Height of an object's lowest point above the floor.
fn object_bottom(object: &SceneObject) -> f32 {
    let parts_bottom = object
        .parts
        .iter()
        .map(|p| p.center[2] - p.size[2] / 2.0)
        .fold(f32::INFINITY, f32::min);
    let local_bottom = if object.parts.is_empty() {
        0.0
    } else {
        parts_bottom
    };
    object.placement.position[2] + local_bottom
}

/// Floor projections of an object's box parts (or of its bounding box without parts).
fn object_footprints(object: &SceneObject) -> Vec<Polygon<f64>> {
    let to_polygon = |corners: [[f32; 2]; 4]| {
        let ring: Vec<Coord<f64>> = corners
            .iter()
            .map(|c| Coord {
                x: c[0] as f64,
                y: c[1] as f64,
            })
            .collect();
        Polygon::new(LineString::new(ring), vec![])
    };
    if object.parts.is_empty() {
        return vec![to_polygon(object.footprint())];
    }
    object
        .parts
        .iter()
        .map(|part| {
            let (hx, hy) = (part.size[0] / 2.0, part.size[1] / 2.0);
            let [cx, cy, _] = part.center;
            to_polygon([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]].map(|[x, y]| {
                let w = object.placement.to_world([cx + x, cy + y, 0.0]);
                [w[0], w[1]]
            }))
        })
        .collect()
}

/// Calls `mark` for every cell whose centre touches `shape`, scanning only its bounding box.
fn rasterise(frame: &GridFrame, shape: &MultiPolygon<f64>, mut mark: impl FnMut(usize)) {
    let Some(rect) = shape.bounding_rect() else {
        return;
    };
    let to_range = |lo: f64, hi: f64, origin: f64| {
        let a = ((lo - origin) / frame.cell_size - 0.5).ceil().max(0.0) as usize;
        let b = ((hi - origin) / frame.cell_size - 0.5).floor();
        let b = if b < 0.0 {
            None
        } else {
            Some((b as usize).min(frame.side - 1))
        };
        b.map(|b| a..=b)
    };
    let (Some(cols), Some(rows)) = (
        to_range(rect.min().x, rect.max().x, frame.origin[0]),
        to_range(rect.min().y, rect.max().y, frame.origin[1]),
    ) else {
        return;
    };
    for row in rows {
        for col in cols.clone() {
            let i = frame.index(row, col);
            if shape.intersects(&centre_point(frame, i)) {
                mark(i);
            }
        }
    }
}

/// A cell's centre as a geo point in world metres (kept in f64 for exact edge tests).
fn centre_point(frame: &GridFrame, index: usize) -> Point<f64> {
    let [gx, gy] = frame.cell_center_grid(index);
    Point::new(
        frame.origin[0] + gx * frame.cell_size,
        frame.origin[1] + gy * frame.cell_size,
    )
}
