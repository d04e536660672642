//! The floor a person can walk on: a grid over the room, free where a body of the given
//! radius clears the walls and every object standing below head height, reduced to the
//! largest connected region (the one an episode starts in). Used to pick start points and to
//! keep tasks to objects a person can actually walk up to.

use crate::floor::floor_polygon;
use bibo_core::rng::Rng;
use bibo_core::scene::{Scene, SceneObject};
use geo::{Contains, Distance, Euclidean, Point};

/// Grid spacing, m.
pub const CELL: f32 = 0.1;
/// Objects whose bottom is at least this high (wall paintings) do not block walking, m.
const OVERHEAD: f32 = 1.0;

/// The walkable floor of one scene.
#[derive(Debug, Clone)]
pub struct WalkMap {
    origin: [f32; 2],
    nx: usize,
    /// Per cell, whether it belongs to the largest connected free region.
    walkable: Vec<bool>,
    /// Free cells in all regions together.
    free_cells: usize,
}

impl WalkMap {
    /// Builds the map for a body of `radius` metres; `None` if no cell is free.
    pub fn new(scene: &Scene, radius: f32) -> Option<Self> {
        let floor = floor_polygon(&scene.floor);
        let blocks: Vec<&SceneObject> = scene
            .objects
            .iter()
            .filter(|o| o.placement.position[2] < OVERHEAD)
            .collect();
        let (lo, hi) = scene.floor_bounds()?;
        let nx = ((hi[0] - lo[0]) / CELL).ceil() as usize;
        let ny = ((hi[1] - lo[1]) / CELL).ceil() as usize;
        let r = radius as f64;
        let free: Vec<bool> = (0..nx * ny)
            .map(|k| {
                let c = cell_centre(lo, nx, k);
                let p = Point::new(c[0] as f64, c[1] as f64);
                floor.contains(&p)
                    && Euclidean.distance(&p, floor.exterior()) >= r
                    && blocks.iter().all(|b| footprint_distance(b, c) >= radius)
            })
            .collect();
        let walkable = largest_region(&free, nx, ny)?;
        let free_cells = free.iter().filter(|&&f| f).count();
        Some(Self {
            origin: lo,
            nx,
            walkable,
            free_cells,
        })
    }

    /// Centres of the walkable cells.
    pub fn cells(&self) -> impl Iterator<Item = [f32; 2]> + '_ {
        (0..self.walkable.len())
            .filter(|&k| self.walkable[k])
            .map(|k| cell_centre(self.origin, self.nx, k))
    }

    /// Number of walkable cells.
    pub fn len(&self) -> usize {
        self.walkable.iter().filter(|&&w| w).count()
    }

    /// Share of the free floor that lies in the walkable region (1 when nothing is cut off).
    pub fn coverage(&self) -> f32 {
        self.len() as f32 / self.free_cells.max(1) as f32
    }

    /// Whether no cell is walkable (never true for a map `new` returned).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether a person can stand within `distance` (horizontally) of `o`'s footprint.
    pub fn can_reach(&self, o: &SceneObject, distance: f32) -> bool {
        self.cells().any(|c| footprint_distance(o, c) <= distance)
    }

    /// Whether a person can stand in front of `o` (beyond its front face) within `distance`
    /// of its footprint.
    pub fn can_view(&self, o: &SceneObject, distance: f32) -> bool {
        self.cells().any(|c| {
            o.placement.to_local([c[0], c[1], 0.0])[0] > o.size[0] / 2.0
                && footprint_distance(o, c) <= distance
        })
    }

    /// A random walkable point (a cell centre), reproducible from `seed`.
    pub fn sample(&self, seed: u64) -> Option<[f32; 2]> {
        let n = self.len();
        if n == 0 {
            return None;
        }
        self.cells().nth(Rng::new(seed).int(0, n - 1))
    }
}

/// Horizontal distance from a floor point to an object's footprint (0 inside).
fn footprint_distance(o: &SceneObject, p: [f32; 2]) -> f32 {
    let l = o.placement.to_local([p[0], p[1], 0.0]);
    let dx = (l[0].abs() - o.size[0] / 2.0).max(0.0);
    let dy = (l[1].abs() - o.size[1] / 2.0).max(0.0);
    dx.hypot(dy)
}

/// Where the humanoid starts an episode: a random walkable point at least `padding` metres
/// from the walls and every object (the paper samples it the same way, with Shapely),
/// reproducible from `seed`; `None` when the room has no such point.
pub fn sample_start(scene: &Scene, padding: f32, seed: u64) -> Option<[f32; 2]> {
    WalkMap::new(scene, padding)?.sample(seed)
}

fn cell_centre(origin: [f32; 2], nx: usize, k: usize) -> [f32; 2] {
    [
        origin[0] + ((k % nx) as f32 + 0.5) * CELL,
        origin[1] + ((k / nx) as f32 + 0.5) * CELL,
    ]
}

/// The largest 4-connected region of free cells, as a mask; `None` if nothing is free.
fn largest_region(free: &[bool], nx: usize, ny: usize) -> Option<Vec<bool>> {
    let mut label = vec![usize::MAX; free.len()];
    let mut best: Option<(usize, usize)> = None; // (label, size)
    for seed in 0..free.len() {
        if !free[seed] || label[seed] != usize::MAX {
            continue;
        }
        let mut size = 0;
        let mut stack = vec![seed];
        label[seed] = seed;
        while let Some(k) = stack.pop() {
            size += 1;
            let (i, j) = (k % nx, k / nx);
            let neighbours = [
                (i > 0).then(|| k - 1),
                (i + 1 < nx).then(|| k + 1),
                (j > 0).then(|| k - nx),
                (j + 1 < ny).then(|| k + nx),
            ];
            for n in neighbours.into_iter().flatten() {
                if free[n] && label[n] == usize::MAX {
                    label[n] = seed;
                    stack.push(n);
                }
            }
        }
        if best.is_none_or(|(_, s)| size > s) {
            best = Some((seed, size));
        }
    }
    let (l, _) = best?;
    Some(label.iter().map(|&x| x == l).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_core::scene::{Placement, RoomType};

    fn block(id: u32, x: f32, y: f32, sx: f32, sy: f32) -> SceneObject {
        SceneObject {
            id,
            name: format!("cabinet{}", id + 1),
            category: "cabinet".into(),
            placement: Placement {
                position: [x, y, 0.0],
                yaw: 0.0,
            },
            size: [sx, sy, 1.0],
            parts: vec![],
            dynamic: false,
            parent: None,
        }
    }

    fn room(objects: Vec<SceneObject>) -> Scene {
        Scene {
            name: "t".into(),
            room_type: RoomType::Bedroom,
            floor: vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]],
            wall_height: 2.8,
            objects,
        }
    }

    #[test]
    fn a_wall_of_furniture_cuts_off_the_smaller_side() {
        // A 6 × 3 room split at x = 4 by a row of cabinets: the 4 m side is the walkable one.
        let scene = Scene {
            name: "t".into(),
            room_type: RoomType::LivingRoom,
            floor: vec![[0.0, 0.0], [6.0, 0.0], [6.0, 3.0], [0.0, 3.0]],
            wall_height: 2.8,
            objects: vec![
                block(0, 4.0, 1.5, 0.4, 3.0),
                block(1, 5.5, 1.5, 0.4, 0.4),
                block(2, 1.0, 1.5, 0.4, 0.4),
            ],
        };
        let map = WalkMap::new(&scene, 0.2).unwrap();
        assert!(map.cells().all(|c| c[0] < 4.0));
        assert!(
            map.coverage() > 0.5 && map.coverage() < 1.0,
            "{}",
            map.coverage()
        );
        assert!(map.can_reach(&scene.objects[2], 0.5));
        assert!(!map.can_reach(&scene.objects[1], 0.5), "behind the row");
        assert!(map.can_reach(&scene.objects[0], 0.5));
        // Cabinet 0 faces +X, into the cut-off side: it cannot be viewed from the front.
        assert!(!map.can_view(&scene.objects[0], 3.0));
        assert!(map.can_view(&scene.objects[2], 3.0));
        let p = map.sample(4).unwrap();
        assert!(p[0] < 4.0 && map.sample(4) == Some(p));
    }

    #[test]
    fn starts_are_padded_from_walls_and_objects_and_reproducible() {
        let scene = room(vec![block(0, 2.0, 1.5, 2.0, 1.0)]);
        for seed in 0..20 {
            let [x, y] = sample_start(&scene, 0.3, seed).unwrap();
            assert!(
                (0.3..=3.7).contains(&x) && (0.3..=2.7).contains(&y),
                "{x} {y}"
            );
            // The block spans [1, 3] × [1, 2].
            let gap = ((x - 2.0).abs() - 1.0)
                .max(0.0)
                .hypot(((y - 1.5).abs() - 0.5).max(0.0));
            assert!(gap >= 0.3, "{x} {y} is {gap} m from the block");
            assert_eq!(sample_start(&scene, 0.3, seed), Some([x, y]));
        }
    }

    #[test]
    fn a_full_room_has_no_start() {
        assert_eq!(
            sample_start(&room(vec![block(0, 2.0, 1.5, 3.6, 2.6)]), 0.3, 1),
            None
        );
    }
}
