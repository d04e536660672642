//! The pipeline's rules with scripted answers on a small hand-made room: format re-asks,
//! conflict and implausible-geometry reflections (bounded), small objects grasped at their
//! centre, and the planning triggers.

use std::sync::{Arc, Mutex};

use bibo_compiler::backend::*;
use bibo_compiler::{CompilerState, OfflinePlanner, Pipeline, PipelineParams, Trigger};
use bibo_core::labels::{DirectionLabel, DistanceLabel, FacingLabel};
use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_msgs::geometry_msgs::{Point, Pose, Quaternion};
use bibo_msgs::{ActionCommand, ActionStatus, AgentStatus};
use bibo_navigator::mapping::ObstacleMap;
use bibo_navigator::NavigatorParams;

fn object(id: u32, name: &str, category: &str, at: [f32; 3], size: [f32; 3]) -> SceneObject {
    SceneObject {
        id,
        name: name.into(),
        category: category.into(),
        placement: Placement {
            position: at,
            yaw: 0.0,
        },
        size,
        parts: vec![BoxPart {
            name: if category == "sofa" { "seat" } else { "body" }.into(),
            center: [0.0, 0.0, size[2] / 2.0],
            size,
        }],
        dynamic: false,
        parent: None,
    }
}

/// A 10 m room: a sofa in the middle, a floor lamp beside it, a cup on the floor in front,
/// a desk lamp and a storage box far away.
fn room() -> Arc<Scene> {
    Arc::new(Scene {
        name: "room".into(),
        room_type: RoomType::LivingRoom,
        floor: vec![[-5.0, -5.0], [5.0, -5.0], [5.0, 5.0], [-5.0, 5.0]],
        wall_height: 2.8,
        objects: vec![
            object(0, "sofa1", "sofa", [0.0, 0.0, 0.0], [0.9, 2.0, 0.45]),
            object(
                1,
                "floor lamp1",
                "floor lamp",
                [0.0, 1.6, 0.0],
                [0.3, 0.3, 1.6],
            ),
            object(2, "cup1", "cup", [1.5, 0.0, 0.0], [0.1, 0.1, 0.12]),
            object(
                3,
                "desk lamp1",
                "desk lamp",
                [4.0, 4.0, 0.0],
                [0.3, 0.3, 0.5],
            ),
            object(
                4,
                "storage box1",
                "storage box",
                [-4.0, -4.0, 0.0],
                [0.5, 0.4, 0.4],
            ),
        ],
    })
}

/// The offline planner with some stages scripted.
#[derive(Default)]
struct Scripted {
    offline: OfflinePlanner,
    /// Next-action answers, in order; the offline planner's after they run out.
    plan: Vec<PlanAnswer>,
    /// Direction answers, in order, before the offline planner's.
    directions: Vec<Result<DirectionLabel, StageError>>,
    /// Stand-pose answers, in order, before the offline planner's.
    stand_poses: Vec<StandPoseAnswer>,
    /// A key-joint surface point to answer with, world frame.
    joint_point: Option<[f32; 3]>,
    /// Whether each key-joint query had the grid, in order (shared: the pipeline owns the
    /// backend).
    joint_grids: Arc<Mutex<Vec<bool>>>,
    /// Every next-action query's notes, in order.
    seen_notes: Vec<Vec<ReflectionNote>>,
    key_joint_calls: usize,
}

impl Backend for Scripted {
    fn name(&self) -> &str {
        "scripted"
    }
    fn refine(&mut self, q: &RefineQuery) -> Result<RefineAnswer, StageError> {
        self.offline.refine(q)
    }
    fn next_action(&mut self, q: &PlanQuery) -> Result<PlanAnswer, StageError> {
        self.seen_notes.push(q.ctx.notes.clone());
        if self.plan.is_empty() {
            return self.offline.next_action(q);
        }
        Ok(self.plan.remove(0))
    }
    fn attributes(&mut self, q: &AttributeQuery) -> Vec<Result<Attributes, StageError>> {
        self.offline.attributes(q)
    }
    fn direction(&mut self, q: &DirectionQuery) -> Result<DirectionLabel, StageError> {
        if self.directions.is_empty() {
            return self.offline.direction(q);
        }
        self.directions.remove(0)
    }
    fn distance(&mut self, q: &DistanceQuery) -> Result<DistanceLabel, StageError> {
        self.offline.distance(q)
    }
    fn facing(&mut self, q: &FacingQuery) -> Result<FacingLabel, StageError> {
        self.offline.facing(q)
    }
    fn stand_pose(&mut self, q: &PoseQuery) -> Result<StandPoseAnswer, StageError> {
        if self.stand_poses.is_empty() {
            return self.offline.stand_pose(q);
        }
        Ok(self.stand_poses.remove(0))
    }
    fn key_joint(&mut self, q: &JointQuery) -> Result<JointAnswer, StageError> {
        self.key_joint_calls += 1;
        self.joint_grids.lock().unwrap().push(q.grid);
        let mut a = self.offline.key_joint(q)?;
        if let Some(p) = self.joint_point {
            a.surface_point = Some(p);
        }
        Ok(a)
    }
}

fn pipeline(backend: Scripted) -> Pipeline {
    pipeline_with(backend, PipelineParams::default())
}

fn pipeline_with(backend: Scripted, params: PipelineParams) -> Pipeline {
    let scene = room();
    let map = ObstacleMap::build(&scene, &NavigatorParams::default()).unwrap();
    Pipeline::new(Box::new(backend), scene, map, params)
}

fn without_labels() -> PipelineParams {
    PipelineParams {
        image_labels: false,
        ..Default::default()
    }
}

fn starts(commands: &[ActionCommand]) -> Vec<&str> {
    commands
        .iter()
        .filter(|c| c.op == ActionCommand::OP_START)
        .map(|c| c.target_object.as_str())
        .collect()
}

fn status(frame: u32, reports: &[(&str, u8)]) -> AgentStatus {
    AgentStatus {
        frame,
        agent_pose: Pose {
            position: Point {
                x: 2.0,
                y: 0.0,
                z: 0.0,
            },
            orientation: Quaternion::IDENTITY,
        },
        actions: reports
            .iter()
            .map(|(id, s)| ActionStatus {
                id: id.to_string(),
                status: *s,
                ..Default::default()
            })
            .collect(),
        ..Default::default()
    }
}

#[test]
fn a_sequence_runs_step_by_step_on_the_state_machines_reports() {
    let mut p = pipeline(Scripted::default());
    let out = p.on_instruction("Sit on sofa1, then turn on floor lamp1");
    assert_eq!(out.trigger, Trigger::Instruction);
    assert_eq!(out.state, CompilerState::Running);
    assert_eq!(starts(&out.commands), vec!["sofa1"]);
    let sit = out.commands[0].id.clone();
    // Executing, fewer than 150 frames on: nothing to do.
    assert!(p
        .on_status(&status(10, &[(&sit, ActionStatus::EXECUTING)]))
        .is_none());
    // 150 frames after the last plan: a periodic step, which skips.
    let periodic = p
        .on_status(&status(160, &[(&sit, ActionStatus::EXECUTING)]))
        .expect("periodic replanning");
    assert_eq!(periodic.trigger, Trigger::Period);
    assert!(periodic.commands.is_empty());
    // Done: the sit is stopped and the lamp started.
    let next = p
        .on_status(&status(170, &[(&sit, ActionStatus::DONE)]))
        .expect("an action ended");
    assert_eq!(next.trigger, Trigger::ActionEnded);
    assert_eq!(next.commands[0].op, ActionCommand::OP_STOP);
    assert_eq!(next.commands[0].id, sit);
    assert_eq!(starts(&next.commands), vec!["floor lamp1"]);
    let lamp = next.commands[1].id.clone();
    let last = p
        .on_status(&status(400, &[(&lamp, ActionStatus::DONE)]))
        .unwrap();
    assert_eq!(last.state, CompilerState::Finished);
    assert_eq!(last.commands.len(), 1);
    assert_eq!(last.commands[0].op, ActionCommand::OP_STOP);
}

#[test]
fn a_failed_action_fails_the_instruction_with_its_reason() {
    let mut p = pipeline(Scripted::default());
    let out = p.on_instruction("Lift storage box1");
    let id = out.commands[0].id.clone();
    let mut failed = status(50, &[(&id, ActionStatus::FAILED)]);
    failed.actions[0].reason = "the humanoid fell".into();
    let next = p.on_status(&failed).unwrap();
    assert_eq!(next.commands.len(), 1, "only the stop: {:?}", next.commands);
    assert_eq!(
        next.state,
        CompilerState::Failed("action \"Pick up storage box1.\" failed: the humanoid fell".into())
    );
}

#[test]
fn a_format_violation_is_asked_again_then_gives_up() {
    let bad = || Err(StageError::Format("no marker between >>> and <<<".into()));
    let mut p = pipeline(Scripted {
        directions: vec![bad()],
        ..Default::default()
    });
    let out = p.on_instruction("Sit on sofa1");
    assert_eq!(starts(&out.commands), vec!["sofa1"]);
    let asks = out
        .log
        .iter()
        .filter(|l| l.stage == Stage::Direction)
        .count();
    assert_eq!(asks, 2, "asked again once");

    let mut p = pipeline(Scripted {
        directions: vec![bad(), bad(), bad()],
        ..Default::default()
    });
    let out = p.on_instruction("Sit on sofa1");
    assert!(out.commands.is_empty());
    match out.state {
        CompilerState::Failed(why) => assert!(why.contains("answer format"), "{why}"),
        s => panic!("{s:?}"),
    }
}

#[test]
fn a_far_concurrent_action_is_rolled_back_with_the_reason_and_a_fix() {
    let mut p = pipeline(Scripted {
        plan: vec![
            PlanAnswer::Start("Sit on sofa1.".into()),
            PlanAnswer::Start("Turn on desk lamp1.".into()),
            PlanAnswer::Skip,
        ],
        ..Default::default()
    });
    let out = p.on_instruction("Sit on sofa1 while you turn on desk lamp1");
    assert_eq!(
        starts(&out.commands),
        vec!["sofa1"],
        "the lamp was rolled back"
    );
    assert_eq!(out.state, CompilerState::Running);
    let notes = out
        .log
        .iter()
        .rev()
        .find(|l| l.stage == Stage::NextAction)
        .unwrap()
        .query["notes"]
        .clone();
    let text = notes.to_string();
    assert!(text.contains("too far apart"), "{text}");
    assert!(text.contains("stop \\\"Sit on sofa1.\\\""), "{text}");
}

#[test]
fn two_hands_on_one_joint_conflict_and_the_offline_planner_follows_the_fix() {
    // Touching the lamp while the cup is touched: both need the right hand; the offline
    // planner answers the note's fix by stopping the cup, then starts the lamp.
    let mut p = pipeline(Scripted {
        plan: vec![
            PlanAnswer::Start("Touch cup1.".into()),
            PlanAnswer::Start("Touch floor lamp1.".into()),
        ],
        ..Default::default()
    });
    let out = p.on_instruction("Touch cup1 while you touch floor lamp1");
    let ops: Vec<(u8, &str)> = out
        .commands
        .iter()
        .map(|c| (c.op, c.target_object.as_str()))
        .collect();
    assert_eq!(
        ops,
        vec![
            (ActionCommand::OP_START, "cup1"),
            (ActionCommand::OP_STOP, ""),
            (ActionCommand::OP_START, "floor lamp1"),
        ]
    );
    let text = serde_json::to_string(&out.log).unwrap();
    assert!(text.contains("both use the right_hand"), "{text}");
}

#[test]
fn an_unreachable_joint_target_is_reflected_and_the_reflections_are_bounded() {
    let mut p = pipeline(Scripted {
        joint_point: Some([3.0, 3.0, 0.5]),
        ..Default::default()
    });
    let out = p.on_instruction("Turn on floor lamp1");
    assert!(out.commands.is_empty());
    match &out.state {
        CompilerState::Failed(why) => {
            assert!(why.contains("gave up after 3 reflections"), "{why}");
            assert!(why.contains("beyond reach"), "{why}");
        }
        s => panic!("{s:?}"),
    }
}

#[test]
fn a_small_object_is_grasped_at_its_centre_without_asking() {
    let scripted = Scripted::default();
    let mut p = pipeline(scripted);
    let out = p.on_instruction("Touch cup1");
    let c = &out.commands[0];
    assert_eq!(c.anchor_object, "cup1");
    assert_eq!(c.joint_targets.len(), 1);
    let t = &c.joint_targets[0].position;
    assert!(
        t.x.abs() < 1e-5 && t.y.abs() < 1e-5 && (t.z - 0.06).abs() < 1e-5,
        "{t:?}"
    );
    assert!(out.log.iter().all(|l| l.stage != Stage::KeyJoint));
}

#[test]
fn regression_at_the_same_time_ran_in_sequence_and_sit_and_lie_down_at_once_was_not_refused() {
    let mut p = pipeline(Scripted::default());
    let out = p.on_instruction("Sit on sofa1 and turn on floor lamp1 at the same time");
    assert_eq!(
        starts(&out.commands),
        vec!["sofa1", "floor lamp1"],
        "both started in one step: {:?}",
        out.log
    );
    let mut p = pipeline(Scripted::default());
    let out = p.on_instruction("sit and lie down on sofa1 at once");
    assert!(out.commands.is_empty(), "{:?}", out.commands);
    let CompilerState::Failed(why) = &out.state else {
        panic!("{:?}", out.state)
    };
    assert!(
        why.contains("\"Sit on sofa1\" and \"Lie down on sofa1\" cannot be done at the same time")
            && why.contains("pelvis")
            && why.contains("then"),
        "{why}"
    );
}

#[test]
fn an_unplannable_instruction_leaves_the_running_one_alone() {
    let mut p = pipeline(Scripted::default());
    let first = p.on_instruction("Sit on sofa1");
    assert_eq!(starts(&first.commands), vec!["sofa1"]);
    let bad = p.on_instruction("Sit on fridge1");
    assert!(bad.commands.is_empty());
    assert!(matches!(bad.state, CompilerState::Failed(ref w) if w.contains("fridge1")));
    assert_eq!(p.state(), CompilerState::Running);
    // A new valid one stops the sit first.
    let next = p.on_instruction("Turn on floor lamp1");
    assert_eq!(next.commands[0].op, ActionCommand::OP_STOP);
    assert_eq!(next.commands[0].id, first.commands[0].id);
    assert_eq!(starts(&next.commands), vec!["floor lamp1"]);
}

#[test]
fn seated_the_body_stays_put_and_sits_at_the_end_near_the_lamp() {
    let scene = room();
    let mut p = pipeline(Scripted::default());
    let out = p.on_instruction("Sit on sofa1 while you turn on floor lamp1");
    assert_eq!(starts(&out.commands), vec!["sofa1", "floor lamp1"]);
    let (sit, lamp) = (&out.commands[0], &out.commands[1]);
    let world = |c: &ActionCommand| {
        let a = scene.object(&c.anchor_object).unwrap();
        a.placement.to_world(c.location.to_f32())
    };
    let (ws, wl) = (world(sit), world(lamp));
    assert!(
        (ws[0] - wl[0]).abs() < 1e-4 && (ws[1] - wl[1]).abs() < 1e-4,
        "{ws:?} {wl:?}"
    );
    // The lamp's command faces as the seated agent does (both anchors have yaw 0).
    assert!(
        (sit.facing.x - lamp.facing.x).abs() < 1e-5 && (sit.facing.y - lamp.facing.y).abs() < 1e-5
    );
    assert!(out
        .log
        .iter()
        .any(|l| l.stage == Stage::Direction && l.query["pinned_by"] == "Sit on sofa1."));
    // Hips at the lamp's end of the 2 m seat: 0.25 m inside its +Y edge, to within half a
    // grid cell (2 m / 8 / 2), on the seat's top.
    let hips = &sit.joint_targets[0].position;
    assert!((hips.y - 0.75).abs() <= 0.125 + 1e-4, "{hips:?}");
    assert!((hips.z - 0.45).abs() < 1e-3, "{hips:?}");
    // The hand goes to the lamp, within reach of the hips.
    let hand = &lamp.joint_targets[0];
    assert_eq!(hand.object, "floor lamp1");
    let h = scene
        .object("floor lamp1")
        .unwrap()
        .placement
        .to_world(hand.position.to_f32());
    assert!(
        (h[0] - hips.x as f32).hypot(h[1] - hips.y as f32) < 1.2,
        "{h:?}"
    );
}

#[test]
fn without_image_labels_the_pose_and_the_joint_points_are_asked_as_coordinates() {
    let scene = room();
    let labelled = pipeline(Scripted::default()).on_instruction("Sit on sofa1");
    let mut p = pipeline_with(Scripted::default(), without_labels());
    let out = p.on_instruction("Sit on sofa1");
    assert_eq!(starts(&out.commands), vec!["sofa1"]);
    let stages: Vec<Stage> = out.log.iter().map(|l| l.stage).collect();
    assert!(stages.contains(&Stage::StandPose), "{stages:?}");
    assert!(
        !stages
            .iter()
            .any(|s| matches!(s, Stage::Direction | Stage::Distance | Stage::Facing)),
        "no label stage is asked: {stages:?}"
    );
    // The offline planner's coordinates are its label rule's point: the same stand pose.
    let (a, b) = (&labelled.commands[0], &out.commands[0]);
    assert!(
        (a.location.x - b.location.x).abs() < 1e-5 && (a.location.y - b.location.y).abs() < 1e-5,
        "{:?} against {:?}",
        a.location,
        b.location
    );
    assert!((a.facing.x - b.facing.x).abs() < 1e-5 && (a.facing.y - b.facing.y).abs() < 1e-5);
    // The hips go on the seat's top, asked without a grid.
    let hips = scene
        .object("sofa1")
        .unwrap()
        .placement
        .to_world(b.joint_targets[0].position.to_f32());
    assert!(hips[0].abs() < 0.45 && hips[1].abs() < 1.0, "{hips:?}");
    assert!((hips[2] - 0.55).abs() < 1e-3, "{hips:?}");
}

#[test]
fn the_key_joint_query_has_the_grid_only_with_image_labels() {
    for (params, grid) in [(PipelineParams::default(), true), (without_labels(), false)] {
        let grids = Arc::new(Mutex::new(Vec::new()));
        let mut p = pipeline_with(
            Scripted {
                joint_grids: grids.clone(),
                ..Default::default()
            },
            params,
        );
        let out = p.on_instruction("Turn on floor lamp1");
        assert_eq!(starts(&out.commands), vec!["floor lamp1"]);
        assert_eq!(*grids.lock().unwrap(), vec![grid]);
    }
}

#[test]
fn a_stand_point_off_the_free_floor_is_rolled_back_with_a_note() {
    let mut p = pipeline_with(
        Scripted {
            // The sofa's middle, then a point outside the room.
            stand_poses: vec![
                StandPoseAnswer {
                    stand: [0.0, 0.0],
                    yaw: 0.0,
                },
                StandPoseAnswer {
                    stand: [7.0, 0.0],
                    yaw: 0.0,
                },
            ],
            ..Default::default()
        },
        without_labels(),
    );
    let out = p.on_instruction("Sit on sofa1");
    assert_eq!(
        starts(&out.commands),
        vec!["sofa1"],
        "started on the third try"
    );
    let notes = &out
        .log
        .iter()
        .rev()
        .find(|l| l.stage == Stage::NextAction)
        .unwrap()
        .query["notes"];
    let notes: Vec<ReflectionNote> = serde_json::from_value(notes.clone()).unwrap();
    assert_eq!(notes.len(), 2, "{notes:?}");
    for (n, at) in notes.iter().zip(["(0.00, 0.00)", "(7.00, 0.00)"]) {
        assert_eq!(n.stage, Stage::StandPose);
        assert!(
            n.reason.starts_with(at) && n.reason.contains("is not free floor"),
            "{n:?}"
        );
        assert!(n.fixes[0].contains("open floor near sofa1"), "{n:?}");
    }
}

#[test]
fn the_offline_planner_without_labels_takes_its_next_side_after_each_rejection() {
    let scene = room();
    let mut offline = OfflinePlanner;
    let mut pose = PoseQuery {
        ctx: StageContext {
            scene: scene.clone(),
            instruction: "Sit on sofa1".into(),
            agent: AgentSnapshot::default(),
            notes: vec![],
        },
        action: "Sit on sofa1.".into(),
        caption: "A person sits down on the sofa.".into(),
        anchor: "sofa1".into(),
        target: Some("sofa1".into()),
        other_anchors: vec![],
        interaction: InteractionKind::Contact,
    };
    let sofa = scene.object("sofa1").unwrap();
    let mut left: Vec<DirectionLabel> = DirectionLabel::all().collect();
    for rejected in 0..3 {
        // With labels, the same rule over the sides not yet turned down.
        let label = offline
            .direction(&DirectionQuery {
                pose: pose.clone(),
                available: left.clone(),
            })
            .unwrap();
        let local = label.stand_point([sofa.size[0], sofa.size[1]]);
        let want = sofa.placement.to_world([local[0], local[1], 0.0]);
        let got = offline.stand_pose(&pose).unwrap();
        assert!(
            (got.stand[0] - want[0]).abs() < 1e-5 && (got.stand[1] - want[1]).abs() < 1e-5,
            "after {rejected} rejections: {got:?}, label {label} at {want:?}"
        );
        left.retain(|&l| l != label);
        pose.ctx.notes.push(ReflectionNote {
            stage: Stage::StandPose,
            action: pose.action.clone(),
            reason: "not free floor".into(),
            fixes: vec![],
        });
    }
}

/// #30 point 1: a killed state machine, restarted by the launcher, was never given its
/// action again with the offline planner (the ground-truth planner re-sends it): the run
/// idled until its time limit. Actions under way that the state machine's statuses stop
/// listing are sent again, once they have been missing for a while; finished ones are not.
#[test]
fn regression_actions_a_restarted_state_machine_forgot_are_sent_again() {
    use bibo_compiler::node::{Resender, RESEND_AFTER_STATUSES};
    let mut p = pipeline(Scripted::default());
    let out = p.on_instruction("Sit on sofa1, then turn on floor lamp1");
    let sit = out.commands[0].clone();
    let mut r = Resender::default();
    // A command in flight: the first statuses do not list it yet, then it is executing.
    for f in 1..4 {
        let s = status(f, &[]);
        p.on_status(&s);
        assert!(r.on_status(&p, &s).is_empty());
    }
    for f in 4..40 {
        let s = status(f, &[(&sit.id, ActionStatus::EXECUTING)]);
        p.on_status(&s);
        assert!(r.on_status(&p, &s).is_empty());
    }
    // The state machine is killed and restarted: it reports no action at all.
    let mut again = Vec::new();
    for f in 40..40 + RESEND_AFTER_STATUSES {
        let s = status(f, &[]);
        p.on_status(&s);
        again = r.on_status(&p, &s);
        if f + 1 < 40 + RESEND_AFTER_STATUSES {
            assert!(again.is_empty(), "sent again too soon, at frame {f}");
        }
    }
    assert_eq!(again.len(), 1, "{again:?}");
    assert_eq!(again[0].id, sit.id);
    assert_eq!(again[0].op, ActionCommand::OP_START);
    assert_eq!(again[0].target_object, "sofa1");
    // Once the sit is done and stopped, a state machine not listing it needs nothing.
    let next = p
        .on_status(&status(200, &[(&sit.id, ActionStatus::DONE)]))
        .unwrap();
    let lamp = next.commands[1].id.clone();
    for f in 201..230 {
        let s = status(f, &[(&lamp, ActionStatus::EXECUTING)]);
        p.on_status(&s);
        assert!(r.on_status(&p, &s).is_empty());
    }
}
