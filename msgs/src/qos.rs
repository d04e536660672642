//! The QoS profiles of bibo's topics, declared in one place.

use ros2_client::qos::{Durability, History, QosProfile, WhenFull};
use std::time::Duration;

/// How long a reliable publisher waits for space in a full send window.
const WHEN_FULL: WhenFull = WhenFull::Wait(Duration::from_millis(500));

/// Which kind of QoS a topic uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QosKind {
    /// Reliable, transient-local, last sample kept: state a late joiner must see (the scene).
    Latched,
    /// Reliable with a deep queue: commands, motion and feedback that must not be lost.
    Reliable,
    /// Best-effort, shallow: high-rate data whose loss is harmless (markers).
    Sensor,
    /// Reliable, depth 1, volatile: `/clock`, where only the newest value matters.
    Clock,
}

impl QosKind {
    /// The profile of this kind.
    pub const fn profile(self) -> QosProfile {
        match self {
            QosKind::Latched => QosProfile::publisher_default()
                .reliability_reliable(WHEN_FULL)
                .durability(Durability::TransientLocal)
                .history(History::KeepLast { depth: 1 }),
            // Depth 100: FINDINGS measured bursts into KEEP_LAST 10 readers losing samples.
            QosKind::Reliable => QosProfile::publisher_default()
                .reliability_reliable(WHEN_FULL)
                .durability(Durability::Volatile)
                .history(History::KeepLast { depth: 100 }),
            QosKind::Sensor => QosProfile::subscription_default()
                .reliability_best_effort()
                .history(History::KeepLast { depth: 5 }),
            QosKind::Clock => QosProfile::publisher_default()
                .reliability_reliable(WHEN_FULL)
                .history(History::KeepLast { depth: 1 }),
        }
    }

    /// The kind's name in docs and `bibo topic list`.
    pub fn label(self) -> &'static str {
        match self {
            QosKind::Latched => "reliable, transient-local, depth 1",
            QosKind::Reliable => "reliable, volatile, depth 100",
            QosKind::Sensor => "best-effort, volatile, depth 5",
            QosKind::Clock => "reliable, volatile, depth 1",
        }
    }
}
