//! The demo relay: the smallest node with bibo's shape, used to show `/instruction`
//! flowing through a launched graph before the full system is wired in.

use bibo_msgs::std_msgs::{Header, String as StringMsg};
use bibo_msgs::{topics, AgentStatus};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use serde::Deserialize;
use std::time::Duration;

/// Parameters of the relay.
#[derive(Debug, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct RelayParams {
    /// Text put before the instruction in the status message.
    prefix: String,
}

impl Default for RelayParams {
    fn default() -> Self {
        RelayParams {
            prefix: "received instruction:".into(),
        }
    }
}

/// Answers every instruction with an agent status naming it, until shutdown.
pub fn run_relay(mut node: BiboNode) -> anyhow::Result<()> {
    let params: RelayParams = node.params()?;
    let mut instructions = node.subscription::<StringMsg>(&topics::INSTRUCTION)?;
    let status = node.publisher::<AgentStatus>(&topics::AGENT_STATUS)?;
    let status_text = node.publisher::<StringMsg>(&topics::STATUS_TEXT)?;
    let mut waits = WaitSet::new()?;
    waits.add(&mut instructions)?;
    tracing::info!(
        "{} ready: {} -> {}",
        node.fqn(),
        topics::INSTRUCTION.name,
        topics::AGENT_STATUS.name
    );
    let mut count = 0u32;
    while !node.shutdown().requested() {
        waits.wait(Duration::from_millis(100))?;
        while let Some((msg, _)) = instructions.take().map_err(|e| anyhow::anyhow!("{e:?}"))? {
            count += 1;
            tracing::info!("instruction #{count}: {:?}", msg.data);
            let message = format!("{} {}", params.prefix, msg.data);
            let reply = AgentStatus {
                header: Header::world(node.now()),
                frame: count,
                state: AgentStatus::STATE_IDLE,
                message: message.clone(),
                ..Default::default()
            };
            status
                .publish(reply)
                .map_err(|e| anyhow::anyhow!("publishing status: {e:?}"))?;
            status_text
                .publish(StringMsg { data: message })
                .map_err(|e| anyhow::anyhow!("publishing status text: {e:?}"))?;
        }
    }
    Ok(())
}
