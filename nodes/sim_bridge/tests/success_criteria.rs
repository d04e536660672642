//! The paper's success criteria (section 4.1) judged on simulated episodes: scripted
//! references (made here by code) run through the physics, the feedback goes through
//! `Feedback::to_frame_state` into `bibo_tasks`' evaluator with tasks in the paper's JSON
//! format and the default (the paper's) thresholds.
//!
//! The scene is a generated living room of the default dataset (`bibo_scene`, seed 0), so the
//! furniture geometry (seat parts, fronts, heights) is the dataset's, not made up for the test.

use std::f32::consts::PI;

use bibo_core::scene::{Scene, SceneObject};
use bibo_scene::{build_scene, GenOptions};
use bibo_sim::testing::{
    bend_over, blend, lie_down, reach, sit_down, stand, transition, turn, walk, Side,
};
use bibo_sim::{Feedback, JointPositions, SimConfig, StartPose, World};
use bibo_tasks::success::{evaluate_episode, Criteria, EpisodeReport, FrameState};

/// The default dataset's scene `index` (what `generate_scenes` writes for 100 scenes, seed 0).
fn generated(index: usize) -> Scene {
    let opts = GenOptions {
        count: 100,
        seed: 0,
        living_room_share: 0.5,
    };
    build_scene(&opts, index)
}

fn object<'s>(scene: &'s Scene, name: &str) -> &'s SceneObject {
    scene
        .objects
        .iter()
        .find(|o| o.name == name)
        .unwrap_or_else(|| panic!("{} has no {name}", scene.name))
}

/// A point given in an object's frame (x front, y left), in the world.
fn world_of(o: &SceneObject, local: [f32; 3]) -> [f32; 3] {
    let (s, c) = o.placement.yaw.sin_cos();
    let p = o.placement.position;
    [
        p[0] + c * local[0] - s * local[1],
        p[1] + s * local[0] + c * local[1],
        p[2] + local[2],
    ]
}

fn simulate(scene: &Scene, start: [f32; 2], yaw: f32, motion: &[JointPositions]) -> Vec<Feedback> {
    simulate_grasping(scene, start, yaw, motion, None)
}

/// Steps `motion`, asking both hands onto `grasp` (object name, until frame index) if given.
fn simulate_grasping(
    scene: &Scene,
    start: [f32; 2],
    yaw: f32,
    motion: &[JointPositions],
    grasp: Option<(&str, usize)>,
) -> Vec<Feedback> {
    let config = SimConfig {
        start: StartPose {
            position: start,
            yaw,
        },
        ..SimConfig::default()
    };
    let mut world = World::from_scene(scene, &config).expect("scene builds");
    let feedback: Vec<Feedback> = motion
        .iter()
        .enumerate()
        .map(|(i, frame)| {
            world.request_grasp(grasp.filter(|(_, until)| i < *until).map(|(o, _)| o));
            world.step_frame(frame).expect("steps")
        })
        .collect();
    assert!(feedback.iter().all(|f| !f.fallen), "the humanoid fell");
    feedback
}

fn judge(task_json: &str, scene: &Scene, feedback: &[Feedback]) -> EpisodeReport {
    let task = bibo_tasks::parse_task(task_json).expect("task parses");
    let frames: Vec<FrameState> = feedback.iter().map(Feedback::to_frame_state).collect();
    evaluate_episode(&task, scene, Criteria::default(), &frames).expect("task resolves")
}

/// `livingroom_0003`: sofa1 against the west wall facing +X with coffee table1 0.45 m in front
/// of it (covering the seat's middle), bookshelf1 on the north wall with trinket2 on its third
/// board at 1.33 m.
fn living_room() -> Scene {
    let scene = generated(3);
    assert_eq!(scene.name, "livingroom_0003");
    scene
}

const SIT_ON_SOFA: &str =
    r#"{"prompt": "Sit on the sofa", "mission": [[{"object": "sofa1", "type": "sit"}]]}"#;

/// Walks to the free end of sofa1's seat (beside the coffee table), turns round and either
/// sits down or keeps standing there.
fn sofa_episode(scene: &Scene, sit: bool) -> Vec<Feedback> {
    let sofa = object(scene, "sofa1");
    let seat = sofa.part("seat").expect("a generated sofa has a seat");
    let front_edge = seat.center[0] + seat.size[0] / 2.0;
    let seat_top = sofa.placement.position[2] + seat.center[2] + seat.size[2] / 2.0;
    // Beside the coffee table, 0.25 m in from the seat's left end.
    let lateral = seat.center[1] + seat.size[1] / 2.0 - 0.25;
    let xy = |x: f32| {
        let p = world_of(sofa, [x, lateral, 0.0]);
        [p[0], p[1]]
    };
    let (start, feet) = (xy(front_edge + 1.2), xy(front_edge + 0.25));
    let facing_sofa = sofa.placement.yaw + PI;
    let mut motion = stand(start, facing_sofa, 5);
    motion.extend(walk(start, feet, 1.0));
    motion.extend(turn(feet, facing_sofa, sofa.placement.yaw + 2.0 * PI, 30));
    let last = if sit {
        // The pelvis joint where this body's pelvis and thighs rest on a rigid seat.
        let pelvis = world_of(sofa, [front_edge - 0.3, lateral, 0.0]);
        let seated = sit_down(
            feet,
            sofa.placement.yaw,
            [pelvis[0], pelvis[1], seat_top + 0.155],
            40,
        );
        let last = *seated.last().unwrap();
        motion.extend(seated);
        last
    } else {
        *motion.last().unwrap()
    };
    motion.extend(std::iter::repeat_n(last, 45));
    simulate(scene, start, facing_sofa, &motion)
}

#[test]
fn standing_in_front_of_the_sofa_without_sitting_fails_sit() {
    let scene = living_room();
    let feedback = sofa_episode(&scene, false);
    let report = judge(SIT_ON_SOFA, &scene, &feedback);
    assert!(report.reached, "{report:?}");
    assert!(!report.success, "{report:?}");
}

/// The issue's acceptance case: a scripted walk to the sofa and sit-down satisfies sit.
#[test]
fn walking_to_the_sofa_and_sitting_down_satisfies_sit() {
    let scene = living_room();
    let feedback = sofa_episode(&scene, true);
    let report = judge(SIT_ON_SOFA, &scene, &feedback);
    assert!(report.success, "{report:?}");
}

/// Regression: sit measured the pelvis root joint, which a seated body holds about 0.16 m
/// above a rigid seat (0.09 m above the hip joints, HumanML3D's offset, carried by the
/// thigh capsules of 0.07 m radius), so no physical sit could pass. Sit now measures the
/// hips, as the paper says; this pins each part of the criterion in the simulator.
#[test]
fn regression_sit_judged_the_pelvis_root_instead_of_the_hips() {
    use bibo_tasks::geometry::{angle, parts_distance, Pose};
    use bibo_tasks::success::criteria::torso_front;

    let scene = living_room();
    let feedback = sofa_episode(&scene, true);
    assert!(judge(SIT_ON_SOFA, &scene, &feedback).success);
    let sofa = object(&scene, "sofa1");
    let pose = Pose::of_placement(sofa);
    let seat = [sofa.part("seat").unwrap()];
    let seat_top = seat[0].center[2] + seat[0].size[2] / 2.0;
    let front = world_of(sofa, [1.0, 0.0, 0.0]);
    let front = [
        front[0] - sofa.placement.position[0],
        front[1] - sofa.placement.position[1],
        0.0,
    ];
    for fb in &feedback[feedback.len() - 30..] {
        let state = fb.to_frame_state();
        let up: [f32; 3] = state
            .contacts
            .iter()
            .filter(|c| c.body <= 2 && c.object.as_deref() == Some("sofa1"))
            .fold([0.0; 3], |a, c| {
                [a[0] + c.force[0], a[1] + c.force[1], a[2] + c.force[2]]
            });
        assert!(
            up[2] > 300.0 && angle(up, [0.0, 0.0, 1.0]) < PI / 4.0,
            "force {up:?}"
        );
        let torso = torso_front(&state);
        assert!(
            angle([torso[0], torso[1], 0.0], front) < PI / 4.0,
            "torso {torso:?}"
        );
        for hip in [1, 2] {
            let d = parts_distance(state.joints[hip], &pose, &seat);
            assert!(d <= 0.1, "hip {hip} {d} m from the seat");
        }
        let pelvis_above = state.joints[0][2] - seat_top;
        assert!(
            (0.12..0.2).contains(&pelvis_above),
            "pelvis {pelvis_above} m above the seat"
        );
    }
}

const SLEEP_ON_BED: &str =
    r#"{"prompt": "Have a nap on the bed", "mission": [[{"object": "bed1", "type": "sleep"}]]}"#;

/// `bedroom_0000`: bed1 (2.14 × 1.6 m, mattress top at 0.43 m) with its headboard on the
/// north wall and free floor along its east side.
fn bedroom() -> Scene {
    let scene = generated(0);
    assert_eq!(scene.name, "bedroom_0000");
    scene
}

/// Walks up to bed1's east side, sits on its edge, swings the legs up as it turns to face
/// the foot end and lies back, the pelvis on the mattress's middle and the head towards the
/// pillow on that side (the ground-truth planner's sleep targets), then lies still.
fn bed_episode(scene: &Scene) -> (Vec<Feedback>, usize) {
    let bed = object(scene, "bed1");
    let mattress = bed
        .part("mattress")
        .expect("a generated bed has a mattress");
    let top = bed.placement.position[2] + mattress.center[2] + mattress.size[2] / 2.0;
    let side = mattress.center[1] + mattress.size[1] / 2.0;
    let pillow = bed
        .part("left pillow")
        .expect("a 1.6 m bed has two pillows");
    let along = mattress.center[0];
    let xy = |y: f32| {
        let p = world_of(bed, [along, y, 0.0]);
        [p[0], p[1]]
    };
    let (start, feet) = (xy(side + 1.2), xy(side + 0.25));
    let facing_bed = bed.placement.yaw - PI / 2.0;
    let sit_yaw = bed.placement.yaw + PI / 2.0;
    let mut motion = stand(start, facing_bed, 5);
    motion.extend(walk(start, feet, 1.0));
    motion.extend(turn(feet, facing_bed, sit_yaw, 30));
    let edge = world_of(bed, [along, side - 0.3, 0.0]);
    let seated = sit_down(feet, sit_yaw, [edge[0], edge[1], top + 0.155], 40);
    let last_seated = *seated.last().unwrap();
    motion.extend(seated);
    motion.extend(std::iter::repeat_n(last_seated, 10));
    let lying = world_of(bed, [along, pillow.center[1], 0.0]);
    let lie = lie_down(
        &last_seated,
        sit_yaw,
        [lying[0], lying[1], top + 0.08],
        bed.placement.yaw,
        pillow.size[2],
        80,
    );
    let last = *lie.last().unwrap();
    motion.extend(lie);
    let lying_from = motion.len();
    motion.extend(std::iter::repeat_n(last, 60));
    let feedback = simulate(scene, start, facing_bed, &motion);
    (feedback, lying_from)
}

/// Issue #26's sleep mechanism: a scripted lie-down on a generated bed meets the sleep
/// criterion (joints on the mattress, force on the body from below, torso facing up) and
/// the mattress, not the root assist, carries the lying body.
#[test]
fn a_scripted_lie_down_on_a_generated_bed_satisfies_sleep_with_the_mattress_carrying_the_body() {
    let scene = bedroom();
    let (feedback, lying_from) = bed_episode(&scene);
    let report = judge(SLEEP_ON_BED, &scene, &feedback);
    let lying = &feedback[lying_from + 20..];
    let weight = feedback[0].body_weight;
    let support: Vec<f32> = lying
        .iter()
        .map(|fb| fb.upward_force_from(|o| o == "bed1") / weight)
        .collect();
    let assist_up: Vec<f32> = lying.iter().map(|fb| fb.assist_force[2] / weight).collect();
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    eprintln!(
        "lying: the bed carries {:.2} body weights (min {:.2}, max {:.2}), the assist {:+.2} upward",
        mean(&support),
        support.iter().cloned().fold(f32::INFINITY, f32::min),
        support.iter().cloned().fold(0.0, f32::max),
        mean(&assist_up),
    );
    assert!(report.success, "{report:?}");
    for (k, s) in support.iter().enumerate() {
        assert!(
            (0.6..=1.3).contains(s),
            "frame {}: the bed carries {s:.2} body weights",
            lying[k].frame
        );
    }
}

const TOUCH_TRINKET_RIGHT: &str = r#"{"prompt": "Touch the trinket on the shelf with your right hand", "mission": [[{"object": "trinket2", "type": "touch", "hand": "right"}]]}"#;
const TOUCH_TRINKET_LEFT: &str = r#"{"prompt": "Touch the trinket on the shelf with your left hand", "mission": [[{"object": "trinket2", "type": "touch", "hand": "left"}]]}"#;

/// Stands in front of bookshelf1 and lays the right palm on trinket2's top (pressing 1 cm
/// in), or stops the hand `short_by` metres before and above it.
fn trinket_episode(scene: &Scene, short_by: f32) -> Vec<Feedback> {
    let shelf = object(scene, "bookshelf1");
    let trinket = object(scene, "trinket2");
    let yaw = shelf.placement.yaw + PI;
    // 0.3 m in front of the shelf's front face, the right shoulder near the trinket.
    let front = world_of(shelf, [shelf.size[0] / 2.0 + 0.3, 0.0, 0.0]);
    let (s, c) = yaw.sin_cos();
    let t = trinket.placement.position;
    // Along the facing direction as in front, across it as the trinket, shifted 0.25 m left
    // so the right arm reaches in diagonally, clear of the shelf's side panel.
    let along = (front[0] - t[0]) * c + (front[1] - t[1]) * s;
    let start = [t[0] + along * c - 0.25 * s, t[1] + along * s + 0.25 * c];
    let standing = stand(start, yaw, 1)[0];
    let top = t[2] + trinket.size[2];
    // Palm down on the top, pressing 1 cm in (the hand box is 4 cm thick).
    let hand = [
        t[0] - short_by * c,
        t[1] - short_by * s,
        top + 0.02 - 0.01 + short_by,
    ];
    let above = [hand[0], hand[1], hand[2] + 0.1];
    // First up in front of the shelf, so the hand comes in over the board, not under it.
    let in_front = [hand[0] - 0.3 * c, hand[1] - 0.3 * s, hand[2] + 0.1];
    // The elbow bends up and to the left, so the forearm comes down onto the trinket over
    // the board's front edge and away from the shelf's side panel.
    let pole = [-s, c, 1.0];
    let raised = reach(&standing, Side::Right, in_front, pole);
    let over = reach(&standing, Side::Right, above, pole);
    let touching = reach(&standing, Side::Right, hand, pole);
    let mut motion = transition(&standing, &raised, 25);
    motion.extend(transition(&raised, &over, 15));
    motion.extend(transition(&over, &touching, 10));
    motion.extend(std::iter::repeat_n(touching, 45));
    simulate(scene, start, yaw, &motion)
}

#[test]
fn a_right_hand_reach_onto_the_trinket_satisfies_touch_with_the_right_hand_only() {
    let scene = living_room();
    let feedback = trinket_episode(&scene, 0.0);
    let last = feedback.last().unwrap();
    println!("contacts {:?}", last.contacts);
    let right = judge(TOUCH_TRINKET_RIGHT, &scene, &feedback);
    assert!(right.success, "{right:?}");
    let left = judge(TOUCH_TRINKET_LEFT, &scene, &feedback);
    assert!(!left.success, "{left:?}");
}

#[test]
fn a_reach_that_stops_short_of_the_trinket_fails_touch() {
    let scene = living_room();
    let feedback = trinket_episode(&scene, 0.12);
    let report = judge(TOUCH_TRINKET_RIGHT, &scene, &feedback);
    assert!(report.reached, "{report:?}");
    assert!(!report.success, "{report:?}");
}

const LIFT_PLANT: &str = r#"{"prompt": "Pick up the plant by the wall", "mission": [[{"object": "large plant container1", "type": "lift"}]]}"#;

/// Stands in front of large plant container1, bends over, squeezes its plant box between
/// the hands (4 cm in from each side), then raises the hands by `rise` while straightening
/// up the fraction `straighten` (0: stay bent, 1: stand) of the way.
fn plant_lift_episode(scene: &Scene, rise: f32, straighten: f32) -> Vec<Feedback> {
    let (motion, feet, yaw) = plant_lift_motion(scene, rise, straighten, -0.04);
    simulate(scene, feet, yaw, &motion)
}

/// The motion of [`plant_lift_episode`], the hands closing to `close` off the plant box's
/// sides (negative: in), and where it starts (feet, yaw).
fn plant_lift_motion(
    scene: &Scene,
    rise: f32,
    straighten: f32,
    close: f32,
) -> (Vec<JointPositions>, [f32; 2], f32) {
    let plant = object(scene, "large plant container1");
    let body = plant
        .part("plant")
        .expect("a large plant container has a plant part");
    let centre = world_of(plant, [0.0, 0.0, body.center[2]]);
    // Face the plant from its front (+X of its frame), the ankles 0.55 m from its centre.
    let yaw = plant.placement.yaw + PI;
    let (s, c) = yaw.sin_cos();
    let feet = [centre[0] - 0.55 * c, centre[1] - 0.55 * s];
    let standing = stand(feet, yaw, 1)[0];
    let bent = bend_over(feet, yaw, [feet[0] - 0.2 * c, feet[1] - 0.2 * s, 0.7], 0.9);
    let side = body.size[1] / 2.0;
    let (left, right) = ([-s, c, 0.0], [s, -c, 0.0]);
    let grip = |frame: &JointPositions, out: f32, lift: f32| {
        let at = |dir: [f32; 3]| {
            [
                centre[0] + dir[0] * (side + out),
                centre[1] + dir[1] * (side + out),
                centre[2] + lift,
            ]
        };
        let l = reach(frame, Side::Left, at(left), [left[0], left[1], -1.0]);
        reach(&l, Side::Right, at(right), [right[0], right[1], -1.0])
    };
    let open = grip(&bent, 0.1, 0.0);
    let closed = grip(&bent, close, 0.0);
    let lifted = grip(&blend(&bent, &standing, straighten), close, rise);
    let mut motion = transition(&standing, &open, 30);
    motion.extend(transition(&open, &closed, 10));
    motion.extend(transition(&closed, &lifted, 30));
    motion.extend(std::iter::repeat_n(lifted, 40));
    (motion, feet, yaw)
}

fn plant_height(feedback: &Feedback) -> f32 {
    feedback
        .object("large plant container1")
        .expect("the plant is dynamic")
        .position[2]
}

#[test]
fn a_two_hand_lift_raises_the_plant_by_more_than_a_quarter_metre_and_satisfies_lift() {
    let scene = living_room();
    let feedback = plant_lift_episode(&scene, 0.45, 1.0);
    let risen = plant_height(feedback.last().unwrap()) - plant_height(&feedback[0]);
    assert!(risen > 0.25, "rose {risen} m");
    let report = judge(LIFT_PLANT, &scene, &feedback);
    assert!(report.success, "{report:?}");
}

#[test]
fn lifting_the_plant_only_a_tenth_of_a_metre_fails_lift() {
    let scene = living_room();
    let feedback = plant_lift_episode(&scene, 0.05, 0.22);
    let risen = plant_height(feedback.last().unwrap()) - plant_height(&feedback[0]);
    assert!((0.08..0.15).contains(&risen), "rose {risen} m");
    let report = judge(LIFT_PLANT, &scene, &feedback);
    assert!(report.reached, "{report:?}");
    assert!(!report.success, "{report:?}");
}

/// The grasp constraint (`bibo_sim::grasp`): arms touching the plant box's sides (1 cm in)
/// and asked onto it engage the grasp, which raises it over 0.25 m and holds it 2 s; asked
/// no longer, it lets go. Never asked, it never engages.
#[test]
fn a_grasp_asked_for_holds_the_plant_up_two_seconds_and_lets_go_when_no_longer_asked() {
    let scene = living_room();
    let name = "large plant container1";
    let (mut motion, feet, yaw) = plant_lift_motion(&scene, 0.45, 1.0, -0.01);
    let held_until = motion.len();
    let last = *motion.last().unwrap();
    motion.extend(std::iter::repeat_n(last, 60));
    let start = |f: &[Feedback]| plant_height(&f[0]);
    // Not asked for: no grasp, whatever the hands touch.
    let loose = simulate_grasping(&scene, feet, yaw, &motion, None);
    assert!(loose.iter().all(|f| f.grasped.is_none()));
    // Asked for: engaged, up, held for the last 40 frames (2 s) of the request.
    let gripped = simulate_grasping(&scene, feet, yaw, &motion, Some((name, held_until)));
    for f in &gripped[held_until - 40..held_until] {
        assert_eq!(f.grasped.as_deref(), Some(name), "frame {}", f.frame);
        let rose = plant_height(f) - start(&gripped);
        assert!(rose > 0.25, "frame {}: {rose} m up", f.frame);
    }
    let report = judge(LIFT_PLANT, &scene, &gripped[..held_until]);
    assert!(report.success, "{report:?}");
    // Asked no longer: let go (the squeezing forearms still hold it by friction).
    assert!(gripped[held_until..].iter().all(|f| f.grasped.is_none()));
}
