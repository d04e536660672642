//! Test scenes: an empty room, single boxes, a sofa and the benchmark's cluttered room.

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
pub fn box_object(
    id: u32,
    name: &str,
    position: [f32; 3],
    yaw: f32,
    size: [f32; 3],
    dynamic: bool,
) -> SceneObject {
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

/// A static sofa facing `yaw` (its front, the seat side, is +X of its frame): a seat box
/// 0.45 m high and a backrest behind it.
pub fn sofa(id: u32, name: &str, position: [f32; 3], yaw: f32) -> SceneObject {
    SceneObject {
        id,
        name: name.into(),
        category: "sofa".into(),
        placement: Placement { position, yaw },
        size: [0.9, 2.0, 0.9],
        parts: vec![
            BoxPart {
                name: "seat".into(),
                center: [0.1, 0.0, 0.225],
                size: [0.7, 2.0, 0.45],
            },
            BoxPart {
                name: "backrest".into(),
                center: [-0.35, 0.0, 0.45],
                size: [0.2, 2.0, 0.9],
            },
        ],
        dynamic: false,
        parent: None,
    }
}

/// A 12 × 10 m room with `statics` fixed boxes on a grid (leaving a 3 m wide aisle along
/// y = 0 free for walking) and `dynamics` light boxes resting on the first of them: the
/// benchmark scene.
pub fn cluttered_room(statics: usize, dynamics: usize) -> Scene {
    let mut scene = empty_room(12.0, 10.0);
    let columns = 10;
    for i in 0..statics {
        let (col, row) = (i % columns, i / columns);
        // Rows alternate on both sides of the aisle.
        let side = if row % 2 == 0 { 1.0 } else { -1.0 };
        let y = side * (1.8 + (row / 2) as f32 * 1.1);
        let x = -5.0 + col as f32 * 1.1;
        let size = [0.6, 0.5, 0.4 + 0.05 * (i % 7) as f32];
        scene.objects.push(box_object(
            i as u32,
            &format!("crate{i}"),
            [x, y, 0.0],
            0.1 * (i % 5) as f32,
            size,
            false,
        ));
    }
    for k in 0..dynamics {
        let support = scene.objects[k % statics.max(1)].clone();
        let top = support.size[2];
        let p = support.placement.position;
        scene.objects.push(box_object(
            (statics + k) as u32,
            &format!("book{k}"),
            [p[0], p[1], top],
            0.0,
            [0.2, 0.15, 0.05],
            true,
        ));
    }
    scene
}
