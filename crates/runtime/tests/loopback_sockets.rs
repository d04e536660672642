//! #30 point 11: with loopback only configured, the DDS UDP sockets were bound to 0.0.0.0
//! and took datagrams from other hosts. RustDDS fixes that address, so each of them is now
//! tied to the loopback device: every UDP socket of a participant started the way the nodes
//! start theirs is on 127.0.0.1, or on 0.0.0.0 / the multicast group bound to `lo`.

use bibo_runtime::context::DdsConfig;
use std::net::Ipv4Addr;
use std::os::fd::{BorrowedFd, RawFd};

/// (local address, bound device) of every IPv4 UDP socket of this process.
fn udp_sockets() -> Vec<(std::net::SocketAddrV4, Option<String>)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc/self/fd").unwrap().flatten() {
        let socket = std::fs::read_link(entry.path())
            .is_ok_and(|t| t.to_string_lossy().starts_with("socket:"));
        let Some(fd) = entry
            .file_name()
            .to_str()
            .and_then(|s| s.parse::<RawFd>().ok())
        else {
            continue;
        };
        if !socket {
            continue;
        }
        // SAFETY: an open socket of this process, borrowed for these calls only.
        let fd = unsafe { BorrowedFd::borrow_raw(fd) };
        let s = socket2::SockRef::from(&fd);
        if !s.r#type().is_ok_and(|t| t == socket2::Type::DGRAM) {
            continue;
        }
        if let Some(addr) = s.local_addr().ok().and_then(|a| a.as_socket_ipv4()) {
            let dev = s
                .device()
                .ok()
                .flatten()
                .map(|d| String::from_utf8_lossy(&d).into_owned());
            out.push((addr, dev));
        }
    }
    out
}

/// The local addresses of this process's UDP sockets as `ss -ulnpe` shows them
/// (`0.0.0.0%lo:7400` for one bound to a device), or `None` without `ss`.
fn ss_local_addresses() -> Option<Vec<String>> {
    let out = std::process::Command::new("ss")
        .args(["-u", "-a", "-n", "-p", "-e"])
        .output()
        .ok()?;
    let me = format!("pid={},", std::process::id());
    Some(
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| l.contains(&me))
            .filter_map(|l| l.split_whitespace().nth(3).map(str::to_string))
            .collect(),
    )
}

#[test]
fn regression_dds_sockets_take_only_loopback_traffic_when_loopback_is_configured() {
    let config = DdsConfig {
        domain_id: 77,
        networks: vec![Ipv4Addr::LOCALHOST],
    };
    let _context = config.create_context().unwrap();
    let sockets = udp_sockets();
    assert!(sockets.len() >= 4, "{sockets:?}");
    for (addr, dev) in &sockets {
        let on_loopback = *addr.ip() == Ipv4Addr::LOCALHOST || dev.as_deref() == Some("lo");
        assert!(
            on_loopback,
            "{addr} (device {dev:?}) takes other hosts' datagrams: {sockets:?}"
        );
    }
    if let Some(shown) = ss_local_addresses() {
        assert!(!shown.is_empty(), "ss lists none of this process's sockets");
        for a in &shown {
            assert!(
                a.starts_with("127.0.0.1:") || a.contains("%lo:"),
                "ss shows {a}: {shown:?}"
            );
        }
    }
}
