//! `bibo bag play`: republishes a bag's messages with their original timing.

use super::BagReader;
use crate::dynamic::{self, RawPublisher};
use bibo_msgs::builtin_interfaces::Time;
use bibo_msgs::rosgraph_msgs::Clock;
use bibo_runtime::BiboNode;
use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

/// How to play a bag.
pub struct PlayOptions {
    /// Time scale: 2.0 plays twice as fast.
    pub rate: f64,
    /// Publish `/clock` with the bag's time stamps (at 100 Hz) while playing.
    pub clock: bool,
    /// Only these topics (all when empty).
    pub topics: Vec<String>,
    /// How long to wait for subscribers before the first message.
    pub wait_matched: Duration,
}

/// Plays `dir`; returns the number of messages published.
pub fn play(node: &mut BiboNode, dir: &Path, opts: &PlayOptions) -> anyhow::Result<u64> {
    if !(opts.rate.is_finite() && opts.rate > 0.0) {
        anyhow::bail!("--rate must be a positive number, got {}", opts.rate);
    }
    let bag = BagReader::open(dir)?;
    for note in bag.notes() {
        eprintln!("bibo bag play: note: {note}");
    }
    let messages = bag.messages()?;
    let mut publishers: BTreeMap<String, Box<dyn RawPublisher>> = BTreeMap::new();
    for t in &bag.info().topics_with_message_count {
        let name = &t.topic_metadata.name;
        if !opts.topics.is_empty() && !opts.topics.contains(name) {
            continue;
        }
        let qos = t
            .topic_metadata
            .offered_qos_profiles
            .first()
            .map_or(dynamic::qos_for(name), |q| q.to_kind());
        match dynamic::advertise(node, name, &t.topic_metadata.type_name, qos) {
            Ok(p) => {
                publishers.insert(name.clone(), p);
            }
            Err(e) => tracing::warn!("not playing {name}: {e:#}"),
        }
    }
    let clock = if opts.clock {
        Some(node.publisher::<Clock>(&bibo_msgs::topics::CLOCK)?)
    } else {
        None
    };
    let any_matched = |node: &BiboNode| publishers.values().map(|p| p.matched(node)).sum::<usize>();
    if node.wait_matched(|| any_matched(node), opts.wait_matched) {
        std::thread::sleep(Duration::from_millis(300));
    }
    let Some(first) = messages.first().map(|m| m.log_time) else {
        return Ok(0);
    };
    let start = Instant::now();
    let bag_time_at = |elapsed: Duration| first + (elapsed.as_secs_f64() * opts.rate * 1e9) as u64;
    let mut sent = 0;
    let mut last_clock = Instant::now() - Duration::from_secs(1);
    for m in &messages {
        let due = start + Duration::from_secs_f64((m.log_time - first) as f64 / 1e9 / opts.rate);
        while Instant::now() < due {
            if node.shutdown().requested() {
                return Ok(sent);
            }
            if let Some(c) = &clock {
                if last_clock.elapsed() >= Duration::from_millis(10) {
                    last_clock = Instant::now();
                    let t = Time::from_nanos(bag_time_at(start.elapsed()) as i64);
                    let _ = c.publish(Clock { clock: t });
                }
            }
            std::thread::sleep((due - Instant::now()).min(Duration::from_millis(5)));
        }
        if let Some(p) = publishers.get(&m.topic) {
            if let Some(c) = &clock {
                let _ = c.publish(Clock {
                    clock: Time::from_nanos(m.log_time as i64),
                });
            }
            p.publish(&m.data).map_err(|e| {
                anyhow::anyhow!("{}: {} at t={}: {e:#}", dir.display(), m.topic, m.log_time)
            })?;
            sent += 1;
        }
    }
    // Let reliable readers acknowledge the tail before the writers go away.
    std::thread::sleep(Duration::from_millis(500));
    Ok(sent)
}
