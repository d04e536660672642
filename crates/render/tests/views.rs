//! The labelled views against the scene they were drawn from: labels sit on their objects,
//! occluded anchor views are dropped, grid labels map onto the object's surface, the map's
//! labels mean what they say, and PNGs decode.

use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_render::walk::footprint_distance;
use bibo_render::*;
use bibo_scene::generate::{build_scene, GenOptions};

fn object(id: u32, category: &str, position: [f32; 3], yaw: f32, size: [f32; 3]) -> SceneObject {
    SceneObject {
        id,
        name: format!("{category}{id}"),
        category: category.into(),
        placement: Placement { position, yaw },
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

fn room(floor: Vec<[f32; 2]>, objects: Vec<SceneObject>) -> Scene {
    Scene {
        name: "test".into(),
        room_type: RoomType::LivingRoom,
        floor,
        wall_height: 2.8,
        objects,
    }
}

fn square_room(objects: Vec<SceneObject>) -> Scene {
    room(
        vec![[-4.0, -4.0], [4.0, -4.0], [4.0, 4.0], [-4.0, 4.0]],
        objects,
    )
}

#[test]
fn labels_sit_on_their_objects_in_generated_rooms() {
    for index in 0..4 {
        let scene = build_scene(&GenOptions::default(), index);
        let views = multi_views(&scene);
        assert!(
            views.len() >= 4,
            "{}: {} corner views",
            scene.name,
            views.len()
        );
        let mut labelled = 0;
        for v in &views {
            for l in label_positions(&v.view) {
                assert_eq!(
                    v.view.object_at(l.pixel.0, l.pixel.1),
                    Some(l.object_id),
                    "{}",
                    scene.name
                );
                labelled += 1;
            }
            for l in &v.labels {
                assert_eq!(object_number(&scene, l.object_id), Some(l.number));
                assert_eq!(object_with_number(&scene, l.number), Some(l.object_id));
                assert_eq!(v.object_for(l.number), Some(l.object_id));
            }
        }
        assert!(labelled > 10, "{}: only {labelled} labels", scene.name);
    }
}

#[test]
fn a_lone_box_is_labelled_at_its_projected_centre() {
    let scene = square_room(vec![object(
        7,
        "cabinet",
        [1.0, 0.0, 0.0],
        0.0,
        [1.0, 1.0, 1.0],
    )]);
    // Looking straight at the box's front face, which fills a symmetric patch of the image.
    let cam = Camera::look_at([3.9, 0.0, 0.5], [1.0, 0.0, 0.5], 60.0, 320, 240);
    let view = render(&scene, &cam, &RenderOptions::default());
    let labels = label_positions(&view);
    assert_eq!(labels.len(), 1);
    let (cx, cy, _) = cam.project([1.5, 0.0, 0.5]).unwrap();
    let (px, py) = labels[0].pixel;
    assert!(
        (px as f64 + 0.5 - cx).abs() <= 1.5 && (py as f64 + 0.5 - cy).abs() <= 1.5,
        "label {px},{py} centre {cx},{cy}"
    );
    // The face spans 1 m at 2.4 m: its half-width in pixels bounds the clearance.
    let half = cam.focal() * 0.5 / 2.4;
    assert!(
        (labels[0].clearance as f64 - half).abs() < 3.0,
        "clearance {} vs {half}",
        labels[0].clearance
    );
}

#[test]
fn the_depth_buffer_holds_the_visible_surface() {
    let scene = square_room(vec![object(
        1,
        "cabinet",
        [0.0, 0.0, 0.0],
        0.3,
        [0.8, 0.6, 1.2],
    )]);
    let cam = Camera::look_at([3.0, 2.0, 2.0], [0.0, 0.0, 0.6], 75.0, 256, 192);
    let view = render(&scene, &cam, &RenderOptions::default());
    let o = &scene.objects[0];
    let mut hits = 0;
    for y in 0..192 {
        for x in 0..256 {
            if view.object_at(x, y) == Some(1) {
                let p = view.world_at(x, y).unwrap();
                let l = o
                    .placement
                    .to_local([p[0] as f32, p[1] as f32, p[2] as f32]);
                let inside = l[0].abs() <= 0.4 + 1e-3
                    && l[1].abs() <= 0.3 + 1e-3
                    && (-1e-3..=1.2 + 1e-3).contains(&l[2]);
                let on_face = (l[0].abs() - 0.4).abs() < 2e-3
                    || (l[1].abs() - 0.3).abs() < 2e-3
                    || (l[2] - 1.2).abs() < 2e-3;
                assert!(inside && on_face, "pixel {x},{y} -> {l:?}");
                hits += 1;
            }
        }
    }
    assert!(hits > 500);
    assert_eq!(view.surface_at(0, 191), Surface::Floor);
}

#[test]
fn a_cabinet_between_camera_and_anchor_drops_that_view() {
    let table = object(1, "coffee table", [0.0, 0.0, 0.0], 0.0, [0.8, 0.6, 0.45]);
    let open = square_room(vec![table.clone()]);
    let all = anchor_views(&open, 1).unwrap();
    assert_eq!(
        all.iter().map(|v| v.direction).collect::<Vec<_>>(),
        (1..=8).collect::<Vec<_>>()
    );
    // A tall, wide cabinet halfway between the front camera and the table.
    let cam = anchor_camera(&table, 1);
    let mid = [cam.eye[0] as f32 / 2.0, cam.eye[1] as f32 / 2.0, 0.0];
    let blocked = square_room(vec![table, object(2, "cabinet", mid, 0.0, [0.4, 2.5, 2.6])]);
    let views = anchor_views(&blocked, 1).unwrap();
    let dirs: Vec<u32> = views.iter().map(|v| v.direction).collect();
    assert!(!dirs.contains(&1), "front view kept: {dirs:?}");
    assert!(
        dirs.contains(&5) && dirs.contains(&3) && dirs.contains(&7),
        "{dirs:?}"
    );
    for v in &views {
        assert!(v.visible_share >= 0.5);
    }
}

#[test]
fn an_inner_corner_wall_between_camera_and_anchor_drops_that_view() {
    // An L-shaped room: the anchor sits in the upper arm just past the inner corner (2, 2);
    // from its back-right (direction 6, world south-east) the camera stands in the lower
    // arm and the inner corner's walls are in between.
    let floor = vec![
        [0.0, 0.0],
        [8.0, 0.0],
        [8.0, 2.0],
        [2.0, 2.0],
        [2.0, 8.0],
        [0.0, 8.0],
    ];
    let anchor = object(
        1,
        "armchair",
        [1.5, 2.9, 0.0],
        std::f32::consts::FRAC_PI_2,
        [0.6, 0.6, 0.9],
    );
    let scene = room(floor, vec![anchor.clone()]);
    let cam = anchor_camera(&anchor, 6);
    assert!(
        walk::inside_polygon(&scene.floor, [cam.eye[0], cam.eye[1]]),
        "camera at {:?}",
        cam.eye
    );
    let dirs: Vec<u32> = anchor_views(&scene, 1)
        .unwrap()
        .iter()
        .map(|v| v.direction)
        .collect();
    assert!(!dirs.contains(&6), "{dirs:?}");
    assert!(dirs.contains(&1), "{dirs:?}");
}

#[test]
fn direction_markers_stand_04_m_off_the_footprint_in_the_documented_order() {
    let anchor = object(1, "sofa", [0.0, 0.0, 0.0], 0.7, [0.9, 2.0, 0.8]);
    let scene = square_room(vec![anchor.clone()]);
    let markers = direction_markers(&scene, &anchor);
    assert_eq!(markers.len(), 8);
    for (k, m) in markers.iter().enumerate() {
        assert_eq!(m.label, k as u32 + 1);
        assert_eq!(m.name, DIRECTION_NAMES[k]);
        let d = footprint_distance(&anchor, [m.world[0], m.world[1]]);
        assert!((d - 0.4).abs() < 1e-5, "{}: {d}", m.name);
        assert!(m.traversable);
        let l = anchor
            .placement
            .to_local([m.world[0] as f32, m.world[1] as f32, 0.0]);
        let (front, left) = (l[0] > 0.45, l[1] > 1.0);
        let (back, right) = (l[0] < -0.45, l[1] < -1.0);
        let expect = match m.name {
            "front" => front && !left && !right,
            "front-left" => front && left,
            "left" => left && !front && !back,
            "back-left" => back && left,
            "back" => back && !left && !right,
            "back-right" => back && right,
            "right" => right && !front && !back,
            "front-right" => front && right,
            _ => false,
        };
        assert!(expect, "{} at local {l:?}", m.name);
    }
    // A marker inside a wall or another object is not a standing spot.
    let cramped = square_room(vec![
        object(
            1,
            "sofa",
            [0.0, -3.5, 0.0],
            std::f32::consts::FRAC_PI_2,
            [0.9, 2.0, 0.8],
        ),
        object(2, "cabinet", [1.6, -3.5, 0.0], 0.0, [0.6, 0.6, 1.8]),
    ]);
    let m = direction_markers(&cramped, &cramped.objects[0]);
    assert!(m[0].traversable, "front faces the room");
    assert!(!m[4].traversable, "back is in the wall");
    assert!(!m[6].traversable, "right is in the cabinet");
}

#[test]
fn drawn_markers_are_the_traversable_ones_in_sight() {
    let scene = build_scene(&GenOptions::default(), 1);
    let anchor = scene
        .objects
        .iter()
        .find(|o| o.category == "sofa" || o.category == "bed")
        .unwrap();
    let views = anchor_views(&scene, anchor.id).unwrap();
    assert!(!views.is_empty());
    for v in &views {
        for &(label, (x, y)) in &v.marker_pixels {
            let m = v.markers[(label - 1) as usize];
            assert!(m.traversable);
            let (mx, my, _) = v.view.camera.project(m.world).unwrap();
            assert!((mx - x).abs() < 1e-9 && (my - y).abs() < 1e-9);
            assert_eq!(
                v.view.surface_at(x as u32, y as u32),
                Surface::Floor,
                "marker {label} drawn off the floor"
            );
            // The marker is drawn: red between its digits and its rim.
            if x as u32 + 9 < v.image.width() {
                assert_eq!(v.image.get_pixel(x as u32 + 9, y as u32).0, [215, 30, 30]);
            }
        }
    }
}

#[test]
fn grid_cells_back_project_onto_the_object() {
    let scene = build_scene(&GenOptions::default(), 2);
    for o in scene
        .objects
        .iter()
        .filter(|o| o.parent.is_none() && o.placement.position[2] < 1.0)
        .take(6)
    {
        let g = grid_view(&scene, o.id).unwrap();
        assert_eq!(g.cells.len(), 64);
        let with_point: Vec<&GridCell> = g.cells.iter().filter(|c| c.point.is_some()).collect();
        assert!(
            with_point.len() >= 8,
            "{}: {} cells on the object",
            o.name,
            with_point.len()
        );
        for c in with_point {
            let p = g.cell_point(c.label).unwrap();
            let (x, y) = c.pixel.unwrap();
            assert_eq!(g.view.object_at(x, y), Some(o.id));
            assert!(x >= c.rect.0 && x < c.rect.2 && y >= c.rect.1 && y < c.rect.3);
            // On the surface of one of the object's parts.
            let l = o
                .placement
                .to_local([p[0] as f32, p[1] as f32, p[2] as f32]);
            let on_part = o.parts.iter().any(|part| {
                let d: Vec<f32> = (0..3)
                    .map(|k| (l[k] - part.center[k]).abs() - part.size[k] / 2.0)
                    .collect();
                d.iter().all(|&v| v < 2e-3) && d.iter().any(|&v| v > -2e-3)
            });
            assert!(on_part, "{} cell {}: {l:?}", o.name, c.label);
            // And it projects back to the cell's pixel.
            let (px, py, _) = g.view.camera.project(p).unwrap();
            assert!((px - (x as f64 + 0.5)).abs() < 1e-3 && (py - (y as f64 + 0.5)).abs() < 1e-3);
        }
        assert_eq!(g.cell_point(0), None);
        assert_eq!(g.cell_point(65), None);
    }
}

#[test]
fn the_birds_eye_map_means_what_its_labels_say() {
    let sofa = object(
        1,
        "sofa",
        [0.0, -2.5, 0.0],
        std::f32::consts::FRAC_PI_2,
        [0.9, 2.0, 0.8],
    );
    let table = object(2, "coffee table", [0.0, 0.5, 0.0], 0.0, [0.6, 1.0, 0.45]);
    let scene = square_room(vec![sofa.clone(), table]);
    let standing = [0.0, -1.0];
    let map = birds_eye(
        &scene,
        &BirdsEyeOptions {
            target: Some(1),
            anchor: Some(1),
            direction: Some(1),
            standing: Some(standing),
            ..Default::default()
        },
    )
    .unwrap();
    // Sofa faces +Y, its front face at y = -2.05: points at 0.5, 1.5, ... from it; 2.5
    // (y = 0.45) lands in the coffee table, 6.5 would be past the 6 m limit and the wall.
    let d: Vec<f64> = map.distance_labels.iter().map(|l| l.distance).collect();
    assert_eq!(d, vec![0.5, 1.5, 3.5, 4.5, 5.5], "{d:?}");
    for l in &map.distance_labels {
        assert!((footprint_distance(&sofa, l.world) - l.distance).abs() < 1e-5);
        assert!(l.world[0].abs() < 1e-6, "along the sofa's front");
        let (x, y) = map.to_pixel(l.world);
        assert!((x - l.pixel.0).abs() < 1e-9 && (y - l.pixel.1).abs() < 1e-9);
        let back = map.to_world(x, y);
        assert!((back[0] - l.world[0]).abs() < 1e-9 && (back[1] - l.world[1]).abs() < 1e-9);
        assert_eq!(map.distance_point(l.label), Some(l.world));
    }
    // The target is the red marker, the other object blue.
    let red = map.object_labels.iter().find(|l| l.object_id == 1).unwrap();
    let blue = map.object_labels.iter().find(|l| l.object_id == 2).unwrap();
    assert_eq!(
        map.image
            .get_pixel(red.pixel.0 as u32 + 7, red.pixel.1 as u32)
            .0,
        [215, 30, 30]
    );
    assert_eq!(
        map.image
            .get_pixel(blue.pixel.0 as u32 + 7, blue.pixel.1 as u32)
            .0,
        [30, 80, 210]
    );
    // Arrow 1 faces the sofa, arrow 5 away from it, counter-clockwise in between.
    assert_eq!(map.facing_arrows.len(), 8);
    let to_sofa = (-2.5f64 - standing[1]).atan2(0.0 - standing[0]);
    assert!((map.facing_yaw(1).unwrap() - to_sofa).abs() < 1e-9);
    assert!((map.facing_yaw(3).unwrap() - (to_sofa + std::f64::consts::FRAC_PI_2)).abs() < 1e-9);
    let five = map.facing_yaw(5).unwrap();
    assert!((five.cos() + to_sofa.cos()).abs() < 1e-9 && (five.sin() + to_sofa.sin()).abs() < 1e-9);
}

#[test]
fn pngs_decode_to_the_rendered_pixels() {
    let scene = build_scene(&GenOptions::default(), 3);
    let v = &multi_views(&scene)[0];
    let bytes = to_png(&v.image);
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let back = image::load_from_memory(&bytes).unwrap().to_rgb8();
    assert_eq!(back, v.image);
    let dir = std::env::temp_dir().join(format!("bibo_render_png_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("view.png");
    save_png(&v.image, &path).unwrap();
    assert_eq!(image::open(&path).unwrap().to_rgb8(), v.image);
    let bad = save_png(&v.image, &dir.join("missing").join("view.png")).unwrap_err();
    assert!(bad.to_string().contains("missing"), "{bad}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn rendering_is_deterministic() {
    let scene = build_scene(&GenOptions::default(), 5);
    let a: Vec<Vec<u8>> = multi_views(&scene)
        .iter()
        .map(|v| to_png(&v.image))
        .collect();
    let b: Vec<Vec<u8>> = multi_views(&scene)
        .iter()
        .map(|v| to_png(&v.image))
        .collect();
    assert_eq!(a, b);
    let id = scene.objects[0].id;
    assert_eq!(
        to_png(&grid_view(&scene, id).unwrap().image),
        to_png(&grid_view(&scene, id).unwrap().image)
    );
}

#[test]
fn walls_hide_nothing_from_an_outside_camera() {
    let scene = square_room(vec![object(
        1,
        "cabinet",
        [0.0, 0.0, 0.0],
        0.0,
        [1.0, 1.0, 1.0],
    )]);
    // Outside the room beyond the +X wall, looking in: the cabinet is seen through it.
    let outside = Camera::look_at([7.0, 0.0, 2.0], [0.0, 0.0, 0.5], 60.0, 200, 150);
    let v = render(&scene, &outside, &RenderOptions::default());
    assert!(v.pixel_count(1) > 100);
    // The far wall (along x = -4, floor edge 3) is still drawn, the near one (edge 1) not.
    let walls: Vec<Surface> = (0..150)
        .flat_map(|y| (0..200).map(move |x| (x, y)))
        .map(|(x, y)| v.surface_at(x, y))
        .collect();
    assert!(walls.contains(&Surface::Wall(3)));
    assert!(!walls.contains(&Surface::Wall(1)));
    // From inside, the far wall is solid.
    let inside = Camera::look_at([3.0, 0.0, 1.5], [-4.0, 0.0, 1.0], 60.0, 200, 150);
    let v = render(&scene, &inside, &RenderOptions::default());
    assert_eq!(v.surface_at(100, 75), Surface::Wall(3));
}

#[test]
fn unknown_objects_are_reported_by_id() {
    let scene = square_room(vec![]);
    assert!(matches!(
        anchor_views(&scene, 9),
        Err(RenderError::UnknownObject(9))
    ));
    assert!(matches!(
        grid_view(&scene, 9),
        Err(RenderError::UnknownObject(9))
    ));
    let e = birds_eye(
        &scene,
        &BirdsEyeOptions {
            target: Some(9),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert_eq!(e.to_string(), "the scene has no object with id 9");
    let bad = birds_eye(
        &square_room(vec![object(1, "sofa", [0.0; 3], 0.0, [1.0; 3])]),
        &BirdsEyeOptions {
            anchor: Some(1),
            direction: Some(9),
            ..Default::default()
        },
    );
    assert!(matches!(bad, Err(RenderError::BadDirection(9))));
    let empty = room(vec![], vec![]);
    assert!(matches!(
        birds_eye(&empty, &BirdsEyeOptions::default()),
        Err(RenderError::EmptyFloor)
    ));
}

#[test]
fn a_painting_on_a_cut_away_wall_goes_with_it() {
    let cabinet = object(1, "cabinet", [0.0, 0.0, 0.0], 0.0, [1.0, 1.0, 1.0]);
    let painting = object(
        2,
        "wall painting",
        [3.97, 0.0, 1.0],
        std::f32::consts::PI,
        [0.05, 1.2, 0.8],
    );
    let scene = square_room(vec![cabinet, painting]);
    // Outside beyond the +X wall, the painting on it would stand right in front of the lens.
    let outside = Camera::look_at([7.0, 0.0, 2.0], [0.0, 0.0, 0.5], 60.0, 200, 150);
    let v = render(&scene, &outside, &RenderOptions::default());
    assert_eq!(v.pixel_count(2), 0);
    assert!(v.pixel_count(1) > 100);
    // From inside the room it hangs where it is.
    let inside = Camera::look_at([-3.0, 0.0, 1.5], [4.0, 0.0, 1.2], 60.0, 200, 150);
    assert!(render(&scene, &inside, &RenderOptions::default()).pixel_count(2) > 100);
}
