//! Small floor-plane and object-frame geometry the state machine needs.

use bibo_core::scene::{parts_bounds, BoxPart, Placement, SceneObject};
use bibo_msgs::geometry_msgs::Quaternion;

/// Euclidean distance between two points.
pub fn distance3(a: [f32; 3], b: [f32; 3]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

/// Distance between the floor projections of two points.
pub fn distance2(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The floor projection of a point.
pub fn xy(p: [f32; 3]) -> [f32; 2] {
    [p[0], p[1]]
}

/// Unsigned angle between two floor directions, radians; 0 when either is (near) zero.
pub fn angle_between(a: [f32; 2], b: [f32; 2]) -> f32 {
    let (na, nb) = (a[0].hypot(a[1]), b[0].hypot(b[1]));
    if na < 1e-9 || nb < 1e-9 {
        return 0.0;
    }
    let cross = a[0] * b[1] - a[1] * b[0];
    let dot = a[0] * b[0] + a[1] * b[1];
    cross.atan2(dot).abs()
}

/// Normalises a floor direction, `None` when it has no length.
pub fn normalize2(v: [f32; 2]) -> Option<[f32; 2]> {
    let n = v[0].hypot(v[1]);
    (n.is_finite() && n > 1e-6).then(|| [v[0] / n, v[1] / n])
}

/// Rotation about +Z of a quaternion (the heading of a possibly tilted object).
pub fn yaw_of(q: &Quaternion) -> f32 {
    let (x, y, z, w) = (q.x, q.y, q.z, q.w);
    (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z)) as f32
}

/// Rotates a direction from an object frame into the world (yaw only).
pub fn rotate_to_world(placement: &Placement, v: [f32; 3]) -> [f32; 3] {
    let (s, c) = placement.yaw.sin_cos();
    [c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]]
}

/// A part's low and high corners, object frame.
pub fn part_box(p: &BoxPart) -> ([f32; 3], [f32; 3]) {
    (
        std::array::from_fn(|k| p.center[k] - p.size[k] / 2.0),
        std::array::from_fn(|k| p.center[k] + p.size[k] / 2.0),
    )
}

/// The object's boxes in its own frame: its parts, or its bounding box when it has none.
pub fn local_boxes(object: &SceneObject) -> Vec<([f32; 3], [f32; 3])> {
    if object.parts.is_empty() {
        let [sx, sy, sz] = object.size;
        return vec![([-sx / 2.0, -sy / 2.0, 0.0], [sx / 2.0, sy / 2.0, sz])];
    }
    object.parts.iter().map(part_box).collect()
}

/// The point of `boxes` nearest to `p` (`p` itself when there are none).
pub fn nearest_on_boxes(boxes: &[([f32; 3], [f32; 3])], p: [f32; 3]) -> [f32; 3] {
    boxes
        .iter()
        .map(|(lo, hi)| std::array::from_fn(|k| p[k].clamp(lo[k], hi[k])))
        .min_by(|a: &[f32; 3], b: &[f32; 3]| {
            let d = |q: &[f32; 3]| (0..3).map(|k| (q[k] - p[k]).powi(2)).sum::<f32>();
            d(a).total_cmp(&d(b))
        })
        .unwrap_or(p)
}

/// The point of `object`'s parts (its bounding box without parts) nearest to `p`, object frame.
pub fn nearest_on_parts(object: &SceneObject, p: [f32; 3]) -> [f32; 3] {
    nearest_on_boxes(&local_boxes(object), p)
}

/// Distance from a world point to the surface of `object` placed at `placement` (0 inside).
pub fn distance_to_object(object: &SceneObject, placement: &Placement, p: [f32; 3]) -> f32 {
    let local = placement.to_local(p);
    local_boxes(object)
        .iter()
        .map(|(lo, hi)| {
            let d: [f32; 3] =
                std::array::from_fn(|k| (lo[k] - local[k]).max(local[k] - hi[k]).max(0.0));
            (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
        })
        .fold(f32::INFINITY, f32::min)
}

/// The point of the floor projection of `object`'s bounding box nearest to `p`.
pub fn nearest_footprint_point(
    object: &SceneObject,
    placement: &Placement,
    p: [f32; 2],
) -> [f32; 2] {
    let (lo, hi) = parts_bounds(&object.parts).unwrap_or((
        [-object.size[0] / 2.0, -object.size[1] / 2.0, 0.0],
        [object.size[0] / 2.0, object.size[1] / 2.0, object.size[2]],
    ));
    let local = placement.to_local([p[0], p[1], 0.0]);
    let clamped = [
        local[0].clamp(lo[0], hi[0]),
        local[1].clamp(lo[1], hi[1]),
        0.0,
    ];
    xy(placement.to_world(clamped))
}

/// Distance from `p` to the segment `a`–`b` on the floor plane.
pub fn distance_to_segment2(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    distance2(p, [a[0] + t * d[0], a[1] + t * d[1]])
}

/// Whether the world segment `a`–`b` passes within `margin` of one of `object`'s boxes
/// (slab test per box, in the object's frame).
pub fn segment_hits_object(object: &SceneObject, a: [f32; 3], b: [f32; 3], margin: f32) -> bool {
    let (la, lb) = (object.placement.to_local(a), object.placement.to_local(b));
    let d: [f32; 3] = std::array::from_fn(|k| lb[k] - la[k]);
    local_boxes(object).iter().any(|(lo, hi)| {
        let (mut t0, mut t1) = (0f32, 1f32);
        for k in 0..3 {
            let (lo, hi) = (lo[k] - margin, hi[k] + margin);
            if d[k].abs() < 1e-9 {
                if la[k] < lo || la[k] > hi {
                    return false;
                }
                continue;
            }
            let (ta, tb) = ((lo - la[k]) / d[k], (hi - la[k]) / d[k]);
            t0 = t0.max(ta.min(tb));
            t1 = t1.min(ta.max(tb));
            if t0 > t1 {
                return false;
            }
        }
        true
    })
}

/// The world centre of `object`'s bounding box at `placement`.
pub fn object_center(object: &SceneObject, placement: &Placement) -> [f32; 3] {
    placement.to_world([0.0, 0.0, object.size[2] / 2.0])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> SceneObject {
        SceneObject {
            id: 1,
            name: "table1".into(),
            category: "table".into(),
            placement: Placement {
                position: [2.0, 0.0, 0.0],
                yaw: std::f32::consts::FRAC_PI_2,
            },
            size: [1.0, 0.5, 0.8],
            parts: vec![BoxPart {
                name: "top".into(),
                center: [0.0, 0.0, 0.75],
                size: [1.0, 0.5, 0.1],
            }],
            dynamic: false,
            parent: None,
        }
    }

    #[test]
    fn surface_distance_uses_the_parts_in_the_rotated_frame() {
        let t = table();
        // Rotated by 90°: the 1 m side runs along world Y. Right above the top: 0.2 m.
        assert!((distance_to_object(&t, &t.placement, [2.0, 0.4, 1.0]) - 0.2).abs() < 1e-5);
        // Under the top (no legs modelled): 0.3 m below its underside at 0.7.
        assert!((distance_to_object(&t, &t.placement, [2.0, 0.0, 0.4]) - 0.3).abs() < 1e-5);
        assert_eq!(distance_to_object(&t, &t.placement, [2.0, 0.0, 0.75]), 0.0);
    }

    #[test]
    fn nearest_footprint_point_clamps_to_the_rotated_box() {
        let t = table();
        let q = nearest_footprint_point(&t, &t.placement, [3.0, 0.1]);
        assert!(
            (q[0] - 2.25).abs() < 1e-5 && (q[1] - 0.1).abs() < 1e-5,
            "{q:?}"
        );
    }

    #[test]
    fn a_segment_hits_the_rotated_top_only_where_it_crosses_it() {
        let t = table();
        // The top spans world x 1.75..2.25, y -0.5..0.5, z 0.7..0.8.
        assert!(segment_hits_object(
            &t,
            [1.0, 0.0, 0.75],
            [3.0, 0.0, 0.75],
            0.0
        ));
        assert!(!segment_hits_object(
            &t,
            [1.0, 0.0, 0.9],
            [3.0, 0.0, 0.9],
            0.0
        ));
        assert!(segment_hits_object(
            &t,
            [1.0, 0.0, 0.9],
            [3.0, 0.0, 0.9],
            0.11
        ));
        // Ends short of the box, along world y past its 0.5 half length.
        assert!(!segment_hits_object(
            &t,
            [2.0, 1.5, 0.75],
            [2.0, 0.6, 0.75],
            0.0
        ));
        assert!(segment_hits_object(
            &t,
            [2.0, 1.5, 0.75],
            [2.0, 0.4, 0.75],
            0.0
        ));
        // Diagonal through a corner region that misses.
        assert!(!segment_hits_object(
            &t,
            [1.0, 1.0, 0.75],
            [1.7, 0.0, 0.75],
            0.0
        ));
    }

    #[test]
    fn distance_to_a_segment_clamps_to_its_ends() {
        let (a, b) = ([0.0, 0.0], [2.0, 0.0]);
        assert!((distance_to_segment2([1.0, 0.5], a, b) - 0.5).abs() < 1e-6);
        assert!((distance_to_segment2([3.0, 0.0], a, b) - 1.0).abs() < 1e-6);
        assert!((distance_to_segment2([-0.3, -0.4], a, b) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn yaw_of_a_quarter_turn_quaternion() {
        let h = std::f64::consts::FRAC_PI_4;
        let q = Quaternion {
            x: 0.0,
            y: 0.0,
            z: h.sin(),
            w: h.cos(),
        };
        assert!((yaw_of(&q) - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
    }

    #[test]
    fn angle_between_is_unsigned() {
        assert!(
            (angle_between([1.0, 0.0], [0.0, -1.0]) - std::f32::consts::FRAC_PI_2).abs() < 1e-6
        );
        assert!((angle_between([1.0, 0.0], [-1.0, 0.0]) - std::f32::consts::PI).abs() < 1e-6);
    }
}
