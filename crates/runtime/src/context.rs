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
        if self.networks == [Ipv4Addr::LOCALHOST] {
            confine_to_loopback();
        }
        Context::from_domain_participant(participant).map_err(|e| create(e.to_string()))
    }
}

/// Sockets a RustDDS participant opens on 0.0.0.0: the SPDP and user multicast listeners, the
/// discovery and user unicast listeners, and the unicast sender (its multicast sender is
/// bound to the interface address, 127.0.0.1 here).
const PARTICIPANT_WILDCARD_SOCKETS: usize = 5;

/// Ties the participant's sockets to the loopback device. RustDDS 0.15 binds its listeners
/// and its unicast sender to 0.0.0.0 whatever `with_only_networks` says (the address is fixed
/// in `participant.rs` and `udp_sender.rs`; docs/run.md, "Network"), so with loopback only
/// they would still take datagrams from other hosts. `SO_BINDTODEVICE lo` on each makes the
/// kernel drop every datagram that did not arrive on loopback (all same-host traffic does,
/// also to this host's external addresses) and send only through it. The sender socket is
/// opened by the participant's event-loop thread, so this waits (up to 1 s) until all of
/// them are seen. Failures (no `CAP_NET_RAW` on kernels before 5.7) are logged, not fatal.
#[cfg(target_os = "linux")]
fn confine_to_loopback() {
    let until = std::time::Instant::now() + std::time::Duration::from_secs(1);
    let mut confined = 0;
    loop {
        match confine_wildcard_udp_sockets() {
            Ok(n) => confined += n,
            Err(e) => {
                tracing::warn!("DDS sockets not tied to loopback: {e}");
                return;
            }
        }
        if confined >= PARTICIPANT_WILDCARD_SOCKETS || std::time::Instant::now() >= until {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    tracing::debug!("{confined} DDS socket(s) tied to loopback");
}

#[cfg(not(target_os = "linux"))]
fn confine_to_loopback() {}

/// Binds every unconnected IPv4 UDP socket of this process that listens on 0.0.0.0 (or a
/// multicast group) and has no device yet to `lo`; returns how many it bound. Connected
/// sockets (a DNS lookup's) are left alone.
#[cfg(target_os = "linux")]
pub fn confine_wildcard_udp_sockets() -> std::io::Result<usize> {
    use std::os::fd::{BorrowedFd, RawFd};
    let mut n = 0;
    for entry in std::fs::read_dir("/proc/self/fd")?.flatten() {
        let is_socket = std::fs::read_link(entry.path())
            .is_ok_and(|t| t.to_string_lossy().starts_with("socket:"));
        let Some(fd) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<RawFd>().ok())
        else {
            continue;
        };
        if !is_socket {
            continue;
        }
        // SAFETY: the fd was just listed as an open socket of this process and is only
        // borrowed for these calls; were it closed meanwhile, the calls fail harmlessly.
        let fd = unsafe { BorrowedFd::borrow_raw(fd) };
        let sock = socket2::SockRef::from(&fd);
        let wildcard = sock
            .local_addr()
            .ok()
            .and_then(|a| a.as_socket_ipv4())
            .is_some_and(|a| a.ip().is_unspecified() || a.ip().is_multicast());
        if !wildcard
            || !sock.r#type().is_ok_and(|t| t == socket2::Type::DGRAM)
            || sock.peer_addr().is_ok()
            || sock.device().ok().flatten().is_some()
        {
            continue;
        }
        sock.bind_device(Some(b"lo"))?;
        n += 1;
    }
    Ok(n)
}
