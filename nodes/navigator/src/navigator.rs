//! The navigator: one obstacle map per scene, answering path queries.

use std::borrow::Cow;

use bibo_core::scene::Scene;

use crate::astar::{CostGrid, SearchGrid};
use crate::error::Endpoint;
use crate::mapping::ObstacleMap;
use crate::repair::{first_free_along, nearest_free_on_axes};
use crate::simplify::simplify_path;
use crate::{NavError, NavigatorParams};

/// A planned path.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// Sparse waypoints from start to goal, world metres (cell centres).
    pub waypoints: Vec<[f32; 2]>,
    /// Whether the start lay in an obstacle, so that the cells from it to the nearest free
    /// cell along an axis were cleared for this query (the path leaves along them).
    pub start_cleared: bool,
    /// Whether the goal lay in an obstacle and was moved.
    pub goal_moved: bool,
    /// Number of cells of the dense A* path.
    pub dense_cells: usize,
}

impl Path {
    /// Total length of the waypoint polyline, metres.
    pub fn length(&self) -> f32 {
        self.waypoints
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum()
    }
}

/// Path planner for one scene (paper C.4, Algorithm 1).
#[derive(Debug, Clone)]
pub struct Navigator {
    params: NavigatorParams,
    map: ObstacleMap,
    cost: CostGrid,
    /// `cost` padded for the search, with its landmark heuristic, built once per scene.
    search: SearchGrid,
}

impl Navigator {
    /// Builds the obstacle map, distance map and repulsion cost grid of `scene`.
    pub fn new(scene: &Scene, params: &NavigatorParams) -> Result<Navigator, NavError> {
        let map = ObstacleMap::build(scene, params)?;
        let cost = repulsion_costs(&map, params);
        let search = SearchGrid::with_landmarks(&cost);
        Ok(Navigator {
            params: params.clone(),
            map,
            cost,
            search,
        })
    }

    /// The obstacle map the navigator plans on.
    pub fn map(&self) -> &ObstacleMap {
        &self.map
    }

    /// The per-cell step costs of Algorithm 1 (infinite on obstacles).
    pub fn cost_grid(&self) -> &CostGrid {
        &self.cost
    }

    /// The cost grid prepared for searching, as `plan` searches it (without a cleared start
    /// corridor).
    pub fn search_grid(&self) -> &SearchGrid {
        &self.search
    }

    /// The parameters in use.
    pub fn params(&self) -> &NavigatorParams {
        &self.params
    }

    /// Plans from `start` to `goal` (world metres). A start in an obstacle gets a cleared
    /// corridor to the nearest free cell along the axes; a goal in an obstacle moves along
    /// `stand_direction` (from the object towards where the agent should stand), or to the
    /// nearest free cell along the axes when no direction is given.
    pub fn plan(
        &self,
        start: [f32; 2],
        goal: [f32; 2],
        stand_direction: Option<[f32; 2]>,
    ) -> Result<Path, NavError> {
        check_point(Endpoint::Start, start)?;
        check_point(Endpoint::Goal, goal)?;
        if let Some(d) = stand_direction {
            if !(d[0].is_finite() && d[1].is_finite()) || d[0].hypot(d[1]) < 1e-6 {
                return Err(NavError::InvalidInput {
                    endpoint: Endpoint::Goal,
                    value: d,
                });
            }
        }
        let frame = self.map.frame();
        // A point inside the floor whose cell centre is not (right at a wall) is treated as
        // lying in an obstacle and repaired like one.
        let cell_inside = |endpoint, p: [f32; 2]| {
            frame
                .cell_at(p)
                .filter(|_| self.map.floor_contains(p))
                .ok_or(NavError::OutsideFloor { endpoint, point: p })
        };
        let start_cell = cell_inside(Endpoint::Start, start)?;
        let goal_cell = cell_inside(Endpoint::Goal, goal)?;

        // Copied only when a start corridor has to be cleared; the search grid is then rebuilt
        // without landmarks, whose costs assume the corridor blocked (they could overestimate).
        let mut cost = Cow::Borrowed(&self.cost);
        let start_cleared = !cost.is_free(start_cell);
        if start_cleared {
            let escape = nearest_free_on_axes(&self.map, start_cell).ok_or(NavError::Blocked {
                endpoint: Endpoint::Start,
                point: start,
            })?;
            // As in the paper, the cells walked through become navigable, so the path starts
            // where the agent is and leads it out; they cost as much as touching an obstacle.
            let cleared = cost.to_mut();
            for &c in &escape.crossed {
                cleared.cost[c] = 1.0;
            }
        }
        let (goal_cell, goal_moved) = if cost.is_free(goal_cell) {
            (goal_cell, false)
        } else {
            let moved = match stand_direction {
                Some(d) => first_free_along(&self.map, goal, d),
                None => nearest_free_on_axes(&self.map, goal_cell).map(|e| e.cell),
            };
            let cell = moved.ok_or(NavError::Blocked {
                endpoint: Endpoint::Goal,
                point: goal,
            })?;
            (cell, true)
        };

        let search = match &cost {
            Cow::Borrowed(_) => Cow::Borrowed(&self.search),
            Cow::Owned(cleared) => Cow::Owned(SearchGrid::new(cleared)),
        };
        let cells = search
            .astar(start_cell, goal_cell, self.params.repulsion_ratio)
            .ok_or(NavError::Unreachable {
                start: frame.cell_center(start_cell),
                goal: frame.cell_center(goal_cell),
            })?;
        let waypoints = simplify_path(
            &cells,
            &self.map,
            &cost,
            self.params.simplify_tolerance as f64 / frame.cell_size,
            self.params.shortcut_clearance,
        );
        Ok(Path {
            waypoints: waypoints
                .into_iter()
                .map(|g| frame.grid_to_world(g))
                .collect(),
            start_cleared,
            goal_moved,
            dense_cells: cells.len(),
        })
    }
}

/// Rejects non-finite query points.
fn check_point(endpoint: Endpoint, p: [f32; 2]) -> Result<(), NavError> {
    if p[0].is_finite() && p[1].is_finite() {
        Ok(())
    } else {
        Err(NavError::InvalidInput { endpoint, value: p })
    }
}

/// Algorithm 1's cost map: `M = max(β − γ·d, 0) / β`, then `(1 − α)·M + α`, with `d` the
/// obstacle distance in metres; obstacles are infinite.
///
/// The paper's γ turns pixel distances into scene units; here the map's cell size does
/// that, and γ is a plain scale on the metric distance (1 by default).
pub fn repulsion_costs(map: &ObstacleMap, params: &NavigatorParams) -> CostGrid {
    let (alpha, beta, gamma) = (
        params.repulsion_ratio,
        params.repulsion_distance,
        params.repulsion_scale,
    );
    let frame = map.frame();
    let cost = (0..frame.len())
        .map(|i| {
            if map.is_obstacle(i) {
                f32::INFINITY
            } else {
                let near = (beta - gamma * map.distance_m(i)).max(0.0) / beta;
                (1.0 - alpha) * near + alpha
            }
        })
        .collect();
    CostGrid {
        side: frame.side,
        cost,
    }
}
