//! The VLM backend against the scripted chat-completions server on 127.0.0.1: each stage
//! sends the expected prompt and rendered images and reads the answer format strictly.

use bibo_compiler::backend::*;
use bibo_compiler::vlm::VlmBackend;
use bibo_compiler::vote::vote_attributes;
use bibo_core::labels::{DirectionLabel, DistanceLabel, FacingLabel, JointDirection};
use bibo_core::scene::Scene;
use bibo_vlm::scripted::{RecordedRequest, Reply, Script, ScriptedServer};
use bibo_vlm::{ApiKey, Prompts, VlmClient, VlmConfig};
use std::sync::Arc;

const KEY: &str = "sk-fake-backend-test-9876543210";

fn scene() -> Arc<Scene> {
    Arc::new(bibo_scene::build_scene(
        &bibo_scene::GenOptions::default(),
        1,
    )) // livingroom_0001
}

fn backend(server: &ScriptedServer) -> VlmBackend {
    let config = VlmConfig {
        base_url: server.base_url(),
        model: "scripted-vlm".into(),
        api_key_env: String::new(),
        request_timeout_s: 5.0,
        max_retries: 2,
        backoff_initial_s: 0.01,
        backoff_max_s: 0.05,
        ..VlmConfig::default()
    };
    VlmBackend::new(
        VlmClient::new(config, ApiKey::new(KEY)).unwrap(),
        Prompts::shipped(),
    )
}

fn ctx(scene: &Arc<Scene>, notes: Vec<ReflectionNote>) -> StageContext {
    StageContext {
        scene: scene.clone(),
        instruction: "have a rest on the sofa".into(),
        agent: AgentSnapshot {
            position: [1.0, 1.0],
            facing: [1.0, 0.0],
            ..Default::default()
        },
        notes,
    }
}

/// The pose query of sitting on sofa1.
fn sit_on_sofa(scene: &Arc<Scene>) -> PoseQuery {
    PoseQuery {
        ctx: ctx(scene, vec![]),
        action: "Sitting on sofa1.".into(),
        caption: "A person sits down on the sofa.".into(),
        anchor: "sofa1".into(),
        target: None,
        other_anchors: vec![],
        interaction: InteractionKind::Contact,
    }
}

/// A key-joint query on sofa1 from 0.6 m in front of it.
fn sofa_joint(scene: &Arc<Scene>, joint: KeyJoint, mode: JointMode, grid: bool) -> JointQuery {
    let sofa = scene.object("sofa1").unwrap();
    let front = sofa
        .placement
        .to_world([sofa.size[0] / 2.0 + 0.6, 0.0, 0.0]);
    let (action, caption) = match joint {
        KeyJoint::Pelvis => ("Sitting on sofa1.", "A person sits down on the sofa."),
        _ => ("Touching sofa1.", "A person touches the sofa."),
    };
    JointQuery {
        ctx: ctx(scene, vec![]),
        action: action.into(),
        caption: caption.into(),
        object: "sofa1".into(),
        joint,
        mode,
        stand: [front[0], front[1]],
        facing: [1.0, 0.0],
        grid,
    }
}

/// Decodes a PNG and returns (width, height).
fn png_size(bytes: &[u8]) -> (u32, u32) {
    let reader = png::Decoder::new(std::io::Cursor::new(bytes.to_vec()))
        .read_info()
        .expect("a PNG");
    let info = reader.info();
    (info.width, info.height)
}

fn only(server: &ScriptedServer) -> RecordedRequest {
    let reqs = server.requests();
    assert_eq!(reqs.len(), 1, "one request");
    reqs.into_iter().next().unwrap()
}

#[test]
fn refine_sends_the_rendered_scene_views_and_the_numbered_object_list() {
    let server = ScriptedServer::start(Script::new().on(
        "Clear instructions:",
        [Reply::answer("Sit on the sofa1. Jump.")],
    ))
    .unwrap();
    let scene = scene();
    let answer = backend(&server)
        .refine(&RefineQuery {
            ctx: ctx(&scene, vec![]),
        })
        .unwrap();
    assert_eq!(answer.instructions, ["Sit on the sofa1.", "Jump."]);
    let r = only(&server);
    let expected: Vec<Vec<u8>> = bibo_render::multi_views(&scene)
        .iter()
        .map(|v| bibo_render::to_png(&v.image))
        .collect();
    assert!(!expected.is_empty());
    assert_eq!(r.images, expected, "the corner views, labelled, as PNG");
    assert!(r.images.iter().all(|i| png_size(i) == (512, 384)));
    let text = r.all_text();
    assert!(text.contains("Request: have a rest on the sofa"), "{text}");
    assert!(
        text.contains("- 1: sofa1 (")
            && text.contains("coffee table1")
            && text.contains("containing [cup1"),
        "{text}"
    );
}

#[test]
fn direction_sends_the_anchor_views_and_reads_the_marker() {
    let script = Script::new().on(
        "which marker should you stand at",
        [
            Reply::answer("Marker >>>3<<<."),
            Reply::answer("I'd stand at 3"),
        ],
    );
    let server = ScriptedServer::start(script).unwrap();
    let scene = scene();
    let sofa = scene.object("sofa1").unwrap().id;
    let query = DirectionQuery {
        pose: sit_on_sofa(&scene),
        available: [1, 3, 7]
            .iter()
            .map(|&n| DirectionLabel::new(n).unwrap())
            .collect(),
    };
    let mut b = backend(&server);
    assert_eq!(
        b.direction(&query).unwrap(),
        DirectionLabel::new(3).unwrap()
    );
    let err = b.direction(&query).unwrap_err();
    assert!(
        matches!(&err, StageError::Format(r) if r.contains(">>>")),
        "{err:?}"
    );
    let r = &server.requests()[0];
    let expected: Vec<Vec<u8>> = bibo_render::anchor_views(&scene, sofa)
        .unwrap()
        .iter()
        .map(|v| bibo_render::to_png(&v.image))
        .collect();
    assert_eq!(
        r.images, expected,
        "the sofa's unoccluded views with markers"
    );
    let text = r.all_text();
    assert!(
        text.contains(
            "- Label 1 is in front of the sofa1\n- Label 3 is at the left of the sofa1\n- Label 7"
        ),
        "{text}"
    );
    assert!(
        !text.contains("Label 2 "),
        "unavailable labels are not offered: {text}"
    );
    assert!(
        text.contains("a place to stand right next to the sofa1"),
        "non-distal wording: {text}"
    );
}

#[test]
fn attribute_instances_are_separate_concurrent_requests_and_the_vote_takes_the_majority() {
    let details = |kind: &str, joint: &str| {
        Reply::answer(format!("- Motion Caption: A person sits down.\n- Interaction Type: {kind}\n- Key Joints: [\"{joint}\"]\n- Use Inverse Kinematic: false"))
    };
    let script = Script::new()
        .on("Tell the role of each", [Reply::answer("target: <sofa1>")])
        .on(
            "Details to give",
            [
                details("contact", "pelvis"),
                details("distal", "head"),
                details("contact", "pelvis"),
                details("non-contact", "pelvis"),
                details("contact", "pelvis"),
            ],
        );
    let server = ScriptedServer::start(script).unwrap();
    let scene = scene();
    let query = AttributeQuery {
        ctx: ctx(&scene, vec![]),
        action: "Sitting on sofa1.".into(),
        instances: 5,
    };
    let answers = backend(&server).attributes(&query);
    assert_eq!(answers.len(), 5);
    let kinds: Vec<InteractionKind> = answers
        .iter()
        .map(|a| a.as_ref().unwrap().interaction)
        .collect();
    assert_eq!(
        kinds
            .iter()
            .filter(|&&k| k == InteractionKind::Contact)
            .count(),
        3,
        "{kinds:?}"
    );
    let winner = vote_attributes(answers).unwrap();
    assert_eq!(
        (winner.interaction, winner.key_joints.as_slice()),
        (InteractionKind::Contact, &[KeyJoint::Pelvis][..])
    );
    assert_eq!(winner.roles.target.as_deref(), Some("sofa1"));
    let reqs = server.requests();
    assert_eq!(reqs.len(), 10, "roles and details for each of 5 instances");
    for k in 1..=5 {
        let id = format!("instance VLM-{k}");
        assert_eq!(
            reqs.iter().filter(|r| r.all_text().contains(&id)).count(),
            2,
            "{id}"
        );
    }
    assert!(
        reqs.iter().all(|r| r.all_text().contains("<sofa1>")),
        "objects marked in the caption"
    );
}

#[test]
fn next_action_is_multi_round_and_carries_the_reflection_reason() {
    let script = Script::new()
        .on(
            "Reason: sofa1 and bed1",
            [Reply::answer("stop(\"Sleeping on bed1.\")")],
        )
        .on_last("Position:", [Reply::answer("start(\"Sitting on sofa1.\")")]);
    let server = ScriptedServer::start(script).unwrap();
    let scene = scene();
    let mut b = backend(&server);
    let refined = vec!["Sit on the sofa1.".to_string()];
    let first = PlanQuery {
        ctx: ctx(&scene, vec![]),
        refined: refined.clone(),
        history: vec![],
        finished: vec![],
    };
    let started = b.next_action(&first).unwrap();
    assert_eq!(started, PlanAnswer::Start("Sitting on sofa1.".into()));

    let note = ReflectionNote {
        stage: Stage::Attributes,
        action: "Lying on sofa1.".into(),
        reason: "sofa1 and bed1 are located too far apart".into(),
        fixes: vec![
            "stop \"Sleeping on bed1.\"".into(),
            "try another action".into(),
        ],
    };
    let second = PlanQuery {
        ctx: ctx(&scene, vec![note]),
        refined,
        history: vec![started],
        finished: vec![],
    };
    let stopped = b.next_action(&second).unwrap();
    assert_eq!(stopped, PlanAnswer::Stop("Sleeping on bed1.".into()));

    let reqs = server.requests();
    let roles: Vec<&str> = reqs[1].messages.iter().map(|(r, _)| r.as_str()).collect();
    // system, example user/assistant, round 1 user/assistant, rejected start, reflection, status
    assert_eq!(
        roles,
        [
            "system",
            "user",
            "assistant",
            "user",
            "assistant",
            "assistant",
            "user",
            "user"
        ]
    );
    assert_eq!(reqs[1].messages[4].1, "start(\"Sitting on sofa1.\")");
    assert_eq!(reqs[1].messages[5].1, "start(\"Lying on sofa1.\")");
    let reflection = &reqs[1].messages[6].1;
    assert!(
        reflection.contains("Reason: sofa1 and bed1 are located too far apart"),
        "{reflection}"
    );
    assert!(
        reflection.contains("- stop \"Sleeping on bed1.\""),
        "{reflection}"
    );
    assert!(
        reqs[1].messages[1].1.contains("Position: origin (0, 0)"),
        "few-shot example kept"
    );
    assert!(
        !reqs[0].images.is_empty() && reqs[0].images == reqs[1].images,
        "scene views in the opening"
    );
}

#[test]
fn distance_and_facing_use_the_birds_eye_map() {
    let script = Script::new()
        .on(
            "which place should you stand at",
            [Reply::answer(">>>2<<<")],
        )
        .on("which way should you face", [Reply::answer(">>>1<<<")]);
    let server = ScriptedServer::start(script).unwrap();
    let scene = scene();
    let mut b = backend(&server);
    let direction = DirectionLabel::new(1).unwrap();
    let query = DistanceQuery {
        ctx: ctx(&scene, vec![]),
        action: "Watching tv1.".into(),
        caption: "A person stands and watches.".into(),
        anchor: "tv1".into(),
        target: None,
        direction,
        available: DistanceLabel::first(4).collect(),
    };
    let got = b.distance(&query).unwrap();
    let r = only(&server);
    assert_eq!(r.images.len(), 1);
    assert_eq!(png_size(&r.images[0]).0.max(png_size(&r.images[0]).1), 512);
    let text = r.all_text();
    let line = format!("- Label 2: {:.1} m", got.gap());
    assert!(
        text.contains(&line),
        "the chosen label's distance is the one offered: {line} in {text}"
    );

    let facing = FacingQuery {
        ctx: ctx(&scene, vec![]),
        action: "Watching tv1.".into(),
        caption: "A person stands and watches.".into(),
        anchor: "tv1".into(),
        target: None,
        interaction: InteractionKind::Distal,
        stand: [1.0, 1.0],
    };
    assert_eq!(b.facing(&facing).unwrap(), FacingLabel::TOWARDS);
    let reqs = server.requests();
    assert_eq!(reqs[1].images.len(), 1, "distal: the map is shown");
    assert!(reqs[1]
        .all_text()
        .contains("- Arrow 5: 180°, facing away from the tv1"));
    let close = FacingQuery {
        interaction: InteractionKind::Contact,
        ..facing
    };
    b.facing(&close).unwrap();
    assert!(server.requests()[2].images.is_empty(), "non-distal: no map");
}

#[test]
fn key_joint_targets_resolve_the_grid_label_on_the_object() {
    let full = "- Target Point: seat cushion\n- Label: 36\n- Direction: up\n- Distance: 0.1 m";
    let off = "- Target Point: air\n- Label: 1\n- Direction: up\n- Distance: 0.1 m";
    let script = Script::new().on(
        "Give the target position of your",
        [Reply::answer(full), Reply::answer(off)],
    );
    let server = ScriptedServer::start(script).unwrap();
    let scene = scene();
    let sofa = scene.object("sofa1").unwrap().clone();
    let query = sofa_joint(&scene, KeyJoint::RightHand, JointMode::Full, true);
    let mut b = backend(&server);
    let got = b.key_joint(&query).unwrap();
    assert_eq!(
        (got.cell.map(|c| c.number()), got.direction, got.distance),
        (Some(36), Some(JointDirection::Up), Some(0.1))
    );
    let view =
        bibo_render::grid_view_with(&scene, sofa.id, &bibo_render::GridOptions { direction: 1 })
            .unwrap();
    let p = view.cell_point(36).expect("cell 36 is on the sofa");
    assert_eq!(
        got.surface_point,
        Some([p[0] as f32, p[1] as f32, p[2] as f32])
    );
    let r = &server.requests()[0];
    assert_eq!(
        r.images,
        vec![bibo_render::to_png(&view.image)],
        "the front grid view"
    );
    assert!(
        r.all_text().contains("seen from the front") && r.all_text().contains("your right_hand")
    );
    // A corner cell off the object is a format error, asked again by the pipeline.
    if view.cell_point(1).is_none() {
        let err = b.key_joint(&query).unwrap_err();
        assert!(
            matches!(&err, StageError::Format(r) if r.contains("label 1")),
            "{err:?}"
        );
    }
}

#[test]
fn a_failing_server_is_a_backend_error_and_exchanges_keep_no_key() {
    let server = ScriptedServer::start(Script::new().otherwise(Reply::EchoHeaders(503))).unwrap();
    let scene = scene();
    let mut b = backend(&server);
    let err = b
        .refine(&RefineQuery {
            ctx: ctx(&scene, vec![]),
        })
        .unwrap_err();
    assert!(
        matches!(&err, StageError::Backend(r) if r.contains("after 3 attempts")),
        "{err:?}"
    );
    assert!(!format!("{err} {err:?}").contains(KEY));
    assert_eq!(server.requests().len(), 3);
    let exchanges = b.take_exchanges();
    assert_eq!(exchanges.len(), 1);
    let e = &exchanges[0];
    assert!(e.prompt.contains("[image: scene_view_1.png]") && !e.images.is_empty());
    assert!(e.answer.contains("Bearer <redacted>"), "{}", e.answer);
    assert!(!e.prompt.contains(KEY) && !e.answer.contains(KEY));
    assert!(b.take_exchanges().is_empty(), "taken once");
}

#[test]
fn contact_targets_ask_for_force_instead_of_direction_and_distance() {
    let script = Script::new().on(
        "touches the sofa1",
        [Reply::answer(
            "- Target Point: seat\n- Label: 36\n- Force: yes",
        )],
    );
    let server = ScriptedServer::start(script).unwrap();
    let scene = scene();
    let query = sofa_joint(&scene, KeyJoint::Pelvis, JointMode::Surface, true);
    let got = backend(&server).key_joint(&query).unwrap();
    assert_eq!(
        (
            got.cell.map(|c| c.number()),
            got.exert_force,
            got.direction,
            got.distance
        ),
        (Some(36), true, None, None)
    );
    let text = only(&server).all_text();
    assert!(
        text.contains("- Force: yes if your pelvis has to press") && !text.contains("Direction:"),
        "{text}"
    );
}

#[test]
fn without_image_labels_the_stand_pose_is_a_pixel_of_the_bare_map_and_an_angle() {
    let scene = scene();
    let sofa = scene.object("sofa1").unwrap().clone();
    let map = bibo_render::birds_eye(
        &scene,
        &bibo_render::BirdsEyeOptions {
            target: Some(sofa.id),
            anchor: Some(sofa.id),
            ..Default::default()
        },
    )
    .unwrap();
    let front = sofa
        .placement
        .to_world([sofa.size[0] / 2.0 + 0.5, 0.0, 0.0]);
    let (px, py) = map.to_pixel([f64::from(front[0]), f64::from(front[1])]);
    let script = Script::new().on(
        "- Position: x, y",
        [
            Reply::answer(format!(
                "- Position: {px:.1}, {py:.1}\n- Facing: 180 degrees"
            )),
            Reply::answer("- Position: 9999, 5\n- Facing: 0"),
        ],
    );
    let server = ScriptedServer::start(script).unwrap();
    let mut b = backend(&server);
    let query = sit_on_sofa(&scene);
    let got = b.stand_pose(&query).unwrap();
    let gap = (got.stand[0] - front[0]).hypot(got.stand[1] - front[1]);
    assert!(gap < 0.01, "{got:?} against {front:?}");
    assert!((got.yaw - std::f32::consts::PI).abs() < 1e-6, "{got:?}");
    let err = b.stand_pose(&query).unwrap_err();
    assert!(
        matches!(&err, StageError::Format(r) if r.contains("'position'")),
        "{err:?}"
    );
    let r = &server.requests()[0];
    assert_eq!(
        r.images,
        vec![bibo_render::to_png(&map.image)],
        "the map without stand points or arrows"
    );
    let (w, h) = png_size(&r.images[0]);
    let text = r.all_text();
    assert!(
        text.contains(&format!("{w} pixels wide and {h}"))
            && text.contains("you stand right next to the sofa1")
            && !text.contains(">>>"),
        "{text}"
    );
}

#[test]
fn without_image_labels_a_key_joint_is_a_pixel_of_the_bare_view() {
    let scene = scene();
    let sofa = scene.object("sofa1").unwrap().clone();
    let view =
        bibo_render::grid_view_with(&scene, sofa.id, &bibo_render::GridOptions { direction: 1 })
            .unwrap();
    let (x, y) = view.cells[35].pixel.expect("cell 36 is on the sofa");
    let script = Script::new().on(
        "touches the sofa1",
        [
            Reply::answer(format!(
                "- Target Point: seat\n- Pixel: {x}, {y}\n- Force: yes"
            )),
            Reply::answer("- Target Point: seat\n- Pixel: 0, 0\n- Force: yes"),
        ],
    );
    let server = ScriptedServer::start(script).unwrap();
    let query = sofa_joint(&scene, KeyJoint::Pelvis, JointMode::Surface, false);
    let mut b = backend(&server);
    let got = b.key_joint(&query).unwrap();
    let p = view.view.world_at(x, y).unwrap();
    assert_eq!(
        (got.cell, got.exert_force, got.surface_point),
        (None, true, Some([p[0] as f32, p[1] as f32, p[2] as f32]))
    );
    assert_ne!(
        view.view.object_at(0, 0),
        Some(sofa.id),
        "the corner is off the sofa"
    );
    let err = b.key_joint(&query).unwrap_err();
    assert!(
        matches!(&err, StageError::Format(r) if r.contains("pixel (0, 0) is not on the sofa1")),
        "{err:?}"
    );
    let r = &server.requests()[0];
    assert_eq!(
        r.images,
        vec![bibo_render::to_png(&view.view.image)],
        "the front view without its grid"
    );
    let text = r.all_text();
    assert!(
        text.contains("- Pixel: x, y") && !text.contains("numbered labels"),
        "{text}"
    );
}
