//! Criteria and mission tests on states built here: the synthetic skeleton posed standing,
//! sitting or lying, plus contacts and object poses.

use super::synthetic::{lying, sitting, standing};
use super::*;
use crate::model::{Hand, Interaction, InteractionType, Task};
use bibo_core::scene::{parts_bounds, BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_core::skeleton::{Joint, NUM_JOINTS};
use std::f32::consts::{FRAC_PI_2, PI};

fn frame(joints: [[f32; 3]; NUM_JOINTS], contacts: Vec<Contact>) -> FrameState {
    FrameState {
        frame: 0,
        joints,
        contacts,
        objects: vec![],
    }
}

fn contact(body: Joint, object: &str, force: [f32; 3]) -> Contact {
    Contact {
        body: body as usize,
        object: Some(object.into()),
        force,
        point: [0.0; 3],
    }
}

fn part(name: &str, x: [f32; 2], y: [f32; 2], z: [f32; 2]) -> BoxPart {
    BoxPart {
        name: name.into(),
        center: [
            (x[0] + x[1]) / 2.0,
            (y[0] + y[1]) / 2.0,
            (z[0] + z[1]) / 2.0,
        ],
        size: [x[1] - x[0], y[1] - y[0], z[1] - z[0]],
    }
}

fn object(
    id: u32,
    name: &str,
    category: &str,
    at: [f32; 3],
    yaw: f32,
    parts: Vec<BoxPart>,
) -> SceneObject {
    let (lo, hi) = parts_bounds(&parts).unwrap();
    SceneObject {
        id,
        name: name.into(),
        category: category.into(),
        placement: Placement { position: at, yaw },
        size: std::array::from_fn(|k| hi[k] - lo[k]),
        parts,
        dynamic: false,
        parent: None,
    }
}

fn cube(id: u32, name: &str, category: &str, at: [f32; 3], s: f32) -> SceneObject {
    object(
        id,
        name,
        category,
        at,
        0.0,
        vec![part(
            "body",
            [-s / 2.0, s / 2.0],
            [-s / 2.0, s / 2.0],
            [0.0, s],
        )],
    )
}

/// A sofa at the origin facing +X (seat top 0.45), a bed at x=5 with its head at -X and its
/// mattress top at 0.5, a TV at (0, 4) facing -Y, a cup on a side table next to the sofa,
/// two book stacks, a storage box.
fn scene() -> Scene {
    let sofa = object(
        0,
        "sofa1",
        "sofa",
        [0.0, 0.0, 0.0],
        0.0,
        vec![
            part("seat", [-0.25, 0.45], [-0.8, 0.8], [0.0, 0.45]),
            part("backrest", [-0.45, -0.25], [-0.8, 0.8], [0.0, 0.9]),
            part("left armrest", [-0.45, 0.45], [0.8, 1.0], [0.0, 0.6]),
            part("right armrest", [-0.45, 0.45], [-1.0, -0.8], [0.0, 0.6]),
        ],
    );
    let bed = object(
        1,
        "bed1",
        "bed",
        [5.0, 0.0, 0.0],
        0.0,
        vec![
            part("headboard", [-1.05, -0.97], [-0.7, 0.7], [0.0, 1.0]),
            part("frame", [-0.97, 1.05], [-0.7, 0.7], [0.0, 0.3]),
            part("mattress", [-0.97, 1.05], [-0.7, 0.7], [0.3, 0.5]),
        ],
    );
    let tv = object(
        2,
        "tv1",
        "tv",
        [0.0, 4.0, 0.5],
        -FRAC_PI_2,
        vec![part("screen", [-0.03, 0.03], [-0.6, 0.6], [0.0, 0.7])],
    );
    let table = cube(3, "side table1", "side table", [0.0, 1.3, 0.0], 0.5);
    let cup = cube(4, "cup1", "cup", [0.0, 1.3, 0.5], 0.08);
    let books1 = cube(5, "book stack1", "book stack", [-3.0, 0.0, 0.0], 0.2);
    let books2 = cube(6, "book stack2", "book stack", [-3.0, 2.0, 0.0], 0.2);
    let crate_ = object(
        7,
        "storage box1",
        "storage box",
        [2.0, -3.0, 0.0],
        0.0,
        vec![part("box", [-0.15, 0.15], [-0.2, 0.2], [0.0, 0.3])],
    );
    Scene {
        name: "test".into(),
        room_type: RoomType::LivingRoom,
        floor: vec![[-6.0, -6.0], [8.0, -6.0], [8.0, 6.0], [-6.0, 6.0]],
        wall_height: 2.8,
        objects: vec![sofa, bed, tv, table, cup, books1, books2, crate_],
    }
}

fn held(kind: InteractionType, hand: Option<Hand>, target: &str, f: &FrameState) -> bool {
    let s = scene();
    holds(
        kind,
        hand,
        s.object(target).unwrap(),
        f,
        &Criteria::default(),
    )
}

fn standing_at(x: f32, y: f32, yaw: f32) -> FrameState {
    frame(standing([x, y, 0.9], yaw), vec![])
}

/// Seated on the sofa, facing the sofa's front, pushed up by the seat.
fn seated(force: [f32; 3], yaw: f32, pelvis_z: f32) -> FrameState {
    frame(
        sitting([0.1, 0.0, pelvis_z], yaw),
        vec![contact(Joint::Pelvis, "sofa1", force)],
    )
}

/// Lying on the bed, head towards the headboard (-X), pelvis at `z`.
fn on_bed(z: f32, face_up: bool) -> FrameState {
    let joints = lying([5.2, 0.0, z], [-1.0, 0.0], face_up);
    frame(
        joints,
        vec![
            contact(Joint::Pelvis, "bed1", [0.0, 0.0, 300.0]),
            contact(Joint::Spine2, "bed1", [0.0, 20.0, 200.0]),
        ],
    )
}

/// Standing next to the side table, the right hand on the cup.
fn hand_on_cup(hand: Joint, force: [f32; 3], offset: f32) -> FrameState {
    let mut f = standing_at(0.6, 1.3, FRAC_PI_2);
    f.joints[hand as usize] = [0.0, 1.3 + offset, 0.58];
    f.contacts.push(contact(hand, "cup1", force));
    f
}

#[test]
fn reach_needs_the_pelvis_within_half_a_metre_of_the_footprint() {
    // The book stack's footprint ends at x = -2.9.
    assert!(held(
        InteractionType::Reach,
        None,
        "book stack1",
        &standing_at(-2.5, 0.0, PI)
    ));
    assert!(!held(
        InteractionType::Reach,
        None,
        "book stack1",
        &standing_at(-2.3, 0.0, PI)
    ));
}

#[test]
fn watch_needs_to_stand_in_front_and_face_the_target() {
    // The TV at y = 4 faces -Y; stand at y = 2 looking +Y.
    assert!(held(
        InteractionType::Watch,
        None,
        "tv1",
        &standing_at(0.0, 2.0, FRAC_PI_2)
    ));
    assert!(held(
        InteractionType::Watch,
        None,
        "tv1",
        &standing_at(0.0, 2.0, FRAC_PI_2 + 0.4)
    ));
    assert!(
        !held(
            InteractionType::Watch,
            None,
            "tv1",
            &standing_at(0.0, 2.0, FRAC_PI_2 + 0.6)
        ),
        "off by more than pi/6"
    );
    assert!(
        !held(
            InteractionType::Watch,
            None,
            "tv1",
            &standing_at(0.0, 6.0, -FRAC_PI_2)
        ),
        "behind the screen"
    );
}

#[test]
fn sit_needs_hips_on_the_seat_upward_force_and_a_forward_torso() {
    assert!(held(
        InteractionType::Sit,
        None,
        "sofa1",
        &seated([0.0, 0.0, 400.0], 0.0, 0.52)
    ));
    assert!(
        !held(
            InteractionType::Sit,
            None,
            "sofa1",
            &seated([0.0, 0.0, 0.0], 0.0, 0.52)
        ),
        "no force"
    );
    assert!(
        !held(
            InteractionType::Sit,
            None,
            "sofa1",
            &seated([0.0, 0.0, -400.0], 0.0, 0.52)
        ),
        "force downward"
    );
    assert!(
        !held(
            InteractionType::Sit,
            None,
            "sofa1",
            &seated([300.0, 0.0, 200.0], 0.0, 0.52)
        ),
        "force tilted past pi/4"
    );
    assert!(
        !held(
            InteractionType::Sit,
            None,
            "sofa1",
            &seated([0.0, 0.0, 400.0], PI, 0.52)
        ),
        "facing the backrest"
    );
    assert!(
        !held(
            InteractionType::Sit,
            None,
            "sofa1",
            &seated([0.0, 0.0, 400.0], 0.0, 0.7)
        ),
        "hovering 0.25 m above"
    );
}

#[test]
fn sleep_needs_the_body_on_the_bed_face_up_and_pushed_up() {
    assert!(held(
        InteractionType::Sleep,
        None,
        "bed1",
        &on_bed(0.55, true)
    ));
    assert!(
        !held(InteractionType::Sleep, None, "bed1", &on_bed(0.55, false)),
        "face down"
    );
    assert!(
        !held(InteractionType::Sleep, None, "bed1", &on_bed(0.8, true)),
        "above the mattress"
    );
    let mut legs_off = on_bed(0.55, true);
    legs_off.joints[Joint::LeftAnkle as usize][1] = 1.2;
    assert!(
        !held(InteractionType::Sleep, None, "bed1", &legs_off),
        "a leg off the bed"
    );
    let mut no_force = on_bed(0.55, true);
    no_force.contacts.clear();
    assert!(!held(InteractionType::Sleep, None, "bed1", &no_force));
}

#[test]
fn touch_needs_the_right_hand_near_and_under_force() {
    let ok = hand_on_cup(Joint::RightWrist, [0.0, 0.0, 3.0], 0.0);
    assert!(held(InteractionType::Touch, None, "cup1", &ok));
    assert!(held(InteractionType::Touch, Some(Hand::Right), "cup1", &ok));
    assert!(
        !held(InteractionType::Touch, Some(Hand::Left), "cup1", &ok),
        "wrong hand"
    );
    assert!(
        !held(
            InteractionType::Touch,
            None,
            "cup1",
            &hand_on_cup(Joint::RightWrist, [0.0; 3], 0.0)
        ),
        "no force"
    );
    assert!(
        !held(
            InteractionType::Touch,
            None,
            "cup1",
            &hand_on_cup(Joint::RightWrist, [0.0, 0.0, 3.0], 0.2)
        ),
        "hand 0.16 m away"
    );
}

#[test]
fn regression_fingertips_on_the_object_left_the_wrist_too_far_for_a_touch() {
    // The simulated hand reaches 0.16 m past the wrist: with the fingertips on the cup's
    // +X face the wrist is 0.14 m off it, farther than the criterion's 0.1 m.
    let arm_out = |elbow_dx: f32| {
        let mut f = standing_at(0.6, 1.3, PI);
        let wrist = [0.04 + 0.14, 1.3, 0.54];
        f.joints[Joint::RightWrist as usize] = wrist;
        f.joints[Joint::RightElbow as usize] = [wrist[0] + elbow_dx, wrist[1], wrist[2]];
        f.contacts
            .push(contact(Joint::RightWrist, "cup1", [-3.0, 0.0, 0.0]));
        f
    };
    assert!(
        held(InteractionType::Touch, None, "cup1", &arm_out(0.25)),
        "the forearm points at the cup: the hand's centre is 0.06 m off it"
    );
    assert!(
        !held(InteractionType::Touch, None, "cup1", &arm_out(-0.25)),
        "the forearm points away: the hand's centre is 0.22 m off"
    );
}

#[test]
fn lift_needs_the_lowest_point_above_a_quarter_metre() {
    let with_box = |z: f32, q: [f32; 4]| {
        let mut f = standing_at(2.0, -2.5, -FRAC_PI_2);
        f.objects.push(ObjectState {
            name: "storage box1".into(),
            position: [2.0, -3.0, z],
            orientation: q,
        });
        f
    };
    let level = [0.0, 0.0, 0.0, 1.0];
    assert!(
        !held(
            InteractionType::Lift,
            None,
            "storage box1",
            &standing_at(2.0, -2.5, 0.0)
        ),
        "at rest on the floor"
    );
    assert!(held(
        InteractionType::Lift,
        None,
        "storage box1",
        &with_box(0.3, level)
    ));
    assert!(!held(
        InteractionType::Lift,
        None,
        "storage box1",
        &with_box(0.2, level)
    ));
    // Tipped 90° about Y, the box's far end hangs 0.15 m below its origin.
    let tipped = [0.0, (PI / 4.0).sin(), 0.0, (PI / 4.0).cos()];
    assert!(!held(
        InteractionType::Lift,
        None,
        "storage box1",
        &with_box(0.3, tipped)
    ));
}

fn task(steps: &[&[(&str, InteractionType)]]) -> Task {
    Task {
        prompt: "test".into(),
        mission: steps
            .iter()
            .map(|s| {
                s.iter()
                    .map(|(o, k)| Interaction {
                        object: o.to_string(),
                        kind: *k,
                        hand: None,
                    })
                    .collect()
            })
            .collect(),
    }
}

fn run(t: &Task, frames: &[FrameState]) -> EpisodeReport {
    evaluate_episode(t, &scene(), Criteria::default(), frames).unwrap()
}

fn repeat(f: &FrameState, n: usize) -> Vec<FrameState> {
    vec![f.clone(); n]
}

#[test]
fn a_criterion_must_hold_for_thirty_frames_in_a_row() {
    let t = task(&[&[("sofa1", InteractionType::Sit)]]);
    let sit = seated([0.0, 0.0, 400.0], 0.0, 0.52);
    assert!(!run(&t, &repeat(&sit, 29)).success);
    assert!(run(&t, &repeat(&sit, 30)).success);
    let mut broken = repeat(&sit, 20);
    broken.push(standing_at(3.0, 3.0, 0.0));
    broken.extend(repeat(&sit, 20));
    assert!(
        !run(&t, &broken).success,
        "20 + 20 frames with a break are not 30"
    );
}

#[test]
fn composite_steps_count_only_in_order() {
    use InteractionType::*;
    let t = task(&[&[("book stack1", Reach)], &[("sofa1", Sit)]]);
    let sit = seated([0.0, 0.0, 400.0], 0.0, 0.52);
    let near_books = standing_at(-2.6, 0.0, PI);
    let mut wrong_order = repeat(&sit, 40);
    wrong_order.extend(repeat(&near_books, 40));
    let r = run(&t, &wrong_order);
    assert!(!r.success);
    assert_eq!(r.completed_steps, 1);
    let mut right = repeat(&near_books, 40);
    right.extend(repeat(&sit, 40));
    let r = run(&t, &right);
    assert!(r.success && r.reached);
    assert_eq!(r.matched, vec![vec![5], vec![0]]);
}

#[test]
fn simultaneous_interactions_must_hold_together() {
    use InteractionType::*;
    let t = task(&[&[("sofa1", Sit), ("cup1", Touch)]]);
    let mut both = seated([0.0, 0.0, 400.0], 0.0, 0.52);
    both.joints[Joint::LeftWrist as usize] = [0.0, 1.3, 0.58];
    both.contacts
        .push(contact(Joint::LeftWrist, "cup1", [0.0, 0.0, 2.0]));
    assert!(run(&t, &repeat(&both, 30)).success);
    let mut one_then_other = repeat(&seated([0.0, 0.0, 400.0], 0.0, 0.52), 30);
    one_then_other.extend(repeat(
        &hand_on_cup(Joint::RightWrist, [0.0, 0.0, 3.0], 0.0),
        30,
    ));
    assert!(!run(&t, &one_then_other).success);
}

#[test]
fn wildcards_skip_visited_objects_unless_starred() {
    use InteractionType::*;
    let at_books1 = standing_at(-2.6, 0.0, PI);
    let at_books2 = standing_at(-2.6, 2.0, PI);
    let twice_same = [
        repeat(&at_books1, 30),
        repeat(&standing_at(0.0, -4.0, 0.0), 1),
        repeat(&at_books1, 30),
    ]
    .concat();
    let plain = task(&[&[("book stack", Reach)], &[("book stack", Reach)]]);
    assert!(
        !run(&plain, &twice_same).success,
        "a bare category needs a not-yet-visited object"
    );
    let then_other = [repeat(&at_books1, 30), repeat(&at_books2, 30)].concat();
    let r = run(&plain, &then_other);
    assert!(r.success);
    assert_eq!(r.matched, vec![vec![5], vec![6]]);
    let starred = task(&[&[("book stack*", Reach)], &[("book stack", Reach)]]);
    assert!(
        run(&starred, &twice_same).success,
        "`*` keeps the object available"
    );
    let indexed = task(&[&[("book stack2", Reach)]]);
    assert!(
        !run(&indexed, &repeat(&at_books1, 40)).success,
        "an index means that object only"
    );
    assert!(run(&indexed, &repeat(&at_books2, 40)).success);
}

#[test]
fn simultaneous_wildcards_need_different_objects() {
    use InteractionType::*;
    let mut s = scene();
    s.objects
        .push(cube(8, "book stack3", "book stack", [-3.0, 0.5, 0.0], 0.2));
    let judge = |t: &Task, at: FrameState| {
        evaluate_episode(t, &s, Criteria::default(), &repeat(&at, 30)).unwrap()
    };
    let two = task(&[&[("book stack", Reach), ("book stack", Reach)]]);
    let r = judge(&two, standing_at(-2.6, 0.25, PI));
    assert!(r.success, "between stacks 1 and 3 both are reached");
    assert_eq!(r.matched, vec![vec![5, 8]]);
    assert!(
        !judge(&two, standing_at(-2.6, -0.3, PI)).success,
        "next to one stack only: it cannot count twice"
    );
    let same = task(&[&[("book stack1", Reach), ("book stack1", Reach)]]);
    assert!(
        judge(&same, standing_at(-2.6, -0.3, PI)).success,
        "an indexed name may repeat"
    );
}

#[test]
fn an_unmet_sit_names_the_failed_checks_with_their_values() {
    let t = task(&[&[("sofa1", InteractionType::Sit)]]);
    let s = scene();
    let mut judge = MissionEvaluator::new(&t, &s, Criteria::default()).unwrap();
    let backwards = seated([0.0, 0.0, 400.0], PI, 0.52);
    judge.update(&backwards);
    let unmet = judge.unmet(&backwards).unwrap();
    assert!(
        unmet.starts_with("step 1 of 1: sit sofa1: torso to the seat's front 180° (under 45°)"),
        "{unmet}"
    );
    assert!(!unmet.contains("hip"), "the hips pass: {unmet}");

    let sit = seated([0.0, 0.0, 400.0], 0.0, 0.52);
    for _ in 0..12 {
        judge.update(&sit);
    }
    assert_eq!(
        judge.unmet(&sit).unwrap(),
        "step 1 of 1: sit sofa1: met for 12 of 30 frames"
    );
    for _ in 0..18 {
        judge.update(&sit);
    }
    assert_eq!(judge.unmet(&sit), None, "complete");
}

#[test]
fn every_check_of_a_holding_criterion_passes_and_a_failing_one_has_a_failed_check() {
    let s = scene();
    let c = Criteria::default();
    let sofa = s.object("sofa1").unwrap();
    let good = seated([0.0, 0.0, 400.0], 0.0, 0.52);
    assert!(checks(InteractionType::Sit, None, sofa, &good, &c)
        .iter()
        .all(Check::passes));
    let hover = seated([0.0, 0.0, 400.0], 0.0, 0.7);
    let failed: Vec<_> = checks(InteractionType::Sit, None, sofa, &hover, &c)
        .into_iter()
        .filter(|k| !k.passes())
        .collect();
    assert_eq!(failed.len(), 1, "{failed:?}");
    assert_eq!(failed[0].what, "farther hip to the seat");
    assert!(failed[0].value > 0.1);
}

#[test]
fn a_criterion_holding_short_of_thirty_frames_leaves_the_verdict_open() {
    let t = task(&[&[("sofa1", InteractionType::Sit)]]);
    let s = scene();
    let mut judge = MissionEvaluator::new(&t, &s, Criteria::default()).unwrap();
    judge.update(&standing_at(3.0, 3.0, 0.0));
    assert!(!judge.is_holding());
    let sit = seated([0.0, 0.0, 400.0], 0.0, 0.52);
    judge.update(&sit);
    assert!(judge.is_holding());
    for _ in 1..30 {
        judge.update(&sit);
    }
    assert!(judge.is_complete() && !judge.is_holding());
}
