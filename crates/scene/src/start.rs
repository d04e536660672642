//! Where the humanoid starts an episode: a random point on the floor, away from the walls
//! and from every object by a padding (the paper samples it the same way, with Shapely).

use crate::floor::{floor_polygon, footprint_polygon};
use bibo_core::rng::Rng;
use bibo_core::scene::Scene;
use geo::{Contains, Distance, Euclidean, Point, Polygon};

/// Samples tried before concluding the floor has no free spot.
const SAMPLES: usize = 2000;

/// A random floor point at least `padding` metres from the walls and from every object's
/// footprint, reproducible from `seed`; `None` when no such point was found.
pub fn sample_start(scene: &Scene, padding: f32, seed: u64) -> Option<[f32; 2]> {
    let floor = floor_polygon(&scene.floor);
    let footprints: Vec<Polygon<f64>> = scene.objects.iter().map(footprint_polygon).collect();
    let (lo, hi) = scene.floor_bounds()?;
    let pad = padding as f64;
    let mut rng = Rng::new(seed);
    (0..SAMPLES).find_map(|_| {
        let p = Point::new(
            rng.range(lo[0], hi[0]) as f64,
            rng.range(lo[1], hi[1]) as f64,
        );
        let free = floor.contains(&p)
            && Euclidean.distance(&p, floor.exterior()) >= pad
            && footprints.iter().all(|f| Euclidean.distance(&p, f) >= pad);
        free.then(|| [p.x() as f32, p.y() as f32])
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_core::scene::{Placement, RoomType, SceneObject};

    fn room(objects: Vec<SceneObject>) -> Scene {
        Scene {
            name: "t".into(),
            room_type: RoomType::Bedroom,
            floor: vec![[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]],
            wall_height: 2.8,
            objects,
        }
    }

    fn block(x: f32, y: f32, sx: f32, sy: f32) -> SceneObject {
        SceneObject {
            id: 0,
            name: "cabinet1".into(),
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

    #[test]
    fn starts_are_padded_from_walls_and_objects_and_reproducible() {
        let scene = room(vec![block(2.0, 1.5, 2.0, 1.0)]);
        for seed in 0..20 {
            let [x, y] = sample_start(&scene, 0.3, seed).unwrap();
            assert!(
                (0.3..=3.7).contains(&x) && (0.3..=2.7).contains(&y),
                "{x} {y}"
            );
            let clear_of_block = !(0.7..=3.3).contains(&x) || !(0.7..=2.3).contains(&y);
            assert!(clear_of_block, "{x} {y} is within padding of the block");
            assert_eq!(sample_start(&scene, 0.3, seed), Some([x, y]));
        }
    }

    #[test]
    fn a_full_room_has_no_start() {
        assert_eq!(
            sample_start(&room(vec![block(2.0, 1.5, 3.6, 2.6)]), 0.3, 1),
            None
        );
    }
}
