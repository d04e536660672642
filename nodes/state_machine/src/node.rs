//! The `state_machine` node: action commands and simulator feedback in, executor commands
//! and agent status out, one update per feedback frame.

use std::path::PathBuf;
use std::time::Duration;

use bibo_msgs::builtin_interfaces::Time;
use bibo_msgs::std_msgs::{Header, String as StringMsg};
use bibo_msgs::visualization_msgs::MarkerArray;
use bibo_msgs::{topics, ActionCommand, AgentStatus, ExecutorCommand, SimFeedback};
use bibo_navigator::{Navigator, NavigatorParams};
use bibo_runtime::pacing::LateReaders;
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use ros2_client::Publisher;
use serde::Deserialize;

use crate::markers::plan_markers;
use crate::node_params::{rest, take_path};
use crate::{AgentFeedback, StateMachine, StateMachineParams, Update};

/// Parameters of the node (`config/state_machine.yaml`).
#[derive(Debug, Deserialize)]
#[serde(try_from = "serde_yaml::Mapping")]
pub struct StateMachineNodeParams {
    /// Directory of the scene the agent is in.
    pub scene_dir: PathBuf,
    /// The navigator's params file (`config/navigator.yaml`); defaults when empty.
    pub navigator_params: PathBuf,
    /// The decision thresholds (every other parameter).
    pub machine: StateMachineParams,
}

impl TryFrom<serde_yaml::Mapping> for StateMachineNodeParams {
    type Error = String;

    fn try_from(mut map: serde_yaml::Mapping) -> Result<Self, String> {
        Ok(StateMachineNodeParams {
            scene_dir: take_path(&mut map, "scene_dir")?,
            navigator_params: take_path(&mut map, "navigator_params")?,
            machine: rest(map)?,
        })
    }
}

fn dds<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> anyhow::Error {
    move |e| anyhow::anyhow!("{what}: {e:?}")
}

/// The node's publishers.
struct Outputs {
    executor: Publisher<ExecutorCommand>,
    status: Publisher<AgentStatus>,
    status_text: Publisher<StringMsg>,
    markers: Publisher<MarkerArray>,
}

impl Outputs {
    /// Publishes one frame's update, stamped with the frame's time (the executor paces on
    /// the command's stamp); the executor command only when `command` is set, and then
    /// gives it back.
    fn publish(
        &self,
        mut update: Update,
        machine: &StateMachine<Navigator>,
        stamp: Time,
        command: bool,
    ) -> anyhow::Result<Option<ExecutorCommand>> {
        // Best effort, like every marker: a viewer that misses one gets the next frame's.
        let drawn = plan_markers(machine.path(), &update.command, stamp.clone());
        self.markers
            .publish(drawn)
            .map_err(dds("publishing markers"))?;
        update.command.header = Header::world(stamp.clone());
        update.status.header = Header::world(stamp);
        let sent = command.then_some(update.command);
        if let Some(c) = &sent {
            self.send(c.clone())?;
        }
        self.status
            .publish(update.status)
            .map_err(dds("publishing agent status"))?;
        self.status_text
            .publish(StringMsg { data: update.text })
            .map_err(dds("publishing status text"))?;
        Ok(sent)
    }

    /// Publishes one executor command.
    fn send(&self, command: ExecutorCommand) -> anyhow::Result<()> {
        self.executor
            .publish(command)
            .map_err(dds("publishing executor command"))
    }
}

/// Runs the state machine until shutdown.
pub fn run_state_machine(mut node: BiboNode) -> anyhow::Result<()> {
    let params: StateMachineNodeParams = node.params()?;
    params.machine.validate()?;
    if params.scene_dir.as_os_str().is_empty() {
        anyhow::bail!("state_machine: parameter scene_dir is not set (the scene directory)");
    }
    let scene = bibo_scene::load_scene(&params.scene_dir).map_err(|e| {
        anyhow::anyhow!(
            "state_machine: scene_dir {}: {e}",
            params.scene_dir.display()
        )
    })?;
    let nav_params = if params.navigator_params.as_os_str().is_empty() {
        NavigatorParams::default()
    } else {
        NavigatorParams::from_ros_params_file(&params.navigator_params)?
    };
    let navigator = Navigator::new(&scene, &nav_params)?;
    let mut machine = StateMachine::new(scene, navigator, params.machine);

    let mut commands = node.subscription::<ActionCommand>(&topics::ACTION_COMMAND)?;
    let mut feedback = node.subscription::<SimFeedback>(&topics::FEEDBACK)?;
    let out = Outputs {
        executor: node.publisher(&topics::EXECUTOR_COMMAND)?,
        status: node.publisher(&topics::AGENT_STATUS)?,
        status_text: node.publisher(&topics::STATUS_TEXT)?,
        markers: node.publisher(&topics::MARKERS)?,
    };
    let mut waits = WaitSet::new()?;
    waits.add(&mut commands)?;
    waits.add(&mut feedback)?;
    tracing::info!("{} ready", node.fqn());
    // Until the first action the agent is not commanded at all, so a lockstep simulator
    // holds its start frame instead of running idle frames while the instruction is being
    // planned (a number of frames that would differ from run to run); the frame held back
    // is acted on as soon as the first action arrives.
    let mut acting = false;
    let mut held: Option<(AgentFeedback, Time)> = None;
    let mut latest: Option<ExecutorCommand> = None;
    let mut executor_readers = LateReaders::default();
    while !node.shutdown().requested() {
        waits.wait(Duration::from_millis(100))?;
        while let Some((command, _)) = commands.take().map_err(dds("reading action command"))? {
            tracing::info!(
                "action {} op {}: {}",
                command.id,
                command.op,
                command.caption
            );
            machine.handle_command(command);
            acting = true;
        }
        let mut frames = Vec::new();
        while let Some((msg, _)) = feedback.take().map_err(dds("reading feedback"))? {
            match AgentFeedback::from_msg(&msg) {
                Ok(f) => frames.push((f, msg.header.stamp)),
                Err(e) => tracing::warn!("skipping feedback: {e}"),
            }
        }
        if frames.is_empty() && acting {
            frames.extend(held.take());
        }
        for (frame, stamp) in frames {
            let update = machine.update(&frame);
            latest = out
                .publish(update, &machine, stamp.clone(), acting)?
                .or(latest);
            held = (!acting).then_some((frame, stamp));
        }
        // An executor that matched after the command for the frame lockstep is holding
        // (started late, or restarted mid-run) would wait for it forever: it gets it again.
        if executor_readers.joined(&out.executor, &node) {
            if let Some(c) = &latest {
                out.send(c.clone())?;
            }
        }
    }
    Ok(())
}
