//! The pipeline driving the VLM backend against the scripted server on 127.0.0.1: format
//! violations are asked again, conflicts reflect with the reason in the next request, and a
//! server that never answers usefully ends in a failed state after a bounded number of requests.

mod common;

use bibo_compiler::{CompilerState, PipelineParams, Stage};
use bibo_vlm::scripted::{Reply, Script, ScriptedServer};
use common::{details, free_labels, pipeline, pipeline_without_labels, scene, sitting_on, starts};

#[test]
fn a_format_violation_is_asked_again_and_the_action_still_compiles() {
    let scene = scene();
    let script = Script::new()
        .on("Clear instructions:", [Reply::answer("Sit on the sofa1.")])
        .on("Details to give", [details()])
        .on("which way should you face", [Reply::answer(">>>1<<<")])
        .on_last(
            "Position:",
            [
                Reply::answer("start(\"Sitting on sofa1.\")"),
                Reply::answer("skip()"),
            ],
        );
    let script = sitting_on(
        script,
        &scene,
        "sofa1",
        vec![Reply::answer("I would stand in front of it.")],
    );
    let server = ScriptedServer::start(script).unwrap();
    let mut p = pipeline(&server, &scene);
    let out = p.on_instruction("Sit on the sofa");
    assert_eq!(out.state, CompilerState::Running, "{:?}", out.log);
    assert_eq!(starts(&out.commands), ["sofa1"]);
    let directions: Vec<_> = out
        .log
        .iter()
        .filter(|l| l.stage == Stage::Direction)
        .collect();
    assert_eq!(directions.len(), 2, "asked again once");
    assert!(
        directions[0].answer["error"]
            .as_str()
            .unwrap()
            .contains("no marker number"),
        "{:?}",
        directions[0].answer
    );
    let reqs: Vec<_> = server
        .requests()
        .into_iter()
        .filter(|r| r.all_text().contains("which marker should you stand at"))
        .collect();
    assert_eq!(reqs.len(), 2);
    assert_eq!(
        reqs[0].messages, reqs[1].messages,
        "a format violation is a plain rollback: the same question"
    );
    // One refine, two next-action rounds, 5 × (roles, details), 2 directions, one facing, one contact point.
    assert_eq!(server.requests().len(), 1 + 2 + 10 + 2 + 1 + 1);
}

#[test]
fn a_conflict_reflects_with_the_reason_in_the_next_request() {
    let scene = scene();
    let script = Script::new()
        .on(
            "Clear instructions:",
            [Reply::answer("Sit on the sofa1. Sit on the chair1.")],
        )
        .on("Details to give", [details()])
        .on("which way should you face", [Reply::answer(">>>1<<<")])
        .on("Reason: You are performing", [Reply::answer("skip()")])
        .on_last(
            "Position:",
            [
                Reply::answer("start(\"Sitting on sofa1.\")"),
                Reply::answer("start(\"Sitting on chair1.\")"),
            ],
        )
        .on(
            "Sentence: Sitting on <chair1>",
            [Reply::answer("target: <chair1>")],
        );
    let script = sitting_on(script, &scene, "sofa1", vec![]);
    let server = ScriptedServer::start(script).unwrap();
    let mut p = pipeline(&server, &scene);
    let out = p.on_instruction("Sit on the sofa and on the chair");
    assert_eq!(out.state, CompilerState::Running, "{:?}", out.log);
    assert_eq!(
        starts(&out.commands),
        ["sofa1"],
        "the chair conflicts with sitting on the sofa (both use the pelvis)"
    );
    let plans: Vec<_> = server
        .requests()
        .into_iter()
        .filter(|r| r.all_text().contains("Reply with exactly one command"))
        .collect();
    assert_eq!(plans.len(), 3);
    let last = &plans[2].messages;
    let rejected = last
        .iter()
        .position(|(role, text)| role == "assistant" && text == "start(\"Sitting on chair1.\")");
    let rejected = rejected.expect("the rejected start stays in the conversation");
    let reflection = &last[rejected + 1].1;
    assert!(
        reflection.starts_with("The command could not be carried out."),
        "{reflection}"
    );
    assert!(
        reflection.contains("Reason: You are performing \"Sitting on sofa1.\""),
        "{reflection}"
    );
    assert!(
        reflection.contains("- stop \"Sitting on sofa1.\""),
        "{reflection}"
    );
    assert!(
        !plans[1].all_text().contains("Reason:"),
        "no reflection before the conflict"
    );
}

#[test]
fn a_server_sending_garbage_forever_ends_in_a_failed_state() {
    let scene = scene();
    let server =
        ScriptedServer::start(Script::new().otherwise(Reply::Raw("\u{0}\u{1}not json".into())))
            .unwrap();
    let mut p = pipeline(&server, &scene);
    let out = p.on_instruction("Sit on the sofa");
    let CompilerState::Failed(why) = &out.state else {
        panic!("{:?}", out.state)
    };
    assert!(
        why.contains("refine") && why.contains("after 2 attempts") && why.contains("not JSON"),
        "{why}"
    );
    assert!(out.commands.is_empty());
    assert_eq!(server.requests().len(), 2, "1 + max_retries");
    assert!(
        !why.contains('\u{0}'),
        "control bytes of the body are not passed on: {why:?}"
    );
    assert_eq!(
        p.state(),
        CompilerState::Idle,
        "nothing had started: the previous (no) instruction carries on"
    );
}

#[test]
fn an_answer_never_in_format_ends_in_a_failed_state_after_the_re_asks() {
    let scene = scene();
    let script = Script::new()
        .on("Clear instructions:", [Reply::answer("Sit on the sofa1.")])
        .otherwise(Reply::answer("Lorem ipsum."));
    let server = ScriptedServer::start(script).unwrap();
    let mut p = pipeline(&server, &scene);
    let out = p.on_instruction("Sit on the sofa");
    let CompilerState::Failed(why) = &out.state else {
        panic!("{:?}", out.state)
    };
    assert!(
        why.contains("next_action") && why.contains("no skip()"),
        "{why}"
    );
    let retries = PipelineParams::default().format_retries;
    assert_eq!(server.requests().len(), 1 + 1 + retries);
}

#[test]
fn without_image_labels_a_stand_pixel_off_the_floor_reflects_and_the_next_one_compiles() {
    let scene = scene();
    let sofa = scene.object("sofa1").unwrap().clone();
    let (_, map) = bibo_compiler::vlm::images::plain_map(&scene, &sofa, &sofa).unwrap();
    let pixel_of = |local: [f32; 2]| {
        let w = sofa.placement.to_world([local[0], local[1], 0.0]);
        map.to_pixel([f64::from(w[0]), f64::from(w[1])])
    };
    // The sofa's middle first, then the stand point of a free side.
    let (inside_x, inside_y) = pixel_of([0.0, 0.0]);
    let (direction, _) = free_labels(&scene, "sofa1");
    let stand = direction.stand_point([sofa.size[0], sofa.size[1]]);
    let (free_x, free_y) = pixel_of(stand);
    let view = bibo_render::grid_view_with(
        &scene,
        sofa.id,
        &bibo_render::GridOptions {
            direction: u32::from(direction.number()),
        },
    )
    .unwrap();
    let (seat_x, seat_y) = [36, 28, 37, 29]
        .into_iter()
        .chain(1..=64)
        .find_map(|n| view.cells[n - 1].point.and(view.cells[n - 1].pixel))
        .unwrap();
    let script = Script::new()
        .on("Clear instructions:", [Reply::answer("Sit on the sofa1.")])
        .on("Details to give", [details()])
        .on(
            "- Position: x, y",
            [
                Reply::answer(format!(
                    "- Position: {inside_x:.0}, {inside_y:.0}\n- Facing: 0"
                )),
                Reply::answer(format!("- Position: {free_x:.1}, {free_y:.1}\n- Facing: 0")),
            ],
        )
        .on(
            "touches the sofa1",
            [Reply::answer(format!(
                "- Target Point: seat\n- Pixel: {seat_x}, {seat_y}\n- Force: yes"
            ))],
        )
        .on(
            "Sentence: Sitting on <sofa1>",
            [Reply::answer("target: <sofa1>")],
        )
        .on_last(
            "Position:",
            [
                Reply::answer("start(\"Sitting on sofa1.\")"),
                Reply::answer("start(\"Sitting on sofa1.\")"),
                Reply::answer("skip()"),
            ],
        );
    let server = ScriptedServer::start(script).unwrap();
    let mut p = pipeline_without_labels(&server, &scene);
    let out = p.on_instruction("Sit on the sofa");
    assert_eq!(out.state, CompilerState::Running, "{:?}", out.log);
    assert_eq!(starts(&out.commands), ["sofa1"]);
    let c = &out.commands[0];
    assert!(
        (c.location.x as f32 - stand[0]).abs() < 0.02
            && (c.location.y as f32 - stand[1]).abs() < 0.02,
        "{:?} against {stand:?}",
        c.location
    );
    let hips = view.view.world_at(seat_x, seat_y).unwrap();
    let hips = sofa
        .placement
        .to_local([hips[0] as f32, hips[1] as f32, hips[2] as f32]);
    let got = c.joint_targets[0].position.to_f32();
    assert!(
        (0..3).all(|k| (got[k] - hips[k]).abs() < 1e-4),
        "{got:?} against {hips:?}"
    );
    let requests = server.requests();
    let poses: Vec<_> = requests
        .iter()
        .filter(|r| r.all_text().contains("- Position: x, y"))
        .collect();
    assert_eq!(poses.len(), 2);
    assert!(
        poses[1].all_text().contains("is not free floor")
            && !poses[0].all_text().contains("free floor"),
        "the second ask carries the rollback's reason"
    );
    assert!(
        requests.iter().all(|r| {
            let t = r.all_text();
            !t.contains("which marker should you stand at")
                && !t.contains("which way should you face")
                && !t.contains("numbered labels")
        }),
        "no labelled stage is asked"
    );
}

#[test]
fn regression_a_10_mb_answer_was_taken_as_the_refined_instruction() {
    // Over the instruction limit (10 000 bytes by default) but under the client's body limit.
    let scene = scene();
    let long = "Sit on the sofa1. ".repeat(1_000);
    let script = Script::new()
        .on("Clear instructions:", [Reply::answer(long)])
        .otherwise(Reply::answer("skip()"));
    let server = ScriptedServer::start(script).unwrap();
    let mut p = pipeline(&server, &scene);
    let out = p.on_instruction("Sit on the sofa");
    let CompilerState::Failed(why) = &out.state else {
        panic!("{:?}", out.state)
    };
    assert!(
        why.contains("refine") && why.contains("over the 10000-byte limit of an instruction"),
        "{why}"
    );
    let retries = PipelineParams::default().format_retries;
    assert_eq!(
        server.requests().len(),
        1 + retries,
        "asked again, never sent on to the next-action stage"
    );
}

#[test]
fn regression_a_marker_answer_was_accepted_as_a_refined_instruction() {
    let scene = scene();
    let script = Script::new()
        .on(
            "Clear instructions:",
            [
                Reply::answer(">>>99<<<"),
                Reply::answer("Sit on the sofa1."),
            ],
        )
        .otherwise(Reply::answer("skip()"));
    let server = ScriptedServer::start(script).unwrap();
    let mut p = pipeline(&server, &scene);
    let out = p.on_instruction("Sit on the sofa");
    let refines: Vec<_> = out
        .log
        .iter()
        .filter(|l| l.stage == Stage::Refine)
        .collect();
    assert_eq!(refines.len(), 2, "asked again: {:?}", out.log);
    let first = refines[0].answer["error"].as_str().unwrap();
    assert!(
        first.contains("\">>>99<<<.\" is not an instruction"),
        "{first}"
    );
    let next = server
        .requests()
        .into_iter()
        .find(|r| r.all_text().contains("Position:"))
        .expect("the next-action stage was asked");
    assert!(
        !next.all_text().contains(">>>99<<<") && next.all_text().contains("Sit on the sofa1."),
        "{}",
        next.all_text()
    );
}
