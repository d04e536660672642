//! [`BiboNode`]: a ros2-client node with bibo's conventions.

use crate::args::{ArgsError, NodeArgs};
use crate::clock::Clock;
use crate::context::{ContextError, DdsConfig};
use crate::params::{Params, ParamsError};
use crate::shutdown::Shutdown;
use bibo_msgs::builtin_interfaces::Time;
use bibo_msgs::qos::QosKind;
use bibo_msgs::topics::{self, TopicSpec};
use bibo_msgs::RosMessage;
use ros2_client::{Name, Node, NodeName, NodeOptions, Publisher, Subscription};
use serde::de::DeserializeOwned;
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

/// Why a node could not start or create an endpoint.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// Bad command-line arguments.
    #[error(transparent)]
    Args(#[from] ArgsError),
    /// Bad parameters.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// DDS could not start.
    #[error(transparent)]
    Context(#[from] ContextError),
    /// A name, topic or endpoint could not be created.
    #[error("node '{node}': {what}")]
    Create {
        /// The node.
        node: String,
        /// What failed.
        what: String,
    },
}

/// A running ROS 2 node: DDS on loopback, parameters, remapping, clock and shutdown flag.
pub struct BiboNode {
    name: String,
    namespace: String,
    remaps: BTreeMap<String, String>,
    params: Params,
    clock: Clock,
    shutdown: Shutdown,
    context: ros2_client::Context,
    node: Node,
}

impl BiboNode {
    /// Starts a node named `default_name` unless `args` renames it, on the DDS domain and
    /// networks of the environment (`ROS_DOMAIN_ID`, `BIBO_DDS_NETWORKS`).
    pub fn new(
        default_name: &str,
        args: &NodeArgs,
        shutdown: Shutdown,
    ) -> Result<BiboNode, NodeError> {
        Self::on(default_name, args, shutdown, &DdsConfig::from_env()?)
    }

    /// [`BiboNode::new`] on the given domain and networks, whatever the environment says
    /// (threads of one process, e.g. parallel tests, each on their own domain).
    pub fn on(
        default_name: &str,
        args: &NodeArgs,
        shutdown: Shutdown,
        dds: &DdsConfig,
    ) -> Result<BiboNode, NodeError> {
        let name = args
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let namespace = args.namespace.clone().unwrap_or_else(|| "/".to_string());
        let fqn = join(&namespace, &name);
        let params = Params::load(&name, &fqn, args)?;
        let create = |what: String| NodeError::Create {
            node: fqn.clone(),
            what,
        };
        let context = dds.create_context()?;
        let node_name =
            NodeName::new(&namespace, &name).map_err(|e| create(format!("bad name: {e:?}")))?;
        let mut node = context
            .clone()
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| create(format!("{e:?}")))?;
        // The spinner keeps the ROS graph (matched endpoints, discovery) up to date.
        let spinner = node.spinner().map_err(|e| create(format!("{e:?}")))?;
        std::thread::Builder::new()
            .name(format!("{name}-spin"))
            .spawn(move || futures::executor::block_on(spinner.spin()))
            .map_err(|e| create(e.to_string()))?;
        let mut this = BiboNode {
            name,
            namespace,
            remaps: args.remaps.clone(),
            clock: Clock::Wall,
            params,
            shutdown,
            context,
            node,
        };
        if this.params.use_sim_time() {
            let sub = this.subscription::<bibo_msgs::rosgraph_msgs::Clock>(&topics::CLOCK)?;
            this.clock = Clock::sim(sub);
        }
        Ok(this)
    }

    /// The node's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The fully qualified name, `/ns/name`.
    pub fn fqn(&self) -> String {
        join(&self.namespace, &self.name)
    }

    /// The node's parameters as its parameter struct.
    pub fn params<T: DeserializeOwned>(&self) -> Result<T, NodeError> {
        Ok(self.params.get()?)
    }

    /// The current time (simulated when `use_sim_time` is set).
    pub fn now(&self) -> Time {
        self.clock.now()
    }

    /// The shutdown flag this node's loops check.
    pub fn shutdown(&self) -> &Shutdown {
        &self.shutdown
    }

    /// The underlying ros2-client node, for what this wrapper does not cover.
    pub fn ros_node(&mut self) -> &mut Node {
        &mut self.node
    }

    /// Topics seen by DDS discovery so far, as ROS 2 `(name, type)` pairs, sorted.
    pub fn discovered_topics(&self) -> Vec<(String, String)> {
        let mut out: Vec<(String, String)> = self
            .context
            .discovered_topics()
            .into_iter()
            .filter_map(|t| Some((ros_topic_name(&t.name)?, ros_type_name(&t.type_name))))
            .collect();
        out.sort();
        out.dedup();
        out
    }

    /// The underlying ros2-client node, read-only (ros2-client's match counts take it).
    pub fn ros_node_ref(&self) -> &Node {
        &self.node
    }

    /// A topic name after remapping, resolved against the namespace.
    pub fn resolve(&self, topic: &str) -> String {
        let remapped = self.remaps.get(topic).map(String::as_str).unwrap_or(topic);
        if remapped.starts_with('/') {
            remapped.to_string()
        } else {
            join(&self.namespace, remapped)
        }
    }

    /// A publisher on one of the graph's topics, with its declared QoS.
    pub fn publisher<T: RosMessage>(
        &mut self,
        spec: &TopicSpec,
    ) -> Result<Publisher<T>, NodeError> {
        self.check_type::<T>(spec)?;
        self.publisher_on(spec.name, spec.qos)
    }

    /// A subscription on one of the graph's topics, with its declared QoS.
    pub fn subscription<T: RosMessage>(
        &mut self,
        spec: &TopicSpec,
    ) -> Result<Subscription<T>, NodeError> {
        self.check_type::<T>(spec)?;
        self.subscription_on(spec.name, spec.qos)
    }

    /// A publisher on any topic (tools), with the given QoS.
    pub fn publisher_on<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: QosKind,
    ) -> Result<Publisher<T>, NodeError> {
        let t = self.topic::<T>(topic, qos)?;
        self.node
            .create_publisher(&t, None)
            .map_err(|e| self.error(format!("publisher on {topic}: {e:?}")))
    }

    /// A subscription on any topic (tools), with the given QoS.
    pub fn subscription_on<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: QosKind,
    ) -> Result<Subscription<T>, NodeError> {
        let t = self.topic::<T>(topic, qos)?;
        self.node
            .create_subscription(&t, None)
            .map_err(|e| self.error(format!("subscription on {topic}: {e:?}")))
    }

    /// Waits until `count()` reports a matched peer, the timeout passes or shutdown is asked.
    pub fn wait_matched(&self, count: impl Fn() -> usize, timeout: Duration) -> bool {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline && !self.shutdown.requested() {
            if count() > 0 {
                return true;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        count() > 0
    }

    fn topic<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: QosKind,
    ) -> Result<rustdds::Topic, NodeError> {
        let resolved = self.resolve(topic);
        let (ns, base) = resolved.rsplit_once('/').unwrap_or(("", &resolved));
        let ns = if ns.is_empty() { "/" } else { ns };
        let name = Name::new(ns, base)
            .map_err(|e| self.error(format!("bad topic name '{resolved}': {e:?}")))?;
        self.node
            .create_topic(&name, T::message_type_name(), &qos.profile())
            .map_err(|e| self.error(format!("topic {resolved}: {e:?}")))
    }

    fn check_type<T: RosMessage>(&self, spec: &TopicSpec) -> Result<(), NodeError> {
        if T::type_name() == spec.type_name {
            Ok(())
        } else {
            Err(self.error(format!(
                "{} carries {}, not {}",
                spec.name,
                spec.type_name,
                T::type_name()
            )))
        }
    }

    fn error(&self, what: String) -> NodeError {
        NodeError::Create {
            node: self.fqn(),
            what,
        }
    }
}

/// DDS topic `rt/a/b` → ROS 2 topic `/a/b`; service and other DDS topics → `None`.
fn ros_topic_name(dds: &str) -> Option<String> {
    dds.strip_prefix("rt/").map(|rest| format!("/{rest}"))
}

/// DDS type `pkg::msg::dds_::Type_` → ROS 2 type `pkg/msg/Type`.
fn ros_type_name(dds: &str) -> String {
    let parts: Vec<&str> = dds.split("::").filter(|p| *p != "dds_").collect();
    match parts.as_slice() {
        [pkg, kind, ty] => format!("{pkg}/{kind}/{}", ty.strip_suffix('_').unwrap_or(ty)),
        _ => dds.to_string(),
    }
}

/// `/ns` + `name` → `/ns/name`.
fn join(namespace: &str, name: &str) -> String {
    let ns = namespace.trim_end_matches('/');
    format!("{ns}/{name}")
}

/// Runs a node binary: logging, `--ros-args`, signals, then `run`; exits non-zero with the
/// error on stderr if it fails.
pub fn main(default_name: &str, run: fn(BiboNode) -> anyhow::Result<()>) -> ! {
    crate::logging::init();
    let result = (|| -> anyhow::Result<()> {
        let args = NodeArgs::parse(std::env::args())?;
        let node = BiboNode::new(default_name, &args, Shutdown::on_signals()?)?;
        run(node)
    })();
    match result {
        Ok(()) => std::process::exit(0),
        Err(e) => {
            eprintln!("{default_name}: error: {e:#}");
            std::process::exit(1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{join, ros_topic_name, ros_type_name};

    #[test]
    fn dds_names_map_to_ros_names() {
        assert_eq!(
            ros_topic_name("rt/motion/raw").as_deref(),
            Some("/motion/raw")
        );
        assert_eq!(ros_topic_name("rq/plan_pathRequest"), None);
        assert_eq!(
            ros_type_name("std_msgs::msg::dds_::String_"),
            "std_msgs/msg/String"
        );
    }

    #[test]
    fn names_join_with_one_slash() {
        assert_eq!(join("/", "sm"), "/sm");
        assert_eq!(join("/robot", "sm"), "/robot/sm");
        assert_eq!(join("/robot/", "sm"), "/robot/sm");
    }
}
