//! End-to-end checks of the generated dataset: determinism, URDF round trips, loader errors,
//! layout rules, tasks and statistics.

use bibo_core::scene::Scene;
use bibo_scene::catalog::Category;
use bibo_scene::floor::{floor_polygon, MAX_AREA, MIN_AREA};
use bibo_scene::{build_scene, generate_scenes, load_scene, scene_stats, GenOptions, SceneError};
use geo::{Contains, Coord, Intersects, LineString, Polygon};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("bibo_scene_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn read_tree(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(
                    p.strip_prefix(dir).unwrap().to_path_buf(),
                    std::fs::read(&p).unwrap(),
                );
            }
        }
    }
    out
}

fn opts(count: usize, seed: u64) -> GenOptions {
    GenOptions {
        count,
        seed,
        living_room_share: 0.5,
    }
}

#[test]
fn same_seed_gives_the_same_files_byte_for_byte() {
    let (a, b, c) = (temp_dir("det_a"), temp_dir("det_b"), temp_dir("det_c"));
    generate_scenes(&opts(3, 42), &a).unwrap();
    generate_scenes(&opts(3, 42), &b).unwrap();
    generate_scenes(&opts(3, 43), &c).unwrap();
    let (ta, tb, tc) = (read_tree(&a), read_tree(&b), read_tree(&c));
    assert!(ta.len() > 30, "only {} files", ta.len());
    assert_eq!(ta, tb);
    assert_ne!(ta, tc, "another seed must change the scenes");
    for d in [a, b, c] {
        std::fs::remove_dir_all(d).unwrap();
    }
}

#[test]
fn a_scene_depends_only_on_seed_and_index() {
    assert_eq!(build_scene(&opts(2, 9), 1), build_scene(&opts(50, 9), 1));
}

#[test]
fn exported_urdfs_parse_back_into_the_same_boxes() {
    let dir = temp_dir("urdf");
    let paths = generate_scenes(&opts(2, 5), &dir).unwrap();
    for p in &paths {
        let scene = build_scene(&opts(2, 5), paths.iter().position(|q| q == p).unwrap());
        let file: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p.scene_json).unwrap()).unwrap();
        for (o, entry) in scene
            .objects
            .iter()
            .zip(file["objects"].as_array().unwrap())
        {
            let robot = urdf_rs::read_file(p.dir.join(entry["urdf"].as_str().unwrap())).unwrap();
            let link = &robot.links[0];
            assert_eq!(link.collision.len(), o.parts.len());
            assert_eq!(link.visual.len(), o.parts.len());
            for (c, part) in link.collision.iter().zip(&o.parts) {
                assert_eq!(c.name.as_deref(), Some(part.name.as_str()));
                let urdf_rs::Geometry::Box { size } = &c.geometry else {
                    panic!("{} is not a box", part.name)
                };
                for k in 0..3 {
                    assert_eq!(
                        size[k] as f32, part.size[k],
                        "{} {} size",
                        o.name, part.name
                    );
                    assert_eq!(
                        c.origin.xyz[k] as f32, part.center[k],
                        "{} {} centre",
                        o.name, part.name
                    );
                }
            }
            if o.dynamic {
                let expected: f32 = o
                    .parts
                    .iter()
                    .map(|p| 50.0 * p.size[0] * p.size[1] * p.size[2])
                    .sum();
                assert!(
                    (link.inertial.mass.value as f32 - expected).abs() < 1e-4 * expected.max(1.0)
                );
                assert!(link.inertial.inertia.ixx > 0.0 && link.inertial.inertia.izz > 0.0);
            }
        }
        let walls = urdf_rs::read_file(p.dir.join("urdf/walls.urdf")).unwrap();
        assert_eq!(walls.links[0].collision.len(), scene.floor.len());
        let loaded = load_scene(&p.dir).unwrap();
        assert_eq!(
            loaded, scene,
            "load_scene must give back the generated scene"
        );
    }
    std::fs::remove_dir_all(dir).unwrap();
}

fn footprint(o: &bibo_core::scene::SceneObject) -> Polygon<f64> {
    Polygon::new(
        LineString::new(
            o.footprint()
                .iter()
                .map(|p| Coord {
                    x: p[0] as f64,
                    y: p[1] as f64,
                })
                .collect(),
        ),
        vec![],
    )
}

#[test]
fn layouts_follow_the_rules() {
    let mut categories = std::collections::BTreeSet::new();
    let mut areas = Vec::new();
    for i in 0..40 {
        let scene: Scene = build_scene(&opts(40, 17), i);
        let floor = floor_polygon(&scene.floor);
        areas.push(bibo_scene::floor::floor_area(&scene.floor));
        let mut counts: BTreeMap<&str, u32> = BTreeMap::new();
        for o in &scene.objects {
            let cat = Category::from_name(&o.category).unwrap();
            categories.insert(cat);
            *counts.entry(&o.category).or_insert(0) += 1;
            assert_eq!(
                o.name,
                format!("{}{}", o.category, counts[o.category.as_str()])
            );
            assert_eq!(o.dynamic, cat.is_dynamic());
            assert!(
                floor.contains(&footprint(o)),
                "{} in {} leaves the floor",
                o.name,
                scene.name
            );
            if let Some(p) = o.parent {
                let parent = scene.object_by_id(p).unwrap();
                assert!(parent.placement.position[2] <= o.placement.position[2] + 1e-3);
            } else if o.placement.position[2] > 0.01 && cat != Category::WallPainting {
                panic!(
                    "{} floats at {} without a parent in {}",
                    o.name, o.placement.position[2], scene.name
                );
            }
        }
        // Solid objects standing on the floor never overlap.
        let ground: Vec<_> = scene
            .objects
            .iter()
            .filter(|o| o.placement.position[2] < 1e-3)
            .collect();
        for (k, a) in ground.iter().enumerate() {
            for b in &ground[k + 1..] {
                let shrink = |o: &bibo_core::scene::SceneObject| {
                    let mut s = (*o).clone();
                    s.size[0] -= 0.002;
                    s.size[1] -= 0.002;
                    footprint(&s)
                };
                assert!(
                    !shrink(a).intersects(&shrink(b)),
                    "{} overlaps {} in {}",
                    a.name,
                    b.name,
                    scene.name
                );
            }
        }
        let must = if scene.name.starts_with("bedroom") {
            "bed"
        } else {
            "sofa"
        };
        assert!(
            scene.objects.iter().any(|o| o.category == must),
            "{} has no {must}",
            scene.name
        );
    }
    assert!(
        categories.len() >= 20,
        "only {} categories appear",
        categories.len()
    );
    assert!(areas.iter().all(|a| (MIN_AREA..=MAX_AREA).contains(a)));
    assert!(
        areas.iter().any(|&a| a < 30.0) && areas.iter().any(|&a| a > 60.0),
        "areas {areas:?}"
    );
}

#[test]
fn generated_tasks_validate_against_their_scene() {
    let dir = temp_dir("tasks");
    let paths = generate_scenes(&opts(4, 3), &dir).unwrap();
    for p in &paths {
        let scene = load_scene(&p.dir).unwrap();
        let tasks = bibo_tasks::load_task_file(&p.tasks_json).unwrap();
        assert_eq!(tasks.scene, scene.name);
        let singles = tasks
            .tasks
            .iter()
            .filter(|t| t.kind == bibo_tasks::TaskKind::Single)
            .count();
        assert!((1..=18).contains(&singles), "{} single tasks", singles);
        assert!(
            tasks.tasks.len() > singles,
            "no composite task in {}",
            scene.name
        );
        for t in &tasks.tasks {
            bibo_tasks::validate_task(t, &scene).unwrap();
        }
        assert!(p.floorplan_png.is_file());
    }
    let stats = scene_stats(&dir).unwrap();
    assert_eq!(
        (stats.scenes, stats.living_rooms, stats.bedrooms),
        (4, 2, 2)
    );
    assert!(
        stats.floor_area[0] <= stats.floor_area[1] && stats.floor_area[1] <= stats.floor_area[2]
    );
    let text = stats.to_string();
    assert!(
        text.contains("scenes: 4") && text.contains("sofa") && text.contains("composite tasks"),
        "{text}"
    );
    std::fs::remove_dir_all(dir).unwrap();
}

/// Generates one scene and returns its directory and parsed scene.json, for breaking it.
fn one_scene(tag: &str) -> (PathBuf, PathBuf, serde_json::Value) {
    let root = temp_dir(tag);
    let p = generate_scenes(&opts(1, 1), &root).unwrap().remove(0);
    let json = serde_json::from_str(&std::fs::read_to_string(&p.scene_json).unwrap()).unwrap();
    (root, p.dir, json)
}

fn write_json(dir: &Path, v: &serde_json::Value) {
    std::fs::write(dir.join("scene.json"), serde_json::to_string(v).unwrap()).unwrap();
}

fn load_error(dir: &Path) -> String {
    let e = load_scene(dir).unwrap_err();
    e.to_string()
}

#[test]
fn loader_names_the_file_and_field_of_each_fault() {
    let (root, dir, good) = one_scene("errors");

    std::fs::remove_file(dir.join("scene.json")).unwrap();
    let e = load_scene(&dir).unwrap_err();
    assert!(
        matches!(e, SceneError::Io { .. }) && e.to_string().contains("scene.json"),
        "{e}"
    );

    std::fs::write(dir.join("scene.json"), "{ not json").unwrap();
    let e = load_error(&dir);
    assert!(e.contains("scene.json") && e.contains("line 1"), "{e}");

    let mut v = good.clone();
    v["objects"][1]["category"] = "spaceship".into();
    write_json(&dir, &v);
    let e = load_error(&dir);
    assert!(
        e.contains("objects[1].category") && e.contains("spaceship"),
        "{e}"
    );

    let mut v = good.clone();
    v["objects"][2]["id"] = v["objects"][0]["id"].clone();
    write_json(&dir, &v);
    let e = load_error(&dir);
    assert!(
        e.contains("objects[2].id") && e.contains("more than one"),
        "{e}"
    );

    let mut v = good.clone();
    v["objects"][0]["parent"] = "ghost1".into();
    write_json(&dir, &v);
    assert!(load_error(&dir).contains("objects[0].parent"));

    let mut v = good.clone();
    v["objects"][0]["front"] = serde_json::json!([0.0, 0.0]);
    write_json(&dir, &v);
    assert!(load_error(&dir).contains("objects[0].front"));

    let mut v = good.clone();
    v["objects"][0]["size"] = serde_json::json!([9.0, 9.0, 9.0]);
    write_json(&dir, &v);
    assert!(load_error(&dir).contains("objects[0].size"));

    write_json(&dir, &good);
    let urdf = dir.join(good["objects"][0]["urdf"].as_str().unwrap());
    std::fs::write(&urdf, "<robot name=\"x\"><link name=\"base_link\"><collision><geometry><box size=\"1 2\"/></geometry></collision></link></robot>").unwrap();
    let e = load_error(&dir);
    assert!(
        e.contains("objects[0].urdf") && e.contains(urdf.file_name().unwrap().to_str().unwrap()),
        "{e}"
    );

    std::fs::write(&urdf, "this is not XML <<<").unwrap();
    let e = load_error(&dir);
    assert!(
        e.contains("objects[0].urdf") && e.contains("not a readable URDF"),
        "{e}"
    );

    std::fs::remove_file(&urdf).unwrap();
    let e = load_error(&dir);
    assert!(
        e.contains("objects[0].urdf") && e.contains("does not exist"),
        "{e}"
    );

    std::fs::remove_file(dir.join("urdf/walls.urdf")).unwrap();
    let e = load_error(&dir);
    assert!(e.contains("walls_urdf"), "{e}");

    std::fs::remove_dir_all(root).unwrap();
}

#[test]
fn every_generated_room_has_free_floor_to_start_on() {
    for i in 0..20 {
        let scene = build_scene(&opts(20, 23), i);
        assert!(
            bibo_scene::sample_start(&scene, 0.3, i as u64).is_some(),
            "{} has no free spot",
            scene.name
        );
    }
}

#[test]
fn furniture_keeps_walkable_floor_in_front() {
    let fronted = [
        "sofa",
        "armchair",
        "bed",
        "bookshelf",
        "cabinet",
        "tv stand",
    ];
    for i in 0..30 {
        let scene = build_scene(&opts(30, 31), i);
        let floor = floor_polygon(&scene.floor);
        for o in scene
            .objects
            .iter()
            .filter(|o| fronted.contains(&o.category.as_str()))
        {
            // A 0.3 m deep strip along the front face, as wide as the object.
            let (hx, hy) = (o.size[0] / 2.0, o.size[1] / 2.0);
            let ring = [[hx + 0.3, hy], [hx, hy], [hx, -hy], [hx + 0.3, -hy]]
                .iter()
                .map(|&[x, y]| {
                    let w = o.placement.to_world([x, y, 0.0]);
                    Coord {
                        x: w[0] as f64,
                        y: w[1] as f64,
                    }
                })
                .collect();
            let strip = Polygon::new(LineString::new(ring), vec![]);
            assert!(
                floor.contains(&strip),
                "{} in {} faces a wall",
                o.name,
                scene.name
            );
            for other in scene
                .objects
                .iter()
                .filter(|x| x.id != o.id && x.placement.position[2] < 1e-3)
            {
                assert!(
                    !footprint(other).intersects(&strip),
                    "{} blocks the front of {} in {}",
                    other.name,
                    o.name,
                    scene.name
                );
            }
        }
    }
}

#[test]
fn check_scene_dir_reports_a_task_naming_a_missing_object() {
    let (root, dir, _) = one_scene("check");
    assert!(bibo_scene::check_scene_dir(&dir).unwrap() > 0);
    let path = dir.join("tasks.json");
    let mut tasks: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    tasks["tasks"][0]["mission"][0][0]["object"] = "grand piano1".into();
    std::fs::write(&path, serde_json::to_string(&tasks).unwrap()).unwrap();
    let e = bibo_scene::check_scene_dir(&dir).unwrap_err().to_string();
    assert!(
        e.contains("tasks.json")
            && e.contains("mission[0][0].object")
            && e.contains("grand piano1"),
        "{e}"
    );
    std::fs::remove_dir_all(root).unwrap();
}

/// An ideal episode for a single interaction with `o`: 30 frames of the synthetic body doing
/// it, with the contacts and object pose a simulator would report.
fn ideal_frames(
    kind: bibo_tasks::InteractionType,
    o: &bibo_core::scene::SceneObject,
) -> Vec<bibo_tasks::success::FrameState> {
    use bibo_core::skeleton::Joint;
    use bibo_tasks::success::synthetic::{lying, sitting, standing};
    use bibo_tasks::success::{Contact, FrameState, ObjectState};
    use bibo_tasks::InteractionType::*;
    let p = o.placement;
    let front = p.front();
    let push = |body: Joint, force: [f32; 3]| Contact {
        body: body as usize,
        object: Some(o.name.clone()),
        force,
        point: [0.0; 3],
    };
    let support = o
        .parts
        .iter()
        .find(|x| x.name == "seat" || x.name == "mattress")
        .unwrap_or(&o.parts[0]);
    let top = p.to_world([
        support.center[0],
        support.center[1],
        support.center[2] + support.size[2] / 2.0,
    ]);
    let (joints, contacts, objects) = match kind {
        Reach | Watch => {
            let at = [
                p.position[0] + front[0] * (o.size[0] / 2.0 + 1.2),
                p.position[1] + front[1] * (o.size[0] / 2.0 + 1.2),
                0.9,
            ];
            (standing(at, p.yaw + std::f32::consts::PI), vec![], vec![])
        }
        Sit => (
            sitting([top[0], top[1], top[2] + 0.07], p.yaw),
            vec![push(Joint::Pelvis, [0.0, 0.0, 400.0])],
            vec![],
        ),
        Sleep => (
            lying(
                [top[0], top[1], top[2] + 0.05],
                [-front[0], -front[1]],
                true,
            ),
            vec![push(Joint::Pelvis, [0.0, 0.0, 400.0])],
            vec![],
        ),
        Touch => {
            let mut j = standing(
                [
                    p.position[0] + front[0] * (o.size[0] / 2.0 + 0.3),
                    p.position[1] + front[1] * (o.size[0] / 2.0 + 0.3),
                    0.9,
                ],
                p.yaw,
            );
            j[Joint::RightWrist as usize] = o.center();
            (j, vec![push(Joint::RightWrist, [0.0, 0.0, 3.0])], vec![])
        }
        Lift => {
            let (s, c) = (p.yaw / 2.0).sin_cos();
            let lifted = ObjectState {
                name: o.name.clone(),
                position: [p.position[0], p.position[1], p.position[2] + 0.5],
                orientation: [0.0, 0.0, s, c],
            };
            (
                standing([p.position[0], p.position[1] + 0.4, 0.9], 0.0),
                vec![],
                vec![lifted],
            )
        }
    };
    (0..30)
        .map(|frame| FrameState {
            frame,
            joints,
            contacts: contacts.clone(),
            objects: objects.clone(),
        })
        .collect()
}

#[test]
fn generated_single_tasks_succeed_for_an_ideal_body_and_fail_without_one() {
    use bibo_tasks::success::{evaluate_episode, Criteria};
    let dir = temp_dir("ideal");
    let paths = generate_scenes(&opts(6, 12), &dir).unwrap();
    let mut judged = std::collections::BTreeMap::new();
    for p in &paths {
        let scene = load_scene(&p.dir).unwrap();
        let tasks = bibo_tasks::load_task_file(&p.tasks_json).unwrap();
        for t in tasks
            .tasks
            .iter()
            .filter(|t| t.kind == bibo_tasks::TaskKind::Single)
        {
            let id = bibo_tasks::validate_task(t, &scene).unwrap()[0][0];
            let target = scene.object_by_id(id).unwrap();
            let kind = t.task.mission[0][0].kind;
            let frames = ideal_frames(kind, target);
            let r = evaluate_episode(&t.task, &scene, Criteria::default(), &frames).unwrap();
            assert!(
                r.success,
                "{} in {}: {:?} with {} not judged a success",
                t.id, scene.name, t.task, target.name
            );
            // Watching happens from a distance; every other interaction implies reaching.
            assert_eq!(
                r.reached,
                kind != bibo_tasks::InteractionType::Watch,
                "{} reach",
                t.id
            );
            let short =
                evaluate_episode(&t.task, &scene, Criteria::default(), &frames[..29]).unwrap();
            assert!(!short.success, "{} succeeded in 29 frames", t.id);
            *judged.entry(kind).or_insert(0) += 1;
        }
    }
    assert!(judged.len() >= 5, "only {judged:?} were exercised");
    std::fs::remove_dir_all(dir).unwrap();
}

#[test]
fn generated_tasks_only_name_targets_a_person_can_walk_up_to() {
    use bibo_scene::generate::{scene_tasks, BODY_RADIUS, VIEW_DISTANCE};
    use bibo_scene::WalkMap;
    let mut checked = 0;
    for i in 0..20 {
        let scene = build_scene(&opts(20, 77), i);
        let map = WalkMap::new(&scene, BODY_RADIUS).unwrap();
        // The walkable region is nearly all of the free floor: furniture cuts off no pockets.
        assert!(
            map.coverage() > 0.9,
            "{}: only {} of the free floor is connected",
            scene.name,
            map.coverage()
        );
        for t in scene_tasks(&scene, 1).tasks {
            let resolved = bibo_tasks::validate_task(&t, &scene).unwrap();
            for (step, ids) in t.task.mission.iter().zip(resolved) {
                for (interaction, id) in step.iter().zip(ids) {
                    let o = scene.object_by_id(id).unwrap();
                    let ok = match interaction.kind {
                        bibo_tasks::InteractionType::Watch => map.can_view(o, VIEW_DISTANCE),
                        _ => map.can_reach(o, 0.5),
                    };
                    assert!(
                        ok,
                        "{} in {} names {}, which no one can get to",
                        t.id, scene.name, o.name
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 200, "only {checked} targets checked");
}
