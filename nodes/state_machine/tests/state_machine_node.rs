//! The `state_machine` node over real DDS (loopback, domain 102): an action command and a
//! feedback stream in, executor commands and agent statuses out.

use std::time::{Duration, Instant};

use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bibo_msgs::{topics, ActionCommand, ActionStatus, AgentStatus, ExecutorCommand, SimFeedback};
use bibo_runtime::{BiboNode, NodeArgs, Shutdown};
use bibo_scene::{generate_scenes, GenOptions, WalkMap};

#[test]
fn node_answers_feedback_with_commands_and_status() {
    std::env::set_var("ROS_DOMAIN_ID", "102");
    std::env::remove_var("BIBO_DDS_NETWORKS");
    let out = std::env::temp_dir().join(format!("bibo_state_machine_node_{}", std::process::id()));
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
    let executor = me
        .subscription::<ExecutorCommand>(&topics::EXECUTOR_COMMAND)
        .unwrap();
    let status = me
        .subscription::<AgentStatus>(&topics::AGENT_STATUS)
        .unwrap();

    let go = ActionCommand {
        id: "go".into(),
        caption: "A person looks around.".into(),
        interaction_type: ActionCommand::TYPE_DISTAL,
        has_location: true,
        location: Point::from_f32([there[0], there[1], 0.0]),
        has_facing: true,
        facing: Vector3::from_f32([1.0, 0.0, 0.0]),
        ..Default::default()
    };
    let mut joints = [[here[0], here[1], 0.9]; NUM_JOINTS];
    joints[Joint::LeftHip as usize][1] += 0.1;
    joints[Joint::RightHip as usize][1] -= 0.1;
    let frame = |f: u32| SimFeedback {
        frame: f,
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_positions: joints.iter().flatten().copied().collect(),
        root_pose: Pose {
            position: Point::from_f32(joints[0]),
            orientation: Quaternion::IDENTITY,
        },
        ..Default::default()
    };
    let start = Instant::now();
    let (mut got_command, mut got_status) = (None, None);
    let mut f = 0;
    // Resend until answered: messages sent before discovery matched are lost.
    while (got_command.is_none() || got_status.is_none())
        && start.elapsed() < Duration::from_secs(30)
    {
        commands.publish(go.clone()).unwrap();
        feedback.publish(frame(f)).unwrap();
        f += 1;
        std::thread::sleep(Duration::from_millis(100));
        while let Some((c, _)) = executor.take().unwrap() {
            if c.caption != "A person is standing still." {
                got_command = Some(c);
            }
        }
        while let Some((s, _)) = status.take().unwrap() {
            if s.actions.iter().any(|a| a.id == "go") {
                got_status = Some(s);
            }
        }
    }
    let c = got_command.expect("an executor command for the action");
    assert!(
        c.caption.starts_with("A person is"),
        "navigating first: {}",
        c.caption
    );
    assert!(c.has_speed);
    let s = got_status.expect("an agent status naming the action");
    let a = s.actions.iter().find(|a| a.id == "go").unwrap();
    assert!(
        matches!(a.status, ActionStatus::PENDING | ActionStatus::EXECUTING),
        "{a:?}"
    );
    assert_eq!(s.state, AgentStatus::STATE_NAVIGATING);

    shutdown.request();
    server.join().unwrap().unwrap();
    std::fs::remove_dir_all(&out).ok();
}
