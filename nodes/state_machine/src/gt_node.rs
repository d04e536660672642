//! The `gt_planner` node: publishes a task's ground-truth action commands on
//! `/action_command`, one mission step at a time as `/agent_status` reports them done.
//!
//! The task comes from `task_file` (a scene's `tasks.json` with `task_id`, or a file holding one
//! task), or from an `/instruction` naming a task of `task_file` by id or by prompt.

use std::path::PathBuf;
use std::time::Duration;

use bibo_msgs::std_msgs::{Header, String as StringMsg};
use bibo_msgs::{topics, ActionCommand, AgentStatus};
use bibo_navigator::{Navigator, NavigatorParams};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use bibo_tasks::{Task, TaskFile};
use serde::Deserialize;

use crate::gt_planner::GtPlanner;
use crate::mission::{MissionRunner, MissionState};

/// Parameters of the node (`config/gt_planner.yaml`).
#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GtNodeParams {
    /// Directory of the scene.
    pub scene_dir: PathBuf,
    /// A task file: a scene's `tasks.json`, or a JSON file holding one task.
    pub task_file: PathBuf,
    /// Which task of a `tasks.json` to run at start; empty to wait for an `/instruction`.
    pub task_id: String,
    /// The navigator's params file; defaults when empty.
    pub navigator_params: PathBuf,
}

/// The tasks a task file offers, with their ids (a single-task file gives id "task").
pub fn read_tasks(path: &std::path::Path) -> anyhow::Result<Vec<(String, Task)>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| anyhow::anyhow!("task_file {}: {e}", path.display()))?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("task_file {}: {e}", path.display()))?;
    if value.get("tasks").is_some() {
        let file: TaskFile = bibo_tasks::load_task_file(path)?;
        return Ok(file.tasks.into_iter().map(|e| (e.id, e.task)).collect());
    }
    let task = bibo_tasks::parse_task(&text)
        .map_err(|e| anyhow::anyhow!("task_file {}: {e}", path.display()))?;
    Ok(vec![("task".into(), task)])
}

/// The task an instruction names: by id, else by prompt (case and surrounding space ignored).
pub fn find_task<'t>(tasks: &'t [(String, Task)], text: &str) -> Option<&'t (String, Task)> {
    let text = text.trim();
    tasks.iter().find(|(id, _)| id == text).or_else(|| {
        tasks
            .iter()
            .find(|(_, t)| t.prompt.trim().eq_ignore_ascii_case(text))
    })
}

/// Statuses in a row that must lack an action before it is sent again (a restart).
const RESEND_AFTER_STATUSES: u32 = 10;

/// `header.frame_id` of the planner's own `/agent_status` messages (its refusals), which
/// it reads back on the same topic and must not take for the state machine's.
pub const STATUS_FRAME: &str = "gt_planner";

/// Runs the node until shutdown.
pub fn run_gt_planner(mut node: BiboNode) -> anyhow::Result<()> {
    let params: GtNodeParams = node.params()?;
    if params.scene_dir.as_os_str().is_empty() || params.task_file.as_os_str().is_empty() {
        anyhow::bail!("gt_planner: parameters scene_dir and task_file must be set");
    }
    let scene = bibo_scene::load_scene(&params.scene_dir).map_err(|e| {
        anyhow::anyhow!("gt_planner: scene_dir {}: {e}", params.scene_dir.display())
    })?;
    let tasks = read_tasks(&params.task_file)?;
    let nav_params = if params.navigator_params.as_os_str().is_empty() {
        NavigatorParams::default()
    } else {
        NavigatorParams::from_ros_params_file(&params.navigator_params)?
    };
    let navigator = Navigator::new(&scene, &nav_params)?;
    let planner = GtPlanner::new(&scene, navigator.map());

    let mut instructions = node.subscription::<StringMsg>(&topics::INSTRUCTION)?;
    let mut statuses = node.subscription::<AgentStatus>(&topics::AGENT_STATUS)?;
    let commands = node.publisher::<ActionCommand>(&topics::ACTION_COMMAND)?;
    let status_out = node.publisher::<AgentStatus>(&topics::AGENT_STATUS)?;
    let text_out = node.publisher::<StringMsg>(&topics::STATUS_TEXT)?;
    // An instruction that cannot become a mission fails like a compiler refusal: a failed
    // agent status with no action, so a run ends at once with the reason.
    let refuse = |node: &BiboNode, frame: u32, why: String| -> anyhow::Result<()> {
        tracing::error!("{why}");
        let message = format!("gt_planner: failed: {why}");
        status_out
            .publish(AgentStatus {
                header: Header {
                    frame_id: STATUS_FRAME.to_string(),
                    ..Header::world(node.now())
                },
                frame,
                state: AgentStatus::STATE_FAILED,
                message: message.clone(),
                ..Default::default()
            })
            .map_err(|e| anyhow::anyhow!("publishing agent status: {e:?}"))?;
        text_out
            .publish(StringMsg { data: message })
            .map_err(|e| anyhow::anyhow!("publishing status text: {e:?}"))
    };
    let mut frame = 0u32;
    let mut waits = WaitSet::new()?;
    waits.add(&mut instructions)?;
    waits.add(&mut statuses)?;

    let mut agent = [0.0f32, 0.0];
    let mut wanted: Option<String> = (!params.task_id.is_empty()).then(|| params.task_id.clone());
    let mut run: Option<MissionRunner> = None;
    let mut missing_for = 0u32;
    let publish = |node: &BiboNode, list: Vec<ActionCommand>| -> anyhow::Result<()> {
        for mut c in list {
            c.header = Header::world(node.now());
            tracing::info!("action {}: {}", c.id, c.caption);
            commands
                .publish(c)
                .map_err(|e| anyhow::anyhow!("publishing action command: {e:?}"))?;
        }
        Ok(())
    };
    tracing::info!("{} ready with {} task(s)", node.fqn(), tasks.len());
    while !node.shutdown().requested() {
        waits.wait(Duration::from_millis(100))?;
        while let Some((msg, _)) = instructions.take().map_err(|e| anyhow::anyhow!("{e:?}"))? {
            wanted = Some(msg.data);
        }
        let mut latest = None;
        while let Some((status, _)) = statuses.take().map_err(|e| anyhow::anyhow!("{e:?}"))? {
            if status.header.frame_id == STATUS_FRAME {
                continue;
            }
            agent = [
                status.agent_pose.position.x as f32,
                status.agent_pose.position.y as f32,
            ];
            frame = status.frame;
            latest = Some(status);
        }
        if let Some(text) = wanted.take() {
            match find_task(&tasks, &text) {
                None => refuse(
                    &node,
                    frame,
                    format!(
                        "no task of {} has the id or prompt {text:?}",
                        params.task_file.display()
                    ),
                )?,
                Some((id, task)) => match planner.plan(task, agent) {
                    Ok(steps) => {
                        tracing::info!("running task {id}: {} step(s)", steps.len());
                        let runner = MissionRunner::new(steps);
                        publish(&node, runner.begin())?;
                        missing_for = 0;
                        run = Some(runner);
                    }
                    Err(e) => refuse(&node, frame, format!("task {id}: {e}"))?,
                },
            }
        }
        if let (Some(runner), Some(status)) = (run.as_mut(), latest) {
            // A restarted state machine lists none of what it was told: tell it again, once
            // it has missed them for a while (not a command merely still in flight).
            let forgotten = runner.forgotten(&status);
            missing_for = if forgotten.is_empty() {
                0
            } else {
                missing_for + 1
            };
            if missing_for >= RESEND_AFTER_STATUSES {
                tracing::warn!(
                    "the state machine lost {} action(s); sending them again",
                    forgotten.len()
                );
                publish(&node, forgotten)?;
                missing_for = 0;
            }
            let next = runner.on_status(&status);
            publish(&node, next)?;
            match runner.state() {
                MissionState::Finished => {
                    tracing::info!("mission finished");
                    run = None;
                }
                MissionState::Failed(id, reason) => {
                    tracing::warn!("mission stopped: action {id} failed: {reason}");
                    run = None;
                }
                MissionState::Running(_) => {}
            }
        }
    }
    Ok(())
}
