//! How well a backend compiles the task generator's instructions, against the generator's
//! ground-truth missions (`bibo compiler accuracy`).
//!
//! Each task's prompt goes through the [`Pipeline`]; the state machine is stood in for by
//! reporting every started action done (the agent moved to its stand point), so the whole
//! mission is planned. The started actions, in order, are compared with the mission's
//! interactions, in order:
//! - **object choice**: the action's target is an object the mission's name may mean
//!   (`category[index][*]` rules) and the number of actions matches;
//! - **attributes**: its interaction type (sit, sleep, touch: contact; lift: manipulation;
//!   watch: distal; reach: non-contact) and key joints (sit: pelvis; sleep: pelvis and head;
//!   touch: one wrist; lift: both wrists; watch, reach: none) are the ones the interaction
//!   needs;
//! - **pose**: the stand point is on free floor and fits the interaction: non-distal within
//!   [`REACH_FROM_SURFACE`] of the target's footprint, facing it within 45° (sit: the way the
//!   seat faces within 45°, as the sit criterion's torso; sleep: away from the bed within
//!   45°); distal in front of the target (its +X half-plane), 0.5–3 m from
//!   its footprint and facing it within 30°.

use std::sync::Arc;

use bibo_core::scene::{Scene, SceneObject};
use bibo_core::skeleton::Joint;
use bibo_msgs::geometry_msgs::{Point as PointMsg, Pose, Quaternion};
use bibo_msgs::{ActionCommand, ActionStatus, AgentStatus};
use bibo_navigator::mapping::ObstacleMap;
use bibo_navigator::NavigatorParams;
use bibo_state_machine::geometry::{
    angle_between, distance2, nearest_footprint_point, rotate_to_world,
};
use bibo_tasks::{Interaction, InteractionType, ObjectRef, Task, TaskEntry, TaskKind};

use crate::backend::Backend;
use crate::pipeline::{CompilerState, Pipeline, PipelineParams};

/// A non-distal stand point may be this far from the target's surface, metres.
pub const REACH_FROM_SURFACE: f32 = 0.75;
/// Most planning steps simulated per task.
const MAX_STEPS: usize = 60;

/// Correct counts over interactions (and tasks).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Tally {
    /// Tasks evaluated.
    pub tasks: usize,
    /// Tasks whose every interaction was right in all three respects.
    pub tasks_correct: usize,
    /// Tasks whose instruction the pipeline failed on.
    pub tasks_failed: usize,
    /// Mission interactions.
    pub interactions: usize,
    /// Right object.
    pub objects: usize,
    /// Right interaction type and key joints.
    pub attributes: usize,
    /// Plausible pose.
    pub poses: usize,
}

impl Tally {
    /// Adds another tally.
    pub fn add(&mut self, o: &Tally) {
        self.tasks += o.tasks;
        self.tasks_correct += o.tasks_correct;
        self.tasks_failed += o.tasks_failed;
        self.interactions += o.interactions;
        self.objects += o.objects;
        self.attributes += o.attributes;
        self.poses += o.poses;
    }
}

/// One task's result.
#[derive(Debug, Clone, serde::Serialize)]
pub struct TaskResult {
    /// The scene's name.
    pub scene: String,
    /// The task's difficulty.
    pub kind: TaskKind,
    /// The prompt.
    pub prompt: String,
    /// Counts.
    pub tally: Tally,
    /// The pipeline's failure, if it failed.
    pub failure: Option<String>,
    /// The started actions' targets and captions, in order.
    pub actions: Vec<(String, String)>,
}

fn expected_type(kind: InteractionType) -> u8 {
    match kind {
        InteractionType::Sit | InteractionType::Sleep | InteractionType::Touch => {
            ActionCommand::TYPE_CONTACT
        }
        InteractionType::Lift => ActionCommand::TYPE_MANIPULATION,
        InteractionType::Watch => ActionCommand::TYPE_DISTAL,
        InteractionType::Reach => ActionCommand::TYPE_NON_CONTACT,
    }
}

fn joints_fit(kind: InteractionType, c: &ActionCommand) -> bool {
    let mut joints: Vec<u8> = c.joint_targets.iter().map(|t| t.joint).collect();
    joints.sort();
    let j = |x: Joint| x as u8;
    let wrist = |x: u8| x == j(Joint::LeftWrist) || x == j(Joint::RightWrist);
    match kind {
        InteractionType::Sit => joints == [j(Joint::Pelvis)],
        InteractionType::Sleep => joints == [j(Joint::Pelvis), j(Joint::Head)],
        InteractionType::Touch => joints.len() == 1 && wrist(joints[0]),
        InteractionType::Lift => joints == [j(Joint::LeftWrist), j(Joint::RightWrist)],
        InteractionType::Watch | InteractionType::Reach => joints.is_empty(),
    }
}

/// Whether a command's pose fits the interaction with `target` (see the module docs).
pub fn pose_fits(
    scene: &Scene,
    map: &ObstacleMap,
    kind: InteractionType,
    target: &SceneObject,
    c: &ActionCommand,
) -> bool {
    let Some(anchor) = scene.object(&c.anchor_object) else {
        return false;
    };
    let stand = anchor.placement.to_world(c.location.to_f32());
    let facing = rotate_to_world(&anchor.placement, c.facing.to_f32());
    if !map.is_free_at([stand[0], stand[1]]) {
        return false;
    }
    let centre = target.center();
    let to_target = [centre[0] - stand[0], centre[1] - stand[1]];
    let angle = angle_between([facing[0], facing[1]], to_target).to_degrees();
    // Horizontal: a book on a shelf is reached from the floor beside the shelf.
    let gap = distance2(
        nearest_footprint_point(target, &target.placement, [stand[0], stand[1]]),
        [stand[0], stand[1]],
    );
    match kind {
        InteractionType::Watch => {
            let local = target.placement.to_local(stand);
            local[0] > 0.0 && (0.5..=3.0).contains(&gap) && angle <= 30.0
        }
        InteractionType::Sit => {
            let front = target.placement.front();
            gap <= REACH_FROM_SURFACE
                && angle_between([facing[0], facing[1]], front).to_degrees() <= 45.0
        }
        InteractionType::Sleep => gap <= REACH_FROM_SURFACE && angle >= 135.0,
        _ => gap <= REACH_FROM_SURFACE && angle <= 45.0,
    }
}

fn status_with_done(frame: u32, started: &[ActionCommand], at: [f32; 2]) -> AgentStatus {
    AgentStatus {
        frame,
        agent_pose: Pose {
            position: PointMsg {
                x: at[0] as f64,
                y: at[1] as f64,
                z: 0.0,
            },
            orientation: Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 1.0,
            },
        },
        actions: started
            .iter()
            .map(|c| ActionStatus {
                id: c.id.clone(),
                caption: c.caption.clone(),
                status: ActionStatus::DONE,
                elapsed_frames: 100,
                elapsed_s: 5.0,
                reason: String::new(),
            })
            .collect(),
        ..Default::default()
    }
}

/// Compiles one task from `start` and scores it.
pub fn evaluate_task(
    backend: Box<dyn Backend>,
    scene: &Arc<Scene>,
    map: &ObstacleMap,
    entry: &TaskEntry,
    start: [f32; 2],
) -> TaskResult {
    let task: &Task = &entry.task;
    let mut pipeline = Pipeline::new(
        backend,
        scene.clone(),
        map.clone(),
        PipelineParams::default(),
    );
    let mut started: Vec<ActionCommand> = Vec::new();
    let mut at = start;
    let initial = status_with_done(0, &[], start);
    pipeline.on_status(&initial);
    let mut outcome = Some(pipeline.on_instruction(&task.prompt));
    let mut frame = 0;
    for _ in 0..MAX_STEPS {
        let Some(step) = outcome.take() else { break };
        for c in step
            .commands
            .into_iter()
            .filter(|c| c.op == ActionCommand::OP_START)
        {
            if let Some(anchor) = scene.object(&c.anchor_object) {
                let w = anchor.placement.to_world(c.location.to_f32());
                at = [w[0], w[1]];
            }
            started.push(c);
        }
        if step.state != CompilerState::Running {
            break;
        }
        frame += 200;
        outcome = pipeline.on_status(&status_with_done(frame, &started, at));
    }
    let failure = match pipeline.state() {
        CompilerState::Failed(why) => Some(why),
        _ => None,
    };
    let wanted: Vec<&Interaction> = task.mission.iter().flatten().collect();
    let mut tally = Tally {
        tasks: 1,
        tasks_failed: usize::from(failure.is_some()),
        interactions: wanted.len(),
        ..Default::default()
    };
    let counts_match = wanted.len() == started.len();
    for (i, c) in wanted.iter().zip(&started) {
        let target = scene.object(&c.target_object);
        let object_ok = counts_match
            && target.is_some_and(|t| ObjectRef::parse(&i.object).is_ok_and(|r| r.names(t)));
        let attr_ok = c.interaction_type == expected_type(i.kind) && joints_fit(i.kind, c);
        let pose_ok = target.is_some_and(|t| pose_fits(scene, map, i.kind, t, c));
        tally.objects += usize::from(object_ok);
        tally.attributes += usize::from(attr_ok);
        tally.poses += usize::from(pose_ok);
    }
    tally.tasks_correct = usize::from(
        failure.is_none()
            && counts_match
            && tally.objects == tally.interactions
            && tally.attributes == tally.interactions
            && tally.poses == tally.interactions,
    );
    TaskResult {
        scene: scene.name.clone(),
        kind: entry.kind,
        prompt: task.prompt.clone(),
        tally,
        failure,
        actions: started
            .iter()
            .map(|c| (c.target_object.clone(), c.caption.clone()))
            .collect(),
    }
}

/// Scores every task of generated scenes `0..scenes` (dataset `seed`), each from the scene's
/// sampled start point; `backend` makes a fresh backend per task.
pub fn evaluate_generated(
    scenes: usize,
    seed: u64,
    backend: &dyn Fn() -> Box<dyn Backend>,
) -> anyhow::Result<(Tally, Vec<TaskResult>)> {
    let opts = bibo_scene::GenOptions {
        count: scenes,
        seed,
        ..Default::default()
    };
    let mut total = Tally::default();
    let mut results = Vec::new();
    for index in 0..scenes {
        let scene = Arc::new(bibo_scene::build_scene(&opts, index));
        let map = ObstacleMap::build(&scene, &NavigatorParams::default())
            .map_err(|e| anyhow::anyhow!("scene {}: {e}", scene.name))?;
        let tasks = bibo_scene::generate::scene_tasks(&scene, seed);
        let start = bibo_scene::sample_start(&scene, 0.3, seed).unwrap_or([0.0, 0.0]);
        for entry in &tasks.tasks {
            let r = evaluate_task(backend(), &scene, &map, entry, start);
            total.add(&r.tally);
            results.push(r);
        }
    }
    Ok((total, results))
}
