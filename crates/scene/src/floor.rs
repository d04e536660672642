//! Floor plans: rectangles and L-shapes of a sampled area, and the walls along their edges.

use bibo_core::rng::Rng;
use bibo_core::scene::{bounds, RoomType, SceneObject};
use geo::{Area, Coord, LineString, Polygon};

/// Smallest floor area the generator makes, m².
pub const MIN_AREA: f32 = 12.0;
/// Largest floor area the generator makes, m².
pub const MAX_AREA: f32 = 100.0;
/// Wall thickness, m; walls stand outside the floor polygon.
pub const WALL_THICKNESS: f32 = 0.1;

/// Samples a counter-clockwise floor polygon centred on the origin.
pub fn sample_floor(room: RoomType, rng: &mut Rng) -> Vec<[f32; 2]> {
    // Bedrooms are the smaller rooms; together the two cover 12–100 m².
    let area = match room {
        RoomType::LivingRoom => rng.range(25.0, MAX_AREA),
        RoomType::Bedroom => rng.range(MIN_AREA, 50.0),
    };
    let aspect = rng.range(1.0, 1.7);
    if rng.chance(0.4) {
        // L-shape: an outer rectangle with one corner rectangle cut away.
        let (fx, fy) = (rng.range(0.3, 0.5), rng.range(0.3, 0.5));
        let outer = area / (1.0 - fx * fy);
        let w = (outer * aspect).sqrt();
        let d = outer / w;
        let (cx, cy) = (w * (1.0 - fx), d * (1.0 - fy));
        let pts = [[0.0, 0.0], [w, 0.0], [w, cy], [cx, cy], [cx, d], [0.0, d]];
        let quarter = rng.int(0, 3) as f32 * std::f32::consts::FRAC_PI_2;
        centre(&pts.map(|p| rotate(p, quarter)))
    } else {
        let w = (area * aspect).sqrt();
        let d = area / w;
        centre(&[[0.0, 0.0], [w, 0.0], [w, d], [0.0, d]])
    }
}

fn rotate(p: [f32; 2], angle: f32) -> [f32; 2] {
    let (s, c) = angle.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// Shifts points so their bounding box is centred on the origin.
fn centre(pts: &[[f32; 2]]) -> Vec<[f32; 2]> {
    let (lo, hi) = bounds(pts.iter().copied()).unwrap_or(([0.0; 2], [0.0; 2]));
    let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
    pts.iter().map(|p| [p[0] - mid[0], p[1] - mid[1]]).collect()
}

/// The floor as a `geo` polygon.
pub fn floor_polygon(floor: &[[f32; 2]]) -> Polygon<f64> {
    let ring: Vec<Coord<f64>> = floor
        .iter()
        .map(|p| Coord {
            x: p[0] as f64,
            y: p[1] as f64,
        })
        .collect();
    Polygon::new(LineString::new(ring), vec![])
}

/// An object's footprint as a `geo` polygon.
pub fn footprint_polygon(o: &SceneObject) -> Polygon<f64> {
    floor_polygon(&o.footprint())
}

/// Floor area, m².
pub fn floor_area(floor: &[[f32; 2]]) -> f32 {
    floor_polygon(floor).unsigned_area() as f32
}

/// One straight wall of the room, along a floor edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Edge start on the floor.
    pub a: [f32; 2],
    /// Edge end on the floor.
    pub b: [f32; 2],
}

impl Wall {
    /// Edge length, m.
    pub fn length(&self) -> f32 {
        ((self.b[0] - self.a[0]).powi(2) + (self.b[1] - self.a[1]).powi(2)).sqrt()
    }

    /// Unit direction from `a` to `b`.
    pub fn direction(&self) -> [f32; 2] {
        let l = self.length();
        [(self.b[0] - self.a[0]) / l, (self.b[1] - self.a[1]) / l]
    }

    /// Unit normal pointing into the room (left of the edge for a counter-clockwise floor).
    pub fn inward(&self) -> [f32; 2] {
        let d = self.direction();
        [-d[1], d[0]]
    }

    /// The point `t` metres from `a` along the edge.
    pub fn at(&self, t: f32) -> [f32; 2] {
        let d = self.direction();
        [self.a[0] + d[0] * t, self.a[1] + d[1] * t]
    }
}

/// The walls along every floor edge.
pub fn walls(floor: &[[f32; 2]]) -> Vec<Wall> {
    (0..floor.len())
        .map(|i| Wall {
            a: floor[i],
            b: floor[(i + 1) % floor.len()],
        })
        .collect()
}

/// One wall as a box in the world frame, for building colliders.
#[derive(Debug, Clone, PartialEq)]
pub struct WallBox {
    /// `wall1`, `wall2`, ... in floor-edge order.
    pub name: String,
    /// Box centre.
    pub center: [f32; 3],
    /// Rotation about +Z, radians; the box's X axis runs along the wall.
    pub yaw: f32,
    /// Full extents: length (closing the corners), thickness, height.
    pub size: [f32; 3],
}

/// The walls around `floor` as boxes standing just outside it, `height` tall.
pub fn wall_boxes(floor: &[[f32; 2]], height: f32) -> Vec<WallBox> {
    walls(floor)
        .iter()
        .enumerate()
        .map(|(i, w)| {
            let (n, d, mid) = (w.inward(), w.direction(), w.at(w.length() / 2.0));
            WallBox {
                name: format!("wall{}", i + 1),
                center: [
                    mid[0] - n[0] * WALL_THICKNESS / 2.0,
                    mid[1] - n[1] * WALL_THICKNESS / 2.0,
                    height / 2.0,
                ],
                yaw: d[1].atan2(d[0]),
                size: [w.length() + 2.0 * WALL_THICKNESS, WALL_THICKNESS, height],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floors_are_counter_clockwise_and_within_the_area_range() {
        let mut rng = Rng::new(11);
        let mut shapes = std::collections::BTreeSet::new();
        for i in 0..200 {
            let room = if i % 2 == 0 {
                RoomType::LivingRoom
            } else {
                RoomType::Bedroom
            };
            let f = sample_floor(room, &mut rng);
            shapes.insert(f.len());
            let a = floor_area(&f);
            assert!((MIN_AREA - 0.01..=MAX_AREA + 0.01).contains(&a), "area {a}");
            let signed: f32 = (0..f.len())
                .map(|k| {
                    let (p, q) = (f[k], f[(k + 1) % f.len()]);
                    p[0] * q[1] - q[0] * p[1]
                })
                .sum::<f32>()
                / 2.0;
            assert!(
                (signed - a).abs() < 1e-2,
                "clockwise or self-crossing floor"
            );
        }
        assert!(
            shapes.contains(&4) && shapes.contains(&6),
            "both rectangles and L-shapes"
        );
    }

    #[test]
    fn wall_boxes_stand_outside_the_floor() {
        let f = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]];
        let b = wall_boxes(&f, 2.8);
        assert_eq!(b.len(), 4);
        // The first wall runs along y = 0, its inner face on the floor edge.
        assert!((b[0].center[1] + WALL_THICKNESS / 2.0).abs() < 1e-6 && b[0].yaw.abs() < 1e-6);
        assert!((b[0].size[0] - (4.0 + 2.0 * WALL_THICKNESS)).abs() < 1e-6);
        assert!((b[1].center[0] - (4.0 + WALL_THICKNESS / 2.0)).abs() < 1e-6);
        assert!((b[1].center[2] - 1.4).abs() < 1e-6);
    }

    #[test]
    fn inward_normal_points_into_the_room() {
        let f = [[0.0, 0.0], [4.0, 0.0], [4.0, 3.0], [0.0, 3.0]];
        let w = walls(&f);
        assert_eq!(w[0].inward(), [0.0, 1.0]);
        assert_eq!(w[1].inward().map(|v| v.round()), [-1.0, 0.0]);
    }
}
