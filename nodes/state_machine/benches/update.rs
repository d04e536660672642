//! Cost of one state machine update (per 20 fps feedback frame) and of a ground-truth plan, on
//! generated living room 0 with the navigator at its default 512² map.
//!
//! `cargo bench -p bibo_state_machine --bench update`

use bibo_core::skeleton::{Joint, JOINT_NAMES, NUM_JOINTS};
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion};
use bibo_msgs::SimFeedback;
use bibo_navigator::{Navigator, NavigatorParams};
use bibo_scene::{build_scene, generate::scene_tasks, GenOptions, WalkMap};
use bibo_state_machine::gt_planner::GtPlanner;
use bibo_state_machine::{AgentFeedback, AgentState, StateMachine, StateMachineParams};
use criterion::{criterion_group, criterion_main, Criterion};

/// A standing body at `at` facing +X.
fn standing(at: [f32; 2]) -> AgentFeedback {
    let mut joints = [[at[0], at[1], 0.9]; NUM_JOINTS];
    joints[Joint::LeftHip as usize][1] += 0.1;
    joints[Joint::RightHip as usize][1] -= 0.1;
    let msg = SimFeedback {
        joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
        joint_positions: joints.iter().flatten().copied().collect(),
        root_pose: Pose {
            position: Point::from_f32(joints[0]),
            orientation: Quaternion::IDENTITY,
        },
        ..Default::default()
    };
    AgentFeedback::from_msg(&msg).expect("a full skeleton")
}

fn benches(c: &mut Criterion) {
    let scene = build_scene(&GenOptions::default(), 0);
    let tasks = scene_tasks(&scene, 0);
    let navigator = Navigator::new(&scene, &NavigatorParams::default()).expect("scene maps");
    let start = WalkMap::new(&scene, 0.2)
        .and_then(|w| w.sample(1))
        .expect("walkable floor");
    let planner = GtPlanner::new(&scene, navigator.map());
    let first = tasks
        .tasks
        .iter()
        .find_map(|e| planner.plan(&e.task, start).ok())
        .expect("a plannable task");
    let command = first[0][0].clone();
    let feedback = standing(start);

    c.bench_function("gt_plan_all_tasks_of_a_scene", |b| {
        b.iter(|| {
            tasks
                .tasks
                .iter()
                .filter_map(|e| planner.plan(&e.task, start).ok())
                .count()
        })
    });
    let mut group = c.benchmark_group("state_machine_update");
    for (name, replan_interval_frames) in [
        ("navigating_cached_path", 1_000_000),
        ("navigating_replanning", 1),
    ] {
        // Frames advance every iteration; the action must not time out during the run.
        let params = StateMachineParams {
            replan_interval_frames,
            action_timeout_frames: u32::MAX,
            ..Default::default()
        };
        let mut machine = StateMachine::new(scene.clone(), navigator.clone(), params);
        machine.handle_command(command.clone());
        let state = machine.update(&feedback).state;
        assert_eq!(
            state,
            AgentState::Navigating,
            "{name}: {:?}",
            machine.actions()[0].progress
        );
        let mut frame = feedback.clone();
        group.bench_function(name, |b| {
            b.iter(|| {
                frame.frame += 1;
                machine.update(&frame)
            })
        });
        assert_eq!(
            machine.update(&frame).state,
            AgentState::Navigating,
            "{name} still navigates"
        );
    }
    group.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
