//! The DDS context: `ROS_DOMAIN_ID` honoured, discovery and traffic on loopback by default.
//!
//! Other interfaces are used only when asked: set `BIBO_DDS_NETWORKS` to a comma-separated
//! list of local IPv4 addresses (e.g. `192.168.1.20,127.0.0.1`) for multi-machine use.

use ros2_client::Context;
use rustdds::DomainParticipantBuilder;
use std::net::Ipv4Addr;

/// Environment variable naming the local addresses DDS may use.
pub const NETWORKS_ENV: &str = "BIBO_DDS_NETWORKS";

/// Where DDS runs: the domain and the local interfaces it binds and announces.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DdsConfig {
    /// DDS domain (ROS_DOMAIN_ID), 0 to 232.
    pub domain_id: u16,
    /// Local IPv4 addresses used for discovery and data.
    pub networks: Vec<Ipv4Addr>,
}

/// A bad `ROS_DOMAIN_ID` or `BIBO_DDS_NETWORKS`, or a participant that could not start.
#[derive(Debug, thiserror::Error)]
pub enum ContextError {
    /// The environment holds a value that is not usable.
    #[error("{var}='{value}': {why}")]
    Env {
        /// The variable.
        var: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        why: &'static str,
    },
    /// RustDDS could not create the participant.
    #[error("cannot start DDS participant on domain {domain}: {error}")]
    Create {
        /// The domain.
        domain: u16,
        /// RustDDS's error.
        error: String,
    },
}

impl DdsConfig {
    /// Reads `ROS_DOMAIN_ID` (default 0) and `BIBO_DDS_NETWORKS` (default 127.0.0.1).
    pub fn from_env() -> Result<DdsConfig, ContextError> {
        let domain_id = match std::env::var("ROS_DOMAIN_ID") {
            Ok(v) if !v.trim().is_empty() => match v.trim().parse::<u16>() {
                Ok(d) if d <= 232 => d,
                _ => {
                    return Err(ContextError::Env {
                        var: "ROS_DOMAIN_ID",
                        value: v,
                        why: "must be an integer from 0 to 232",
                    })
                }
            },
            _ => 0,
        };
        let networks = match std::env::var(NETWORKS_ENV) {
            Ok(v) if !v.trim().is_empty() => v
                .split(',')
                .map(|a| a.trim().parse::<Ipv4Addr>())
                .collect::<Result<Vec<_>, _>>()
                .map_err(|_| ContextError::Env {
                    var: NETWORKS_ENV,
                    value: v.clone(),
                    why: "must be a comma-separated list of IPv4 addresses",
                })?,
            _ => vec![Ipv4Addr::LOCALHOST],
        };
        Ok(DdsConfig {
            domain_id,
            networks,
        })
    }

    /// Starts a DDS participant and wraps it in a ros2-client context.
    pub fn create_context(&self) -> Result<Context, ContextError> {
        let create = |error: String| ContextError::Create {
            domain: self.domain_id,
            error,
        };
        let participant = DomainParticipantBuilder::new(self.domain_id)
            .with_only_networks(self.networks.iter().copied())
            .build()
            .map_err(|e| create(e.to_string()))?;
        Context::from_domain_participant(participant).map_err(|e| create(e.to_string()))
    }
}
