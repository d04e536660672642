//! The scene model every node shares: a floor polygon and furniture made of named box parts.
//!
//! Conventions (world frame Z up, metres):
//! - An object's origin is the centre of the bottom face of its bounding box, so its box spans
//!   `[-sx/2, sx/2] × [-sy/2, sy/2] × [0, sz]` in the object frame.
//! - The object frame's +X axis is the object's front (the side a person uses: a sofa's
//!   seat side, a TV's screen side).
//! - Objects are placed with a yaw about +Z; dynamic objects may later tilt, which the
//!   simulator's object poses report as full quaternions.

use serde::{Deserialize, Serialize};

/// The kind of room a scene is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomType {
    /// A living room.
    LivingRoom,
    /// A bedroom.
    Bedroom,
}

/// An object's placement: position of its origin and yaw about +Z (radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// Position of the object's origin in the world.
    pub position: [f32; 3],
    /// Rotation about world +Z, radians.
    pub yaw: f32,
}

impl Placement {
    /// Maps a point from the object frame to the world frame.
    pub fn to_world(&self, p: [f32; 3]) -> [f32; 3] {
        let (s, c) = self.yaw.sin_cos();
        [
            self.position[0] + c * p[0] - s * p[1],
            self.position[1] + s * p[0] + c * p[1],
            self.position[2] + p[2],
        ]
    }

    /// Maps a point from the world frame to the object frame.
    pub fn to_local(&self, p: [f32; 3]) -> [f32; 3] {
        let (s, c) = self.yaw.sin_cos();
        let d = [
            p[0] - self.position[0],
            p[1] - self.position[1],
            p[2] - self.position[2],
        ];
        [c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]]
    }

    /// The object's front (+X of its frame) as a unit vector on the floor.
    pub fn front(&self) -> [f32; 2] {
        let (s, c) = self.yaw.sin_cos();
        [c, s]
    }
}

/// One named axis-aligned box of an object, in the object frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BoxPart {
    /// Part name, e.g. `seat`, `backrest`, `mattress`, `screen`.
    pub name: String,
    /// Box centre in the object frame.
    pub center: [f32; 3],
    /// Full extents along the object frame's axes.
    pub size: [f32; 3],
}

/// One object of a scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneObject {
    /// Stable numeric id, unique in the scene.
    pub id: u32,
    /// Unique name: category plus index, e.g. `sofa1`, `book stack2`.
    pub name: String,
    /// Category, e.g. `sofa`, `book stack`.
    pub category: String,
    /// Where the object stands.
    pub placement: Placement,
    /// Full extents of the bounding box in the object frame.
    pub size: [f32; 3],
    /// The boxes the object is made of.
    pub parts: Vec<BoxPart>,
    /// Whether physics moves the object (small objects) or it is static (furniture).
    pub dynamic: bool,
    /// Id of the object this one stands on or in, if any.
    pub parent: Option<u32>,
}

impl SceneObject {
    /// The four floor corners of the bounding box in the world, counter-clockwise.
    pub fn footprint(&self) -> [[f32; 2]; 4] {
        let (hx, hy) = (self.size[0] / 2.0, self.size[1] / 2.0);
        [[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]].map(|[x, y]| {
            let w = self.placement.to_world([x, y, 0.0]);
            [w[0], w[1]]
        })
    }

    /// The centre of the bounding box in the world.
    pub fn center(&self) -> [f32; 3] {
        self.placement.to_world([0.0, 0.0, self.size[2] / 2.0])
    }

    /// Looks up a part by name.
    pub fn part(&self, name: &str) -> Option<&BoxPart> {
        self.parts.iter().find(|p| p.name == name)
    }
}

/// A whole scene: a room's floor and the objects in it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Scene name, e.g. `livingroom_0003`.
    pub name: String,
    /// What kind of room it is.
    pub room_type: RoomType,
    /// Floor polygon on z = 0, counter-clockwise, metres.
    pub floor: Vec<[f32; 2]>,
    /// Wall height, metres.
    pub wall_height: f32,
    /// The objects, furniture and small items alike.
    pub objects: Vec<SceneObject>,
}

impl Scene {
    /// Looks up an object by name.
    pub fn object(&self, name: &str) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// Looks up an object by id.
    pub fn object_by_id(&self, id: u32) -> Option<&SceneObject> {
        self.objects.iter().find(|o| o.id == id)
    }

    /// The smallest and largest corner of the floor polygon, `None` for an empty floor.
    pub fn floor_bounds(&self) -> Option<([f32; 2], [f32; 2])> {
        bounds(self.floor.iter().copied())
    }
}

/// The smallest and largest corner of a set of points, `None` for no points.
pub fn bounds<const N: usize>(
    points: impl IntoIterator<Item = [f32; N]>,
) -> Option<([f32; N], [f32; N])> {
    points.into_iter().fold(None, |acc, p| {
        Some(match acc {
            None => (p, p),
            Some((lo, hi)) => (
                std::array::from_fn(|k| lo[k].min(p[k])),
                std::array::from_fn(|k| hi[k].max(p[k])),
            ),
        })
    })
}

/// The bounding box of a set of parts in their common frame, `None` for no parts.
pub fn parts_bounds(parts: &[BoxPart]) -> Option<([f32; 3], [f32; 3])> {
    bounds(parts.iter().flat_map(|p| {
        [
            std::array::from_fn(|k| p.center[k] - p.size[k] / 2.0),
            std::array::from_fn(|k| p.center[k] + p.size[k] / 2.0),
        ]
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn placement_round_trips_and_front_follows_yaw() {
        let p = Placement {
            position: [1.0, 2.0, 0.5],
            yaw: std::f32::consts::FRAC_PI_2,
        };
        let q = [0.3, -0.2, 0.1];
        let back = p.to_local(p.to_world(q));
        for i in 0..3 {
            assert!((back[i] - q[i]).abs() < 1e-6);
        }
        let f = p.front();
        assert!(f[0].abs() < 1e-6 && (f[1] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn bounds_cover_every_point_and_part() {
        assert_eq!(bounds::<2>([]), None);
        assert_eq!(
            bounds([[1.0, -2.0], [-3.0, 4.0], [0.0, 0.0]]),
            Some(([-3.0, -2.0], [1.0, 4.0]))
        );
        let parts = [
            BoxPart {
                name: "a".into(),
                center: [0.0, 0.0, 0.5],
                size: [1.0, 2.0, 1.0],
            },
            BoxPart {
                name: "b".into(),
                center: [1.0, 0.0, 1.5],
                size: [1.0, 1.0, 1.0],
            },
        ];
        assert_eq!(
            parts_bounds(&parts),
            Some(([-0.5, -1.0, 0.0], [1.5, 1.0, 2.0]))
        );
    }
}
