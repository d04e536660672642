//! Physical scenarios: standing, walking to a sofa and sitting, a two-hand lift and a hand
//! reach, each driven by a scripted kinematic reference from `bibo_sim::testing`.

use std::f32::consts::PI;

use bibo_core::skeleton::Joint;
use bibo_sim::testing::{
    box_object, empty_room, hand_center_for_tip, reach, sit_down, sofa, stand, transition, turn,
    walk, Side,
};
use bibo_sim::{Feedback, JointPositions, SimConfig, StartPose, World};

fn config_at(position: [f32; 2], yaw: f32) -> SimConfig {
    SimConfig {
        start: StartPose { position, yaw },
        ..SimConfig::default()
    }
}

fn run(world: &mut World, motion: &[JointPositions]) -> Vec<Feedback> {
    motion
        .iter()
        .map(|f| world.step_frame(f).expect("step"))
        .collect()
}

fn norm(v: [f32; 3]) -> f32 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

#[test]
fn humanoid_stands_for_10_seconds_without_falling() {
    let scene = empty_room(6.0, 6.0);
    let mut world = World::from_scene(&scene, &config_at([0.5, -0.5], 0.7)).unwrap();
    let reference = stand([0.5, -0.5], 0.7, 200);
    let feedback = run(&mut world, &reference);
    let weight = bibo_sim::body::total_mass() * 9.81;
    for fb in &feedback {
        assert!(!fb.fallen, "fell at frame {}", fb.frame);
        assert!(
            (fb.pelvis_height - reference[0][0][2]).abs() < 0.03,
            "frame {}",
            fb.frame
        );
        assert!(
            fb.torso_tilt < 0.1,
            "tilt {} at frame {}",
            fb.torso_tilt,
            fb.frame
        );
    }
    // At the end the feet carry the body weight: the root assist is not holding it up.
    let last = feedback.last().unwrap();
    let floor_up: f32 = last
        .contacts
        .iter()
        .filter(|c| c.object == "floor")
        .map(|c| c.force[2])
        .sum();
    assert!(
        (floor_up - weight).abs() < 0.05 * weight,
        "floor {floor_up} N vs weight {weight} N"
    );
    assert!(last.force_between("left_foot", "floor").is_some());
    assert!(last.force_between("right_foot", "floor").is_some());
    let drift =
        ((last.root.position[0] - 0.5).powi(2) + (last.root.position[1] + 0.5).powi(2)).sqrt();
    assert!(drift < 0.05, "drifted {drift} m");
}

#[test]
fn walking_to_a_sofa_and_sitting_rests_the_hips_on_the_seat() {
    // The sofa's front faces -X; the agent walks towards it, turns round and sits.
    let mut scene = empty_room(8.0, 6.0);
    scene.objects.push(sofa(1, "sofa1", [2.0, 0.0, 0.0], PI));
    let seat_top = scene.objects[0].part("seat").unwrap().size[2];
    let mut world = World::from_scene(&scene, &config_at([-0.5, 0.0], 0.0)).unwrap();
    let mut motion = stand([-0.5, 0.0], 0.0, 5);
    motion.extend(walk([-0.5, 0.0], [1.3, 0.0], 1.0));
    motion.extend(turn([1.3, 0.0], 0.0, PI, 30));
    let seated = sit_down([1.3, 0.0], PI, [1.85, 0.0, seat_top + 0.155], 40);
    let last = *seated.last().unwrap();
    motion.extend(seated);
    let sitting_from = motion.len();
    motion.extend(std::iter::repeat_n(last, 40));
    let feedback = run(&mut world, &motion);
    assert!(feedback.iter().all(|f| !f.fallen), "fell on the way");

    let sofa_front = [-1.0, 0.0];
    let sitting = |fb: &Feedback| {
        let hips_on_seat = [Joint::LeftHip, Joint::RightHip].iter().all(|&h| {
            let p = fb.joints[h as usize];
            // Seat top area in the world: x in [1.45, 2.15], |y| < 1, hips within 0.1 m above it.
            (1.45..2.15).contains(&p[0]) && p[1].abs() < 1.0 && (p[2] - seat_top).abs() < 0.1
        });
        let upward: f32 = fb
            .contacts
            .iter()
            .filter(|c| {
                c.object == "sofa1" && ["pelvis", "left_thigh", "right_thigh"].contains(&c.part)
            })
            .map(|c| c.force[2])
            .sum();
        let [x, y, z, w] = fb.root.orientation;
        // The pelvis frame's forward (+X) in the world.
        let forward = [1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y + w * z)];
        let facing = forward[0] * sofa_front[0] + forward[1] * sofa_front[1];
        hips_on_seat && upward > 200.0 && fb.torso_tilt < 0.35 && facing > (PI / 6.0).cos()
    };
    let held = feedback[sitting_from..]
        .iter()
        .filter(|fb| sitting(fb))
        .count();
    assert!(
        held >= 30,
        "sat for {held} of 40 frames; last: {:?}",
        feedback.last().unwrap()
    );
    // Honest forces: the sofa carries about the body's weight, not the assist's push too.
    for fb in &feedback[sitting_from..] {
        let seat = fb.upward_force_from(|o| o == "sofa1") / fb.body_weight;
        assert!(
            (0.6..=1.3).contains(&seat),
            "frame {}: the sofa carries {seat:.2} body weights",
            fb.frame
        );
        let pressing = -fb.assist_force[2] / fb.body_weight;
        assert!(
            pressing < 0.3,
            "frame {}: the assist presses {pressing:.2}",
            fb.frame
        );
    }
}

#[test]
fn the_measured_root_assist_and_the_contacts_together_carry_the_body_weight() {
    let scene = empty_room(6.0, 6.0);
    // Standing: the floor carries the body and the assist next to nothing.
    let mut world = World::from_scene(&scene, &config_at([0.5, -0.5], 0.7)).unwrap();
    let standing = run(&mut world, &stand([0.5, -0.5], 0.7, 40));
    // Held 0.5 m above the floor: the assist alone carries it.
    let mut raised = stand([0.5, -0.5], 0.7, 40);
    for frame in raised.iter_mut() {
        for joint in frame.iter_mut() {
            joint[2] += 0.5;
        }
    }
    // Unlimited, so that the assist brings the body up there without bouncing for long.
    let unlimited = SimConfig {
        root_assist_push_limit: f32::INFINITY,
        ..config_at([0.5, -0.5], 0.7)
    };
    let mut world = World::from_scene(&scene, &unlimited).unwrap();
    let floating = run(&mut world, &raised);
    let weight = bibo_sim::body::total_mass() * 9.81;
    for fb in standing[20..].iter().chain(&floating[20..]) {
        assert!((fb.body_weight - weight).abs() < 1e-3 * weight);
        let floor = fb.upward_force_from(|o| o == "floor");
        // Still bodies: momentum balance says contacts and assist sum to the weight.
        let total = floor + fb.assist_force[2];
        assert!(
            (total - weight).abs() < 0.02 * weight,
            "frame {}: floor {floor} N + assist {:?} N vs weight {weight} N",
            fb.frame,
            fb.assist_force
        );
    }
    let last_standing = standing.last().unwrap();
    assert!(
        norm(last_standing.assist_force) < 0.05 * weight,
        "{last_standing:?}"
    );
    let last_floating = floating.last().unwrap();
    assert!(last_floating.contacts.is_empty(), "{last_floating:?}");
    assert!((last_floating.assist_force[2] - weight).abs() < 0.01 * weight);
}

/// The horizontal assist force of each frame, body weights, for a reference that walks
/// 0.4 m into a wardrobe standing 0.3 m in front of the pelvis, then stays there.
fn pushing_into_a_wardrobe(push_limit: f32) -> Vec<f32> {
    let mut scene = empty_room(6.0, 6.0);
    scene.objects.push(box_object(
        1,
        "wardrobe1",
        [0.6, 0.0, 0.0],
        0.0,
        [0.6, 1.2, 2.0],
        false,
    ));
    let config = SimConfig {
        root_assist_push_limit: push_limit,
        ..config_at([0.0, 0.0], 0.0)
    };
    let mut world = World::from_scene(&scene, &config).unwrap();
    let mut motion = stand([0.0, 0.0], 0.0, 10);
    motion.extend(walk([0.0, 0.0], [0.7, 0.0], 0.8));
    let last = *motion.last().unwrap();
    motion.extend(std::iter::repeat_n(last, 40));
    run(&mut world, &motion)
        .iter()
        .map(|fb| fb.assist_force[0].hypot(fb.assist_force[1]) / fb.body_weight)
        .collect()
}

#[test]
fn regression_the_root_assist_pressed_the_body_into_a_shelf_with_several_body_weights() {
    let unlimited = pushing_into_a_wardrobe(f32::INFINITY);
    let limited = pushing_into_a_wardrobe(0.5);
    let held = |f: &[f32]| f[f.len() - 20..].iter().sum::<f32>() / 20.0;
    eprintln!(
        "pushed into the wardrobe: {:.2} body weights unlimited, {:.2} limited to 0.5",
        held(&unlimited),
        held(&limited)
    );
    assert!(held(&unlimited) > 1.5, "unlimited: {:.2}", held(&unlimited));
    // The implicit damper's share makes the exerted force differ a little from the aim.
    assert!(held(&limited) < 0.55, "limited: {:.2}", held(&limited));
}

/// What the root assist does in a scripted 6 m walk at 1.2 m/s on the simulator's own
/// skeleton (docs/results.md, "Honest forces"; `-- --nocapture` prints the figures): it
/// brakes a body its legs push forward, and the floor's reported contact forces carry none
/// of that push, because they leave friction out (docs/simulator.md, Feedback).
#[test]
fn a_scripted_walk_is_braked_by_the_root_assist_and_the_floors_friction_goes_unreported() {
    let scene = empty_room(10.0, 6.0);
    let walk_with = |push_limit: f32| {
        let config = SimConfig {
            root_assist_push_limit: push_limit,
            ..config_at([-3.0, 0.0], 0.0)
        };
        let mut world = World::from_scene(&scene, &config).unwrap();
        let mut motion = stand([-3.0, 0.0], 0.0, 10);
        motion.extend(walk([-3.0, 0.0], [3.0, 0.0], 1.2));
        run(&mut world, &motion)
    };
    let feedback = walk_with(f32::INFINITY);
    let weight = feedback[0].body_weight;
    let steady = &feedback[30..feedback.len() - 20];
    let mean =
        |f: &dyn Fn(&Feedback) -> f32| steady.iter().map(f).sum::<f32>() / steady.len() as f32;
    let magnitude = mean(&|fb| norm(fb.assist_force) / weight);
    let forward = mean(&|fb| fb.assist_force[0] / weight);
    let floor_forward = mean(&|fb| {
        fb.contacts
            .iter()
            .filter(|c| c.object == "floor")
            .map(|c| c.force[0])
            .sum::<f32>()
            / weight
    });
    let overshoot = |fb: &[Feedback]| fb.last().unwrap().joints[0][0] - 3.0;
    let limited = walk_with(0.5);
    eprintln!(
        "scripted walk: assist {magnitude:.2} body weights on average, {forward:+.2} forward; \
         floor {floor_forward:+.3} forward; end {:+.3} m past the goal, {:+.3} m with a 0.5 \
         push limit",
        overshoot(&feedback),
        overshoot(&limited)
    );
    assert!(forward < -0.1, "the assist brakes: {forward}");
    assert!(
        floor_forward.abs() < 0.01,
        "no friction in the contacts: {floor_forward}"
    );
    assert!(magnitude > 0.3, "{magnitude}");
    assert!(overshoot(&limited).abs() < 0.1, "{}", overshoot(&limited));
}

#[test]
fn with_the_root_assist_off_its_force_is_zero_and_the_body_is_not_held() {
    let off = SimConfig {
        root_linear_assist: SimConfig::default().root_linear_assist.scaled(0.0),
        root_angular_assist: SimConfig::default().root_angular_assist.scaled(0.0),
        ..config_at([0.0, 0.0], 0.0)
    };
    let mut raised = stand([0.0, 0.0], 0.0, 20);
    for frame in raised.iter_mut() {
        for joint in frame.iter_mut() {
            joint[2] += 0.5;
        }
    }
    let mut world = World::from_scene(&empty_room(6.0, 6.0), &off).unwrap();
    let feedback = run(&mut world, &raised);
    assert!(feedback.iter().all(|fb| fb.assist_force == [0.0; 3]));
    // Nothing holds it up: it falls back to the floor.
    let last = feedback.last().unwrap();
    assert!(last.upward_force_from(|o| o == "floor") > 0.5 * last.body_weight);
}

/// A counter with a light box on it, the agent standing in front facing +X.
fn counter_scene() -> bibo_core::scene::Scene {
    let mut scene = empty_room(6.0, 6.0);
    scene.objects.push(box_object(
        1,
        "counter1",
        [0.85, 0.0, 0.0],
        0.0,
        [0.8, 1.2, 0.95],
        false,
    ));
    scene.objects.push(box_object(
        2,
        "box1",
        [0.6, 0.0, 0.95],
        0.0,
        [0.3, 0.3, 0.3],
        true,
    ));
    scene
}

#[test]
fn a_two_hand_lift_raises_a_dynamic_box_by_more_than_a_quarter_metre() {
    let scene = counter_scene();
    let start = [0.2, 0.0];
    let mut world = World::from_scene(&scene, &config_at(start, 0.0)).unwrap();
    let standing = stand(start, 0.0, 1)[0];
    let grip = |x: f32, y: f32, z: f32| {
        let left = reach(&standing, Side::Left, [x, y, z], [0.0, 1.0, -1.0]);
        reach(&left, Side::Right, [x, -y, z], [0.0, -1.0, -1.0])
    };
    // Raise the hands clear of the counter, open them beside the box, close onto its sides
    // (pressing 4 cm in), lift 0.4 m, hold.
    let raised = grip(0.35, 0.26, 1.3);
    let open = grip(0.6, 0.26, 1.1);
    let closed = grip(0.6, 0.15, 1.1);
    let lifted = grip(0.6, 0.15, 1.5);
    let mut motion = stand(start, 0.0, 5);
    motion.extend(transition(&standing, &raised, 15));
    motion.extend(transition(&raised, &open, 10));
    motion.extend(transition(&open, &closed, 10));
    motion.extend(transition(&closed, &lifted, 30));
    motion.extend(std::iter::repeat_n(lifted, 10));
    let feedback = run(&mut world, &motion);
    let start_z = feedback[0].object("box1").unwrap().position[2];
    let last = feedback.last().unwrap();
    let rise = last.object("box1").unwrap().position[2] - start_z;
    assert!(rise > 0.25, "box rose {rise} m; last: {last:?}");
    assert!(
        last.held.contains(&"box1".to_string()),
        "held: {:?}",
        last.held
    );
    assert!(last.force_between("left_hand", "box1").is_some());
    assert!(last.force_between("right_hand", "box1").is_some());
    assert!(!last.fallen);
}

#[test]
fn a_hand_reach_touches_the_object_with_the_right_hand_under_force() {
    let mut scene = empty_room(6.0, 6.0);
    scene.objects.push(box_object(
        1,
        "cabinet1",
        [0.65, -0.3, 0.0],
        0.0,
        [0.3, 0.4, 1.2],
        false,
    ));
    let mut world = World::from_scene(&scene, &config_at([0.0, 0.0], 0.0)).unwrap();
    let standing = stand([0.0, 0.0], 0.0, 1)[0];
    // Fingertips 2 cm into the cabinet's front face (x = 0.5), forearm pointing forward.
    let hand = hand_center_for_tip([0.52, -0.25, 1.1], [1.0, 0.0, -0.2]);
    let touching = reach(&standing, Side::Right, hand, [0.0, -1.0, -1.0]);
    let mut motion = transition(&standing, &touching, 25);
    motion.extend(std::iter::repeat_n(touching, 15));
    let feedback = run(&mut world, &motion);
    let last = feedback.last().unwrap();
    let force = last
        .force_between("right_hand", "cabinet1")
        .unwrap_or_else(|| panic!("no right-hand contact: {:?}", last.contacts));
    assert!(norm(force) > 5.0, "force {force:?}");
    // The cabinet pushes the hand back (-X).
    assert!(force[0] < 0.0, "force {force:?}");
    assert!(last.force_between("left_hand", "cabinet1").is_none());
    let wrist = last.joints[Joint::RightWrist as usize];
    assert!((wrist[0] - 0.5).abs() < 0.25, "wrist {wrist:?}");
}

#[test]
fn a_limp_humanoid_collapses_and_the_fall_flag_rises() {
    // No joint springs and no root assist: nothing holds the body up.
    let limp = bibo_sim::Gains { kp: 0.0, kd: 1.0 };
    let config = SimConfig {
        leg_gains: limp,
        ankle_gains: limp,
        spine_gains: limp,
        head_gains: limp,
        arm_gains: limp,
        root_linear_assist: limp,
        root_angular_assist: limp,
        ..SimConfig::default()
    };
    let mut world = World::from_scene(&empty_room(6.0, 6.0), &config).unwrap();
    let feedback = run(&mut world, &stand([0.0, 0.0], 0.0, 60));
    assert!(!feedback[0].fallen);
    let last = feedback.last().unwrap();
    assert!(
        last.fallen,
        "pelvis {} tilt {}",
        last.pelvis_height, last.torso_tilt
    );
    assert!(last.pelvis_height < 0.6, "pelvis {}", last.pelvis_height);
}

#[test]
fn walking_and_turning_along_the_benchmark_aisle_keeps_the_humanoid_up_and_the_books_put() {
    let scene = bibo_sim::testing::cluttered_room(60, 10);
    let mut world = World::from_scene(&scene, &config_at([-3.0, 0.0], 0.0)).unwrap();
    let mut motion = walk([-3.0, 0.0], [3.0, 0.0], 1.0);
    motion.extend(turn([3.0, 0.0], 0.0, PI, 30));
    let feedback = run(&mut world, &motion);
    assert!(feedback.iter().all(|f| !f.fallen));
    let last = feedback.last().unwrap();
    assert!(
        (last.root.position[0] - 3.0).abs() < 0.15,
        "ended at {:?}",
        last.root.position
    );
    assert_eq!(last.objects.len(), 10);
    for (o, start) in last.objects.iter().zip(&feedback[0].objects) {
        let moved = norm([
            o.pose.position[0] - start.pose.position[0],
            o.pose.position[1] - start.pose.position[1],
            o.pose.position[2] - start.pose.position[2],
        ]);
        assert!(moved < 0.01, "{} moved {moved} m", o.name);
    }
}

#[test]
fn a_longer_legged_reference_still_stands_on_the_floor() {
    // The reference's thighs and shins are 15 % longer than the simulator's (same feet).
    let scene = empty_room(6.0, 6.0);
    let mut world = World::from_scene(&scene, &config_at([0.0, 0.0], 0.0)).unwrap();
    let mut tall = stand([0.0, 0.0], 0.0, 1)[0];
    let (hip, knee, ankle) = (
        tall[Joint::LeftHip as usize][2],
        tall[Joint::LeftKnee as usize][2],
        tall[Joint::LeftAnkle as usize][2],
    );
    let (thigh, shin) = (0.15 * (hip - knee), 0.15 * (knee - ankle));
    for j in Joint::ALL {
        tall[j as usize][2] += match j {
            Joint::LeftAnkle | Joint::RightAnkle | Joint::LeftFoot | Joint::RightFoot => 0.0,
            Joint::LeftKnee | Joint::RightKnee => shin,
            _ => thigh + shin,
        };
    }
    let feedback = run(&mut world, &vec![tall; 60]);
    let last = feedback.last().unwrap();
    let weight = bibo_sim::body::total_mass() * 9.81;
    let floor_up: f32 = last
        .contacts
        .iter()
        .filter(|c| c.object == "floor")
        .map(|c| c.force[2])
        .sum();
    assert!(
        (floor_up - weight).abs() < 0.05 * weight,
        "floor {floor_up} N"
    );
    assert!(feedback.iter().all(|f| !f.fallen));
}

/// Mean and worst distance between executed and reference joints over a run.
fn tracking_error(reference: &[JointPositions], feedback: &[Feedback]) -> (f32, f32) {
    let mut sum = 0.0;
    let mut worst: f32 = 0.0;
    let mut count = 0;
    for (r, f) in reference.iter().zip(feedback) {
        for (a, b) in r.iter().zip(&f.joints) {
            let e = norm([a[0] - b[0], a[1] - b[1], a[2] - b[2]]);
            sum += e;
            worst = worst.max(e);
            count += 1;
        }
    }
    (sum / count as f32, worst)
}

#[test]
fn walking_tracks_the_reference_joints_closely() {
    let scene = empty_room(8.0, 6.0);
    let mut world = World::from_scene(&scene, &config_at([-2.0, 0.0], 0.0)).unwrap();
    let motion = walk([-2.0, 0.0], [2.0, 0.0], 1.0);
    let feedback = run(&mut world, &motion);
    let (mean, worst) = tracking_error(&motion, &feedback);
    println!("walking tracking error: mean {mean:.4} m, worst {worst:.4} m");
    assert!(mean < 0.05, "mean error {mean} m");
    assert!(worst < 0.2, "worst error {worst} m");
}

#[test]
fn one_hand_touching_a_box_that_rests_on_the_counter_does_not_hold_it() {
    let scene = counter_scene();
    let start = [0.2, 0.0];
    let mut world = World::from_scene(&scene, &config_at(start, 0.0)).unwrap();
    let standing = stand(start, 0.0, 1)[0];
    // The right hand comes down onto the box's top and rests there, pressing lightly.
    let above = reach(
        &standing,
        Side::Right,
        [0.6, -0.02, 1.35],
        [0.0, -1.0, -1.0],
    );
    let on_top = reach(
        &standing,
        Side::Right,
        [0.6, -0.02, 1.24],
        [0.0, -1.0, -1.0],
    );
    let mut motion = transition(&standing, &above, 20);
    motion.extend(transition(&above, &on_top, 10));
    motion.extend(std::iter::repeat_n(on_top, 10));
    let feedback = run(&mut world, &motion);
    let touching: Vec<&Feedback> = feedback
        .iter()
        .filter(|f| f.force_between("right_hand", "box1").is_some())
        .collect();
    assert!(
        touching.len() >= 5,
        "the hand touched the box in {} frames",
        touching.len()
    );
    assert!(
        touching.iter().all(|f| f.held.is_empty()),
        "{:?}",
        touching.last().unwrap().held
    );
}
