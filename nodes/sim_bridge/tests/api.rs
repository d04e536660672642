//! The library's contract: lockstep determinism, clear errors for bad input, start poses.

use bibo_core::scene::BoxPart;
use bibo_core::skeleton::Joint;
use bibo_sim::testing::{box_object, empty_room, sofa, stand, walk};
use bibo_sim::{sample_start_pose, Feedback, SimConfig, SimError, StartPose, World};

fn scene_with_objects() -> bibo_core::scene::Scene {
    let mut scene = empty_room(6.0, 5.0);
    scene
        .objects
        .push(sofa(1, "sofa1", [2.0, 0.0, 0.0], std::f32::consts::PI));
    scene.objects.push(box_object(
        2,
        "table1",
        [0.5, 1.5, 0.0],
        0.3,
        [1.0, 0.6, 0.75],
        false,
    ));
    scene.objects.push(box_object(
        3,
        "book1",
        [0.5, 1.5, 0.75],
        0.0,
        [0.2, 0.15, 0.05],
        true,
    ));
    scene
}

fn run_walk() -> Vec<Feedback> {
    let scene = scene_with_objects();
    let config = SimConfig {
        start: StartPose {
            position: [-1.0, -1.0],
            yaw: 0.0,
        },
        ..SimConfig::default()
    };
    let mut world = World::from_scene(&scene, &config).unwrap();
    let mut motion = stand([-1.0, -1.0], 0.0, 3);
    motion.extend(walk([-1.0, -1.0], [0.5, -1.0], 1.0));
    motion
        .iter()
        .map(|f| world.step_frame(f).unwrap())
        .collect()
}

#[test]
fn two_lockstep_runs_with_the_same_inputs_give_bit_identical_feedback() {
    let (a, b) = (run_walk(), run_walk());
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        // Compare bit patterns, so even a NaN or a sign of zero would have to match.
        let bits = |f: &Feedback| {
            f.joints
                .iter()
                .flatten()
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(x), bits(y), "frame {}", x.frame);
        assert_eq!(x, y, "frame {}", x.frame);
    }
    // The run did move: determinism of a frozen world would prove nothing.
    let moved = a.last().unwrap().root.position[0] - a[0].root.position[0];
    assert!(moved > 1.0, "moved {moved} m");
}

#[test]
fn feedback_counts_frames_and_reports_dynamic_objects_only() {
    let feedback = run_walk();
    assert_eq!(feedback[0].frame, 0);
    assert_eq!(feedback[5].frame, 5);
    assert!((feedback[19].time - 1.0).abs() < 1e-9);
    let names: Vec<&str> = feedback[0]
        .objects
        .iter()
        .map(|o| o.name.as_str())
        .collect();
    assert_eq!(names, ["book1"]);
    // The book rests on the table: it is not held, and it stays where it was put.
    let book = feedback.last().unwrap().object("book1").unwrap();
    assert!(
        (book.position[2] - 0.75).abs() < 0.01,
        "book at {:?}",
        book.position
    );
    assert!(feedback.last().unwrap().held.is_empty());
}

#[test]
fn a_nan_in_the_reference_is_an_error_naming_the_joint_and_the_world_stays_usable() {
    let scene = empty_room(4.0, 4.0);
    let mut world = World::from_scene(&scene, &SimConfig::default()).unwrap();
    let mut frame = stand([0.0, 0.0], 0.0, 1)[0];
    frame[Joint::LeftKnee as usize][2] = f32::NAN;
    let err = world.step_frame(&frame).unwrap_err();
    assert!(
        matches!(err, SimError::NonFiniteReference { joint: "left_knee", axis: 2, value } if value.is_nan()),
        "{err}"
    );
    assert!(err.to_string().contains("left_knee"), "{err}");
    let good = stand([0.0, 0.0], 0.0, 1)[0];
    let fb = world.step_frame(&good).unwrap();
    assert_eq!(fb.frame, 0, "the failed call must not advance the world");
}

#[test]
fn an_empty_scene_is_an_error() {
    let mut scene = empty_room(4.0, 4.0);
    scene.floor.clear();
    let err = World::from_scene(&scene, &SimConfig::default())
        .err()
        .unwrap();
    assert!(
        matches!(err, SimError::EmptyScene { points: 0, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("test_room"), "{err}");
}

#[test]
fn a_degenerate_box_is_an_error_naming_object_and_part() {
    let mut scene = scene_with_objects();
    scene.objects[0].parts.push(BoxPart {
        name: "armrest".into(),
        center: [0.0, 0.9, 0.3],
        size: [0.8, 0.0, 0.3],
    });
    let err = World::from_scene(&scene, &SimConfig::default())
        .err()
        .unwrap();
    let message = err.to_string();
    assert!(
        message.contains("sofa1") && message.contains("armrest"),
        "{message}"
    );
    assert!(matches!(err, SimError::DegenerateBox { .. }));
}

#[test]
fn a_non_finite_placement_a_zero_area_floor_and_duplicate_names_are_errors() {
    let mut scene = scene_with_objects();
    scene.objects[1].placement.yaw = f32::INFINITY;
    let err = World::from_scene(&scene, &SimConfig::default())
        .err()
        .unwrap();
    assert!(
        err.to_string().contains("objects[table1].placement.yaw"),
        "{err}"
    );

    let mut flat = empty_room(4.0, 4.0);
    flat.floor = vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]];
    let err = World::from_scene(&flat, &SimConfig::default())
        .err()
        .unwrap();
    assert!(matches!(err, SimError::DegenerateFloor { .. }), "{err}");

    let mut twice = scene_with_objects();
    twice.objects[2].name = "table1".into();
    let err = World::from_scene(&twice, &SimConfig::default())
        .err()
        .unwrap();
    assert!(matches!(err, SimError::DuplicateObjectName { .. }), "{err}");
}

#[test]
fn a_bad_config_is_an_error_naming_the_field() {
    let config = SimConfig {
        substeps: 0,
        ..SimConfig::default()
    };
    let err = World::from_scene(&empty_room(4.0, 4.0), &config)
        .err()
        .unwrap();
    assert!(err.to_string().contains("substeps"), "{err}");
}

#[test]
fn start_poses_are_on_the_floor_outside_padded_footprints_and_follow_the_seed() {
    let scene = scene_with_objects();
    let padding = 0.3;
    let mut seen = Vec::new();
    for seed in 0..50 {
        let pose = sample_start_pose(&scene, seed, padding).unwrap();
        let [x, y] = pose.position;
        assert!(
            x.abs() < 3.0 - 0.29 && y.abs() < 2.5 - 0.29,
            "{pose:?} too close to a wall"
        );
        for o in &scene.objects {
            let local = o.placement.to_local([x, y, 0.0]);
            let outside = local[0].abs() > o.size[0] / 2.0 + padding
                || local[1].abs() > o.size[1] / 2.0 + padding;
            assert!(
                outside,
                "seed {seed}: {pose:?} inside {}'s padded footprint",
                o.name
            );
        }
        assert!((-std::f32::consts::PI..=std::f32::consts::PI).contains(&pose.yaw));
        seen.push(pose);
    }
    assert_eq!(sample_start_pose(&scene, 7, padding).unwrap(), seen[7]);
    assert_ne!(seen[7], seen[8]);
}

#[test]
fn a_room_filled_by_furniture_has_no_start_pose() {
    let mut scene = empty_room(2.0, 2.0);
    scene.objects.push(box_object(
        1,
        "bed1",
        [0.0, 0.0, 0.0],
        0.0,
        [1.9, 1.9, 0.5],
        false,
    ));
    let err = sample_start_pose(&scene, 1, 0.1).unwrap_err();
    assert!(matches!(err, SimError::NoFreeStartPose { .. }), "{err}");
}

#[test]
fn a_sampled_start_pose_is_where_the_world_puts_the_humanoid() {
    let scene = scene_with_objects();
    let start = sample_start_pose(&scene, 3, 0.3).unwrap();
    let config = SimConfig {
        start,
        ..SimConfig::default()
    };
    let mut world = World::from_scene(&scene, &config).unwrap();
    let fb = world
        .step_frame(&stand(start.position, start.yaw, 1)[0])
        .unwrap();
    let p = fb.joints[Joint::Pelvis as usize];
    assert!((p[0] - start.position[0]).abs() < 0.02 && (p[1] - start.position[1]).abs() < 0.02);
}

#[test]
fn reset_humanoid_teleports_it_to_a_frame_at_rest() {
    let scene = empty_room(6.0, 6.0);
    let mut world = World::from_scene(&scene, &SimConfig::default()).unwrap();
    let there = stand([1.5, -1.0], 2.0, 1)[0];
    world.reset_humanoid(&there).unwrap();
    let fb = world.step_frame(&there).unwrap();
    for j in [
        Joint::Pelvis,
        Joint::Head,
        Joint::LeftWrist,
        Joint::RightFoot,
    ] {
        let (got, want) = (fb.joints[j as usize], there[j as usize]);
        let error =
            ((got[0] - want[0]).powi(2) + (got[1] - want[1]).powi(2) + (got[2] - want[2]).powi(2))
                .sqrt();
        assert!(error < 0.02, "{j:?}: {got:?} vs {want:?}");
    }
    let mut bad = there;
    bad[0][0] = f32::INFINITY;
    assert!(world.reset_humanoid(&bad).is_err());
}

#[test]
fn a_motion_chunk_with_one_bad_frame_is_rejected_before_any_frame_runs() {
    let scene = empty_room(4.0, 4.0);
    let mut world = World::from_scene(&scene, &SimConfig::default()).unwrap();
    let mut chunk = stand([0.0, 0.0], 0.0, 40);
    chunk[30][Joint::Head as usize][0] = f32::NAN;
    let err = world.step_motion(&chunk).unwrap_err();
    assert!(err.to_string().contains("head"), "{err}");
    chunk[30] = chunk[29];
    let feedback = world.step_motion(&chunk).unwrap();
    assert_eq!(feedback.len(), 40);
    assert_eq!(
        feedback[0].frame, 0,
        "the rejected chunk must not have advanced the world"
    );
}
