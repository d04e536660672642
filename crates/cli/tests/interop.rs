//! Independent peers talk to a Rust node over DDS on loopback: the real rclpy from PyPI,
//! and Eclipse Cyclone DDS with no ROS layer at all.

mod common;
use common::*;
use std::time::Duration;

fn relay(d: u16) -> Proc {
    let mut c = bibo(d);
    c.args(["node", "relay"]);
    let mut p = Proc::spawn(c);
    p.wait_for("ready", Duration::from_secs(20));
    p
}

#[test]
fn rclpy_client_gets_a_reply_from_a_rust_node() {
    let d = domain(70);
    let mut node = relay(d);
    let mut client = python_cmd(d, "rclpy_instruction_client.py");
    client.arg("have a rest");
    let out = run(client, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "rclpy client: {}\nrelay: {}",
        text(&out),
        node.seen.join("\n")
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "received instruction: have a rest"
    );
    node.wait_for("instruction #1: \"have a rest\"", Duration::from_secs(5));
}

#[test]
fn cyclonedds_peer_gets_a_reply_from_a_rust_node() {
    let d = domain(70);
    let mut node = relay(d);
    let mut client = python_cmd(d, "cyclone_instruction_client.py");
    client.arg("turn on the lamp");
    let out = run(client, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "cyclone client: {}\nrelay: {}",
        text(&out),
        node.seen.join("\n")
    );
    assert_eq!(
        String::from_utf8_lossy(&out.stdout).trim(),
        "received instruction: turn on the lamp"
    );
    node.wait_for("turn on the lamp", Duration::from_secs(5));
}
