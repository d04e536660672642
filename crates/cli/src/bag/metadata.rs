//! `metadata.yaml` of a rosbag2 directory (format version 9) and the QoS profiles it lists.

use bibo_msgs::qos::QosKind;
use ros2_client::qos::{Durability, History, Reliability};
use serde::{Deserialize, Serialize};

/// The whole file: one top-level key.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct MetadataFile {
    /// The bag's information.
    pub rosbag2_bagfile_information: BagInfo,
}

/// What rosbag2 records about a bag.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct BagInfo {
    /// Format version.
    pub version: u32,
    /// Storage plugin, `mcap`.
    pub storage_identifier: String,
    /// Data files, relative to the bag directory.
    pub relative_file_paths: Vec<String>,
    /// Time from the first to the last message.
    pub duration: Nanoseconds,
    /// Time of the first message.
    pub starting_time: NanosecondsSinceEpoch,
    /// Number of messages.
    pub message_count: u64,
    /// Each topic with its message count.
    pub topics_with_message_count: Vec<TopicWithCount>,
    /// Compression format, empty for none.
    #[serde(default)]
    pub compression_format: String,
    /// Compression mode, empty for none.
    #[serde(default)]
    pub compression_mode: String,
    /// The ROS distribution the bag was made for.
    #[serde(default)]
    pub ros_distro: String,
}

/// A duration in nanoseconds.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct Nanoseconds {
    /// Nanoseconds.
    pub nanoseconds: u64,
}

/// A time in nanoseconds since the epoch.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
pub struct NanosecondsSinceEpoch {
    /// Nanoseconds since the epoch.
    pub nanoseconds_since_epoch: u64,
}

/// A topic and how many messages it has.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TopicWithCount {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Messages recorded on it.
    pub message_count: u64,
}

/// A recorded topic.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct TopicMetadata {
    /// Topic name.
    pub name: String,
    /// Message type, `pkg/msg/Type`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// Always `cdr`.
    pub serialization_format: String,
    /// QoS of the publishers the recorder saw.
    #[serde(default)]
    pub offered_qos_profiles: Vec<QosDict>,
    /// RIHS01 type hash, empty when unknown.
    #[serde(default)]
    pub type_description_hash: String,
}

/// One QoS profile as rosbag2 writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QosDict {
    /// `keep_last` or `keep_all`.
    pub history: String,
    /// Queue depth.
    pub depth: u32,
    /// `reliable` or `best_effort`.
    pub reliability: String,
    /// `volatile` or `transient_local`.
    pub durability: String,
    /// Deadline (infinite when unset).
    pub deadline: RosDuration,
    /// Lifespan (infinite when unset).
    pub lifespan: RosDuration,
    /// `automatic` or `manual_by_topic`.
    pub liveliness: String,
    /// Liveliness lease (infinite when unset).
    pub liveliness_lease_duration: RosDuration,
    /// Whether the names skip the ROS prefixes.
    pub avoid_ros_namespace_conventions: bool,
}

/// A duration as `{sec, nsec}`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RosDuration {
    /// Seconds.
    pub sec: u64,
    /// Nanoseconds.
    pub nsec: u64,
}

/// rmw's "infinite" duration.
const INFINITE: RosDuration = RosDuration {
    sec: 9_223_372_036,
    nsec: 854_775_807,
};

impl QosDict {
    /// The profile of a bibo QoS kind.
    pub fn from_kind(kind: QosKind) -> QosDict {
        let p = kind.profile();
        let (history, depth) = match p.history {
            History::KeepLast { depth } => ("keep_last", depth as u32),
            History::KeepAll => ("keep_all", 0),
        };
        QosDict {
            history: history.into(),
            depth,
            reliability: match p.reliability {
                Reliability::BestEffort => "best_effort",
                Reliability::Reliable { .. } => "reliable",
            }
            .into(),
            durability: match p.durability {
                Durability::Volatile => "volatile",
                Durability::TransientLocal => "transient_local",
            }
            .into(),
            deadline: INFINITE,
            lifespan: INFINITE,
            liveliness: "automatic".into(),
            liveliness_lease_duration: INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }

    /// The bibo QoS kind closest to this profile, for republishing.
    pub fn to_kind(&self) -> QosKind {
        match (self.reliability.as_str(), self.durability.as_str()) {
            (_, "transient_local") => QosKind::Latched,
            ("best_effort", _) => QosKind::Sensor,
            _ => QosKind::Reliable,
        }
    }
}
