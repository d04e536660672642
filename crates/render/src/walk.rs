//! Floor geometry for markers: whether a floor point is inside the room and clear of the
//! furniture standing on the floor.

use bibo_core::scene::{Scene, SceneObject};

/// Objects whose bottom is at least this high (wall paintings) do not block walking, m.
const OVERHEAD: f32 = 1.0;

/// Whether `p` lies inside the polygon (even-odd rule).
pub fn inside_polygon(poly: &[[f32; 2]], p: [f64; 2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (ax, ay, bx, by) = (a[0] as f64, a[1] as f64, b[0] as f64, b[1] as f64);
        if (ay > p[1]) != (by > p[1]) && p[0] < ax + (p[1] - ay) / (by - ay) * (bx - ax) {
            inside = !inside;
        }
    }
    inside
}

/// Distance from `p` to the polygon's boundary.
pub fn boundary_distance(poly: &[[f32; 2]], p: [f64; 2]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            segment_distance([a[0] as f64, a[1] as f64], [b[0] as f64, b[1] as f64], p)
        })
        .fold(f64::INFINITY, f64::min)
}

/// Distance from `p` to the segment from `a` to `b`.
pub fn segment_distance(a: [f64; 2], b: [f64; 2], p: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a[0] + t * dx - p[0]).powi(2) + (a[1] + t * dy - p[1]).powi(2)).sqrt()
}

/// Horizontal distance from `p` to an object's footprint, 0 inside it.
pub fn footprint_distance(o: &SceneObject, p: [f64; 2]) -> f64 {
    let l = o.placement.to_local([p[0] as f32, p[1] as f32, 0.0]);
    let dx = (l[0].abs() - o.size[0] / 2.0).max(0.0) as f64;
    let dy = (l[1].abs() - o.size[1] / 2.0).max(0.0) as f64;
    (dx * dx + dy * dy).sqrt()
}

/// Whether an object stands in the way of walking (low enough to block).
pub fn blocks_walking(o: &SceneObject) -> bool {
    o.placement.position[2] < OVERHEAD
}

/// Whether a person could stand at `p`: inside the floor, at least `clearance` from the
/// walls and from every blocking object's footprint.
pub fn is_free(scene: &Scene, p: [f64; 2], clearance: f64) -> bool {
    inside_polygon(&scene.floor, p)
        && boundary_distance(&scene.floor, p) >= clearance
        && scene
            .objects
            .iter()
            .filter(|o| blocks_walking(o))
            .all(|o| footprint_distance(o, p) >= clearance.max(1e-9))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inside_an_l_shape_but_not_its_cut_corner() {
        let l = [
            [0.0, 0.0],
            [4.0, 0.0],
            [4.0, 2.0],
            [2.0, 2.0],
            [2.0, 4.0],
            [0.0, 4.0],
        ];
        assert!(inside_polygon(&l, [1.0, 3.0]));
        assert!(inside_polygon(&l, [3.0, 1.0]));
        assert!(!inside_polygon(&l, [3.0, 3.0]));
        assert!((boundary_distance(&l, [1.0, 3.0]) - 1.0).abs() < 1e-9);
    }
}
