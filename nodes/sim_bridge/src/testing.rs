//! Scripted scenes and kinematic reference motion for tests, benchmarks and demos: a stand
//! pose, a linear walk with leg swing, a squat onto a seat and arm reaches by two-bone IK.
//! These are hand-built references, not generated motion.

use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};

/// A rectangular room `width × depth` metres centred on the origin, with no objects.
pub fn empty_room(width: f32, depth: f32) -> Scene {
    let (hx, hy) = (width / 2.0, depth / 2.0);
    Scene {
        name: "test_room".into(),
        room_type: RoomType::LivingRoom,
        floor: vec![[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy]],
        wall_height: 2.5,
        objects: Vec::new(),
    }
}

/// A single-box object.
pub fn box_object(id: u32, name: &str, position: [f32; 3], yaw: f32, size: [f32; 3], dynamic: bool) -> SceneObject {
    SceneObject {
        id,
        name: name.into(),
        category: name.trim_end_matches(|c: char| c.is_ascii_digit()).into(),
        placement: Placement { position, yaw },
        size,
        parts: vec![BoxPart {
            name: "body".into(),
            center: [0.0, 0.0, size[2] / 2.0],
            size,
        }],
        dynamic,
        parent: None,
    }
}
