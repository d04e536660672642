//! The state machine driven by scripted feedback: poses, contacts and object motion in, the
//! executor commands, captions, speeds and action statuses out.

use std::f32::consts::PI;

use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::{
    ActionCommand, ActionStatus, AgentStatus, Contact, ExecutorCommand, JointTarget, ObjectPose,
    SimFeedback,
};
use bibo_navigator::{Navigator, NavigatorParams};
use bibo_state_machine::{
    AgentFeedback, AgentState, FeedbackError, PathPlanner, StateMachine, StateMachineParams, Update,
};

const WALK: &str = "A person is walking.";
const TURN: &str = "A person is slowly turning around in place.";

fn object(
    id: u32,
    name: &str,
    position: [f32; 3],
    yaw: f32,
    size: [f32; 3],
    parts: Vec<BoxPart>,
    dynamic: bool,
) -> SceneObject {
    SceneObject {
        id,
        name: name.into(),
        category: name.trim_end_matches(char::is_numeric).into(),
        placement: Placement { position, yaw },
        size,
        parts,
        dynamic,
        parent: None,
    }
}

fn part(name: &str, center: [f32; 3], size: [f32; 3]) -> BoxPart {
    BoxPart {
        name: name.into(),
        center,
        size,
    }
}

/// An 8 m × 6 m room: a sofa at +X facing −X, a TV at −X facing +X, a box on the floor.
fn scene() -> Scene {
    Scene {
        name: "test_room".into(),
        room_type: RoomType::LivingRoom,
        floor: vec![[-4.0, -3.0], [4.0, -3.0], [4.0, 3.0], [-4.0, 3.0]],
        wall_height: 2.8,
        objects: vec![
            object(
                1,
                "sofa1",
                [3.0, 0.0, 0.0],
                PI,
                [0.9, 2.0, 0.9],
                vec![
                    part("seat", [0.1, 0.0, 0.22], [0.7, 2.0, 0.44]),
                    part("backrest", [-0.35, 0.0, 0.6], [0.2, 2.0, 0.6]),
                ],
                false,
            ),
            object(
                2,
                "tv1",
                [-3.8, 0.0, 0.0],
                0.0,
                [0.3, 1.2, 1.2],
                vec![part("screen", [0.0, 0.0, 0.9], [0.1, 1.2, 0.6])],
                false,
            ),
            object(
                3,
                "box1",
                [-1.0, 2.0, 0.0],
                0.0,
                [0.3, 0.3, 0.3],
                vec![],
                true,
            ),
        ],
    }
}

fn machine() -> StateMachine<Navigator> {
    machine_with(StateMachineParams::default())
}

/// The paper's completion rule: done at the first check that holds.
fn single_check() -> StateMachine<Navigator> {
    machine_with(StateMachineParams {
        completion_hold_frames: 1,
        ..Default::default()
    })
}

fn machine_with(params: StateMachineParams) -> StateMachine<Navigator> {
    machine_in(scene(), params)
}

fn machine_in(scene: Scene, params: StateMachineParams) -> StateMachine<Navigator> {
    let nav = Navigator::new(
        &scene,
        &NavigatorParams {
            map_resolution: 160,
            ..Default::default()
        },
    )
    .unwrap();
    StateMachine::new(scene, nav, params)
}

/// A standing body with the pelvis over `at`, facing `facing` (radians from +X).
struct Body {
    joints: [[f32; 3]; NUM_JOINTS],
}

impl Body {
    fn standing(at: [f32; 2], facing: f32) -> Body {
        let (s, c) = facing.sin_cos();
        let left = [-s, c];
        let mut joints = [[at[0], at[1], 0.9]; NUM_JOINTS];
        let side = |d: f32, z: f32| [at[0] + d * left[0], at[1] + d * left[1], z];
        joints[Joint::LeftHip as usize] = side(0.1, 0.85);
        joints[Joint::RightHip as usize] = side(-0.1, 0.85);
        joints[Joint::LeftShoulder as usize] = side(0.18, 1.4);
        joints[Joint::RightShoulder as usize] = side(-0.18, 1.4);
        joints[Joint::LeftWrist as usize] = side(0.25, 0.85);
        joints[Joint::RightWrist as usize] = side(-0.25, 0.85);
        Body { joints }
    }

    fn with(mut self, joint: Joint, p: [f32; 3]) -> Body {
        self.joints[joint as usize] = p;
        self
    }
}

#[derive(Default)]
struct World {
    contacts: Vec<Contact>,
    objects: Vec<ObjectPose>,
    fallen: bool,
}

fn feedback(frame: u32, body: &Body, world: &World) -> AgentFeedback {
    let msg = SimFeedback {
        frame,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_positions: body.joints.iter().flatten().copied().collect(),
        root_pose: Pose {
            position: Point::from_f32(body.joints[0]),
            orientation: Quaternion::IDENTITY,
        },
        contacts: world.contacts.clone(),
        objects: world.objects.clone(),
        fallen: world.fallen,
        ..Default::default()
    };
    AgentFeedback::from_msg(&msg).unwrap()
}

fn force(body: Joint, object: &str, newtons: f32) -> Contact {
    Contact {
        body: body as u8,
        object: object.into(),
        force: Vector3::from_f32([0.0, 0.0, newtons]),
        ..Default::default()
    }
}

fn start(id: &str, caption: &str, kind: u8, target: &str) -> ActionCommand {
    ActionCommand {
        id: id.into(),
        op: ActionCommand::OP_START,
        caption: caption.into(),
        interaction_type: kind,
        target_object: target.into(),
        anchor_object: target.into(),
        ..Default::default()
    }
}

fn at(mut c: ActionCommand, location: [f32; 3], facing: [f32; 3]) -> ActionCommand {
    c.has_location = true;
    c.location = Point::from_f32(location);
    c.has_facing = true;
    c.facing = Vector3::from_f32(facing);
    c
}

fn target(mut c: ActionCommand, joint: Joint, p: [f32; 3], exert_force: bool) -> ActionCommand {
    c.joint_targets.push(JointTarget {
        joint: joint as u8,
        position: Point::from_f32(p),
        exert_force,
        object: String::new(),
    });
    c
}

/// Sitting on the sofa: stand 0.6 m in front of it (its +X), facing away from it, hips on the seat.
fn sit() -> ActionCommand {
    let c = at(
        start(
            "sit",
            "A person sits down on the sofa.",
            ActionCommand::TYPE_CONTACT,
            "sofa1",
        ),
        [0.6, 0.0, 0.0],
        [1.0, 0.0, 0.0],
    );
    target(c, Joint::Pelvis, [0.1, 0.0, 0.5], false)
}

fn status_of<'a>(u: &'a Update, id: &str) -> &'a ActionStatus {
    u.status
        .actions
        .iter()
        .find(|a| a.id == id)
        .unwrap_or_else(|| panic!("no status for {id}: {:?}", u.status))
}

fn loc(c: &ExecutorCommand) -> [f32; 2] {
    [c.location.x as f32, c.location.y as f32]
}

fn near(a: [f32; 2], b: [f32; 2], tol: f32) -> bool {
    (a[0] - b[0]).hypot(a[1] - b[1]) <= tol
}

/// World stand location of `sit()`: 0.6 m in front of the sofa (which faces −X).
const SIT_STAND: [f32; 2] = [2.4, 0.0];
/// Where `sit()` closes in to: `seat_approach_distance` (0.1 m) from the seat's front edge
/// at x = 3 − 0.45.
const SIT_APPROACH: [f32; 2] = [2.45, 0.0];

/// The idle command holds the agent where it stands, so its location followed every
/// centimetre of drift and got a new id, and the executor regenerated, every frame.
#[test]
fn regression_the_agents_drift_renumbered_the_idle_command_every_frame() {
    let mut m = machine();
    let id_at = |m: &mut StateMachine<Navigator>, frame, x: f32, yaw: f32| {
        let u = m.update(&feedback(
            frame,
            &Body::standing([x, 0.0], yaw),
            &World::default(),
        ));
        u.command.command_id
    };
    let first = id_at(&mut m, 0, 0.0, 0.0);
    assert_eq!(id_at(&mut m, 1, 0.02, 0.0), first, "2 cm of drift");
    assert_eq!(id_at(&mut m, 2, 0.15, 0.05), first, "15 cm and 3° in all");
    let moved = id_at(&mut m, 3, 0.3, 0.0);
    assert!(moved > first, "30 cm from where the command was given");
    assert!(id_at(&mut m, 4, 0.3, 0.5) > moved, "turned by 29°");
}

#[test]
fn without_speed_control_the_walk_command_carries_no_speed_but_keeps_its_waypoint() {
    let body = Body::standing([-2.0, 0.0], 0.0);
    let mut with = machine();
    with.handle_command(sit());
    let controlled = with.update(&feedback(0, &body, &World::default())).command;
    let mut without = machine_with(StateMachineParams {
        speed_control: false,
        ..StateMachineParams::default()
    });
    without.handle_command(sit());
    let u = without.update(&feedback(0, &body, &World::default()));
    assert_eq!(u.command.caption, WALK);
    assert!(!u.command.has_speed, "{:?}", u.command);
    assert!(u.command.has_location && u.command.has_facing);
    assert!(near(loc(&u.command), loc(&controlled), 1e-6));
}

#[test]
fn far_from_the_goal_and_facing_it_walks_at_full_speed_towards_a_waypoint() {
    let mut m = machine();
    m.handle_command(sit());
    let u = m.update(&feedback(
        0,
        &Body::standing([-2.0, 0.0], 0.0),
        &World::default(),
    ));
    assert_eq!(u.state, AgentState::Navigating);
    assert_eq!(u.command.caption, WALK);
    assert!(
        u.command.has_speed && u.command.speed == 1.0,
        "{:?}",
        u.command
    );
    let w = loc(&u.command);
    assert!(
        w[0] > -1.4,
        "waypoint {w:?} should lie ahead, more than 0.5 m away"
    );
    assert!(u.command.facing.x > 0.7, "facing {:?}", u.command.facing);
    assert!(
        u.command.joint_targets.is_empty(),
        "sitting targets are not sent while walking"
    );
    assert_eq!(status_of(&u, "sit").status, ActionStatus::PENDING);
    assert_eq!(u.status.state, AgentStatus::STATE_NAVIGATING);
}

#[test]
fn facing_away_from_the_waypoint_turns_in_place() {
    let mut m = machine();
    m.handle_command(sit());
    let u = m.update(&feedback(
        0,
        &Body::standing([-2.0, 0.0], PI),
        &World::default(),
    ));
    assert_eq!(u.command.caption, TURN);
    assert!(
        near(loc(&u.command), [-2.0, 0.0], 1e-4),
        "location stays put: {:?}",
        u.command.location
    );
    assert_eq!(u.command.speed, 0.0);
    // A half turn is commanded a quarter at a time, then the goal once within a step.
    let quarter = [u.command.facing.x as f32, u.command.facing.y as f32];
    assert!(
        quarter[0].abs() < 1e-4 && (quarter[1].abs() - 1.0).abs() < 1e-4,
        "a quarter turn first: {:?}",
        u.command.facing
    );
    let yaw = quarter[1].atan2(quarter[0]);
    let u = m.update(&feedback(
        1,
        &Body::standing([-2.1, 0.05], yaw),
        &World::default(),
    ));
    assert_eq!(u.command.caption, TURN);
    assert!(
        near(loc(&u.command), [-2.0, 0.0], 1e-4),
        "the turn keeps its spot as the body drifts: {:?}",
        u.command.location
    );
    assert!(
        u.command.facing.x > 0.7,
        "then towards +X: {:?}",
        u.command.facing
    );
}

#[test]
fn turning_in_place_sends_a_pelvis_target_over_the_turns_spot() {
    let turn = |params: StateMachineParams| {
        let mut m = machine_with(params);
        m.handle_command(sit());
        let first = m.update(&feedback(
            0,
            &Body::standing([-2.0, 0.0], PI),
            &World::default(),
        ));
        // The body drifts forwards while turning: the target stays where the turn began.
        let drifted = m.update(&feedback(
            1,
            &Body::standing([-2.3, 0.1], PI),
            &World::default(),
        ));
        (first, drifted)
    };
    let (first, drifted) = turn(StateMachineParams::default());
    for u in [&first, &drifted] {
        assert_eq!(u.command.caption, TURN);
        let [t] = &u.command.joint_targets[..] else {
            panic!("{:?}", u.command.joint_targets);
        };
        assert_eq!(t.joint, Joint::Pelvis as u8);
        let p = t.position.to_f32();
        assert!(
            near([p[0], p[1]], [-2.0, 0.0], 1e-4) && (p[2] - 0.9).abs() < 1e-5,
            "{p:?}"
        );
    }
    let paper = StateMachineParams {
        turn_pelvis_target: false,
        ..Default::default()
    };
    assert!(turn(paper).0.command.joint_targets.is_empty());
}

/// A planner with two routes to any goal, by way of `(0, 0.5)` or `(0, -0.5 - extra)`, that
/// answers with the other one at each call.
struct TwoRoutes {
    extra: f32,
    calls: std::cell::Cell<u32>,
}

impl PathPlanner for TwoRoutes {
    fn plan(
        &self,
        start: [f32; 2],
        goal: [f32; 2],
        _: Option<[f32; 2]>,
    ) -> Result<Vec<[f32; 2]>, String> {
        let n = self.calls.get();
        self.calls.set(n + 1);
        let via = if n.is_multiple_of(2) {
            [0.0, 0.5]
        } else {
            [0.0, -0.5 - self.extra]
        };
        Ok(vec![start, via, goal])
    }
}

/// The commands at frame 0 and at the first replanning, with [`TwoRoutes`] answering the
/// longer route first when `longer_first`.
fn commands_over_a_replan(extra: f32, longer_first: bool) -> (ExecutorCommand, ExecutorCommand) {
    let params = StateMachineParams::default();
    let replan = params.replan_interval_frames;
    let planner = TwoRoutes {
        extra,
        calls: std::cell::Cell::new(u32::from(longer_first)),
    };
    let mut m = StateMachine::new(scene(), planner, params);
    m.handle_command(sit());
    let body = Body::standing([-2.0, 0.0], 0.0);
    let first = m.update(&feedback(0, &body, &World::default()));
    let later = m.update(&feedback(replan, &body, &World::default()));
    (first.command, later.command)
}

#[test]
fn regression_two_routes_of_about_equal_length_swapped_at_every_replan() {
    // Mirror images: the route being followed is kept.
    let (first, later) = commands_over_a_replan(0.0, false);
    assert_eq!(
        (first.caption.as_str(), later.caption.as_str()),
        (WALK, WALK)
    );
    assert!(near(loc(&first), [0.0, 0.5], 1e-4), "{:?}", first.location);
    assert!(near(loc(&later), [0.0, 0.5], 1e-4), "{:?}", later.location);
    // Following a route about 0.3 m longer: not worth turning round for the other.
    let (first, later) = commands_over_a_replan(0.3, true);
    assert!(near(loc(&first), [0.0, -0.8], 1e-4), "{:?}", first.location);
    assert!(near(loc(&later), [0.0, -0.8], 1e-4), "{:?}", later.location);
}

#[test]
fn a_replanned_route_much_shorter_than_the_followed_one_replaces_it() {
    // The long way round by (0, -2.5) first, then the short one by (0, 0.5).
    let (_, later) = commands_over_a_replan(2.0, true);
    assert_eq!(later.caption, WALK);
    assert!(near(loc(&later), [0.0, 0.5], 1e-4), "{:?}", later.location);
}

#[test]
fn speed_falls_linearly_near_the_last_waypoint() {
    let mut m = machine();
    m.handle_command(sit());
    // 0.7 m before the stand location: the goal is the waypoint, speed (0.7-0.2)/1.0 = 0.5.
    let u = m.update(&feedback(
        0,
        &Body::standing([SIT_STAND[0] - 0.7, 0.0], 0.0),
        &World::default(),
    ));
    assert_eq!(u.command.caption, WALK);
    assert!(
        near(loc(&u.command), SIT_STAND, 0.05),
        "{:?}",
        u.command.location
    );
    assert!(
        (u.command.speed - 0.5).abs() < 0.05,
        "speed {}",
        u.command.speed
    );
}

#[test]
fn anchor_local_location_and_targets_are_converted_to_the_world() {
    let mut m = machine();
    m.handle_command(sit());
    // At the world stand location, facing −X... the sofa's +X (its front) in the world.
    let body = Body::standing(SIT_STAND, PI);
    let u = m.update(&feedback(0, &body, &World::default()));
    // Within 0.5 m and 45°: Interaction. The stand location is 0.15 m from the seat's front
    // edge (sofa x 2.55), 0.05 m from the approach point, so it starts at once.
    assert_eq!(u.state, AgentState::Interacting);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::EXECUTING);
    assert_eq!(u.command.caption, "A person sits down on the sofa.");
    assert!(near(loc(&u.command), SIT_STAND, 1e-4));
    assert!(
        (u.command.facing.x + 1.0).abs() < 1e-5,
        "facing {:?}",
        u.command.facing
    );
    let t = &u.command.joint_targets[0];
    assert_eq!(t.joint, Joint::Pelvis as u8);
    assert!(
        near([t.position.x as f32, t.position.y as f32], [2.9, 0.0], 1e-4),
        "{:?}",
        t.position
    );
    assert!((t.position.z - 0.5).abs() < 1e-5);
}

#[test]
fn non_distal_action_closes_in_to_0_3_m_before_it_starts() {
    let mut m = machine();
    // Stand 0.7 m in front of the sofa: 0.35 m from the seat edge, farther than 0.3 m.
    let c = at(
        start(
            "sit",
            "A person sits down on the sofa.",
            ActionCommand::TYPE_CONTACT,
            "sofa1",
        ),
        [0.8, 0.0, 0.0],
        [1.0, 0.0, 0.0],
    );
    m.handle_command(c);
    let stand = [2.2, 0.0];
    let u = m.update(&feedback(0, &Body::standing(stand, PI), &World::default()));
    assert_eq!(u.state, AgentState::Interacting);
    // The seat's front edge is at world x = 3 - 0.45 = 2.55; 0.3 m from it is x = 2.25.
    // The agent is only 0.05 m from there: under 0.2 m, so it starts.
    assert_eq!(status_of(&u, "sit").status, ActionStatus::EXECUTING);

    let mut m = machine();
    let c = at(
        start(
            "sit",
            "A person sits down on the sofa.",
            ActionCommand::TYPE_CONTACT,
            "sofa1",
        ),
        [1.2, 0.0, 0.0],
        [1.0, 0.0, 0.0],
    );
    m.handle_command(c);
    // Stand at 1.8 (0.75 m from the edge): within 0.5 m of the commanded location 1.8 ...
    let u = m.update(&feedback(
        0,
        &Body::standing([1.8, 0.0], PI),
        &World::default(),
    ));
    // ... so it walks closer to 0.3 m from the sofa before starting.
    assert_eq!(u.state, AgentState::Interacting);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::PENDING);
    assert_eq!(u.command.caption, WALK);
    assert!(
        near(loc(&u.command), [2.25, 0.0], 1e-3),
        "{:?}",
        u.command.location
    );
    let u = m.update(&feedback(
        1,
        &Body::standing([2.1, 0.0], PI),
        &World::default(),
    ));
    assert_eq!(status_of(&u, "sit").status, ActionStatus::EXECUTING);
}

#[test]
fn arrived_but_facing_wrong_turns_towards_the_action_facing() {
    let mut m = machine();
    m.handle_command(sit());
    let u = m.update(&feedback(
        0,
        &Body::standing(SIT_STAND, 0.0),
        &World::default(),
    ));
    assert_eq!(u.command.caption, TURN);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::PENDING);
    // Towards −X from +X: a quarter turn first.
    assert!(
        u.command.facing.x.abs() < 1e-5 && (u.command.facing.y.abs() - 1.0).abs() < 1e-5,
        "{:?}",
        u.command.facing
    );
}

/// A turn in place drifts 0.2–0.5 m: stepping out of the 0.5 m circle sent the agent back
/// to navigating (walk away, turn round, walk back) until the action timed out.
#[test]
fn regression_a_turn_drifting_out_of_the_arrival_circle_sent_the_agent_back_to_navigating() {
    let arrive_then_drift = |params: StateMachineParams| {
        let mut m = machine_with(params);
        m.handle_command(sit());
        // Arrived facing +X, the wrong way (the sit faces −X from here): turn.
        let u = m.update(&feedback(
            0,
            &Body::standing(SIT_STAND, 0.0),
            &World::default(),
        ));
        assert_eq!(u.command.caption, TURN);
        // The turn drifted 0.7 m towards the room, still facing +X.
        m.update(&feedback(
            1,
            &Body::standing([SIT_STAND[0] - 0.7, 0.0], 0.0),
            &World::default(),
        ))
    };
    let u = arrive_then_drift(StateMachineParams::default());
    assert_eq!(u.command.caption, TURN, "still arrived: turning on");
    let paper = StateMachineParams {
        arrival_leave_distance: 0.5,
        ..Default::default()
    };
    let u = arrive_then_drift(paper);
    assert_eq!(u.command.caption, WALK, "one threshold: navigating again");
}

/// The executor walks forwards where closing in needs a side or back step, so the approach
/// also names the pelvis over the approach point, for the IK node's root refinement.
#[test]
fn closing_in_sends_a_pelvis_target_over_the_approach_point_at_the_pelvis_height() {
    let close_in = |params: StateMachineParams| {
        let mut m = machine_with(params);
        m.handle_command(sit());
        let body =
            Body::standing([SIT_STAND[0] - 0.3, 0.1], PI).with(Joint::Pelvis, [2.1, 0.1, 0.93]);
        m.update(&feedback(0, &body, &World::default()))
    };
    let u = close_in(StateMachineParams::default());
    assert_eq!(u.state, AgentState::Interacting);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::PENDING);
    assert_eq!(u.command.caption, WALK);
    let [t] = &u.command.joint_targets[..] else {
        panic!("{:?}", u.command.joint_targets);
    };
    assert_eq!(t.joint, Joint::Pelvis as u8);
    let p = t.position.to_f32();
    assert!(
        near([p[0], p[1]], SIT_APPROACH, 1e-3) && (p[2] - 0.93).abs() < 1e-5,
        "{p:?}"
    );
    assert!(
        near(loc(&u.command), SIT_APPROACH, 1e-3),
        "{:?}",
        u.command.location
    );
    assert!(!t.exert_force);
    let paper = StateMachineParams {
        approach_pelvis_target: false,
        ..Default::default()
    };
    assert!(close_in(paper).command.joint_targets.is_empty());
}

/// Executes `sit()` at the stand location for `frames` frames with the given hips and world.
fn run_sit(m: &mut StateMachine<Navigator>, frames: u32, hips: [f32; 3], world: &World) -> Update {
    m.handle_command(sit());
    // Arrive standing (frame 0 starts it), then the hips go where the script says.
    let mut last = Some(m.update(&feedback(0, &Body::standing(SIT_STAND, PI), world)));
    for f in 1..=frames {
        let body = Body::standing(SIT_STAND, PI).with(Joint::Pelvis, hips);
        last = Some(m.update(&feedback(f, &body, world)));
    }
    last.unwrap()
}

#[test]
fn contact_is_done_with_force_near_target_and_surface_only_after_60_frames() {
    let world = World {
        contacts: vec![force(Joint::Pelvis, "sofa1", 400.0)],
        ..Default::default()
    };
    let hips = [2.9, 0.0, 0.5]; // 0.06 m above the seat top (0.44)
    let mut m = single_check();
    let u = run_sit(&mut m, 59, hips, &world);
    assert_eq!(
        status_of(&u, "sit").status,
        ActionStatus::EXECUTING,
        "not checked before 60 frames"
    );
    let u = m.update(&feedback(
        60,
        &Body::standing(SIT_STAND, PI).with(Joint::Pelvis, hips),
        &world,
    ));
    assert_eq!(status_of(&u, "sit").status, ActionStatus::DONE);
    assert_eq!(u.state, AgentState::Idle);
}

/// "Standing still" after a done sit made the humanoid get up before the evaluator's 30
/// frames had passed; it now keeps the command the sit ended on. A failed one stands.
#[test]
fn regression_the_humanoid_stood_up_as_soon_as_its_sit_was_done() {
    let world = World {
        contacts: vec![force(Joint::Pelvis, "sofa1", 400.0)],
        ..Default::default()
    };
    let hips = [2.9, 0.0, 0.5];
    let mut m = single_check();
    let executing = run_sit(&mut m, 59, hips, &world).command;
    assert_eq!(executing.caption, "A person sits down on the sofa.");
    let seated = Body::standing(SIT_STAND, PI).with(Joint::Pelvis, hips);
    for f in 60..100 {
        let u = m.update(&feedback(f, &seated, &world));
        assert_eq!(status_of(&u, "sit").status, ActionStatus::DONE);
        assert_eq!(u.state, AgentState::Idle);
        assert_eq!(
            u.command, executing,
            "frame {f}: still seated, same command"
        );
    }

    let mut m = single_check();
    run_sit(&mut m, 10, hips, &world);
    let fallen = AgentFeedback {
        fallen: true,
        ..feedback(11, &seated, &world)
    };
    let u = m.update(&fallen);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::FAILED);
    assert_eq!(u.command.caption, "A person is standing still.");
}

/// A single check ended sits the evaluator (30 frames held) never counted, and the agent
/// stood up at once; a flickering contact restarts the count.
#[test]
fn contact_is_done_once_its_check_held_30_frames_in_a_row() {
    let hips = [2.9, 0.0, 0.5];
    let seated = Body::standing(SIT_STAND, PI).with(Joint::Pelvis, hips);
    let pressed = World {
        contacts: vec![force(Joint::Pelvis, "sofa1", 400.0)],
        ..Default::default()
    };
    let mut m = machine();
    let u = run_sit(&mut m, 88, hips, &pressed);
    assert_eq!(
        status_of(&u, "sit").status,
        ActionStatus::EXECUTING,
        "29 frames held"
    );
    let u = m.update(&feedback(89, &seated, &pressed));
    assert_eq!(
        status_of(&u, "sit").status,
        ActionStatus::DONE,
        "30 frames held"
    );

    let mut m = machine();
    run_sit(&mut m, 80, hips, &pressed);
    m.update(&feedback(81, &seated, &World::default()));
    for f in 82..=110 {
        let u = m.update(&feedback(f, &seated, &pressed));
        assert_eq!(
            status_of(&u, "sit").status,
            ActionStatus::EXECUTING,
            "frame {f}"
        );
    }
    let u = m.update(&feedback(111, &seated, &pressed));
    assert_eq!(status_of(&u, "sit").status, ActionStatus::DONE);
}

#[test]
fn contact_without_force_or_off_the_surface_is_not_done() {
    let no_force = World::default();
    let u = run_sit(&mut machine(), 100, [2.9, 0.0, 0.5], &no_force);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::EXECUTING);
    // Force, within 0.25 m of the target, but 0.16 m above the seat surface.
    let world = World {
        contacts: vec![force(Joint::Pelvis, "sofa1", 400.0)],
        ..Default::default()
    };
    let u = run_sit(&mut machine(), 100, [2.9, 0.0, 0.6], &world);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::EXECUTING);
    // Force from another object does not count.
    let world = World {
        contacts: vec![force(Joint::Pelvis, "floor", 400.0)],
        ..Default::default()
    };
    let u = run_sit(&mut machine(), 100, [2.9, 0.0, 0.5], &world);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::EXECUTING);
}

/// The sit's status after 60 frames seated on sofa1, the pelvis joint 0.165 m over the seat
/// and the hip joints at `left_z` and `right_z`, with 400 N on `pressed`.
fn seated_status(left_z: f32, right_z: f32, pressed: Joint) -> u8 {
    let world = World {
        contacts: vec![force(pressed, "sofa1", 400.0)],
        ..Default::default()
    };
    let mut m = single_check();
    m.handle_command(sit());
    m.update(&feedback(0, &Body::standing(SIT_STAND, PI), &world));
    let mut last = None;
    for f in 1..=60 {
        let body = Body::standing(SIT_STAND, PI)
            .with(Joint::Pelvis, [2.9, 0.0, 0.44 + 0.165])
            .with(Joint::LeftHip, [2.88, 0.1, left_z])
            .with(Joint::RightHip, [2.88, -0.1, right_z]);
        last = Some(m.update(&feedback(f, &body, &world)));
    }
    status_of(&last.unwrap(), "sit").status
}

/// Seated in physics, the pelvis joint rides 0.165 m above the seat and the hip joints
/// 0.075 m; completion measured the pelvis joint against the 0.1 m, so a held sit in the
/// simulator never finished while the evaluator (which reads the hips) counted it.
#[test]
fn regression_sit_completion_measured_the_pelvis_joint_not_the_hips() {
    let seated = |left_z: f32, right_z: f32| seated_status(left_z, right_z, Joint::Pelvis);
    assert_eq!(seated(0.44 + 0.075, 0.44 + 0.075), ActionStatus::DONE);
    // Perched: hips held 0.12 m above the seat, or one of them.
    assert_eq!(seated(0.44 + 0.12, 0.44 + 0.12), ActionStatus::EXECUTING);
    assert_eq!(seated(0.44 + 0.075, 0.44 + 0.12), ActionStatus::EXECUTING);
}

#[test]
fn regression_a_sit_resting_on_the_thighs_had_no_force_on_the_pelvis() {
    // Seated, the weight rests on the pelvis or on the thighs, from frame to frame; the
    // check asked for force on the pelvis's own body only.
    let seated_on = |pressed: Joint| seated_status(0.44 + 0.075, 0.44 + 0.075, pressed);
    assert_eq!(seated_on(Joint::RightHip), ActionStatus::DONE);
    assert_eq!(seated_on(Joint::Pelvis), ActionStatus::DONE);
    // Pressed by a knee only, the body is not sitting.
    assert_eq!(seated_on(Joint::LeftKnee), ActionStatus::EXECUTING);
}

/// A sit from beside the seat carries knee targets where a body facing the seat's front has
/// them; the seated body's knees at `knees` (world).
fn seated_with_knee_targets(knees: [[f32; 3]; 2]) -> u8 {
    let world = World {
        contacts: vec![force(Joint::Pelvis, "sofa1", 400.0)],
        ..Default::default()
    };
    let mut m = single_check();
    // The sofa faces −X from x = 3: its frame's +X ahead of the hips is world −X.
    let c = target(sit(), Joint::LeftKnee, [0.52, 0.1, 0.5], false);
    m.handle_command(target(c, Joint::RightKnee, [0.52, -0.1, 0.5], false));
    m.update(&feedback(0, &Body::standing(SIT_STAND, PI), &world));
    let mut last = None;
    for f in 1..=60 {
        let body = Body::standing(SIT_STAND, PI)
            .with(Joint::Pelvis, [2.9, 0.0, 0.44 + 0.165])
            .with(Joint::LeftHip, [2.88, 0.1, 0.44 + 0.075])
            .with(Joint::RightHip, [2.88, -0.1, 0.44 + 0.075])
            .with(Joint::LeftKnee, knees[0])
            .with(Joint::RightKnee, knees[1]);
        last = Some(m.update(&feedback(f, &body, &world)));
    }
    status_of(&last.unwrap(), "sit").status
}

#[test]
fn a_sit_with_knee_targets_is_done_once_the_knees_are_there_with_no_force_on_them() {
    // Facing the sofa's front: the knees 0.4 m ahead of the hips.
    let front = [[2.48, -0.1, 0.5], [2.48, 0.1, 0.5]];
    assert_eq!(seated_with_knee_targets(front), ActionStatus::DONE);
    // Still sideways on the seat (not yet turned): the knees 0.4 m to the side.
    let sideways = [[2.9, -0.3, 0.5], [2.9, -0.5, 0.5]];
    assert_eq!(seated_with_knee_targets(sideways), ActionStatus::EXECUTING);
}

#[test]
fn an_action_not_done_in_time_fails_with_a_timeout() {
    let params = StateMachineParams {
        action_timeout_frames: 150,
        ..Default::default()
    };
    let mut m = machine_with(params);
    let u = run_sit(&mut m, 149, [2.9, 0.0, 0.8], &World::default());
    assert_eq!(status_of(&u, "sit").status, ActionStatus::EXECUTING);
    let u = m.update(&feedback(
        150,
        &Body::standing(SIT_STAND, PI),
        &World::default(),
    ));
    let s = status_of(&u, "sit");
    assert_eq!(s.status, ActionStatus::FAILED);
    assert!(s.reason.contains("timed out"), "{}", s.reason);
    assert_eq!(u.status.state, AgentStatus::STATE_FAILED);
}

#[test]
fn falling_fails_the_active_actions() {
    let mut m = machine();
    m.handle_command(sit());
    let world = World {
        fallen: true,
        ..Default::default()
    };
    let u = m.update(&feedback(0, &Body::standing([0.0, 0.0], 0.0), &world));
    let s = status_of(&u, "sit");
    assert_eq!(s.status, ActionStatus::FAILED);
    assert!(s.reason.contains("fell"));
}

/// Touching the box with the right hand, pushing (force), standing in front of it (−Y side).
fn touch_box() -> ActionCommand {
    touch_box_at([0.0, -0.15, 0.2])
}

/// [`touch_box`] with the hand sent to `surface` (box frame).
fn touch_box_at(surface: [f32; 3]) -> ActionCommand {
    let c = at(
        start(
            "touch",
            "A person touches the box.",
            ActionCommand::TYPE_CONTACT,
            "box1",
        ),
        [0.0, -0.5, 0.0],
        [0.0, 1.0, 0.0],
    );
    target(c, Joint::RightWrist, surface, true)
}

/// livingroom_0007/touch-11 of the benchmark: the push swept a plant off its dining table;
/// the touch's targets followed it to the floor, and the hand sent down after it bent the
/// body over the table until it fell. A touch whose object falls has failed, and says so.
#[test]
fn regression_a_hand_chased_a_plant_swept_off_its_table_down_to_the_floor() {
    let body = Body::standing([-1.0, 1.5], PI / 2.0);
    let mut m = machine();
    m.handle_command(touch_box());
    for f in 0..10 {
        m.update(&feedback(f, &body, &box_at([-1.0, 2.0, 0.7])));
    }
    // Nudged: 0.1 m lower is not a fall.
    let u = m.update(&feedback(10, &body, &box_at([-1.05, 2.0, 0.6])));
    assert_ne!(status_of(&u, "touch").status, ActionStatus::FAILED);
    let u = m.update(&feedback(11, &body, &box_at([-1.2, 2.2, 0.0])));
    let s = status_of(&u, "touch");
    assert_eq!(s.status, ActionStatus::FAILED);
    assert!(
        s.reason.contains("box1 fell: 0.70 m below where it was"),
        "{}",
        s.reason
    );
    assert!(
        u.command.joint_targets.is_empty(),
        "no target sent after it: {:?}",
        u.command.joint_targets
    );
    // A lift moves its object on purpose: one set down again has not failed by this rule.
    let mut m = machine();
    m.handle_command(lift_box());
    m.update(&feedback(0, &body, &box_at([-1.0, 2.0, 0.7])));
    let u = m.update(&feedback(1, &body, &box_at([-1.0, 2.0, 0.0])));
    assert_ne!(status_of(&u, "lift").status, ActionStatus::FAILED);
}

/// livingroom_0005/touch-14 of the benchmark: sent straight at a plant on a bookshelf board,
/// the arm rose into the board below and stuck under its edge. A force contact aims first
/// at a point `force_approach_offset` out from the surface point, then at the surface
/// point, then at the object's centre.
#[test]
fn regression_an_arm_sent_straight_at_a_shelf_rose_into_the_board_below() {
    let mut m = machine();
    m.handle_command(touch_box());
    let stand = [-1.0, 1.5];
    let facing = PI / 2.0;
    let goal = |u: &Update| u.command.joint_targets[0].position.to_f32();
    let u = m.update(&feedback(
        0,
        &Body::standing(stand, facing),
        &World::default(),
    ));
    assert_eq!(status_of(&u, "touch").status, ActionStatus::EXECUTING);
    assert!(u.command.joint_targets[0].exert_force);
    // Out from the surface point (-1, 1.85, 0.2), horizontally away from the centre (-1, 2).
    let offset = StateMachineParams::default().force_approach_offset;
    let approach = [-1.0, 1.85 - offset, 0.2];
    let g = goal(&u);
    assert!(
        (0..3).all(|i| (g[i] - approach[i]).abs() < 1e-4),
        "approach point first: {g:?}, not {approach:?}"
    );
    // At the approach point: the surface point.
    let body = Body::standing(stand, facing).with(Joint::RightWrist, [-1.0, 1.66, 0.25]);
    let u = m.update(&feedback(1, &body, &World::default()));
    assert!(
        near(xy2(goal(&u)), [-1.0, 1.85], 1e-4),
        "surface: {:?}",
        goal(&u)
    );
    // The hand reaches within 0.1 m of the surface point: now a point pressed
    // `force_press_depth` into the box, towards its centre (-1, 2, 0.15).
    let body = Body::standing(stand, facing).with(Joint::RightWrist, [-1.0, 1.8, 0.2]);
    let u = m.update(&feedback(2, &body, &World::default()));
    let depth = StateMachineParams::default().force_press_depth;
    let inward = [0.0, 0.15, -0.05].map(|v: f32| v / 0.05f32.hypot(0.15));
    let pressed = [0, 1, 2].map(|k| [-1.0, 1.85, 0.2][k] + inward[k] * depth);
    assert!(
        (0..3).all(|k| (goal(&u)[k] - pressed[k]).abs() < 1e-4),
        "pressed: {:?}, not {pressed:?}",
        goal(&u)
    );
    // It keeps pressing even when the hand slips back a little.
    let u = m.update(&feedback(
        3,
        &Body::standing(stand, facing),
        &World::default(),
    ));
    assert!((goal(&u)[1] - pressed[1]).abs() < 1e-4);
}

/// livingroom_0009/touch-10 of the benchmark: pressing towards the centre of a cup on a
/// coffee table, the hand went in 5 cm under its top and pushed it off. The pressed point
/// is `force_press_depth` past the surface point, and never past the centre.
#[test]
fn regression_a_hand_pressing_towards_a_cups_centre_pushed_it_off_its_table() {
    let pressed_goal = |depth: f32| {
        let mut m = machine_with(StateMachineParams {
            force_press_depth: depth,
            ..StateMachineParams::default()
        });
        m.handle_command(touch_box_at([0.0, 0.0, 0.3]));
        let goal = |u: &Update| u.command.joint_targets[0].position.to_f32();
        let offset = StateMachineParams::default().force_approach_offset;
        // The hand's centre at height z over the top's middle (-1, 2, 0.3), the forearm
        // pointing down.
        let at = |z: f32| {
            Body::standing([-1.0, 1.5], PI / 2.0)
                .with(Joint::RightWrist, [-1.0, 2.0, z + 0.08])
                .with(Joint::RightElbow, [-1.0, 2.0, z + 0.4])
        };
        // Above the top, then on it, then pressed in.
        m.update(&feedback(0, &at(0.8), &World::default()));
        m.update(&feedback(1, &at(0.3 + offset), &World::default()));
        goal(&m.update(&feedback(2, &at(0.31), &World::default())))
    };
    let g = pressed_goal(0.03);
    assert!(
        near(xy2(g), [-1.0, 2.0], 1e-4) && (g[2] - 0.27).abs() < 1e-4,
        "{g:?}"
    );
    // Deeper than the centre (0.15 m): the centre.
    let g = pressed_goal(0.5);
    assert!((g[2] - 0.15).abs() < 1e-4, "{g:?}");
}

/// livingroom_0005/touch-15 of the benchmark: a trinket's surface point lay low on its near
/// face, and the approach point straight out from the trinket's centre went down into the
/// cabinet under it; the body bent towards it and its head knocked the trinket off. The
/// approach is horizontal, at the surface point's height; a top face is approached from
/// above.
#[test]
fn regression_the_approach_to_a_low_surface_point_went_down_into_the_cabinet_below() {
    let goal_for = |surface: [f32; 3]| {
        let mut m = machine();
        m.handle_command(touch_box_at(surface));
        let body = Body::standing([-1.0, 1.5], PI / 2.0);
        let u = m.update(&feedback(0, &body, &World::default()));
        u.command.joint_targets[0].position.to_f32()
    };
    let offset = StateMachineParams::default().force_approach_offset;
    // Near the bottom of the near face (the centre is at 0.15 m).
    let g = goal_for([0.0, -0.15, 0.02]);
    assert!(
        near(xy2(g), [-1.0, 1.85 - offset], 1e-4) && (g[2] - 0.02).abs() < 1e-5,
        "{g:?}"
    );
    // The middle of the top face.
    let g = goal_for([0.0, 0.0, 0.3]);
    assert!(
        near(xy2(g), [-1.0, 2.0], 1e-4) && (g[2] - (0.3 + offset)).abs() < 1e-5,
        "{g:?}"
    );
}

fn xy2(p: [f32; 3]) -> [f32; 2] {
    [p[0], p[1]]
}

/// The simulated hand reaches 0.16 m past the wrist: with the fingertips pressing on the
/// box the wrist is 0.14 m off its surface, so a touch measured at the wrist was never done.
#[test]
fn regression_a_touch_with_the_fingertips_on_the_box_was_never_done() {
    let world = World {
        contacts: vec![force(Joint::RightWrist, "box1", 5.0)],
        ..Default::default()
    };
    // The box's -Y face is at y = 1.85; the wrist stops 0.14 m short of it.
    let status_after_60_frames = |elbow: [f32; 3]| {
        let mut m = single_check();
        m.handle_command(touch_box());
        let body = Body::standing([-1.0, 1.5], PI / 2.0)
            .with(Joint::RightWrist, [-1.0, 1.71, 0.15])
            .with(Joint::RightElbow, elbow);
        let mut u = m.update(&feedback(0, &body, &world));
        for f in 1..=60 {
            u = m.update(&feedback(f, &body, &world));
        }
        status_of(&u, "touch").status
    };
    assert_eq!(
        status_after_60_frames([-1.0, 1.46, 0.15]),
        ActionStatus::DONE,
        "the forearm points at the box: the hand's centre is 0.06 m off it"
    );
    assert_eq!(
        status_after_60_frames([-1.0, 1.71, 0.4]),
        ActionStatus::EXECUTING,
        "the forearm points down: the hand's centre is 0.14 m off"
    );
}

#[test]
fn non_contact_is_done_within_0_1_m_of_the_target_after_60_frames() {
    let mut m = single_check();
    let c = at(
        start(
            "point",
            "A person points at the box.",
            ActionCommand::TYPE_NON_CONTACT,
            "box1",
        ),
        [0.0, -0.5, 0.0],
        [0.0, 1.0, 0.0],
    );
    m.handle_command(target(c, Joint::RightWrist, [0.0, -0.3, 0.6], false));
    let reach = |f: u32, hand: [f32; 3]| {
        feedback(
            f,
            &Body::standing([-1.0, 1.5], PI / 2.0).with(Joint::RightWrist, hand),
            &World::default(),
        )
    };
    for f in 0..60 {
        let u = m.update(&reach(f, [-1.0, 1.7, 0.6]));
        assert_eq!(
            status_of(&u, "point").status,
            ActionStatus::EXECUTING,
            "frame {f}"
        );
    }
    // 0.15 m off: not done.
    let u = m.update(&reach(60, [-1.0, 1.55, 0.6]));
    assert_eq!(status_of(&u, "point").status, ActionStatus::EXECUTING);
    let u = m.update(&reach(61, [-1.0, 1.65, 0.6]));
    assert_eq!(status_of(&u, "point").status, ActionStatus::DONE);
    assert_eq!(status_of(&u, "point").elapsed_frames, 61);
}

#[test]
fn distal_is_done_after_more_than_120_frames() {
    let mut m = machine();
    let c = at(
        start(
            "watch",
            "A person watches TV.",
            ActionCommand::TYPE_DISTAL,
            "tv1",
        ),
        [2.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
    );
    m.handle_command(c);
    let body = Body::standing([-1.8, 0.0], PI);
    for f in 0..=120 {
        let u = m.update(&feedback(f, &body, &World::default()));
        assert_eq!(
            status_of(&u, "watch").status,
            ActionStatus::EXECUTING,
            "frame {f}"
        );
        assert_eq!(u.state, AgentState::Interacting);
    }
    let u = m.update(&feedback(121, &body, &World::default()));
    let s = status_of(&u, "watch");
    assert_eq!(s.status, ActionStatus::DONE);
    assert!((s.elapsed_s - 121.0 / 20.0).abs() < 1e-4);
}

fn box_at(p: [f32; 3]) -> World {
    World {
        objects: vec![ObjectPose {
            name: "box1".into(),
            pose: Pose {
                position: Point::from_f32(p),
                orientation: Quaternion::IDENTITY,
            },
        }],
        ..Default::default()
    }
}

/// box1 at `p`, pressed by both hands with 5 N each.
fn gripped_box_at(p: [f32; 3]) -> World {
    World {
        contacts: vec![
            force(Joint::LeftWrist, "box1", 5.0),
            force(Joint::RightWrist, "box1", 5.0),
        ],
        ..box_at(p)
    }
}

/// Lifting box1 with both hands from its −Y side.
fn lift_box() -> ActionCommand {
    let c = at(
        start(
            "lift",
            "A person lifts the box.",
            ActionCommand::TYPE_MANIPULATION,
            "box1",
        ),
        [0.0, -0.5, 0.0],
        [0.0, 1.0, 0.0],
    );
    let c = target(c, Joint::LeftWrist, [0.15, 0.0, 0.15], false);
    target(c, Joint::RightWrist, [-0.15, 0.0, 0.15], false)
}

#[test]
fn manipulation_is_done_when_the_object_moved_while_in_hand() {
    let body = |hand_y: f32| {
        Body::standing([-1.0, 1.5], PI / 2.0).with(Joint::RightWrist, [-1.0, hand_y, 0.6])
    };
    // Gripped at frame 0, raised over 40 frames, lifted 0.4 m with the hand at the box's side.
    let mut m = single_check();
    m.handle_command(lift_box());
    for f in 0..60 {
        m.update(&feedback(f, &body(1.85), &gripped_box_at([-1.0, 2.0, 0.0])));
    }
    let u = m.update(&feedback(
        60,
        &body(1.85),
        &gripped_box_at([-1.0, 2.0, 0.4]),
    ));
    assert_eq!(status_of(&u, "lift").status, ActionStatus::DONE);
    // Moved as far, but the hands are 0.35 m away: someone else moved it.
    let mut m = single_check();
    m.handle_command(lift_box());
    for f in 0..60 {
        m.update(&feedback(f, &body(1.5), &gripped_box_at([-1.0, 2.0, 0.0])));
    }
    let u = m.update(&feedback(60, &body(1.5), &gripped_box_at([-1.0, 2.0, 0.4])));
    assert_eq!(status_of(&u, "lift").status, ActionStatus::EXECUTING);
    // In hand but barely moved (5 cm).
    let mut m = single_check();
    m.handle_command(lift_box());
    for f in 0..60 {
        m.update(&feedback(f, &body(1.85), &gripped_box_at([-1.0, 2.0, 0.0])));
    }
    let u = m.update(&feedback(
        60,
        &body(1.85),
        &gripped_box_at([-1.0, 2.0, 0.05]),
    ));
    assert_eq!(status_of(&u, "lift").status, ActionStatus::EXECUTING);
}

fn wrist_goal(u: &Update, joint: Joint) -> [f32; 3] {
    let t = u
        .command
        .joint_targets
        .iter()
        .find(|t| t.joint == joint as u8)
        .expect("a wrist target");
    t.position.to_f32()
}

/// The planner's lift targets lie on the box's sides: the IK stopped the palms there, and
/// friction had nothing to hold. Until both press on it they aim `lift_squeeze` inside.
#[test]
fn regression_lift_hands_stopped_on_the_sides_and_friction_had_nothing_to_hold() {
    let mut m = machine();
    m.handle_command(lift_box());
    let body = Body::standing([-1.0, 1.5], PI / 2.0);
    let u = m.update(&feedback(0, &body, &box_at([-1.0, 2.0, 0.0])));
    assert_eq!(status_of(&u, "lift").status, ActionStatus::EXECUTING);
    let squeeze = StateMachineParams::default().lift_squeeze;
    // The box's frame is the world's shifted to (-1, 2): left hand at x = -1 + 0.15.
    let l = wrist_goal(&u, Joint::LeftWrist);
    let r = wrist_goal(&u, Joint::RightWrist);
    assert!((l[0] - (-0.85 - squeeze)).abs() < 1e-4, "left {l:?}");
    assert!((r[0] - (-1.15 + squeeze)).abs() < 1e-4, "right {r:?}");
    assert!((l[2] - 0.15).abs() < 1e-4 && (l[1] - 2.0).abs() < 1e-4);
}

/// Once both hands press, the targets rise from where they were at the grip, not with the
/// box: targets tied to a rising box would rise with it without end.
#[test]
fn a_gripped_lift_raises_its_targets_from_the_grip_and_is_done_after_the_raise() {
    let p = StateMachineParams {
        completion_hold_frames: 1,
        ..Default::default()
    };
    let (raise, frames) = (p.lift_raise_height, p.lift_raise_frames);
    let mut m = machine_with(p);
    m.handle_command(lift_box());
    let body = Body::standing([-1.0, 1.5], PI / 2.0)
        .with(Joint::LeftWrist, [-0.85, 2.0, 0.3])
        .with(Joint::RightWrist, [-1.15, 2.0, 0.3]);
    // The action starts at frame 0; the grip is checked from the next frame on.
    m.update(&feedback(0, &body, &gripped_box_at([-1.0, 2.0, 0.0])));
    let u = m.update(&feedback(1, &body, &gripped_box_at([-1.0, 2.0, 0.0])));
    let start = wrist_goal(&u, Joint::LeftWrist);
    // Halfway through the raise, with the box already 0.3 m up.
    let half = 1 + frames / 2;
    let u = m.update(&feedback(half, &body, &gripped_box_at([-1.0, 2.0, 0.3])));
    let l = wrist_goal(&u, Joint::LeftWrist);
    assert!(
        (l[2] - (start[2] + raise / 2.0)).abs() < 1e-4 && (l[0] - start[0]).abs() < 1e-4,
        "halfway: {l:?} from {start:?}"
    );
    assert_eq!(status_of(&u, "lift").status, ActionStatus::EXECUTING);
    // Moved 0.3 m in hand, but the raise is not over: not done before frame `frames`.
    for f in half + 1..=frames {
        let u = m.update(&feedback(f, &body, &gripped_box_at([-1.0, 2.0, 0.3])));
        if f < 60 {
            continue;
        }
        assert_eq!(
            status_of(&u, "lift").status,
            ActionStatus::EXECUTING,
            "frame {f}"
        );
    }
    // The raise is over, the box 0.4 m up between the hands.
    let body = Body::standing([-1.0, 1.5], PI / 2.0)
        .with(Joint::LeftWrist, [-0.9, 2.0, 0.55])
        .with(Joint::RightWrist, [-1.1, 2.0, 0.55]);
    let mut done = None;
    for f in frames + 1..frames + 80 {
        let u = m.update(&feedback(f, &body, &gripped_box_at([-1.0, 2.0, 0.4])));
        if status_of(&u, "lift").status == ActionStatus::DONE {
            done = Some(u);
            break;
        }
    }
    let u = done.expect("the lift was never done");
    let l = wrist_goal(&u, Joint::LeftWrist);
    assert!((l[2] - (start[2] + raise)).abs() < 1e-4, "after: {l:?}");
    // With nothing left to do the hands keep the box up.
    let u = m.update(&feedback(
        frames + 100,
        &body,
        &gripped_box_at([-1.0, 2.0, 0.4]),
    ));
    assert_eq!(u.state, AgentState::Idle);
    let l = wrist_goal(&u, Joint::LeftWrist);
    assert!((l[2] - (start[2] + raise)).abs() < 1e-4, "held: {l:?}");
}

fn wave() -> ActionCommand {
    let c = start(
        "wave",
        "A person waves the right hand.",
        ActionCommand::TYPE_NON_CONTACT,
        "",
    );
    target(c, Joint::RightWrist, [0.0, 0.0, 1.8], false)
}

#[test]
fn concurrent_actions_merge_caption_pose_of_the_newest_and_all_joint_targets() {
    let mut m = machine();
    m.handle_command(sit());
    let body = Body::standing(SIT_STAND, PI);
    m.update(&feedback(0, &body, &World::default()));
    m.handle_command(wave());
    let u = m.update(&feedback(1, &body, &World::default()));
    assert_eq!(
        status_of(&u, "wave").status,
        ActionStatus::EXECUTING,
        "object-free actions start at once"
    );
    assert_eq!(
        u.command.caption,
        "A person sits down on the sofa and waves the right hand."
    );
    assert!(
        near(loc(&u.command), SIT_STAND, 1e-4),
        "location of the newest action with one"
    );
    let joints: Vec<u8> = u.command.joint_targets.iter().map(|t| t.joint).collect();
    assert_eq!(joints, vec![Joint::Pelvis as u8, Joint::RightWrist as u8]);
}

#[test]
fn navigation_merges_with_object_free_actions_but_not_with_pending_ones() {
    let mut m = machine();
    m.handle_command(wave());
    m.handle_command(sit());
    let u = m.update(&feedback(
        0,
        &Body::standing([-2.0, 0.0], 0.0),
        &World::default(),
    ));
    assert_eq!(u.state, AgentState::Navigating);
    assert_eq!(
        u.command.caption,
        "A person is walking and waves the right hand."
    );
    assert_eq!(u.command.joint_targets.len(), 1);
    assert_eq!(u.command.joint_targets[0].joint, Joint::RightWrist as u8);
    assert_eq!(status_of(&u, "sit").status, ActionStatus::PENDING);
}

#[test]
fn stop_ends_an_action_and_the_agent_goes_idle() {
    let mut m = machine();
    m.handle_command(wave());
    m.update(&feedback(
        0,
        &Body::standing([0.0, 0.0], 0.0),
        &World::default(),
    ));
    m.handle_command(ActionCommand {
        id: "wave".into(),
        op: ActionCommand::OP_STOP,
        ..Default::default()
    });
    let u = m.update(&feedback(
        1,
        &Body::standing([0.0, 0.0], 0.0),
        &World::default(),
    ));
    assert_eq!(status_of(&u, "wave").status, ActionStatus::DONE);
    assert_eq!(u.state, AgentState::Idle);
}

#[test]
fn unknown_anchor_fails_the_action_naming_it() {
    let mut m = machine();
    let mut c = sit();
    c.anchor_object = "sofa9".into();
    m.handle_command(c);
    let u = m.update(&feedback(
        0,
        &Body::standing([0.0, 0.0], 0.0),
        &World::default(),
    ));
    let s = status_of(&u, "sit");
    assert_eq!(s.status, ActionStatus::FAILED);
    assert!(s.reason.contains("sofa9"), "{}", s.reason);
    assert!(u.status.message.contains("sofa9"));
}

#[test]
fn unreachable_stand_location_fails_with_the_planner_reason() {
    let mut m = machine();
    let c = at(
        start(
            "go",
            "A person stands outside.",
            ActionCommand::TYPE_DISTAL,
            "",
        ),
        [9.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
    );
    m.handle_command(c);
    let u = m.update(&feedback(
        0,
        &Body::standing([0.0, 0.0], 0.0),
        &World::default(),
    ));
    let s = status_of(&u, "go");
    assert_eq!(s.status, ActionStatus::FAILED);
    assert!(s.reason.contains("no path"), "{}", s.reason);
}

#[test]
fn command_id_changes_only_when_the_command_does() {
    let mut m = machine();
    let body = Body::standing([0.0, 0.0], 0.0);
    let a = m
        .update(&feedback(0, &body, &World::default()))
        .command
        .command_id;
    let b = m
        .update(&feedback(1, &body, &World::default()))
        .command
        .command_id;
    assert_eq!(a, b);
    m.handle_command(wave());
    let c = m
        .update(&feedback(2, &body, &World::default()))
        .command
        .command_id;
    assert_eq!(c, a + 1);
}

#[test]
fn status_reports_pose_held_objects_and_a_status_line() {
    let mut m = machine();
    m.handle_command(wave());
    let mut fb = feedback(5, &Body::standing([0.5, 0.25], 0.0), &World::default());
    fb.held_objects = vec!["box1".into()];
    let u = m.update(&fb);
    assert_eq!(u.status.frame, 5);
    assert!((u.status.agent_pose.position.x - 0.5).abs() < 1e-6);
    assert_eq!(u.status.held_objects, vec!["box1".to_string()]);
    assert!(
        u.text
            .starts_with("frame 5 interacting: A person waves the right hand."),
        "{}",
        u.text
    );
    assert!(u.text.contains("wave executing"), "{}", u.text);
}

#[test]
fn feedback_missing_a_joint_is_an_error_naming_it() {
    let msg = SimFeedback {
        joint_names: JOINT_NAMES[..21].iter().map(|s| s.to_string()).collect(),
        joint_positions: vec![0.0; 63],
        ..Default::default()
    };
    assert_eq!(
        AgentFeedback::from_msg(&msg),
        Err(FeedbackError::MissingJoint {
            frame: 0,
            joint: "right_wrist"
        })
    );
    let msg = SimFeedback {
        joint_names: vec!["pelvis".into()],
        joint_positions: vec![0.0; 2],
        ..Default::default()
    };
    assert!(matches!(
        AgentFeedback::from_msg(&msg),
        Err(FeedbackError::Length {
            values: 2,
            names: 1,
            ..
        })
    ));
}

/// livingroom_0005/touch-6 of the benchmark: a book stack on a coffee table, the stand
/// 0.45 m from the table's edge. Closing in to 0.3 m of the book stack's own footprint put
/// the approach point over the table, and the body walked onto it. It closes in on the
/// table's edge instead.
#[test]
fn regression_closing_in_on_a_book_on_a_table_walked_onto_the_table() {
    let mut scene = scene();
    scene.objects.push(object(
        10,
        "coffee table1",
        [0.0, -1.5, 0.0],
        0.0,
        [1.0, 0.6, 0.4],
        vec![part("top", [0.0, 0.0, 0.38], [1.0, 0.6, 0.04])],
        false,
    ));
    let mut books = object(
        11,
        "book stack1",
        [0.2, -1.5, 0.4],
        0.3,
        [0.2, 0.15, 0.08],
        vec![],
        true,
    );
    books.parent = Some(10);
    scene.objects.push(books);
    let mut m = machine_in(scene, StateMachineParams::default());
    // In front of the table's +Y edge (y = -1.2), 0.45 m out, facing -Y.
    let stand = [0.2, -0.75];
    let c = target(
        at(
            start(
                "touch",
                "A person touches the book stack with the right hand.",
                ActionCommand::TYPE_CONTACT,
                "book stack1",
            ),
            [stand[0], stand[1], 0.0],
            [0.0, -1.0, 0.0],
        ),
        Joint::RightWrist,
        [0.2, -1.45, 0.44],
        true,
    );
    // Without an anchor object the command's points are world points.
    let c = ActionCommand {
        anchor_object: String::new(),
        ..c
    };
    m.handle_command(c);
    let u = m.update(&feedback(
        0,
        &Body::standing(stand, -PI / 2.0),
        &World::default(),
    ));
    let goal = loc(&u.command);
    assert!(
        goal[1] >= -1.2 + 0.3 - 1e-3,
        "closed in to {goal:?}, past 0.3 m from the table's edge at y = -1.2"
    );
}

/// livingroom_0005/touch-8 of the benchmark: the approach jostled a desk lamp, it tipped
/// over, and a stand that turned with its yaw swung 0.5-1 m around the side table each
/// frame; the body chased it into the table. The stand and facing stay where the object
/// was when the action was first resolved, and the hand's target follows the object's
/// position at that yaw.
#[test]
fn regression_a_stand_turning_with_a_tipped_over_object_swung_round_the_table() {
    // Straight at the surface point, to read the target's own position.
    let mut m = machine_with(StateMachineParams {
        force_approach_offset: 0.0,
        ..Default::default()
    });
    m.handle_command(touch_box());
    let stand = [-1.0, 1.5];
    let body = Body::standing(stand, PI / 2.0);
    let u = m.update(&feedback(0, &body, &World::default()));
    assert_eq!(status_of(&u, "touch").status, ActionStatus::EXECUTING);
    assert!(near(loc(&u.command), stand, 1e-4));
    // The box is knocked 0.1 m along +X and turned a quarter turn.
    let (s, c) = (PI / 4.0).sin_cos();
    let mut world = box_at([-0.9, 2.0, 0.0]);
    world.objects[0].pose.orientation = Quaternion {
        x: 0.0,
        y: 0.0,
        z: s as f64,
        w: c as f64,
    };
    let u = m.update(&feedback(1, &body, &world));
    assert!(
        near(loc(&u.command), stand, 1e-4),
        "the stand moved to {:?}",
        loc(&u.command)
    );
    let f = &u.command.facing;
    assert!(
        near([f.x as f32, f.y as f32], [0.0, 1.0], 1e-4),
        "facing {f:?}"
    );
    let t = &u.command.joint_targets[0].position;
    assert!(
        near([t.x as f32, t.y as f32], [-0.9, 1.85], 1e-4),
        "the hand's target {t:?} did not follow the box at its first yaw"
    );
}

/// bedroom_0000/lift-13 of the benchmark: the hands pushed a large plant container 0.13 m
/// across the floor, and the lift was done. A two-hand lift counts only the rise.
#[test]
fn regression_a_lift_that_pushed_the_plant_across_the_floor_was_done() {
    let mut m = single_check();
    m.handle_command(lift_box());
    let body = Body::standing([-1.0, 1.5], PI / 2.0)
        .with(Joint::LeftWrist, [-0.9, 2.3, 0.15])
        .with(Joint::RightWrist, [-1.1, 2.3, 0.15]);
    for f in 0..120 {
        // Pushed 0.3 m on from frame 1.
        let y = if f == 0 { 2.0 } else { 2.3 };
        let u = m.update(&feedback(f, &body, &gripped_box_at([-1.0, y, 0.0])));
        assert_eq!(
            status_of(&u, "lift").status,
            ActionStatus::EXECUTING,
            "frame {f}"
        );
    }
}

/// bedroom_0000/lift-13 of the benchmark: the executor's motion for a lift walked on into
/// the plant container, the pelvis 5 cm from its face and the arms with no room to reach
/// its sides. An executing touch or lift holds the pelvis where the body closed in, as a
/// pelvis target on no object (a floor hold, not a seat).
#[test]
fn regression_the_body_walked_on_into_the_plant_it_was_to_lift() {
    let hold = |params: StateMachineParams| {
        let mut m = machine_with(params);
        m.handle_command(touch_box());
        let u = m.update(&feedback(
            0,
            &Body::standing([-1.0, 1.5], PI / 2.0),
            &World::default(),
        ));
        assert_eq!(status_of(&u, "touch").status, ActionStatus::EXECUTING);
        u.command
            .joint_targets
            .iter()
            .find(|t| t.joint == Joint::Pelvis as u8)
            .cloned()
    };
    let t = hold(StateMachineParams::default()).expect("no pelvis hold");
    assert!(
        t.object.is_empty(),
        "a hold names no object: {:?}",
        t.object
    );
    // Closed in to 0.3 m of the box's face at y = 1.85.
    let p = t.position.to_f32();
    assert!(near([p[0], p[1]], [-1.0, 1.55], 1e-3), "held at {p:?}");
    let off = StateMachineParams {
        reach_pelvis_hold: false,
        ..Default::default()
    };
    assert!(hold(off).is_none());
}

/// bedroom_0004/sleep-7 of the benchmark: lying with the head on its pillow, the head joint
/// rode the head's radius, 0.10-0.105 m, over the pillow, past `contact_surface_distance`,
/// so the sleep was never done. A head under force from its object is on its surface.
#[test]
fn regression_a_head_resting_on_its_pillow_was_never_on_the_surface() {
    let lie = target(
        at(
            start(
                "lie",
                "A person lies down on the box.",
                ActionCommand::TYPE_CONTACT,
                "box1",
            ),
            [0.0, -0.5, 0.0],
            [0.0, 1.0, 0.0],
        ),
        Joint::Head,
        [0.0, 0.0, 0.405],
        false,
    );
    let status_after_60_frames = |world: &World| {
        let mut m = single_check();
        m.handle_command(lie.clone());
        let body = Body::standing([-1.0, 1.5], PI / 2.0).with(Joint::Head, [-1.0, 2.0, 0.405]);
        let mut u = m.update(&feedback(0, &body, world));
        for f in 1..=60 {
            u = m.update(&feedback(f, &body, world));
        }
        status_of(&u, "lie").status
    };
    let resting = World {
        contacts: vec![force(Joint::Head, "box1", 20.0)],
        ..Default::default()
    };
    assert_eq!(status_after_60_frames(&resting), ActionStatus::DONE);
    assert_eq!(
        status_after_60_frames(&World::default()),
        ActionStatus::EXECUTING,
        "hovering 0.105 m over it, untouched"
    );
}
