//! `bibo bag record`: subscribes to topics and writes what arrives into a rosbag2 bag.

use super::metadata::QosDict;
use super::BagWriter;
use crate::dynamic::{self, qos_for, RawSubscription};
use crate::topic::resolve_type;
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use std::collections::BTreeSet;
use std::path::Path;
use std::time::{Duration, Instant};

/// How often the bag is made readable as it stands (chunk flushed, metadata rewritten): a
/// recorder killed with SIGKILL loses at most this much.
pub const CHECKPOINT_EVERY: Duration = Duration::from_secs(1);

/// What to record and for how long.
pub struct RecordOptions {
    /// Topics to record; empty with `all` records whatever is discovered.
    pub topics: Vec<String>,
    /// Record every discovered topic of a known type, including ones appearing later.
    pub all: bool,
    /// Stop after this long.
    pub duration: Option<Duration>,
    /// Stop after this many messages.
    pub max_messages: Option<u64>,
    /// How long to wait for a topic's type to be discovered.
    pub discovery_wait: Duration,
}

/// Records into `out` until Ctrl-C, the duration or the message limit; returns the count.
pub fn record(node: &mut BiboNode, out: &Path, opts: &RecordOptions) -> anyhow::Result<u64> {
    let mut writer = BagWriter::create(out)?;
    let mut subs: Vec<(String, Box<dyn RawSubscription>)> = Vec::new();
    let mut waits = WaitSet::new()?;
    let mut known: BTreeSet<String> = BTreeSet::new();
    for topic in &opts.topics {
        let ty = resolve_type(node, topic, None, opts.discovery_wait)?;
        add(node, &mut writer, &mut subs, &mut waits, topic, &ty)?;
        known.insert(topic.clone());
    }
    tracing::info!("recording {} topic(s) into {}", subs.len(), out.display());
    let start = Instant::now();
    let mut last_checkpoint = Instant::now();
    let mut last_discovery = Instant::now() - Duration::from_secs(10);
    loop {
        if node.shutdown().requested()
            || opts.duration.is_some_and(|d| start.elapsed() >= d)
            || opts
                .max_messages
                .is_some_and(|m| writer.message_count() >= m)
        {
            break;
        }
        if opts.all && last_discovery.elapsed() >= Duration::from_millis(500) {
            last_discovery = Instant::now();
            for (topic, ty) in node.discovered_topics() {
                if known.insert(topic.clone()) {
                    match add(node, &mut writer, &mut subs, &mut waits, &topic, &ty) {
                        Ok(()) => tracing::info!("recording {topic} [{ty}]"),
                        Err(e) => tracing::warn!("not recording {topic}: {e:#}"),
                    }
                }
            }
        }
        waits.wait(Duration::from_millis(50))?;
        for (topic, sub) in &subs {
            while let Some((bytes, stamp)) = sub.take()? {
                let now = std::time::SystemTime::now()
                    .duration_since(std::time::UNIX_EPOCH)
                    .unwrap_or_default()
                    .as_nanos() as u64;
                let time = stamp.map_or(now, |s| s.max(0) as u64);
                writer.write(topic, time, &bytes)?;
            }
        }
        if last_checkpoint.elapsed() >= CHECKPOINT_EVERY {
            last_checkpoint = Instant::now();
            writer.checkpoint()?;
        }
    }
    let info = writer.finish()?;
    Ok(info.message_count)
}

fn add(
    node: &mut BiboNode,
    writer: &mut BagWriter,
    subs: &mut Vec<(String, Box<dyn RawSubscription>)>,
    waits: &mut WaitSet,
    topic: &str,
    type_name: &str,
) -> anyhow::Result<()> {
    let canonical = bibo_msgs::registry::canonical(type_name)
        .ok_or_else(|| anyhow::anyhow!("topic {topic}: unknown message type '{type_name}'"))?;
    let qos = qos_for(topic);
    let mut sub = dynamic::subscribe(node, topic, &canonical, qos)?;
    sub.register(waits)?;
    writer.add_topic(topic, &canonical, QosDict::from_kind(qos))?;
    subs.push((topic.to_string(), sub));
    Ok(())
}
