//! Distances between points, object boxes and parts, with objects posed by a yaw (from the
//! scene) or a full quaternion (from the simulator).

use bibo_core::scene::{BoxPart, SceneObject};

/// A rigid pose: position of the object origin and orientation quaternion `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Origin position in the world.
    pub position: [f32; 3],
    /// Orientation, unit quaternion `[x, y, z, w]`.
    pub orientation: [f32; 4],
}

impl Pose {
    /// The pose of an object standing at its scene placement.
    pub fn of_placement(o: &SceneObject) -> Self {
        let (s, c) = (o.placement.yaw / 2.0).sin_cos();
        Self {
            position: o.placement.position,
            orientation: [0.0, 0.0, s, c],
        }
    }

    /// Rotates `v` by the orientation.
    pub fn rotate(&self, v: [f32; 3]) -> [f32; 3] {
        let [x, y, z, w] = self.orientation;
        let u = [x, y, z];
        let t = scale(cross(u, v), 2.0);
        add(add(v, scale(t, w)), cross(u, t))
    }

    /// Maps a world point into the object frame.
    pub fn to_local(&self, p: [f32; 3]) -> [f32; 3] {
        let inv = Pose {
            position: [0.0; 3],
            orientation: [
                -self.orientation[0],
                -self.orientation[1],
                -self.orientation[2],
                self.orientation[3],
            ],
        };
        inv.rotate(sub(p, self.position))
    }

    /// Maps an object-frame point into the world.
    pub fn to_world(&self, p: [f32; 3]) -> [f32; 3] {
        add(self.rotate(p), self.position)
    }
}

/// `a + b`.
pub fn add(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a - b`.
pub fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a · s`.
pub fn scale(a: [f32; 3], s: f32) -> [f32; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// Dot product.
pub fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Cross product.
pub fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Euclidean length.
pub fn norm(a: [f32; 3]) -> f32 {
    dot(a, a).sqrt()
}

/// Angle between two vectors, radians; π for a zero vector (no direction is no match).
pub fn angle(a: [f32; 3], b: [f32; 3]) -> f32 {
    let n = norm(a) * norm(b);
    if n <= f32::EPSILON {
        std::f32::consts::PI
    } else {
        (dot(a, b) / n).clamp(-1.0, 1.0).acos()
    }
}

/// Distance from an object-frame point to an axis-aligned box of that frame (0 inside).
pub fn box_distance(p: [f32; 3], center: [f32; 3], size: [f32; 3]) -> f32 {
    let d: [f32; 3] = std::array::from_fn(|k| ((p[k] - center[k]).abs() - size[k] / 2.0).max(0.0));
    norm(d)
}

/// Distance from a world point to a part of an object posed at `pose`.
pub fn part_distance(p: [f32; 3], pose: &Pose, part: &BoxPart) -> f32 {
    box_distance(pose.to_local(p), part.center, part.size)
}

/// Distance from a world point to the nearest of `parts`; infinite when there are none.
pub fn parts_distance(p: [f32; 3], pose: &Pose, parts: &[&BoxPart]) -> f32 {
    parts
        .iter()
        .map(|part| part_distance(p, pose, part))
        .fold(f32::INFINITY, f32::min)
}

/// Gap between the bounding boxes of two objects at their scene placements, m (0 when they
/// touch or overlap): the horizontal gap between footprints combined with the vertical gap.
pub fn object_gap(a: &SceneObject, b: &SceneObject) -> f32 {
    let (fa, fb) = (a.footprint(), b.footprint());
    let horizontal = if rects_overlap(&fa, &fb) {
        0.0
    } else {
        let mut best = f32::INFINITY;
        for (p, q) in [(&fa, &fb), (&fb, &fa)] {
            for v in p.iter() {
                for k in 0..4 {
                    best = best.min(point_segment(*v, q[k], q[(k + 1) % 4]));
                }
            }
        }
        best
    };
    let (za, zb) = (a.placement.position[2], b.placement.position[2]);
    let vertical = (za - (zb + b.size[2])).max(zb - (za + a.size[2])).max(0.0);
    (horizontal * horizontal + vertical * vertical).sqrt()
}

fn point_segment(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let ab = [b[0] - a[0], b[1] - a[1]];
    let ap = [p[0] - a[0], p[1] - a[1]];
    let len2 = ab[0] * ab[0] + ab[1] * ab[1];
    let t = if len2 > 0.0 {
        ((ap[0] * ab[0] + ap[1] * ab[1]) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let d = [ap[0] - t * ab[0], ap[1] - t * ab[1]];
    (d[0] * d[0] + d[1] * d[1]).sqrt()
}

/// Separating-axis test of two convex quadrilaterals.
fn rects_overlap(a: &[[f32; 2]; 4], b: &[[f32; 2]; 4]) -> bool {
    for poly in [a, b] {
        for k in 0..4 {
            let (p, q) = (poly[k], poly[(k + 1) % 4]);
            let axis = [q[1] - p[1], p[0] - q[0]];
            let project = |r: &[[f32; 2]; 4]| {
                r.iter()
                    .map(|v| v[0] * axis[0] + v[1] * axis[1])
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), x| {
                        (lo.min(x), hi.max(x))
                    })
            };
            let ((alo, ahi), (blo, bhi)) = (project(a), project(b));
            if ahi < blo || bhi < alo {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_core::scene::Placement;

    fn obj(at: [f32; 3], yaw: f32, size: [f32; 3]) -> SceneObject {
        SceneObject {
            id: 0,
            name: "o1".into(),
            category: "o".into(),
            placement: Placement { position: at, yaw },
            size,
            parts: vec![],
            dynamic: false,
            parent: None,
        }
    }

    #[test]
    fn quaternion_pose_matches_yaw_placement() {
        let o = obj([1.0, 2.0, 0.0], 0.7, [1.0, 1.0, 1.0]);
        let pose = Pose::of_placement(&o);
        let p = [0.3, -0.4, 0.5];
        let a = pose.to_world(p);
        let b = o.placement.to_world(p);
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() < 1e-5);
        }
        let back = pose.to_local(a);
        for k in 0..3 {
            assert!((back[k] - p[k]).abs() < 1e-5);
        }
    }

    #[test]
    fn gaps_between_boxes() {
        let a = obj([0.0, 0.0, 0.0], 0.0, [1.0, 1.0, 1.0]);
        assert!((object_gap(&a, &obj([2.0, 0.0, 0.0], 0.0, [1.0, 1.0, 1.0])) - 1.0).abs() < 1e-5);
        assert_eq!(
            object_gap(&a, &obj([0.5, 0.5, 0.0], 0.8, [1.0, 1.0, 1.0])),
            0.0
        );
        assert!((object_gap(&a, &obj([0.0, 0.0, 1.5], 0.0, [0.2, 0.2, 0.2])) - 0.5).abs() < 1e-5);
        assert!(
            (box_distance([0.0, 0.0, 2.0], [0.0, 0.0, 0.5], [1.0, 1.0, 1.0]) - 1.0).abs() < 1e-6
        );
    }
}
