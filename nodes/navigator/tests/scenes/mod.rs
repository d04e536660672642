//! Scenes built by hand for the navigator tests (the procedural generator lives elsewhere).

#![allow(dead_code)] // each test binary uses a different subset

use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};

/// An axis-aligned rectangular floor centred on the origin, counter-clockwise.
pub fn rectangle(width: f32, depth: f32) -> Vec<[f32; 2]> {
    let (w, d) = (width / 2.0, depth / 2.0);
    vec![[-w, -d], [w, -d], [w, d], [-w, d]]
}

/// An object made of one box filling its bounding box.
pub fn block(id: u32, name: &str, at: [f32; 3], yaw: f32, size: [f32; 3]) -> SceneObject {
    SceneObject {
        id,
        name: name.into(),
        category: name.trim_end_matches(char::is_numeric).into(),
        placement: Placement { position: at, yaw },
        size,
        parts: vec![BoxPart {
            name: "body".into(),
            center: [0.0, 0.0, size[2] / 2.0],
            size,
        }],
        dynamic: false,
        parent: None,
    }
}

/// A scene from a floor and objects.
pub fn scene(name: &str, floor: Vec<[f32; 2]>, objects: Vec<SceneObject>) -> Scene {
    Scene {
        name: name.into(),
        room_type: RoomType::LivingRoom,
        floor,
        wall_height: 2.8,
        objects,
    }
}

/// A 6 m × 5 m living room: sofa against the south wall facing north, coffee table in
/// front of it, TV stand on the north wall, an armchair, a book on the table and a
/// painting hanging on the east wall.
pub fn living_room() -> Scene {
    let sofa = SceneObject {
        id: 1,
        name: "sofa1".into(),
        category: "sofa".into(),
        placement: Placement {
            position: [0.0, -2.05, 0.0],
            yaw: std::f32::consts::FRAC_PI_2,
        },
        size: [0.9, 2.0, 0.8],
        parts: vec![
            BoxPart {
                name: "seat".into(),
                center: [0.1, 0.0, 0.22],
                size: [0.7, 2.0, 0.44],
            },
            BoxPart {
                name: "backrest".into(),
                center: [-0.35, 0.0, 0.4],
                size: [0.2, 2.0, 0.8],
            },
        ],
        dynamic: false,
        parent: None,
    };
    let table = block(2, "coffee table1", [0.0, -0.6, 0.0], 0.0, [1.0, 0.6, 0.45]);
    let tv_stand = block(
        3,
        "tv stand1",
        [0.0, 2.3, 0.0],
        -std::f32::consts::FRAC_PI_2,
        [0.4, 1.6, 0.5],
    );
    let armchair = block(
        4,
        "armchair1",
        [2.2, 0.3, 0.0],
        std::f32::consts::PI,
        [0.8, 0.8, 0.9],
    );
    let mut book = block(5, "book1", [0.0, -0.6, 0.45], 0.3, [0.2, 0.15, 0.04]);
    book.parent = Some(2);
    book.dynamic = true;
    let painting = block(
        6,
        "painting1",
        [2.97, -1.0, 1.3],
        std::f32::consts::PI,
        [0.04, 0.9, 0.6],
    );
    scene(
        "living_room_test",
        rectangle(6.0, 5.0),
        vec![sofa, table, tv_stand, armchair, book, painting],
    )
}

/// An L-shaped room: a 6 m × 3 m southern wing and a 3 m × 3 m northern wing on its west
/// half, with a bed in the northern wing and a desk in the southern one.
pub fn l_shaped_room() -> Scene {
    let floor = vec![
        [0.0, 0.0],
        [6.0, 0.0],
        [6.0, 3.0],
        [3.0, 3.0],
        [3.0, 6.0],
        [0.0, 6.0],
    ];
    let bed = block(1, "bed1", [1.0, 4.5, 0.0], 0.0, [2.0, 1.6, 0.5]);
    let desk = block(2, "desk1", [5.0, 1.5, 0.0], 0.0, [0.7, 1.4, 0.75]);
    scene("l_room_test", floor, vec![bed, desk])
}
