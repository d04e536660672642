//! The `compiler` node: `/instruction` (std_msgs/String) and the state machine's
//! `/agent_status` in, `/action_command` out; its own status on `/agent_status` (header frame
//! [`STATUS_FRAME`], so it ignores its own messages) and `/status_text`.
//!
//! Empty, oversized (> `max_instruction_bytes`) or unplannable instructions (nothing
//! understood, objects the scene lacks) end in a failed status naming the reason, and nothing
//! is sent to the state machine. Each planning step is saved under `output_dir` when set.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Duration;

use bibo_msgs::std_msgs::{Header, String as StringMsg};
use bibo_msgs::{topics, ActionCommand, AgentStatus};
use bibo_navigator::mapping::ObstacleMap;
use bibo_navigator::NavigatorParams;
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use bibo_state_machine::node_params::{rest, take_path};
use serde::Deserialize;

use crate::backend::Backend;
use crate::offline::OfflinePlanner;
use crate::pipeline::{CompilerState, Pipeline, PipelineParams, StepOutcome};
use crate::record::StepWriter;

/// Header frame of the compiler's own agent status messages.
pub const STATUS_FRAME: &str = "compiler";
/// Default limit on an instruction's size, bytes.
pub const MAX_INSTRUCTION_BYTES: usize = 10_000;

/// Parameters of the node (`config/compiler.yaml`).
#[derive(Debug, Deserialize)]
#[serde(try_from = "serde_yaml::Mapping")]
pub struct CompilerNodeParams {
    /// Which backend answers the stages: `offline` (rule-based) or `vlm`.
    pub backend: String,
    /// Directory of the scene.
    pub scene_dir: PathBuf,
    /// The navigator's params file (obstacle map for free stand points); defaults when empty.
    pub navigator_params: PathBuf,
    /// Where planning steps are saved; nothing is saved when empty.
    pub output_dir: PathBuf,
    /// Longest instruction accepted, bytes.
    pub max_instruction_bytes: usize,
    /// The VLM endpoint, for `backend: vlm`.
    pub vlm: crate::vlm::VlmParams,
    /// The pipeline's limits (every other parameter).
    pub pipeline: PipelineParams,
}

impl TryFrom<serde_yaml::Mapping> for CompilerNodeParams {
    type Error = String;

    fn try_from(mut map: serde_yaml::Mapping) -> Result<Self, String> {
        let backend = match map.remove("backend") {
            None | Some(serde_yaml::Value::Null) => "offline".to_string(),
            Some(serde_yaml::Value::String(s)) => s,
            Some(other) => {
                return Err(format!("parameter backend: expected a name, got {other:?}"))
            }
        };
        let max_instruction_bytes = match map.remove("max_instruction_bytes") {
            None | Some(serde_yaml::Value::Null) => MAX_INSTRUCTION_BYTES,
            Some(v) => v.as_u64().filter(|&n| n > 0).ok_or_else(|| {
                format!("parameter max_instruction_bytes: expected a positive integer, got {v:?}")
            })? as usize,
        };
        Ok(CompilerNodeParams {
            backend,
            scene_dir: take_path(&mut map, "scene_dir")?,
            navigator_params: take_path(&mut map, "navigator_params")?,
            output_dir: take_path(&mut map, "output_dir")?,
            max_instruction_bytes,
            vlm: crate::vlm::VlmParams::take(&mut map)?,
            pipeline: rest(map)?,
        })
    }
}

/// The backend a `backend` parameter names.
pub fn make_backend(name: &str, params: &CompilerNodeParams) -> anyhow::Result<Box<dyn Backend>> {
    match name {
        "offline" => Ok(Box::new(OfflinePlanner)),
        "vlm" => Ok(Box::new(
            crate::vlm::VlmBackend::from_params(&params.vlm)
                .map_err(|e| anyhow::anyhow!("compiler: {e}"))?,
        )),
        other => {
            anyhow::bail!(
                "parameter backend: `{other}` is not a backend of this build (offline, vlm)"
            )
        }
    }
}

/// Why an instruction is refused before planning, if it is.
pub fn reject_instruction(text: &str, max_bytes: usize) -> Option<String> {
    if text.trim().is_empty() {
        return Some("empty instruction".into());
    }
    if text.len() > max_bytes {
        return Some(format!(
            "instruction of {} bytes is over the {max_bytes}-byte limit",
            text.len()
        ));
    }
    None
}

fn dds<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> anyhow::Error {
    move |e| anyhow::anyhow!("{what}: {e:?}")
}

/// The status message for a compiler state.
fn status_of(state: &CompilerState, instruction: &str, frame: u32) -> AgentStatus {
    let (code, message) = match state {
        CompilerState::Failed(why) => (
            AgentStatus::STATE_FAILED,
            format!("compiler: failed: {why}"),
        ),
        CompilerState::Finished => (
            AgentStatus::STATE_IDLE,
            format!("compiler: done: {instruction}"),
        ),
        CompilerState::Running => (
            AgentStatus::STATE_INTERACTING,
            format!("compiler: running: {instruction}"),
        ),
        CompilerState::Idle => (AgentStatus::STATE_IDLE, "compiler: idle".to_string()),
    };
    AgentStatus {
        frame,
        state: code,
        message,
        ..Default::default()
    }
}

fn load(
    params: &CompilerNodeParams,
) -> anyhow::Result<(Arc<bibo_core::scene::Scene>, ObstacleMap)> {
    if params.scene_dir.as_os_str().is_empty() {
        anyhow::bail!("compiler: parameter scene_dir is not set (the scene directory)");
    }
    let scene = bibo_scene::load_scene(&params.scene_dir)
        .map_err(|e| anyhow::anyhow!("compiler: scene_dir {}: {e}", params.scene_dir.display()))?;
    let nav = if params.navigator_params.as_os_str().is_empty() {
        NavigatorParams::default()
    } else {
        NavigatorParams::from_ros_params_file(&params.navigator_params)?
    };
    let map = ObstacleMap::build(&scene, &nav)
        .map_err(|e| anyhow::anyhow!("compiler: obstacle map of {}: {e}", scene.name))?;
    Ok((Arc::new(scene), map))
}

/// Runs the node until shutdown.
pub fn run_compiler(mut node: BiboNode) -> anyhow::Result<()> {
    let params: CompilerNodeParams = node.params()?;
    params
        .pipeline
        .validate()
        .map_err(|e| anyhow::anyhow!("compiler: {e}"))?;
    let (scene, map) = load(&params)?;
    let backend = make_backend(&params.backend, &params)?;
    let mut pipeline = Pipeline::new(backend, scene, map, params.pipeline.clone());
    let mut writer = (!params.output_dir.as_os_str().is_empty())
        .then(|| StepWriter::new(Path::new(&params.output_dir)))
        .transpose()?;

    let mut instructions = node.subscription::<StringMsg>(&topics::INSTRUCTION)?;
    let mut statuses = node.subscription::<AgentStatus>(&topics::AGENT_STATUS)?;
    let commands = node.publisher::<ActionCommand>(&topics::ACTION_COMMAND)?;
    let status_out = node.publisher::<AgentStatus>(&topics::AGENT_STATUS)?;
    let text_out = node.publisher::<StringMsg>(&topics::STATUS_TEXT)?;
    let mut waits = WaitSet::new()?;
    waits.add(&mut instructions)?;
    waits.add(&mut statuses)?;
    tracing::info!("{} ready, backend {}", node.fqn(), pipeline.backend_name());

    let mut instruction = String::new();
    let mut frame = 0u32;
    let mut last_state: Option<CompilerState> = None;
    while !node.shutdown().requested() {
        waits.wait(Duration::from_millis(100))?;
        let mut outcomes: Vec<(String, StepOutcome)> = Vec::new();
        let mut rejected: Vec<(String, String)> = Vec::new();
        while let Some((msg, _)) = instructions.take().map_err(dds("reading instruction"))? {
            match reject_instruction(&msg.data, params.max_instruction_bytes) {
                Some(why) => rejected.push((msg.data, why)),
                None => {
                    let out = pipeline.on_instruction(&msg.data);
                    if !matches!(out.state, CompilerState::Failed(_)) || !out.commands.is_empty() {
                        instruction = msg.data.clone();
                    }
                    outcomes.push((msg.data, out));
                }
            }
        }
        while let Some((status, _)) = statuses.take().map_err(dds("reading agent status"))? {
            if status.header.frame_id == STATUS_FRAME {
                continue;
            }
            frame = status.frame;
            if let Some(out) = pipeline.on_status(&status) {
                outcomes.push((instruction.clone(), out));
            }
        }
        let publish_status = |state: &CompilerState, text: &str| -> anyhow::Result<()> {
            let mut s = status_of(state, text, frame);
            s.header = Header::world(node.now());
            s.header.frame_id = STATUS_FRAME.to_string();
            tracing::info!("{}", s.message);
            text_out
                .publish(StringMsg {
                    data: s.message.clone(),
                })
                .map_err(dds("publishing status text"))?;
            status_out
                .publish(s)
                .map_err(dds("publishing agent status"))
        };
        for (text, why) in rejected {
            let shown: String = text.chars().take(80).collect();
            publish_status(&CompilerState::Failed(why), &shown)?;
        }
        for (text, out) in outcomes {
            if let Some(w) = writer.as_mut() {
                if let Err(e) = w.write(&text, &out) {
                    tracing::warn!("saving the planning step: {e}");
                }
            }
            for mut c in out.commands.iter().cloned() {
                c.header = Header::world(node.now());
                tracing::info!("action {} op {}: {}", c.id, c.op, c.caption);
                commands
                    .publish(c)
                    .map_err(dds("publishing action command"))?;
            }
            let changed = last_state.as_ref() != Some(&out.state);
            if changed || matches!(out.state, CompilerState::Failed(_)) || !out.commands.is_empty()
            {
                publish_status(&out.state, &text)?;
            }
            last_state = Some(out.state);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(yaml: &str) -> Result<CompilerNodeParams, serde_yaml::Error> {
        serde_yaml::from_str(yaml)
    }

    #[test]
    fn params_default_the_limits_and_name_unknown_ones() {
        let p = params("scene_dir: /tmp/s\nbackend: offline\n").unwrap();
        assert_eq!(p.max_instruction_bytes, MAX_INSTRUCTION_BYTES);
        assert_eq!(p.pipeline, PipelineParams::default());
        assert!(p.pipeline.image_labels);
        // `bibo eval --no-image-labels` sets this one.
        let p = params("image_labels: false\n").unwrap();
        assert!(!p.pipeline.image_labels);
        let e = params("image_labels: maybe\n").unwrap_err();
        assert!(e.to_string().contains("image_labels"), "{e}");
        let e = params("scene_dir: /tmp/s\nreplan_frame: 10\n").unwrap_err();
        assert!(e.to_string().contains("replan_frame"), "{e}");
        let e = params("max_instruction_bytes: -3\n").unwrap_err();
        assert!(e.to_string().contains("max_instruction_bytes"), "{e}");
    }

    #[test]
    fn empty_and_oversized_instructions_are_refused() {
        assert_eq!(
            reject_instruction("  \n", 10).as_deref(),
            Some("empty instruction")
        );
        assert!(reject_instruction("Sit on sofa1", 10)
            .unwrap()
            .contains("12 bytes is over the 10-byte limit"));
        assert_eq!(reject_instruction("Sit on sofa1", 100), None);
    }
}
