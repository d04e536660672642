//! Ground-truth plans on generated scenes: stand locations are walkable and reachable, key
//! joints land on the right parts, wildcards follow the object_ref rules.

use std::collections::HashMap;
use std::path::PathBuf;

use bibo_core::scene::{Scene, SceneObject};
use bibo_core::skeleton::Joint;
use bibo_msgs::ActionCommand;
use bibo_navigator::{Navigator, NavigatorParams};
use bibo_scene::{generate_scenes, GenOptions, WalkMap};
use bibo_state_machine::geometry::{angle_between, distance3, distance_to_object, xy};
use bibo_state_machine::gt_planner::{GtPlanError, GtPlanner};
use bibo_tasks::{load_task_file, parse_task, InteractionType, TaskFile};

struct Fixture {
    scene: Scene,
    tasks: TaskFile,
    navigator: Navigator,
}

fn fixtures(tag: &str, count: usize, seed: u64) -> (PathBuf, Vec<Fixture>) {
    let out = std::env::temp_dir().join(format!("bibo_gt_planner_{tag}_{}", std::process::id()));
    let scenes = generate_scenes(
        &GenOptions {
            count,
            seed,
            living_room_share: 0.5,
        },
        &out,
    )
    .unwrap();
    let fixtures = scenes
        .iter()
        .map(|paths| {
            let scene = bibo_scene::load_scene(&paths.dir).unwrap();
            let tasks = load_task_file(&paths.tasks_json).unwrap();
            let navigator = Navigator::new(
                &scene,
                &NavigatorParams {
                    map_resolution: 256,
                    ..Default::default()
                },
            )
            .unwrap();
            Fixture {
                scene,
                tasks,
                navigator,
            }
        })
        .collect();
    (out, fixtures)
}

fn world(o: &SceneObject, p: [f32; 3]) -> [f32; 3] {
    o.placement.to_world(p)
}

fn target(c: &ActionCommand, joint: Joint) -> [f32; 3] {
    c.joint_targets
        .iter()
        .find(|t| t.joint == joint as u8)
        .unwrap_or_else(|| panic!("{} lacks {joint:?}", c.id))
        .position
        .to_f32()
}

/// Whether a point of `o`'s frame lies over a part named `*name_suffix` (inside its floor
/// footprint) and above its top.
fn over_part(o: &SceneObject, name_suffix: &str, local: [f32; 3]) -> bool {
    o.parts
        .iter()
        .filter(|part| part.name.ends_with(name_suffix))
        .any(|part| {
            (0..2).all(|k| (local[k] - part.center[k]).abs() <= part.size[k] / 2.0 + 1e-4)
                && local[2] >= part.center[2] + part.size[2] / 2.0
        })
}

fn kind_of(c: &ActionCommand) -> InteractionType {
    let name = c.id.split('-').nth(1).unwrap();
    InteractionType::from_name(name).unwrap()
}

#[test]
fn every_generated_task_plans_to_walkable_stand_locations_with_targets_on_the_right_parts() {
    let (out, fixtures) = fixtures("all", 4, 11);
    let mut seen: HashMap<InteractionType, usize> = HashMap::new();
    for f in &fixtures {
        let start = WalkMap::new(&f.scene, 0.2).unwrap().sample(3).unwrap();
        let planner = GtPlanner::new(&f.scene, f.navigator.map());
        for entry in &f.tasks.tasks {
            let steps = planner
                .plan(&entry.task, start)
                .unwrap_or_else(|e| panic!("{} {}: {e}", f.scene.name, entry.id));
            assert_eq!(steps.len(), entry.task.mission.len());
            for c in steps.iter().flatten() {
                let o = f.scene.object(&c.target_object).unwrap();
                let kind = kind_of(c);
                *seen.entry(kind).or_default() += 1;
                let ctx = format!("{} {} {}", f.scene.name, entry.id, c.id);
                // Walkable: free on the map, and the navigator reaches it without moving it.
                let stand = xy(world(o, c.location.to_f32()));
                assert!(
                    f.navigator.map().is_free_at(stand),
                    "{ctx}: stand {stand:?} not free"
                );
                let path = f
                    .navigator
                    .plan(start, stand, None)
                    .unwrap_or_else(|e| panic!("{ctx}: {e}"));
                assert!(!path.goal_moved, "{ctx}");
                let facing = xy(bibo_state_machine::geometry::rotate_to_world(
                    &o.placement,
                    c.facing.to_f32(),
                ));
                let to_object = [o.center()[0] - stand[0], o.center()[1] - stand[1]];
                match kind {
                    InteractionType::Sit => {
                        let support = if o.part("seat").is_some() {
                            "seat"
                        } else {
                            "mattress"
                        };
                        assert!(
                            over_part(o, support, target(c, Joint::Pelvis)),
                            "{ctx}: hips not over the {support}"
                        );
                        let front = xy(bibo_state_machine::geometry::rotate_to_world(
                            &o.placement,
                            [1.0, 0.0, 0.0],
                        ));
                        // The back to the seat: in front of it facing its front, or
                        // beside it facing away, with the knees' targets ahead of the hips
                        // along its front, for the body to turn to once seated.
                        let away = [-to_object[0], -to_object[1]];
                        let knees: Vec<_> = c
                            .joint_targets
                            .iter()
                            .filter(|t| {
                                [Joint::LeftKnee, Joint::RightKnee]
                                    .iter()
                                    .any(|&k| t.joint == k as u8)
                            })
                            .collect();
                        if angle_between(facing, front) < 1e-3 {
                            assert!(knees.is_empty(), "{ctx}: knee targets from the front");
                        } else {
                            assert!(
                                angle_between(facing, away) < 0.5,
                                "{ctx}: beside the seat, not facing away from it"
                            );
                            assert_eq!(knees.len(), 2, "{ctx}: beside the seat, no knee targets");
                            let hips = target(c, Joint::Pelvis);
                            for k in knees {
                                let d: Vec<f32> =
                                    (0..2).map(|i| k.position.to_f32()[i] - hips[i]).collect();
                                // Ahead along the seat's front (+X of its frame).
                                assert!(
                                    d[0] > 0.3 && d[1].abs() < 0.15,
                                    "{ctx}: knee target {d:?} from the hips"
                                );
                            }
                        }
                    }
                    InteractionType::Sleep => {
                        assert!(
                            over_part(o, "mattress", target(c, Joint::Pelvis)),
                            "{ctx}: pelvis not on the mattress"
                        );
                        assert!(
                            over_part(o, "pillow", target(c, Joint::Head)),
                            "{ctx}: head not on a pillow"
                        );
                        // A lying body's length apart, so a lying body can meet both.
                        let apart = distance3(target(c, Joint::Pelvis), target(c, Joint::Head));
                        assert!(
                            (0.55..0.66).contains(&apart),
                            "{ctx}: {apart} m from pelvis to head"
                        );
                    }
                    InteractionType::Touch => {
                        let t = c
                            .joint_targets
                            .iter()
                            .find(|t| t.exert_force)
                            .expect("a pushing hand");
                        assert!(
                            distance_to_object(o, &o.placement, world(o, t.position.to_f32()))
                                < 0.05,
                            "{ctx}: hand off the object"
                        );
                        assert!(
                            angle_between(facing, to_object) < 0.6,
                            "{ctx}: not facing the object"
                        );
                    }
                    InteractionType::Lift => {
                        let (l, r) = (
                            world(o, target(c, Joint::LeftWrist)),
                            world(o, target(c, Joint::RightWrist)),
                        );
                        for h in [l, r] {
                            assert!(
                                distance_to_object(o, &o.placement, h) < 0.05,
                                "{ctx}: hand off the object"
                            );
                        }
                        let c3 = o.center();
                        let (dl, dr) = ([l[0] - c3[0], l[1] - c3[1]], [r[0] - c3[0], r[1] - c3[1]]);
                        assert!(
                            dl[0] * dr[0] + dl[1] * dr[1] < 0.0,
                            "{ctx}: hands on the same side"
                        );
                        assert_eq!(c.interaction_type, ActionCommand::TYPE_MANIPULATION);
                    }
                    InteractionType::Watch => {
                        assert!(
                            o.placement.to_local([stand[0], stand[1], 0.0])[0] > o.size[0] / 2.0,
                            "{ctx}: not in front"
                        );
                        assert!(
                            angle_between(facing, to_object) < 0.6,
                            "{ctx}: not facing it"
                        );
                        assert_eq!(c.interaction_type, ActionCommand::TYPE_DISTAL);
                    }
                    InteractionType::Reach => assert!(c.joint_targets.is_empty()),
                }
            }
        }
    }
    for kind in [
        InteractionType::Sit,
        InteractionType::Watch,
        InteractionType::Touch,
    ] {
        assert!(
            seen.get(&kind).copied().unwrap_or(0) > 0,
            "no {kind} command was checked: {seen:?}"
        );
    }
    std::fs::remove_dir_all(out).ok();
}

#[test]
fn wildcards_use_each_object_once_unless_starred() {
    let (out, fixtures) = fixtures("wild", 2, 11);
    // A category with two instances and a free spot in front of each.
    let (f, category) = fixtures
        .iter()
        .find_map(|f| {
            let mut counts: HashMap<&str, usize> = HashMap::new();
            for o in f.scene.objects.iter().filter(|o| o.parent.is_none()) {
                *counts.entry(o.category.as_str()).or_default() += 1;
            }
            counts
                .into_iter()
                .filter(|&(_, n)| n >= 2)
                .map(|(c, _)| c.to_string())
                .min()
                .map(|c| (f, c))
        })
        .expect("a generated scene with two objects of one category");
    let start = WalkMap::new(&f.scene, 0.2).unwrap().sample(5).unwrap();
    let planner = GtPlanner::new(&f.scene, f.navigator.map());
    let task = |a: &str, b: &str| {
        parse_task(&format!(r#"{{"prompt": "x", "mission": [[{{"object": "{a}", "type": "reach"}}], [{{"object": "{b}", "type": "reach"}}]]}}"#)).unwrap()
    };
    let objects = |t| -> Vec<String> {
        planner
            .plan(&t, start)
            .unwrap()
            .iter()
            .flatten()
            .map(|c| c.target_object.clone())
            .collect()
    };
    let plain = objects(task(&category, &category));
    assert_ne!(
        plain[0], plain[1],
        "a bare category means an unvisited object"
    );
    let starred = objects(task(&format!("{category}*"), &category));
    assert_eq!(starred[0], starred[1], "`*` keeps the object available");
    let missing = planner
        .plan(&task("spaceship", "spaceship"), start)
        .unwrap_err();
    assert!(
        matches!(missing, GtPlanError::NoMatch { step: 0, .. }),
        "{missing}"
    );
    std::fs::remove_dir_all(out).ok();
}

#[test]
fn task_files_are_read_and_tasks_found_by_id_or_prompt() {
    let (out, _) = fixtures("files", 1, 11);
    let dir = std::fs::read_dir(&out)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let tasks = bibo_state_machine::gt_node::read_tasks(&dir.join("tasks.json")).unwrap();
    assert!(!tasks.is_empty());
    let (id, task) = &tasks[tasks.len() - 1];
    let by_id = bibo_state_machine::gt_node::find_task(&tasks, &format!(" {id} ")).unwrap();
    assert_eq!(&by_id.1, task);
    let by_prompt =
        bibo_state_machine::gt_node::find_task(&tasks, &task.prompt.to_uppercase()).unwrap();
    assert_eq!(&by_prompt.1.prompt, &task.prompt);
    assert!(bibo_state_machine::gt_node::find_task(&tasks, "no such task").is_none());
    // A file with one task, and a malformed one named in the error.
    let single = out.join("single.json");
    std::fs::write(
        &single,
        r#"{"prompt": "sit", "mission": [[{"object": "sofa", "type": "sit"}]]}"#,
    )
    .unwrap();
    assert_eq!(
        bibo_state_machine::gt_node::read_tasks(&single).unwrap()[0].0,
        "task"
    );
    let bad = out.join("bad.json");
    std::fs::write(&bad, "{not json").unwrap();
    let err = bibo_state_machine::gt_node::read_tasks(&bad)
        .unwrap_err()
        .to_string();
    assert!(err.contains("bad.json"), "{err}");
    std::fs::remove_dir_all(out).ok();
}

/// In livingroom_0005 of the benchmark (`bibo scene gen --count 100 --seed 0`; the first six
/// scenes are the same with `--count 6`), sofa1 stands under wall painting2, covering every
/// stand point straight in front of it: "nowhere to stand to watch `wall painting2`".
#[test]
fn regression_a_sofa_under_a_painting_left_nowhere_to_stand_to_watch_it() {
    let (out, fixtures) = fixtures("watch", 6, 0);
    let f = fixtures
        .iter()
        .find(|f| f.scene.name == "livingroom_0005")
        .expect("the sixth scene is livingroom_0005");
    let (scene, navigator) = (&f.scene, &f.navigator);
    let task = parse_task(
        r#"{"prompt": "Look at wall painting2",
            "mission": [[{"object": "wall painting2", "type": "watch"}]]}"#,
    )
    .unwrap();
    let painting = scene.object("wall painting2").unwrap();
    let start = [0.0, 0.0];
    let steps = GtPlanner::new(scene, navigator.map())
        .plan(&task, start)
        .unwrap();
    let c = &steps[0][0];
    let stand = xy(world(painting, c.location.to_f32()));
    assert!(navigator.map().is_free_at(stand), "{stand:?}");
    let local = painting.placement.to_local([stand[0], stand[1], 0.0]);
    assert!(local[0] > painting.size[0] / 2.0, "in front: {local:?}");
    let facing = xy(bibo_state_machine::geometry::rotate_to_world(
        &painting.placement,
        c.facing.to_f32(),
    ));
    let to_painting = [
        painting.center()[0] - stand[0],
        painting.center()[1] - stand[1],
    ];
    assert!(angle_between(facing, to_painting) < 1e-3, "faces it");
    std::fs::remove_dir_all(out).ok();
}

/// In bedroom_0002 of the benchmark (`bibo scene gen --count 100 --seed 0`; the first three
/// scenes are the same with `--count 3`), trinket2 stands on the fourth board of bookshelf1
/// with its own front towards the shelf's side panel. The stand went in front of the
/// trinket, beside the shelf, and the hand pressed on the panel until the action timed out
/// 0.31 m from the target (gt run of 23 Dec, `bedroom_0002/touch-10`).
#[test]
fn regression_a_trinket_on_a_bookshelf_was_touched_through_the_side_panel() {
    let (out, fixtures) = fixtures("shelf", 3, 0);
    let f = fixtures
        .iter()
        .find(|f| f.scene.name == "bedroom_0002")
        .expect("the third scene is bedroom_0002");
    let (scene, navigator) = (&f.scene, &f.navigator);
    let shelf = scene.object("bookshelf1").unwrap();
    let trinket = scene.object("trinket2").unwrap();
    assert_eq!(trinket.parent, Some(shelf.id), "the fixture moved");
    let task = parse_task(
        r#"{"prompt": "Touch trinket2",
            "mission": [[{"object": "trinket2", "type": "touch"}]]}"#,
    )
    .unwrap();
    let steps = GtPlanner::new(scene, navigator.map())
        .plan(&task, [0.0, 0.0])
        .unwrap();
    let c = &steps[0][0];
    let stand = world(trinket, c.location.to_f32());
    let local = shelf.placement.to_local(stand);
    assert!(
        local[0] > shelf.size[0] / 2.0 && local[1].abs() < shelf.size[1] / 2.0,
        "in front of the shelf's open side, not beside it: {local:?}"
    );
    let hand = world(trinket, target(c, Joint::RightWrist));
    let from = shoulder(c, trinket, stand, Joint::RightWrist);
    assert!(
        clear_level_reach(scene, trinket, from, hand),
        "nothing in the way"
    );
    assert!(
        distance_to_object(shelf, &shelf.placement, [stand[0], stand[1], 0.3]) >= 0.2,
        "the knees clear the shelf"
    );
    std::fs::remove_dir_all(out).ok();
}

/// The shoulder of `wrist` for a body standing at `stand` (world) with `c`'s facing: 0.19 m
/// to its left or right.
fn shoulder(c: &ActionCommand, o: &SceneObject, stand: [f32; 3], wrist: Joint) -> [f32; 3] {
    let f = bibo_state_machine::geometry::rotate_to_world(&o.placement, c.facing.to_f32());
    let side = if wrist == Joint::LeftWrist {
        0.19
    } else {
        -0.19
    };
    [stand[0] - f[1] * side, stand[1] + f[0] * side, stand[2]]
}

/// Whether the level segment from above `stand` to `target` (world) stays 3 cm clear of
/// every static part of the scene but `object`'s, sampled every centimetre up to 6 cm short
/// of the target and at least 5 cm above `object`'s base.
fn clear_level_reach(
    scene: &Scene,
    object: &SceneObject,
    stand: [f32; 3],
    target: [f32; 3],
) -> bool {
    let z = target[2].max(object.placement.position[2] + 0.05);
    let (a, b) = ([stand[0], stand[1], z], [target[0], target[1], z]);
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    let n = (len / 0.01) as usize;
    (0..n)
        .map(|i| i as f32 * 0.01)
        .take_while(|t| *t <= len - 0.06)
        .all(|t| {
            let p: [f32; 3] = std::array::from_fn(|k| a[k] + (b[k] - a[k]) * t / len);
            scene
                .objects
                .iter()
                .filter(|o| !o.dynamic && o.id != object.id)
                .all(|o| distance_to_object(o, &o.placement, p) > 0.03)
        })
}

/// Over generated scenes: every touch's hand comes in with no furniture in the way (the
/// planner falls back to a blocked side only when every side of an object is blocked).
#[test]
fn touch_stands_reach_their_target_with_no_furniture_in_the_way() {
    let (out, fixtures) = fixtures("reach", 4, 5);
    let (mut checked, mut clear) = (0, 0);
    for f in &fixtures {
        let planner = GtPlanner::new(&f.scene, f.navigator.map());
        for entry in &f.tasks.tasks {
            let Ok(steps) = planner.plan(&entry.task, [0.0, 0.0]) else {
                continue;
            };
            for c in steps.iter().flatten() {
                if kind_of(c) != InteractionType::Touch {
                    continue;
                }
                let o = f.scene.object(&c.target_object).unwrap();
                let stand = world(o, c.location.to_f32());
                let hand = world(o, c.joint_targets[0].position.to_f32());
                let wrist = if c.joint_targets[0].joint == Joint::LeftWrist as u8 {
                    Joint::LeftWrist
                } else {
                    Joint::RightWrist
                };
                checked += 1;
                let from = shoulder(c, o, stand, wrist);
                clear += clear_level_reach(&f.scene, o, from, hand) as usize;
            }
        }
    }
    assert!(checked >= 20, "only {checked} touches planned");
    // Sampling (3 cm, every centimetre) is a little more lenient than the planner's test
    // (4 cm, exact), so every stand the planner calls clear passes here. In these scenes
    // every touched object has a clear side (without the check: 29 of 43 stands were).
    assert_eq!(clear, checked, "{clear} of {checked} touches reach clear");
    std::fs::remove_dir_all(out).ok();
}

/// In bedroom_0002 (as above), book stack2 lies on desk1 near the room's corner; the stand
/// went 0.13 m from the wall behind the desk, and the body, pinned between wall and desk,
/// fell reaching (gt run of 24 Dec, `bedroom_0002/touch-8`).
#[test]
fn regression_a_touch_stand_between_a_desk_and_the_wall_pinned_the_body() {
    let (out, fixtures) = fixtures("wall", 3, 0);
    let f = fixtures
        .iter()
        .find(|f| f.scene.name == "bedroom_0002")
        .expect("the third scene is bedroom_0002");
    let task = parse_task(
        r#"{"prompt": "Touch book stack2",
            "mission": [[{"object": "book stack2", "type": "touch"}]]}"#,
    )
    .unwrap();
    let steps = GtPlanner::new(&f.scene, f.navigator.map())
        .plan(&task, [0.0, 0.0])
        .unwrap();
    let c = &steps[0][0];
    let books = f.scene.object("book stack2").unwrap();
    let stand = xy(world(books, c.location.to_f32()));
    let floor = &f.scene.floor;
    let to_wall = (0..floor.len())
        .map(|i| {
            bibo_state_machine::geometry::distance_to_segment2(
                stand,
                floor[i],
                floor[(i + 1) % floor.len()],
            )
        })
        .fold(f32::INFINITY, f32::min);
    assert!(to_wall >= 0.2, "the stand is {to_wall:.2} m from a wall");
    std::fs::remove_dir_all(out).ok();
}

/// livingroom_0007/touch-17 of the benchmark: the touch aimed at the floor lamp's pole at
/// mid height, 0.2 m in under its shade; the body bent in, its head hit the shade and it
/// fell. The hand aims at the point of the near face nearest elbow height: the shade's rim.
#[test]
fn regression_a_floor_lamps_pole_under_its_shade_was_the_touch_target() {
    use bibo_core::scene::{BoxPart, Placement};
    use bibo_state_machine::gt_planner::key_joint_targets;
    let part = |name: &str, center: [f32; 3], size: [f32; 3]| BoxPart {
        name: name.into(),
        center,
        size,
    };
    let lamp = SceneObject {
        id: 1,
        name: "floor lamp1".into(),
        category: "floor lamp".into(),
        placement: Placement {
            position: [0.0; 3],
            yaw: 0.0,
        },
        size: [0.42, 0.42, 1.38],
        parts: vec![
            part("base", [0.0, 0.0, 0.015], [0.26, 0.26, 0.03]),
            part("pole", [0.0, 0.0, 0.56], [0.03, 0.03, 1.05]),
            part("shade", [0.0, 0.0, 1.23], [0.42, 0.42, 0.29]),
        ],
        dynamic: false,
        parent: None,
    };
    // Standing 0.5 m in front (+X), facing the lamp.
    let targets = key_joint_targets(
        InteractionType::Touch,
        None,
        &lamp,
        [0.5, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        f32::INFINITY,
    )
    .unwrap();
    let (_, p, pushes) = targets[0];
    assert!(pushes);
    assert!(
        p[0] > 0.2 && (1.0..1.1).contains(&p[2]),
        "aimed at {p:?}, not the shade's near rim"
    );
}

/// livingroom_0009/touch-10 of the benchmark: the hand pushing a cup's near face slid it
/// across the coffee table and off. A movable object with room over it is touched on its
/// top, pressing down; one under a shelf board keeps the near face.
#[test]
fn regression_a_cup_pushed_on_its_near_face_slid_off_its_table() {
    use bibo_core::scene::{Placement, Scene};
    use bibo_state_machine::gt_planner::{headroom, key_joint_targets};
    let boxy =
        |id: u32, name: &str, position: [f32; 3], size: [f32; 3], dynamic: bool| SceneObject {
            id,
            name: name.into(),
            category: name.trim_end_matches(char::is_numeric).into(),
            placement: Placement { position, yaw: 0.3 },
            size,
            parts: Vec::new(),
            dynamic,
            parent: None,
        };
    let table = boxy(1, "coffee table1", [0.0, 0.0, 0.0], [1.0, 0.6, 0.4], false);
    let cup = boxy(2, "cup1", [0.1, 0.0, 0.4], [0.08, 0.08, 0.1], true);
    // A board 0.35 m over the cup (a bookshelf's room), and a lamp standing beside the
    // table.
    let board = boxy(3, "bookshelf1", [0.1, 0.0, 0.85], [0.3, 0.3, 0.02], false);
    let lamp = boxy(4, "floor lamp1", [1.0, 0.0, 0.0], [0.3, 0.3, 1.5], false);
    let mut scene = Scene {
        name: "room".into(),
        room_type: bibo_core::scene::RoomType::LivingRoom,
        floor: vec![[-3.0, -3.0], [3.0, -3.0], [3.0, 3.0], [-3.0, 3.0]],
        wall_height: 2.8,
        objects: vec![table, cup.clone(), lamp],
    };
    assert_eq!(
        headroom(&scene, &cup),
        f32::INFINITY,
        "the table under it is no ceiling"
    );
    let touch = |room: f32| {
        key_joint_targets(
            InteractionType::Touch,
            None,
            &cup,
            [0.5, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            room,
        )
        .unwrap()[0]
    };
    let (_, top, pushes) = touch(headroom(&scene, &cup));
    assert!(pushes);
    assert!(
        top[0].abs() < 1e-5 && top[1].abs() < 1e-5 && (top[2] - 0.1).abs() < 1e-5,
        "{top:?}"
    );
    scene.objects.push(board);
    let room = headroom(&scene, &cup);
    assert!((room - 0.35).abs() < 1e-4, "{room}");
    let (_, face, _) = touch(room);
    assert!((face[0] - 0.04).abs() < 1e-5, "the near face: {face:?}");
}

/// bedroom_0002/touch-11 of the benchmark: a book stack on a bookshelf board at 1.27 m,
/// above elbow height, was aimed at the bottom of its near face, level with the board; the
/// hand came in under the board and stuck there for the whole action. The touch point of
/// an object above elbow height is the middle of its near face.
#[test]
fn regression_a_book_stack_above_elbow_height_was_aimed_at_its_board() {
    use bibo_core::scene::Placement;
    use bibo_state_machine::gt_planner::key_joint_targets;
    let books = SceneObject {
        id: 1,
        name: "book stack1".into(),
        category: "book stack".into(),
        placement: Placement {
            position: [0.0, 0.0, 1.27],
            yaw: 0.0,
        },
        size: [0.18, 0.26, 0.14],
        parts: Vec::new(),
        dynamic: true,
        parent: None,
    };
    let touch = |z: f32| {
        let mut o = books.clone();
        o.placement.position[2] = z;
        key_joint_targets(
            InteractionType::Touch,
            None,
            &o,
            [0.5, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            0.3,
        )
        .unwrap()[0]
            .1
    };
    let high = touch(1.27);
    assert!((high[0] - 0.09).abs() < 1e-5, "the near face: {high:?}");
    assert!((high[2] - 0.07).abs() < 1e-5, "the face's middle: {high:?}");
    // Below elbow height the near face's top edge, as before; spanning it, elbow height.
    assert!((touch(0.5)[2] - 0.14).abs() < 1e-5);
    assert!((touch(0.9)[2] - 0.1).abs() < 1e-5);
}
