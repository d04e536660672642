//! Builds the static and dynamic rigid bodies of a [`Scene`]: a floor slab under the floor
//! polygon, a wall on each polygon edge, and one body per object made of its box parts.

use bibo_core::scene::{BoxPart, Scene, SceneObject};
use rapier3d::math::{Pose, Rot3, Vec3};
use rapier3d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

use crate::config::SimConfig;
use crate::error::SimError;

/// Wall and floor slab thickness, metres.
const SLAB: f32 = 0.2;

/// An object of the scene inside the physics world.
#[derive(Debug, Clone)]
pub(crate) struct SimObject {
    /// The object's unique name.
    pub name: String,
    /// Its rigid body.
    pub body: RigidBodyHandle,
    /// Its colliders (one per box part).
    pub colliders: Vec<ColliderHandle>,
    /// Whether physics moves it.
    pub dynamic: bool,
}

/// Checks a scene for everything that would make a broken physics world.
pub fn validate_scene(scene: &Scene) -> Result<(), SimError> {
    if scene.floor.len() < 3 {
        return Err(SimError::EmptyScene {
            scene: scene.name.clone(),
            points: scene.floor.len(),
        });
    }
    if scene.floor.iter().flatten().any(|v| !v.is_finite()) {
        return Err(SimError::DegenerateFloor {
            scene: scene.name.clone(),
            reason: "a point is not finite".into(),
        });
    }
    if polygon_area(&scene.floor).abs() < 1e-3 {
        return Err(SimError::DegenerateFloor {
            scene: scene.name.clone(),
            reason: "zero area".into(),
        });
    }
    if !(scene.wall_height.is_finite() && scene.wall_height > 0.0) {
        return Err(SimError::InvalidSceneField {
            scene: scene.name.clone(),
            field: "wall_height".into(),
            value: scene.wall_height,
        });
    }
    let mut names = std::collections::BTreeSet::new();
    for object in &scene.objects {
        if !names.insert(object.name.as_str()) {
            return Err(SimError::DuplicateObjectName {
                scene: scene.name.clone(),
                name: object.name.clone(),
            });
        }
        let p = &object.placement;
        for (field, value) in [
            ("placement.position[0]", p.position[0]),
            ("placement.position[1]", p.position[1]),
            ("placement.position[2]", p.position[2]),
            ("placement.yaw", p.yaw),
        ] {
            if !value.is_finite() {
                return Err(SimError::InvalidSceneField {
                    scene: scene.name.clone(),
                    field: format!("objects[{}].{field}", object.name),
                    value,
                });
            }
        }
        for part in parts_of(object) {
            let bad_size = part.size.iter().any(|s| !(s.is_finite() && *s > 1e-4));
            let bad_center = part.center.iter().any(|c| !c.is_finite());
            if bad_size || bad_center {
                return Err(SimError::DegenerateBox {
                    object: object.name.clone(),
                    part: part.name.clone(),
                    size: part.size,
                    center: part.center,
                });
            }
        }
    }
    Ok(())
}

/// Signed area of a polygon (positive when counter-clockwise).
pub(crate) fn polygon_area(points: &[[f32; 2]]) -> f32 {
    let n = points.len();
    (0..n)
        .map(|i| {
            let (a, b) = (points[i], points[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f32>()
        / 2.0
}

/// An object's boxes; an object listed without parts is its bounding box.
fn parts_of(object: &SceneObject) -> Vec<BoxPart> {
    if object.parts.is_empty() {
        vec![BoxPart {
            name: "body".into(),
            center: [0.0, 0.0, object.size[2] / 2.0],
            size: object.size,
        }]
    } else {
        object.parts.clone()
    }
}

/// Adds the floor slab and walls; `tag` gives each collider's user data.
pub(crate) fn build_room(
    world: &mut PhysicsWorld,
    scene: &Scene,
    config: &SimConfig,
    floor_tag: u128,
    wall_tag: u128,
) {
    let (mut lo, mut hi) = ([f32::MAX; 2], [f32::MIN; 2]);
    for p in &scene.floor {
        for a in 0..2 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let margin = 1.0;
    let room = world.insert_body(RigidBodyBuilder::fixed());
    world.insert_collider(
        ColliderBuilder::cuboid(
            (hi[0] - lo[0]) / 2.0 + margin,
            (hi[1] - lo[1]) / 2.0 + margin,
            SLAB / 2.0,
        )
        .translation(Vec3::new(
            (lo[0] + hi[0]) / 2.0,
            (lo[1] + hi[1]) / 2.0,
            -SLAB / 2.0,
        ))
        .friction(config.friction)
        .user_data(floor_tag),
        Some(room),
    );
    // Walls stand outside each edge; the polygon's winding says which side is outside.
    let outward_sign = if polygon_area(&scene.floor) > 0.0 {
        1.0
    } else {
        -1.0
    };
    let n = scene.floor.len();
    for i in 0..n {
        let (a, b) = (scene.floor[i], scene.floor[(i + 1) % n]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let length = (dx * dx + dy * dy).sqrt();
        if length < 1e-4 {
            continue;
        }
        let outward = Vec3::new(dy, -dx, 0.0) / length * outward_sign;
        let centre = Vec3::new(
            (a[0] + b[0]) / 2.0,
            (a[1] + b[1]) / 2.0,
            scene.wall_height / 2.0,
        ) + outward * (SLAB / 2.0);
        world.insert_collider(
            ColliderBuilder::cuboid(length / 2.0 + SLAB, SLAB / 2.0, scene.wall_height / 2.0)
                .position(Pose::from_parts(
                    centre,
                    Rot3::from_rotation_z(dy.atan2(dx)),
                ))
                .friction(config.friction)
                .user_data(wall_tag),
            Some(room),
        );
    }
}

/// Adds one object: a fixed body for furniture, a dynamic one (density from the config)
/// for small objects. `tag` is every collider's user data.
pub(crate) fn build_object(
    world: &mut PhysicsWorld,
    object: &SceneObject,
    config: &SimConfig,
    tag: u128,
) -> SimObject {
    let p = &object.placement;
    let pose = Pose::from_parts(Vec3::from_array(p.position), Rot3::from_rotation_z(p.yaw));
    let builder = if object.dynamic {
        RigidBodyBuilder::dynamic()
    } else {
        RigidBodyBuilder::fixed()
    };
    let body = world.insert_body(builder.pose(pose));
    let colliders = parts_of(object)
        .iter()
        .map(|part| {
            let h = part.size.map(|s| s / 2.0);
            let collider = ColliderBuilder::cuboid(h[0], h[1], h[2])
                .translation(Vec3::from_array(part.center))
                .friction(config.friction)
                .user_data(tag);
            let collider = if object.dynamic {
                collider.density(config.dynamic_density)
            } else {
                collider
            };
            world.insert_collider(collider, Some(body))
        })
        .collect();
    SimObject {
        name: object.name.clone(),
        body,
        colliders,
        dynamic: object.dynamic,
    }
}
