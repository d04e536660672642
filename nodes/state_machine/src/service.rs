//! The navigator as a ROS 2 service node: `navigator` answers `bibo_msgs/srv/PlanPath` on
//! `/plan_path` with the navigator library, for the scene named in its parameters.

use std::path::PathBuf;
use std::time::Duration;

use bibo_msgs::geometry_msgs::Point;
use bibo_msgs::plan_path::{self, Request, Response};
use bibo_msgs::qos::QosKind;
use bibo_msgs::topics;
use bibo_navigator::{Navigator, NavigatorParams};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use ros2_client::{Name, ServiceMapping};
use serde::Deserialize;

use crate::node_params::{rest, take_path};

/// Parameters of the navigator node (`config/navigator.yaml`): the scene plus the
/// navigator library's own parameters.
#[derive(Debug, Deserialize)]
#[serde(try_from = "serde_yaml::Mapping")]
pub struct NavigatorNodeParams {
    /// Directory of the scene (`scene.json` and URDFs), as `bibo_scene::load_scene` reads it.
    pub scene_dir: PathBuf,
    /// Mapping, A* and simplification parameters (every other parameter).
    pub navigator: NavigatorParams,
}

impl TryFrom<serde_yaml::Mapping> for NavigatorNodeParams {
    type Error = String;

    fn try_from(mut map: serde_yaml::Mapping) -> Result<Self, String> {
        Ok(NavigatorNodeParams {
            scene_dir: take_path(&mut map, "scene_dir")?,
            navigator: rest(map)?,
        })
    }
}

/// Answers one request with the navigator.
pub fn answer(navigator: &Navigator, request: &Request) -> Response {
    let start = [request.start.x as f32, request.start.y as f32];
    let goal = [request.goal.x as f32, request.goal.y as f32];
    let direction = request.has_stand_direction.then_some([
        request.stand_direction.x as f32,
        request.stand_direction.y as f32,
    ]);
    match navigator.plan(start, goal, direction) {
        Ok(path) => Response {
            success: true,
            error: String::new(),
            waypoints: path
                .waypoints
                .iter()
                .map(|w| Point::from_f32([w[0], w[1], 0.0]))
                .collect(),
        },
        Err(e) => Response {
            success: false,
            error: e.to_string(),
            waypoints: Vec::new(),
        },
    }
}

/// The `navigator` node: loads the scene, builds the map once, serves `/plan_path`.
pub fn run_navigator(mut node: BiboNode) -> anyhow::Result<()> {
    let params: NavigatorNodeParams = node.params()?;
    params.navigator.validate()?;
    if params.scene_dir.as_os_str().is_empty() {
        anyhow::bail!("navigator: parameter scene_dir is not set (the scene directory to plan in)");
    }
    let scene = bibo_scene::load_scene(&params.scene_dir)
        .map_err(|e| anyhow::anyhow!("navigator: scene_dir {}: {e}", params.scene_dir.display()))?;
    let navigator = Navigator::new(&scene, &params.navigator)?;
    let name = node.resolve(topics::PLAN_PATH_SERVICE);
    let qos = QosKind::Reliable.profile();
    let mut server = node
        .ros_node()
        .create_server::<Request, Response>(
            ServiceMapping::Enhanced,
            &Name::parse(&name).map_err(|e| anyhow::anyhow!("service name {name}: {e:?}"))?,
            &plan_path::service_type_name(),
            qos.clone(),
            qos,
        )
        .map_err(|e| anyhow::anyhow!("creating service {name}: {e:?}"))?;
    let mut waits = WaitSet::new()?;
    waits.add(&mut server)?;
    tracing::info!("{} serving {name} for scene {}", node.fqn(), scene.name);
    while !node.shutdown().requested() {
        waits.wait(Duration::from_millis(100))?;
        while let Some((id, request)) = server
            .receive_request()
            .map_err(|e| anyhow::anyhow!("{e:?}"))?
        {
            let response = answer(&navigator, &request);
            if !response.success {
                tracing::warn!("no path for {request:?}: {}", response.error);
            }
            server
                .send_response(id, response)
                .map_err(|e| anyhow::anyhow!("responding: {e:?}"))?;
        }
    }
    Ok(())
}
