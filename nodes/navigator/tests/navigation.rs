//! Behaviour of the navigator on hand-built rooms and on rooms from the procedural generator.

mod scenes;

use bibo_core::scene::{BoxPart, SceneObject};
use bibo_navigator::segment::segment_keeps_clearance;
use bibo_navigator::{Endpoint, NavError, Navigator, NavigatorParams, Path};
use geo::{Distance, Euclidean, LineString, Point, Polygon};
use scenes::{block, l_shaped_room, living_room, rectangle, scene};

fn navigator(s: &bibo_core::scene::Scene) -> Navigator {
    Navigator::new(s, &NavigatorParams::default()).unwrap()
}

/// Points every `step` metres along the path's segments.
fn samples(path: &Path, step: f32) -> Vec<[f32; 2]> {
    let mut out = Vec::new();
    for w in path.waypoints.windows(2) {
        let len = (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]);
        let n = (len / step).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f32 / n as f32;
            out.push([
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ]);
        }
    }
    out
}

/// Floor polygons of every box part of the given objects (unpadded).
fn part_polygons(objects: &[&SceneObject]) -> Vec<Polygon<f64>> {
    objects
        .iter()
        .flat_map(|o| {
            o.parts.iter().map(move |p: &BoxPart| {
                let (hx, hy) = (p.size[0] / 2.0, p.size[1] / 2.0);
                let ring: Vec<(f64, f64)> = [[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]]
                    .iter()
                    .map(|&[x, y]| {
                        let w = o
                            .placement
                            .to_world([p.center[0] + x, p.center[1] + y, 0.0]);
                        (w[0] as f64, w[1] as f64)
                    })
                    .collect();
                Polygon::new(LineString::from(ring), vec![])
            })
        })
        .collect()
}

/// Smallest distance from the sampled path to the given (unpadded) objects, metres.
fn clearance_to(path: &Path, objects: &[&SceneObject]) -> f64 {
    let polygons = part_polygons(objects);
    samples(path, 0.01)
        .iter()
        .flat_map(|p| {
            let pt = Point::new(p[0] as f64, p[1] as f64);
            polygons
                .iter()
                .map(move |poly| Euclidean.distance(&pt, poly))
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn path_around_the_coffee_table_stays_free_and_clear_of_furniture() {
    let room = living_room();
    let nav = navigator(&room);
    let path = nav.plan([-2.0, -0.6], [2.0, -0.6], None).unwrap();
    for p in samples(&path, 0.005) {
        assert!(
            nav.map().is_free_at(p),
            "path point {p:?} is in an obstacle"
        );
    }
    let furniture: Vec<&SceneObject> = room.objects.iter().filter(|o| o.parent.is_none()).collect();
    let cell = nav.map().frame().cell_size;
    // Padding 0.1 m, minus half a cell diagonal of rasterisation error.
    let clearance = clearance_to(&path, &furniture);
    assert!(clearance >= 0.1 - cell * 0.75, "clearance {clearance}");
    assert!((path.waypoints[0][0] + 2.0).abs() < 0.02);
    assert!((path.waypoints.last().unwrap()[0] - 2.0).abs() < 0.02);
    assert!(!path.start_cleared && !path.goal_moved);
}

#[test]
fn repulsion_keeps_the_path_further_from_obstacles_than_the_shortest_path() {
    let room = scene(
        "box_in_a_hall",
        rectangle(8.0, 8.0),
        vec![block(1, "crate1", [0.0, 0.0, 0.0], 0.4, [1.5, 1.5, 1.0])],
    );
    let plain = NavigatorParams {
        repulsion_ratio: 1.0,
        ..NavigatorParams::default()
    };
    let shortest = Navigator::new(&room, &plain)
        .unwrap()
        .plan([-3.0, 0.1], [3.0, -0.1], None)
        .unwrap();
    let repelled = navigator(&room)
        .plan([-3.0, 0.1], [3.0, -0.1], None)
        .unwrap();
    let crate_only: Vec<&SceneObject> = room.objects.iter().collect();
    let (near, far) = (
        clearance_to(&shortest, &crate_only),
        clearance_to(&repelled, &crate_only),
    );
    assert!(
        near < 0.2,
        "shortest path should hug the padding, clearance {near}"
    );
    assert!(
        far > near + 0.3,
        "repulsion clearance {far} vs shortest {near}"
    );
    assert!(repelled.length() < shortest.length() * 1.5);
}

#[test]
fn straight_line_across_an_empty_room_is_two_waypoints() {
    let room = scene("empty", rectangle(5.0, 4.0), vec![]);
    let path = navigator(&room)
        .plan([-1.5, -0.5], [1.5, 0.5], None)
        .unwrap();
    assert_eq!(path.waypoints.len(), 2, "{:?}", path.waypoints);
}

#[test]
fn shortcut_segments_keep_the_clearance_and_the_path_is_sparse() {
    let room = living_room();
    let nav = navigator(&room);
    let path = nav.plan([-2.5, -1.0], [1.0, 1.9], None).unwrap();
    assert!(
        path.waypoints.len() <= 8,
        "{} waypoints",
        path.waypoints.len()
    );
    assert!(path.dense_cells > 100);
    for p in samples(&path, 0.005) {
        assert!(
            nav.map().is_free_at(p),
            "path point {p:?} is in an obstacle"
        );
    }
    // Shortcuts are maximal: skipping any further waypoint would break the clearance.
    let frame = nav.map().frame();
    let grid: Vec<[f64; 2]> = path
        .waypoints
        .iter()
        .map(|&w| frame.world_to_grid(w))
        .collect();
    for w in grid.windows(3) {
        assert!(
            !segment_keeps_clearance(nav.map(), nav.cost_grid(), w[0], w[2], 0.5),
            "{w:?} could skip its middle waypoint"
        );
    }
    // Across open floor (north of the table) a shortcut keeping 0.5 m exists and is used.
    let open = nav.plan([-2.0, 0.6], [1.2, 1.2], None).unwrap();
    assert_eq!(open.waypoints.len(), 2, "{:?}", open.waypoints);
}

#[test]
fn start_inside_the_sofa_leaves_along_the_cleared_corridor() {
    let room = living_room();
    let nav = navigator(&room);
    // Sitting on the seat; the sofa spans y in [-2.5, -1.6] and x in [-1, 1].
    let path = nav.plan([0.8, -2.0], [0.0, 1.0], None).unwrap();
    assert!(path.start_cleared);
    let first = path.waypoints[0];
    assert!(
        (first[0] - 0.8).abs() < 0.02 && (first[1] + 2.0).abs() < 0.02,
        "{first:?}"
    );
    // Nearest free cell along the axes: out through the seat front (y = -1.6 + 0.1, 0.5 m
    // away) or the armrest side (x = 1.0 + 0.1, 0.3 m away): the side. Inside the padded
    // sofa the path must stay on that corridor.
    let points = samples(&path, 0.005);
    for p in points.iter().filter(|p| !nav.map().is_free_at(**p)) {
        assert!(
            p[0] >= 0.78 && p[0] <= 1.11 && (p[1] + 2.0).abs() < 0.015,
            "{p:?} off the corridor"
        );
    }
    assert!(points
        .iter()
        .any(|p| (p[0] - 1.1).abs() < 0.02 && (p[1] + 2.0).abs() < 0.015));
}

#[test]
fn goal_inside_the_table_is_pushed_out_towards_the_stand_direction() {
    let room = living_room();
    let nav = navigator(&room);
    // Table spans x in [-0.5, 0.5], y in [-0.9, -0.3]; stand north of it.
    let path = nav
        .plan([-2.0, 1.0], [0.1, -0.6], Some([0.0, 1.0]))
        .unwrap();
    assert!(path.goal_moved);
    let last = *path.waypoints.last().unwrap();
    assert!((last[0] - 0.1).abs() < 0.02, "{last:?}");
    assert!(
        last[1] > -0.3 + 0.1 - 0.02 && last[1] < -0.3 + 0.1 + 0.03,
        "{last:?}"
    );
}

#[test]
fn hanging_painting_and_tabletop_book_do_not_block() {
    let mut room = living_room();
    // Make the book overhang the table's west edge by 0.3 m.
    room.objects[4].placement.position = [-0.7, -0.6, 0.45];
    let nav = navigator(&room);
    assert!(
        nav.map().is_free_at([-0.7, -0.6]),
        "child object must not add a footprint"
    );
    assert!(nav.map().is_free_at([2.95, -1.0]) || !nav.map().floor_contains([2.95, -1.0]));
    assert!(
        nav.map().is_free_at([2.85, -1.0]),
        "hanging painting must not block"
    );
    // The same painting standing on the floor blocks.
    room.objects[5].placement.position[2] = 0.0;
    let nav = navigator(&room);
    assert!(!nav.map().is_free_at([2.85, -1.0]));
}

#[test]
fn padding_blocks_near_the_box_and_frees_beyond_it() {
    let room = living_room();
    let nav = navigator(&room);
    // Coffee table's east edge is at x = 0.5.
    assert!(!nav.map().is_free_at([0.55, -0.6]));
    assert!(!nav.map().is_free_at([0.58, -0.6]));
    assert!(nav.map().is_free_at([0.63, -0.6]));
    // Walls are the floor's edge, unpadded.
    assert!(nav.map().is_free_at([-2.98, 0.0]));
    assert!(!nav.map().is_free_at([-3.01, 0.0]));
}

#[test]
fn l_shaped_room_path_turns_the_corner_inside_the_floor() {
    let room = l_shaped_room();
    let nav = navigator(&room);
    let path = nav.plan([5.5, 0.5], [2.5, 5.5], None).unwrap();
    for p in samples(&path, 0.005) {
        assert!(nav.map().is_free_at(p), "{p:?}");
        assert!(nav.map().floor_contains(p), "{p:?} outside the L");
    }
    assert!(
        path.waypoints.len() >= 3,
        "must bend around the inner corner"
    );
}

#[test]
fn points_outside_the_floor_are_rejected() {
    let nav = navigator(&l_shaped_room());
    // The L's missing north-east square.
    let err = nav.plan([4.5, 4.5], [1.0, 1.0], None).unwrap_err();
    assert_eq!(
        err,
        NavError::OutsideFloor {
            endpoint: Endpoint::Start,
            point: [4.5, 4.5]
        }
    );
    let err = nav.plan([1.0, 1.0], [-1.0, 1.0], None).unwrap_err();
    assert!(
        matches!(
            err,
            NavError::OutsideFloor {
                endpoint: Endpoint::Goal,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn goal_behind_a_wall_to_wall_cabinet_is_unreachable() {
    let mut room = l_shaped_room();
    // A cabinet closing the northern wing off at y = 3.
    room.objects
        .push(block(3, "cabinet1", [1.5, 3.0, 0.0], 0.0, [3.2, 0.4, 2.0]));
    let nav = navigator(&room);
    let err = nav.plan([5.5, 0.5], [1.5, 5.5], None).unwrap_err();
    assert!(matches!(err, NavError::Unreachable { .. }), "{err}");
}

#[test]
fn start_boxed_in_along_every_axis_is_an_error() {
    // Everything but the north-east corner is covered; rays from the centre hit only walls.
    let mut cover = block(1, "platform1", [0.0, 0.0, 0.0], 0.0, [3.0, 3.0, 0.3]);
    cover.parts = vec![
        BoxPart {
            name: "west".into(),
            center: [-0.5, 0.0, 0.15],
            size: [2.0, 3.0, 0.3],
        },
        BoxPart {
            name: "south_east".into(),
            center: [1.0, -0.5, 0.15],
            size: [1.0, 2.0, 0.3],
        },
    ];
    let room = scene("boxed", rectangle(3.0, 3.0), vec![cover]);
    let nav = navigator(&room);
    assert!(nav.map().is_free_at([1.2, 1.2]));
    let err = nav.plan([0.0, 0.0], [1.2, 1.2], None).unwrap_err();
    assert_eq!(
        err,
        NavError::Blocked {
            endpoint: Endpoint::Start,
            point: [0.0, 0.0]
        }
    );
}

#[test]
fn malformed_scenes_and_inputs_give_clear_errors() {
    let params = NavigatorParams::default();
    let two_points = scene("line", vec![[0.0, 0.0], [1.0, 0.0]], vec![]);
    let err = Navigator::new(&two_points, &params).unwrap_err();
    assert!(
        err.to_string().contains("line") && err.to_string().contains("3"),
        "{err}"
    );

    let bowtie = scene(
        "bowtie",
        vec![[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0]],
        vec![],
    );
    let err = Navigator::new(&bowtie, &params).unwrap_err();
    assert!(err.to_string().contains("invalid"), "{err}");

    let mut orphan = block(7, "book7", [0.0, 0.0, 0.5], 0.0, [0.2, 0.2, 0.05]);
    orphan.parent = Some(42);
    let err =
        Navigator::new(&scene("orphan", rectangle(3.0, 3.0), vec![orphan]), &params).unwrap_err();
    assert!(
        err.to_string().contains("book7") && err.to_string().contains("42"),
        "{err}"
    );

    let mut nan = block(1, "chair1", [0.0, 0.0, 0.0], 0.0, [0.5, 0.5, 0.9]);
    nan.placement.yaw = f32::NAN;
    let err = Navigator::new(&scene("nan", rectangle(3.0, 3.0), vec![nan]), &params).unwrap_err();
    assert!(err.to_string().contains("chair1"), "{err}");

    let mut inverted = block(1, "shelf1", [0.0, 0.0, 0.0], 0.0, [0.5, 0.5, 0.9]);
    inverted.parts[0].size[1] = -0.5;
    let err =
        Navigator::new(&scene("neg", rectangle(3.0, 3.0), vec![inverted]), &params).unwrap_err();
    assert!(
        err.to_string().contains("shelf1") && err.to_string().contains("body"),
        "{err}"
    );

    let full = scene(
        "full",
        rectangle(2.0, 2.0),
        vec![block(1, "rug1", [0.0, 0.0, 0.0], 0.0, [2.0, 2.0, 0.01])],
    );
    assert_eq!(
        Navigator::new(&full, &params).unwrap_err(),
        NavError::NoFreeSpace {
            scene: "full".into()
        }
    );

    let nav = navigator(&living_room());
    let err = nav.plan([f32::NAN, 0.0], [1.0, 1.0], None).unwrap_err();
    assert!(matches!(
        err,
        NavError::InvalidInput {
            endpoint: Endpoint::Start,
            ..
        }
    ));
    let err = nav
        .plan([-2.0, 1.0], [0.0, -0.6], Some([0.0, 0.0]))
        .unwrap_err();
    assert!(matches!(
        err,
        NavError::InvalidInput {
            endpoint: Endpoint::Goal,
            ..
        }
    ));
}

#[test]
fn start_equal_to_goal_is_a_single_waypoint() {
    let nav = navigator(&living_room());
    let path = nav.plan([-2.0, 1.0], [-2.0, 1.0], None).unwrap();
    assert_eq!(path.waypoints.len(), 1);
    assert_eq!(path.length(), 0.0);
}

#[test]
fn start_and_goal_a_millimetre_inside_the_wall_are_repaired_not_rejected() {
    // 4 m × 3 m: the grid is fitted to the 4 m side, so the 3 m side's walls cut cells.
    let nav = navigator(&scene("empty", rectangle(4.0, 3.0), vec![]));
    let cell = nav.map().frame().cell_size as f32;
    // Inside the floor, but in a wall cell whose centre is outside.
    let start = [0.0, -1.5 + 0.001];
    let goal = [0.5, 1.5 - 0.001];
    for p in [start, goal] {
        assert!(
            nav.map().floor_contains(p) && !nav.map().is_free_at(p),
            "{p:?}"
        );
    }
    let path = nav.plan(start, goal, Some([0.0, -1.0])).unwrap();
    assert!(path.start_cleared && path.goal_moved);
    let last = path.waypoints.last().unwrap();
    assert!((last[0] - 0.5).abs() < cell, "{last:?}");
    assert!(last[1] < 1.5 && last[1] > 1.5 - 2.0 * cell, "{last:?}");
}

#[test]
fn navigator_can_be_shared_across_service_threads() {
    fn assert_send_sync<T: Send + Sync>() {}
    assert_send_sync::<Navigator>();
    let nav = std::sync::Arc::new(navigator(&living_room()));
    let handles: Vec<_> = [[-2.0, 1.0], [2.0, -0.6]]
        .into_iter()
        .map(|start| {
            let nav = nav.clone();
            std::thread::spawn(move || nav.plan(start, [1.0, 1.9], None).map(|p| p.waypoints.len()))
        })
        .collect();
    for h in handles {
        assert!(h.join().unwrap().unwrap() >= 2);
    }
}

#[test]
fn paths_in_generated_rooms_are_free_and_keep_the_padding_from_furniture() {
    let opts = bibo_scene::GenOptions::default();
    let (mut planned, mut asked) = (0, 0);
    for index in 0..6 {
        let room = bibo_scene::build_scene(&opts, index);
        let nav = navigator(&room);
        let cell = nav.map().frame().cell_size;
        let blocking: Vec<&SceneObject> = room
            .objects
            .iter()
            .filter(|o| {
                o.parent.is_none()
                    && o.placement.position[2] < NavigatorParams::default().hanging_min_bottom
            })
            .collect();
        for k in 0..4 {
            let start = bibo_scene::sample_start(&room, 0.3, k).unwrap();
            let goal = bibo_scene::sample_start(&room, 0.3, 100 + k).unwrap();
            asked += 1;
            let path = match nav.plan(start, goal, None) {
                Ok(p) => p,
                // The walk map may hold separate pockets of floor; the planner must say so.
                Err(NavError::Unreachable { .. }) => continue,
                Err(e) => panic!("{}: {start:?} -> {goal:?}: {e}", room.name),
            };
            planned += 1;
            for p in samples(&path, 0.01) {
                assert!(
                    nav.map().is_free_at(p),
                    "{}: path point {p:?} is in an obstacle",
                    room.name
                );
            }
            let clearance = clearance_to(&path, &blocking);
            assert!(
                clearance >= 0.1 - cell * 0.75,
                "{}: clearance {clearance}",
                room.name
            );
        }
    }
    assert!(
        planned * 4 >= asked * 3,
        "only {planned} of {asked} plans succeeded"
    );
}
