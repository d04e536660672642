//! Shared by the VLM tests: a generated living room, a pipeline over the VLM backend, and
//! scripted answers for sitting on an object.

// Each test binary uses a part of these.
#![allow(dead_code)]

use bibo_compiler::vlm::{images::side_of, VlmBackend};
use bibo_compiler::{Pipeline, PipelineParams};
use bibo_core::labels::DirectionLabel;
use bibo_core::scene::Scene;
use bibo_msgs::ActionCommand;
use bibo_navigator::mapping::ObstacleMap;
use bibo_navigator::NavigatorParams;
use bibo_vlm::scripted::{Reply, Script, ScriptedServer};
use bibo_vlm::{Prompts, VlmClient, VlmConfig};
use std::sync::Arc;

/// Generated living room 1 (sofa1, chair1, tv1, ...).
pub fn scene() -> Arc<Scene> {
    Arc::new(bibo_scene::build_scene(
        &bibo_scene::GenOptions::default(),
        1,
    )) // livingroom_0001
}

/// The scripted server's endpoint with fast retries.
pub fn config(server: &ScriptedServer) -> VlmConfig {
    VlmConfig {
        base_url: server.base_url(),
        model: "scripted-vlm".into(),
        api_key_env: String::new(),
        request_timeout_s: 5.0,
        max_retries: 1,
        backoff_initial_s: 0.01,
        backoff_max_s: 0.02,
        ..VlmConfig::default()
    }
}

/// A pipeline over `backend` in `scene`.
pub fn pipeline_with(backend: VlmBackend, scene: &Arc<Scene>, params: PipelineParams) -> Pipeline {
    let map = ObstacleMap::build(scene, &NavigatorParams::default()).unwrap();
    Pipeline::new(Box::new(backend), scene.clone(), map, params)
}

fn scripted_backend(server: &ScriptedServer) -> VlmBackend {
    VlmBackend::new(
        VlmClient::new(config(server), None).unwrap(),
        Prompts::shipped(),
    )
}

/// A pipeline asking the scripted server, with no API key.
pub fn pipeline(server: &ScriptedServer, scene: &Arc<Scene>) -> Pipeline {
    pipeline_with(scripted_backend(server), scene, PipelineParams::default())
}

/// [`pipeline`] without image labels: coordinates asked directly.
pub fn pipeline_without_labels(server: &ScriptedServer, scene: &Arc<Scene>) -> Pipeline {
    let params = PipelineParams {
        image_labels: false,
        ..Default::default()
    };
    pipeline_with(scripted_backend(server), scene, params)
}

/// A direction marker of `object` on free floor, and a grid label on the object as seen from there.
pub fn free_labels(scene: &Scene, object: &str) -> (DirectionLabel, u32) {
    let o = scene.object(object).unwrap();
    let map = ObstacleMap::build(scene, &NavigatorParams::default()).unwrap();
    let stand = |l: DirectionLabel| {
        let w = o.placement.to_world({
            let p = l.stand_point([o.size[0], o.size[1]]);
            [p[0], p[1], 0.0]
        });
        [w[0], w[1]]
    };
    let direction = DirectionLabel::all()
        .find(|&l| map.is_free_at(stand(l)))
        .expect("a free side");
    let side = side_of(o, stand(direction));
    let grid = bibo_render::grid_view_with(
        scene,
        o.id,
        &bibo_render::GridOptions {
            direction: u32::from(side.number()),
        },
    )
    .unwrap();
    let cell = [36, 28, 37, 29]
        .into_iter()
        .chain(1..=64)
        .find(|&n| grid.cell_point(n).is_some())
        .unwrap();
    (direction, cell)
}

/// Answers for sitting on `object` (roles, details, pose, contact point).
pub fn sitting_on(
    script: Script,
    scene: &Scene,
    object: &str,
    direction_replies: Vec<Reply>,
) -> Script {
    let (direction, cell) = free_labels(scene, object);
    let mut direction_replies = direction_replies;
    direction_replies.push(Reply::answer(format!(">>>{}<<<", direction.number())));
    script
        .on(
            &format!("Sentence: Sitting on <{object}>"),
            [Reply::answer(format!("target: <{object}>"))],
        )
        .on(
            &format!("The pictures show the {object} from several viewpoints"),
            direction_replies,
        )
        .on(
            &format!("touches the {object}"),
            [Reply::answer(format!(
                "- Target Point: seat\n- Label: {cell}\n- Force: yes"
            ))],
        )
}

/// Details of a contact with the pelvis.
pub fn details() -> Reply {
    Reply::answer("- Motion Caption: A person sits down.\n- Interaction Type: contact\n- Key Joints: [\"pelvis\"]\n- Use Inverse Kinematic: false")
}

/// The anchors of the START commands.
pub fn starts(commands: &[ActionCommand]) -> Vec<&str> {
    commands
        .iter()
        .filter(|c| c.op == ActionCommand::OP_START)
        .map(|c| c.anchor_object.as_str())
        .collect()
}
