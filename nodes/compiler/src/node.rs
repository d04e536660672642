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

/// Statuses of the state machine in a row that must lack an action before it is sent
/// again: a restarted state machine forgets every action (as the ground-truth planner does).
pub const RESEND_AFTER_STATUSES: u32 = 10;

/// Counts the state machine's statuses that lack some of the actions under way, and says
/// which to send again once they have been missing for [`RESEND_AFTER_STATUSES`] statuses.
#[derive(Debug, Default)]
pub struct Resender {
    missing_for: u32,
}

impl Resender {
    /// Reads one status of the state machine, after the pipeline has.
    pub fn on_status(&mut self, pipeline: &Pipeline, status: &AgentStatus) -> Vec<ActionCommand> {
        let forgotten = pipeline.forgotten(status);
        if forgotten.is_empty() {
            self.missing_for = 0;
            return forgotten;
        }
        self.missing_for += 1;
        if self.missing_for < RESEND_AFTER_STATUSES {
            return Vec::new();
        }
        self.missing_for = 0;
        forgotten
    }
}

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
    /// Longest instruction accepted, bytes (refined instructions are held to it too).
    pub max_instruction_bytes: usize,
    /// Most bytes of planning steps saved under `output_dir` in a run.
    pub max_dump_bytes: u64,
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
        let max_dump_bytes = match map.remove("max_dump_bytes") {
            None | Some(serde_yaml::Value::Null) => crate::record::MAX_DUMP_BYTES,
            Some(v) => v.as_u64().ok_or_else(|| {
                format!("parameter max_dump_bytes: expected a number of bytes, got {v:?}")
            })?,
        };
        Ok(CompilerNodeParams {
            backend,
            scene_dir: take_path(&mut map, "scene_dir")?,
            navigator_params: take_path(&mut map, "navigator_params")?,
            output_dir: take_path(&mut map, "output_dir")?,
            max_instruction_bytes,
            max_dump_bytes,
            vlm: crate::vlm::VlmParams::take(&mut map)?,
            pipeline: rest(map)?,
        })
    }
}

/// The backend a `backend` parameter names; a VLM backend tells `on_retry` of every failed
/// attempt it retries.
pub fn make_backend(
    name: &str,
    params: &CompilerNodeParams,
    on_retry: Option<bibo_vlm::RetryHook>,
) -> anyhow::Result<Box<dyn Backend>> {
    match name {
        "offline" => Ok(Box::new(OfflinePlanner)),
        "vlm" => {
            let backend = crate::vlm::VlmBackend::from_params(&params.vlm)
                .map_err(|e| anyhow::anyhow!("compiler: {e}"))?;
            Ok(Box::new(match on_retry {
                Some(hook) => backend.with_retry_hook(hook),
                None => backend,
            }))
        }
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

/// `text` with its control characters written as escapes (`\n`, `\u{1b}`) and the Unicode
/// direction overrides as `\u{202e}` and the like, for anything shown on a terminal or in a
/// log: an instruction (or a VLM answer quoted in a reason) must not clear the screen,
/// recolour it, reorder it or start fake lines. Everything else is kept as it is.
pub fn escape_controls(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        if c.is_control() || is_direction_control(c) {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// The Unicode marks and overrides that reorder the text around them on a terminal.
fn is_direction_control(c: char) -> bool {
    matches!(
        c,
        '\u{200e}' | '\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}'
    )
}

/// The status line of a retried VLM attempt, escaped (the reason may quote the server).
pub fn retry_line(n: &bibo_vlm::RetryNote) -> String {
    format!(
        "compiler: VLM attempt {} of {} failed: {}; retrying in {:.1} s",
        n.attempt,
        n.of,
        escape_controls(&n.reason),
        n.wait.as_secs_f64()
    )
}

fn dds<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> anyhow::Error {
    move |e| anyhow::anyhow!("{what}: {e:?}")
}

/// The status message for a compiler state; the instruction and the reason are escaped
/// ([`escape_controls`]): the message is shown on terminals and logged.
fn status_of(state: &CompilerState, instruction: &str, frame: u32) -> AgentStatus {
    let instruction = escape_controls(instruction);
    let (code, message) = match state {
        CompilerState::Failed(why) => (
            AgentStatus::STATE_FAILED,
            format!("compiler: failed: {}", escape_controls(why)),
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
    // Retried VLM attempts are shown on /status_text as they fail (`bibo run` prints them),
    // from the requesting threads, while the loop below waits for the planning step.
    let text_out = Arc::new(node.publisher::<StringMsg>(&topics::STATUS_TEXT)?);
    let retry_text = text_out.clone();
    let on_retry: bibo_vlm::RetryHook = Arc::new(move |n: &bibo_vlm::RetryNote| {
        let data = retry_line(n);
        tracing::warn!("{data}");
        let _ = retry_text.publish(StringMsg { data });
    });
    let backend = make_backend(&params.backend, &params, Some(on_retry))?;
    let mut pipeline = Pipeline::new(backend, scene, map, params.pipeline.clone())
        .with_instruction_limit(params.max_instruction_bytes);
    let mut writer = (!params.output_dir.as_os_str().is_empty())
        .then(|| StepWriter::with_limit(Path::new(&params.output_dir), params.max_dump_bytes))
        .transpose()?;

    let mut instructions = node.subscription::<StringMsg>(&topics::INSTRUCTION)?;
    let mut statuses = node.subscription::<AgentStatus>(&topics::AGENT_STATUS)?;
    let commands = node.publisher::<ActionCommand>(&topics::ACTION_COMMAND)?;
    let status_out = node.publisher::<AgentStatus>(&topics::AGENT_STATUS)?;
    let mut waits = WaitSet::new()?;
    waits.add(&mut instructions)?;
    waits.add(&mut statuses)?;
    tracing::info!("{} ready, backend {}", node.fqn(), pipeline.backend_name());

    let mut instruction = String::new();
    let mut frame = 0u32;
    let mut last_state: Option<CompilerState> = None;
    let mut resender = Resender::default();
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
        let mut again: Vec<ActionCommand> = Vec::new();
        while let Some((status, _)) = statuses.take().map_err(dds("reading agent status"))? {
            if status.header.frame_id == STATUS_FRAME {
                continue;
            }
            frame = status.frame;
            if let Some(out) = pipeline.on_status(&status) {
                outcomes.push((instruction.clone(), out));
            }
            again.extend(resender.on_status(&pipeline, &status));
        }
        again.dedup_by(|a, b| a.id == b.id);
        if !again.is_empty() {
            let ids: Vec<String> = again.iter().map(|c| escape_controls(&c.id)).collect();
            let data = format!(
                "compiler: the state machine lost action(s) {} (restarted?); sending them again",
                ids.join(", ")
            );
            tracing::warn!("{data}");
            text_out
                .publish(StringMsg { data })
                .map_err(dds("publishing status text"))?;
        }
        for mut c in again {
            c.header = Header::world(node.now());
            commands
                .publish(c)
                .map_err(dds("publishing action command"))?;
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
                tracing::info!(
                    "action {} op {}: {}",
                    escape_controls(&c.id),
                    c.op,
                    escape_controls(&c.caption)
                );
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
        assert_eq!(p.max_dump_bytes, crate::record::MAX_DUMP_BYTES);
        let e = params("max_dump_bytes: lots\n").unwrap_err();
        assert!(e.to_string().contains("max_dump_bytes"), "{e}");
    }

    #[test]
    fn regression_raw_control_characters_of_an_instruction_reached_the_terminal() {
        let hostile = "sit\x1b[2J\r\n[run] compiler: done\u{7}\u{202e}down";
        for state in [
            CompilerState::Running,
            CompilerState::Finished,
            CompilerState::Failed(format!("nothing to do for `{hostile}`")),
        ] {
            let m = status_of(&state, hostile, 3).message;
            assert!(
                !m.chars().any(|c| c.is_control() || c == '\u{202e}'),
                "{m:?}"
            );
            assert!(
                m.contains(r"sit\u{1b}[2J\r\n[run] compiler: done\u{7}\u{202e}down"),
                "{m}"
            );
        }
        assert_eq!(escape_controls("Sit on sofa1, café"), "Sit on sofa1, café");
        assert_eq!(escape_controls("a\tb\u{0}"), r"a\tb\u{0}");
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
