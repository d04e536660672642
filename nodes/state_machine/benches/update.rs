//! Cost of one state machine update (per 20 fps feedback frame) and of a ground-truth plan, on
//! generated living room 0 with the navigator at its default 512² map.
//!
//! `cargo bench -p bibo_state_machine --bench update`

#[path = "../tests/common/mod.rs"]
mod common;

use bibo_navigator::{Navigator, NavigatorParams};
use bibo_scene::{build_scene, generate::scene_tasks, GenOptions, WalkMap};
use bibo_state_machine::gt_planner::GtPlanner;
use bibo_state_machine::{AgentFeedback, AgentState, StateMachine, StateMachineParams};
use criterion::{criterion_group, criterion_main, Criterion};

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
    let feedback = AgentFeedback::from_msg(&common::standing(0, start)).expect("a full skeleton");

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
