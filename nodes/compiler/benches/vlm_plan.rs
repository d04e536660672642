//! Planning one action through the VLM backend against the scripted server on 127.0.0.1:
//! VLM calls per action and planning latency (rendering, HTTP, parsing, voting), with an
//! instant server and with 100 ms per answer (a stand-in for model time; the 10 attribute
//! requests run concurrently, so they cost one answer's time, not ten).
//!
//! `cargo bench -p bibo_compiler --bench vlm_plan`

use bibo_compiler::vlm::VlmBackend;
use bibo_compiler::{CompilerState, Pipeline, PipelineParams};
use bibo_navigator::mapping::ObstacleMap;
use bibo_navigator::NavigatorParams;
use bibo_vlm::scripted::{Reply, Script, ScriptedServer};
use bibo_vlm::{Prompts, VlmClient, VlmConfig};
use criterion::{criterion_group, criterion_main, Criterion};
use std::sync::Arc;
use std::time::Duration;

/// The two actions planned: (instruction, next-action answer, roles, details).
const ACTIONS: [(&str, &str, &str, &str); 2] = [
    (
        "Sit on the sofa1.",
        "start(\"Sitting on sofa1.\")",
        "target: <sofa1>",
        "- Motion Caption: A person sits down.\n- Interaction Type: contact\n- Key Joints: [\"pelvis\"]\n- Use Inverse Kinematic: false",
    ),
    (
        "Watch the tv1.",
        "start(\"Watching tv1.\")",
        "target: <tv1>",
        "- Motion Caption: A person stands and watches.\n- Interaction Type: distal\n- Key Joints: [\"head\"]\n- Use Inverse Kinematic: false",
    ),
];

/// Answers every stage of `action`, each after `delay`.
fn script(action: usize, delay: Duration) -> Script {
    let (refined, start, roles, details) = ACTIONS[action];
    let after = |r: Reply| Reply::Delay(delay, Box::new(r));
    let number = |after_text: &str, answer: &str| {
        after(Reply::NumberAfter {
            after: after_text.into(),
            answer: answer.into(),
        })
    };
    Script::new()
        .on("Clear instructions:", [after(Reply::answer(refined))])
        // Started already (it is in the conversation): nothing more to do.
        .on(start, [after(Reply::answer("skip()"))])
        .on_last("Position:", [after(Reply::answer(start))])
        .on("Tell the role of each", [after(Reply::answer(roles))])
        .on("Details to give", [after(Reply::answer(details))])
        .on("which marker should you stand at", [number("- Label ", ">>>{}<<<")])
        .on("which place should you stand at", [number("- Label ", ">>>{}<<<")])
        .on("which way should you face", [after(Reply::answer(">>>1<<<"))])
        .on("Force: yes if", [after(Reply::answer("- Target Point: seat\n- Label: 36\n- Force: yes"))])
        .on("Give the target position", [after(Reply::answer("- Target Point: screen\n- Label: 36\n- Direction: out of the image\n- Distance: 0.3 m"))])
}

fn pipeline(
    server: &ScriptedServer,
    scene: &Arc<bibo_core::scene::Scene>,
    map: &ObstacleMap,
) -> Pipeline {
    let config = VlmConfig {
        base_url: server.base_url(),
        model: "scripted".into(),
        api_key_env: String::new(),
        ..VlmConfig::default()
    };
    let backend = VlmBackend::new(
        VlmClient::new(config, None).expect("client"),
        Prompts::shipped(),
    );
    Pipeline::new(
        Box::new(backend),
        scene.clone(),
        map.clone(),
        PipelineParams::default(),
    )
}

fn benches(c: &mut Criterion) {
    let scene = Arc::new(bibo_scene::build_scene(
        &bibo_scene::GenOptions::default(),
        1,
    ));
    let map = ObstacleMap::build(&scene, &NavigatorParams::default()).expect("scene maps");
    let mut group = c.benchmark_group("vlm_plan");
    group.sample_size(10);
    for (k, (instruction, ..)) in ACTIONS.iter().enumerate() {
        for delay_ms in [0, 100] {
            let server =
                ScriptedServer::start(script(k, Duration::from_millis(delay_ms))).expect("server");
            let out = pipeline(&server, &scene, &map).on_instruction(instruction);
            assert_eq!(
                out.state,
                CompilerState::Running,
                "{instruction}: {:?}",
                out.log
            );
            let calls = server.requests().len();
            let images: usize = server.requests().iter().map(|r| r.images.len()).sum();
            println!("{instruction} (answers after {delay_ms} ms): {calls} VLM calls, {images} images sent");
            group.bench_function(format!("{instruction} answers after {delay_ms} ms"), |b| {
                b.iter(|| pipeline(&server, &scene, &map).on_instruction(instruction))
            });
        }
    }
    group.finish();
}

criterion_group!(vlm, benches);
criterion_main!(vlm);
