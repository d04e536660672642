//! Which object stands on or in which: from 2D footprint containment, the largest (then
//! lowest) containing object is the parent, as in the paper's scene description.

use crate::floor::footprint_polygon;
use bibo_core::scene::SceneObject;
use geo::{Area, Contains, Polygon};

/// How much a footprint is shrunk before the containment test, so that a child flush with its
/// parent's edge still counts as inside despite rounding, m.
const TOLERANCE: f32 = 1e-3;

fn polygon(o: &SceneObject, shrink: f32) -> Polygon<f64> {
    let mut shrunk = o.clone();
    shrunk.size[0] = (o.size[0] - 2.0 * shrink).max(shrink);
    shrunk.size[1] = (o.size[1] - 2.0 * shrink).max(shrink);
    footprint_polygon(&shrunk)
}

/// Sets every object's `parent` from footprint containment: a parent's footprint contains the
/// child's, is larger, and starts no higher; of several, the largest, then the lowest, wins.
pub fn assign_parents(objects: &mut [SceneObject]) {
    let full: Vec<Polygon<f64>> = objects.iter().map(|o| polygon(o, 0.0)).collect();
    let inner: Vec<Polygon<f64>> = objects.iter().map(|o| polygon(o, TOLERANCE)).collect();
    let areas: Vec<f64> = full.iter().map(|p| p.unsigned_area()).collect();
    let parents: Vec<Option<u32>> = (0..objects.len())
        .map(|c| {
            (0..objects.len())
                .filter(|&p| {
                    p != c
                        && areas[p] > areas[c]
                        && objects[p].placement.position[2]
                            <= objects[c].placement.position[2] + TOLERANCE
                        && full[p].contains(&inner[c])
                })
                .max_by(|&a, &b| {
                    areas[a].total_cmp(&areas[b]).then(
                        objects[b].placement.position[2]
                            .total_cmp(&objects[a].placement.position[2]),
                    )
                })
                .map(|p| objects[p].id)
        })
        .collect();
    for (o, p) in objects.iter_mut().zip(parents) {
        o.parent = p;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_core::scene::Placement;

    fn obj(id: u32, at: [f32; 3], size: [f32; 3]) -> SceneObject {
        SceneObject {
            id,
            name: format!("o{id}"),
            category: "x".into(),
            placement: Placement {
                position: at,
                yaw: 0.3,
            },
            size,
            parts: vec![],
            dynamic: false,
            parent: None,
        }
    }

    #[test]
    fn largest_containing_object_is_the_parent() {
        let mut v = vec![
            obj(0, [0.0, 0.0, 0.0], [2.0, 2.0, 0.5]),  // big table
            obj(1, [0.1, 0.0, 0.5], [1.0, 1.0, 0.1]),  // tray on it
            obj(2, [0.1, 0.0, 0.6], [0.1, 0.1, 0.1]),  // cup on the tray: the table is larger
            obj(3, [5.0, 0.0, 0.0], [0.1, 0.1, 0.1]),  // alone on the floor
            obj(4, [0.0, 0.0, -0.5], [3.0, 3.0, 0.1]), // below the table: never its child
        ];
        assign_parents(&mut v);
        assert_eq!(v[1].parent, Some(4));
        assert_eq!(v[2].parent, Some(4));
        assert_eq!(v[3].parent, None);
        assert_eq!(v[4].parent, None);
        assert_eq!(v[0].parent, Some(4));
    }

    #[test]
    fn a_footprint_sticking_out_is_not_contained() {
        let mut v = vec![
            obj(0, [0.0, 0.0, 0.0], [1.0, 1.0, 0.5]),
            obj(1, [0.6, 0.0, 0.5], [0.4, 0.4, 0.1]),
        ];
        assign_parents(&mut v);
        assert_eq!(v[1].parent, None);
    }
}
