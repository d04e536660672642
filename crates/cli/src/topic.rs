//! `bibo topic`: list, echo, pub and hz for every registered type, without rqt or the ros2 CLI.

use crate::dynamic::{self, qos_for};
use anyhow::{bail, Context as _};
use bibo_msgs::{definition, registry};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use std::time::{Duration, Instant};

/// How a tool finds a topic's type: given, declared by the graph, or discovered.
pub fn resolve_type(
    node: &BiboNode,
    topic: &str,
    given: Option<&str>,
    wait: Duration,
) -> anyhow::Result<String> {
    if let Some(t) = given {
        return registry::canonical(t)
            .with_context(|| format!("unknown message type '{t}' (see `bibo topic types`)"));
    }
    if let Some(spec) = bibo_msgs::topics::find(topic) {
        return Ok(spec.type_name.to_string());
    }
    let deadline = Instant::now() + wait;
    loop {
        if let Some((_, ty)) = node
            .discovered_topics()
            .into_iter()
            .find(|(n, _)| n == topic)
        {
            return registry::canonical(&ty).with_context(|| {
                format!("topic {topic} carries '{ty}', a type bibo does not know")
            });
        }
        if Instant::now() >= deadline || node.shutdown().requested() {
            bail!(
                "topic {topic} not found within {:.1} s; give its type with --type",
                wait.as_secs_f64()
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Prints the topics DDS discovery finds within `wait`.
pub fn list(node: &BiboNode, wait: Duration, show_types: bool) -> anyhow::Result<()> {
    let deadline = Instant::now() + wait;
    while Instant::now() < deadline && !node.shutdown().requested() {
        std::thread::sleep(Duration::from_millis(50));
    }
    for (name, ty) in node.discovered_topics() {
        if show_types {
            println!("{name} [{ty}]");
        } else {
            println!("{name}");
        }
    }
    Ok(())
}

/// Output format of `echo`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum EchoFormat {
    /// YAML documents separated by `---`, as `ros2 topic echo` prints.
    Yaml,
    /// One JSON object per line.
    Json,
}

/// Prints messages on `topic` until `count` arrived, `timeout` passed or Ctrl-C.
pub fn echo(
    node: &mut BiboNode,
    topic: &str,
    type_name: &str,
    count: Option<u64>,
    timeout: Option<Duration>,
    format: EchoFormat,
) -> anyhow::Result<u64> {
    let mut sub = dynamic::subscribe(node, topic, type_name, qos_for(topic))?;
    let mut waits = WaitSet::new()?;
    sub.register(&mut waits)?;
    let start = Instant::now();
    let mut seen = 0;
    while !node.shutdown().requested() && count.is_none_or(|c| seen < c) {
        if timeout.is_some_and(|t| start.elapsed() >= t) {
            break;
        }
        waits.wait(Duration::from_millis(100))?;
        while let Some((bytes, _)) = sub.take()? {
            let value = registry::cdr_to_yaml(type_name, &bytes)?;
            match format {
                EchoFormat::Yaml => println!("{}---", serde_yaml::to_string(&value)?),
                EchoFormat::Json => println!("{}", serde_json::to_string(&value)?),
            }
            seen += 1;
            if count.is_some_and(|c| seen >= c) {
                break;
            }
        }
    }
    Ok(seen)
}

/// Publishes a YAML-described message `times` times at `rate` Hz, after waiting up to
/// `wait_matched` for a subscriber (volatile topics drop what is sent before discovery).
pub fn publish(
    node: &mut BiboNode,
    topic: &str,
    type_name: &str,
    yaml: &str,
    times: u64,
    rate: f64,
    wait_matched: Duration,
) -> anyhow::Result<()> {
    let value: serde_yaml::Value = serde_yaml::from_str(yaml)
        .with_context(|| format!("message for {topic} is not valid YAML"))?;
    let value = if value.is_null() {
        serde_yaml::Value::Mapping(Default::default())
    } else {
        value
    };
    let bytes = registry::yaml_to_cdr(type_name, value)?;
    if !(rate.is_finite() && rate > 0.0) {
        bail!("--rate must be a positive number of Hz, got {rate}");
    }
    let publisher = dynamic::advertise(node, topic, type_name, qos_for(topic))?;
    if node.wait_matched(|| publisher.matched(node), wait_matched) {
        // Matching finishes before the reader is ready for data (FINDINGS): give it a moment.
        std::thread::sleep(Duration::from_millis(300));
    } else {
        tracing::warn!(
            "no subscriber on {topic} after {:.1} s; publishing anyway",
            wait_matched.as_secs_f64()
        );
    }
    let period = Duration::from_secs_f64(1.0 / rate);
    for i in 0..times {
        if node.shutdown().requested() {
            break;
        }
        publisher.publish(&bytes)?;
        eprintln!("publishing #{}: {topic} [{type_name}]", i + 1);
        if i + 1 < times {
            std::thread::sleep(period);
        }
    }
    // Reliable delivery needs the writer alive until readers have acknowledged, and
    // ros2-client offers no wait for acknowledgements: linger a second.
    std::thread::sleep(Duration::from_secs(1));
    Ok(())
}

/// Prints the message rate on `topic` once a second until `duration` passed or Ctrl-C.
pub fn hz(
    node: &mut BiboNode,
    topic: &str,
    type_name: &str,
    duration: Option<Duration>,
) -> anyhow::Result<()> {
    let mut sub = dynamic::subscribe(node, topic, type_name, qos_for(topic))?;
    let mut waits = WaitSet::new()?;
    sub.register(&mut waits)?;
    let start = Instant::now();
    let mut last_report = Instant::now();
    let mut arrivals: Vec<Instant> = Vec::new();
    while !node.shutdown().requested() && duration.is_none_or(|d| start.elapsed() < d) {
        waits.wait(Duration::from_millis(50))?;
        while sub.take()?.is_some() {
            arrivals.push(Instant::now());
        }
        if last_report.elapsed() >= Duration::from_secs(1) {
            last_report = Instant::now();
            println!("{}", rate_report(&arrivals));
        }
    }
    println!("{}", rate_report(&arrivals));
    Ok(())
}

/// "average rate" line from arrival times.
fn rate_report(arrivals: &[Instant]) -> String {
    if arrivals.len() < 2 {
        return format!("{} message(s), not enough for a rate", arrivals.len());
    }
    let gaps: Vec<f64> = arrivals
        .windows(2)
        .map(|w| (w[1] - w[0]).as_secs_f64())
        .collect();
    let mean = gaps.iter().sum::<f64>() / gaps.len() as f64;
    let var = gaps.iter().map(|g| (g - mean).powi(2)).sum::<f64>() / gaps.len() as f64;
    let min = gaps.iter().cloned().fold(f64::INFINITY, f64::min);
    let max = gaps.iter().cloned().fold(0.0, f64::max);
    format!(
        "average rate: {:.3} Hz\n  min: {:.4}s max: {:.4}s std dev: {:.5}s window: {}",
        1.0 / mean,
        min,
        max,
        var.sqrt(),
        arrivals.len()
    )
}

/// Prints the registered types, or one type's full definition.
pub fn types(name: Option<&str>) -> anyhow::Result<()> {
    match name {
        None => registry::TYPE_NAMES.iter().for_each(|t| println!("{t}")),
        Some(n) => {
            let canonical =
                registry::canonical(n).with_context(|| format!("unknown message type '{n}'"))?;
            print!(
                "{}",
                definition::full_definition(&canonical).unwrap_or_default()
            );
        }
    }
    Ok(())
}
