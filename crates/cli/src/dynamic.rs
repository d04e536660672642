//! Publishers and subscriptions whose message type is chosen at run time by name, for the
//! tools that handle any registered type (topic echo/pub/hz, bag record/play).

use bibo_msgs::qos::QosKind;
use bibo_msgs::{cdr, registry, RosMessage};
use bibo_runtime::wait::WaitSet;
use bibo_runtime::BiboNode;
use ros2_client::{Publisher, Subscription};

/// A subscription that yields CDR bytes.
pub trait RawSubscription {
    /// The next sample, as CDR bytes and its source time stamp (ns), if one is waiting.
    fn take(&self) -> anyhow::Result<Option<(Vec<u8>, Option<i64>)>>;
    /// Adds the subscription to a wait set.
    fn register(&mut self, waits: &mut WaitSet) -> std::io::Result<()>;
}

/// A publisher that takes CDR bytes.
pub trait RawPublisher {
    /// Decodes the bytes as the publisher's type and publishes them.
    fn publish(&self, cdr: &[u8]) -> anyhow::Result<()>;
    /// Number of matched subscriptions.
    fn matched(&self, node: &BiboNode) -> usize;
}

struct TypedSubscription<T: RosMessage>(Subscription<T>);

impl<T: RosMessage> RawSubscription for TypedSubscription<T> {
    fn take(&self) -> anyhow::Result<Option<(Vec<u8>, Option<i64>)>> {
        Ok(self
            .0
            .take()
            .map_err(|e| anyhow::anyhow!("reading {}: {e:?}", T::type_name()))?
            .map(|(msg, info)| {
                let stamp = info.source_timestamp().map(|t| t.to_nanos());
                (cdr::encode(&msg), stamp)
            }))
    }

    fn register(&mut self, waits: &mut WaitSet) -> std::io::Result<()> {
        waits.add(&mut self.0)
    }
}

struct TypedPublisher<T: RosMessage>(Publisher<T>);

impl<T: RosMessage> RawPublisher for TypedPublisher<T> {
    fn publish(&self, bytes: &[u8]) -> anyhow::Result<()> {
        let msg: T = cdr::decode(bytes)?;
        self.0
            .publish(msg)
            .map_err(|e| anyhow::anyhow!("publishing {}: {e:?}", T::type_name()))
    }

    fn matched(&self, node: &BiboNode) -> usize {
        // ros2-client needs the node that made the publisher to count its matches.
        self.0.get_subscription_count(node.ros_node_ref())
    }
}

struct Subscribe<'a> {
    node: &'a mut BiboNode,
    topic: &'a str,
    qos: QosKind,
}

impl registry::TypeVisitor for Subscribe<'_> {
    type Output = anyhow::Result<Box<dyn RawSubscription>>;
    fn visit<T: RosMessage>(self) -> Self::Output {
        Ok(Box::new(TypedSubscription(
            self.node.subscription_on::<T>(self.topic, self.qos)?,
        )))
    }
}

struct Advertise<'a> {
    node: &'a mut BiboNode,
    topic: &'a str,
    qos: QosKind,
}

impl registry::TypeVisitor for Advertise<'_> {
    type Output = anyhow::Result<Box<dyn RawPublisher>>;
    fn visit<T: RosMessage>(self) -> Self::Output {
        Ok(Box::new(TypedPublisher(
            self.node.publisher_on::<T>(self.topic, self.qos)?,
        )))
    }
}

/// Subscribes to `topic` as the registered type `type_name`.
pub fn subscribe(
    node: &mut BiboNode,
    topic: &str,
    type_name: &str,
    qos: QosKind,
) -> anyhow::Result<Box<dyn RawSubscription>> {
    registry::visit(type_name, Subscribe { node, topic, qos }).ok_or_else(|| {
        anyhow::anyhow!(
            "topic {topic}: unknown message type '{type_name}' (see `bibo topic types`)"
        )
    })?
}

/// Advertises `topic` as the registered type `type_name`.
pub fn advertise(
    node: &mut BiboNode,
    topic: &str,
    type_name: &str,
    qos: QosKind,
) -> anyhow::Result<Box<dyn RawPublisher>> {
    registry::visit(type_name, Advertise { node, topic, qos }).ok_or_else(|| {
        anyhow::anyhow!(
            "topic {topic}: unknown message type '{type_name}' (see `bibo topic types`)"
        )
    })?
}

/// The QoS a tool should use on `topic`: the graph's declared one, else reliable.
pub fn qos_for(topic: &str) -> QosKind {
    bibo_msgs::topics::find(topic).map_or(QosKind::Reliable, |t| t.qos)
}
