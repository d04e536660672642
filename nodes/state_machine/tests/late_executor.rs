//! The `state_machine` node over real DDS (loopback, domain 103), holding a lockstep frame:
//! an executor whose `/executor_command` reader matches after the command for that frame
//! went out still gets it.

use std::time::{Duration, Instant};

use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::{topics, ActionCommand, AgentStatus, ExecutorCommand, SimFeedback};
use bibo_runtime::{BiboNode, NodeArgs, Shutdown};
use bibo_scene::{generate_scenes, GenOptions, WalkMap};

/// Polls `take` until it gives a message that `want` accepts, for at most `limit`.
fn wait_for<T>(
    limit: Duration,
    mut take: impl FnMut() -> Option<T>,
    want: impl Fn(&T) -> bool,
) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < limit {
        while let Some(m) = take() {
            if want(&m) {
                return Some(m);
            }
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    None
}

/// Regression: in lockstep an executor that started after the state machine got its first
/// action missed the command for frame 0 (volatile QoS replays nothing), so no motion came,
/// the simulator held frame 0, and the episode stalled until `bibo eval`'s 60 s watchdog
/// (bedroom_0038/touch-11 of the offline benchmark).
#[test]
fn regression_an_executor_matching_after_the_first_command_waited_for_it_forever() {
    std::env::set_var("ROS_DOMAIN_ID", "103");
    std::env::remove_var("BIBO_DDS_NETWORKS");
    let out = std::env::temp_dir().join(format!("bibo_late_executor_{}", std::process::id()));
    let scenes = generate_scenes(
        &GenOptions {
            count: 1,
            seed: 3,
            living_room_share: 1.0,
        },
        &out,
    )
    .unwrap();
    let scene = bibo_scene::load_scene(&scenes[0].dir).unwrap();
    let walk = WalkMap::new(&scene, 0.3).unwrap();
    let (here, there) = (walk.sample(1).unwrap(), walk.sample(2).unwrap());

    let shutdown = Shutdown::new();
    let args = NodeArgs::parse([
        "--ros-args".to_string(),
        "-p".into(),
        format!("scene_dir:={}", scenes[0].dir.display()),
    ])
    .unwrap();
    let node_shutdown = shutdown.clone();
    let server = std::thread::spawn(move || {
        bibo_state_machine::node::run_state_machine(
            BiboNode::new("state_machine", &args, node_shutdown).unwrap(),
        )
    });

    let mut me = BiboNode::new("script", &NodeArgs::default(), shutdown.clone()).unwrap();
    let commands = me
        .publisher::<ActionCommand>(&topics::ACTION_COMMAND)
        .unwrap();
    let feedback = me.publisher::<SimFeedback>(&topics::FEEDBACK).unwrap();
    let status = me
        .subscription::<AgentStatus>(&topics::AGENT_STATUS)
        .unwrap();
    let start = Instant::now();
    while commands.get_subscription_count(me.ros_node_ref()) == 0
        || feedback.get_subscription_count(me.ros_node_ref()) == 0
    {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "no state machine"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    // Samples sent right after a match can lag (FINDINGS); each is sent once here.
    std::thread::sleep(Duration::from_millis(500));

    // Frame 0 of a lockstep simulator, held until the action comes; no frame follows it.
    let mut joints = [[here[0], here[1], 0.9]; NUM_JOINTS];
    joints[Joint::LeftHip as usize][1] += 0.1;
    joints[Joint::RightHip as usize][1] -= 0.1;
    feedback
        .publish(SimFeedback {
            frame: 0,
            joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
            joint_positions: joints.iter().flatten().copied().collect(),
            root_pose: Pose {
                position: Point::from_f32(joints[0]),
                orientation: Quaternion::IDENTITY,
            },
            ..Default::default()
        })
        .unwrap();
    std::thread::sleep(Duration::from_millis(500));
    commands
        .publish(ActionCommand {
            id: "go".into(),
            caption: "A person looks around.".into(),
            interaction_type: ActionCommand::TYPE_DISTAL,
            has_location: true,
            location: Point::from_f32([there[0], there[1], 0.0]),
            has_facing: true,
            facing: Vector3::from_f32([1.0, 0.0, 0.0]),
            ..Default::default()
        })
        .unwrap();
    // The status goes out with the command for frame 0, which nobody was reading yet.
    let acting = wait_for(
        Duration::from_secs(20),
        || status.take().unwrap().map(|(s, _)| s),
        |s| s.actions.iter().any(|a| a.id == "go"),
    );
    assert!(acting.is_some(), "no agent status naming the action");

    let executor = me
        .subscription::<ExecutorCommand>(&topics::EXECUTOR_COMMAND)
        .unwrap();
    let late = wait_for(
        Duration::from_secs(20),
        || executor.take().unwrap().map(|(c, _)| c),
        |_| true,
    );
    let c = late.expect("the command for the held frame, sent again to the late executor");
    assert!(
        c.caption.starts_with("A person is") && c.has_speed,
        "navigating to the action first: {c:?}"
    );

    shutdown.request();
    server.join().unwrap().unwrap();
    std::fs::remove_dir_all(&out).ok();
}
