//! `bibo topic`: discovery listing, rates, sim time, and one clear error line for bad input.

mod common;
use common::*;
use std::time::Duration;

fn fails_with(d: u16, args: &[&str], needle: &str) {
    let mut c = bibo(d);
    c.args(args);
    let out = run(c, Duration::from_secs(30));
    let all = text(&out);
    assert!(!out.status.success(), "{args:?} succeeded: {all}");
    assert!(
        all.contains(needle),
        "{args:?}: expected {needle:?} in {all}"
    );
    assert!(!all.contains("panicked"), "{args:?}: {all}");
}

#[test]
fn bad_topic_commands_fail_with_one_clear_line() {
    let d = domain(190);
    fails_with(
        d,
        &[
            "topic",
            "pub",
            "/instruction",
            "std_msgs/msg/Strin",
            "{data: x}",
        ],
        "std_msgs/msg/Strin",
    );
    fails_with(
        d,
        &[
            "topic",
            "pub",
            "/instruction",
            "std_msgs/msg/String",
            "{data: [unclosed",
        ],
        "not valid YAML",
    );
    fails_with(
        d,
        &[
            "topic",
            "pub",
            "/instruction",
            "std_msgs/msg/String",
            "{dat: x}",
        ],
        "dat",
    );
    fails_with(
        d,
        &[
            "topic",
            "pub",
            "/x",
            "std_msgs/msg/String",
            "{}",
            "--rate",
            "0",
        ],
        "--rate",
    );
    fails_with(
        d,
        &["topic", "echo", "/nobody/publishes/this"],
        "/nobody/publishes/this",
    );
    fails_with(
        d,
        &["topic", "types", "bibo_msgs/msg/Nope"],
        "bibo_msgs/msg/Nope",
    );
}

#[test]
fn list_shows_a_running_nodes_topics_and_types_prints_definitions() {
    let d = domain(190);
    let mut relay = bibo(d);
    relay.args(["node", "relay"]);
    let mut relay = Proc::spawn(relay);
    relay.wait_for("ready", Duration::from_secs(20));
    let mut c = bibo(d);
    c.args(["topic", "list", "-t", "--wait", "2"]);
    let out = text(&run(c, Duration::from_secs(30)));
    for line in [
        "/instruction [std_msgs/msg/String]",
        "/agent_status [bibo_msgs/msg/AgentStatus]",
        "/status_text [std_msgs/msg/String]",
    ] {
        assert!(out.contains(line), "missing {line:?} in:\n{out}");
    }
    let mut c = bibo(d);
    c.args(["topic", "types", "bibo_msgs/msg/AgentStatus"]);
    let out = text(&run(c, Duration::from_secs(30)));
    assert!(
        out.contains("ActionStatus[] actions") && out.contains("MSG: bibo_msgs/ActionStatus"),
        "{out}"
    );
}

#[test]
fn hz_measures_the_publishing_rate() {
    let d = domain(190);
    let mut hz = bibo(d);
    hz.args(["topic", "hz", "/instruction", "--duration", "6"]);
    let mut hz = Proc::spawn(hz);
    std::thread::sleep(Duration::from_secs(1));
    let mut c = bibo(d);
    c.args([
        "topic",
        "pub",
        "/instruction",
        "std_msgs/msg/String",
        "{data: tick}",
        "--times",
        "20",
        "--rate",
        "10",
    ]);
    assert!(run(c, Duration::from_secs(30)).status.success());
    let line = hz.wait_for("average rate", Duration::from_secs(10));
    let rate: f64 = line.split_whitespace().nth(3).unwrap().parse().unwrap();
    assert!((7.0..13.0).contains(&rate), "{line}");
}

#[test]
fn use_sim_time_stamps_replies_with_the_simulated_clock() {
    let d = domain(190);
    let mut relay = bibo(d);
    relay.args(["node", "relay", "--ros-args", "-p", "use_sim_time:=true"]);
    let mut relay = Proc::spawn(relay);
    relay.wait_for("ready", Duration::from_secs(20));
    // A simulator streams /clock; so does this test, for as long as it runs.
    let mut clock = bibo(d);
    clock.args([
        "topic",
        "pub",
        "/clock",
        "rosgraph_msgs/msg/Clock",
        "{clock: {sec: 4242, nanosec: 5}}",
        "--times",
        "600",
        "--rate",
        "20",
    ]);
    let _clock = Proc::spawn(clock);
    // Until the relay's first /clock sample arrives its sim time is 0, as in ROS, so an
    // instruction sent before that is stamped 0: retry until one is stamped by the clock.
    let mut replies = echo(d, "/agent_status", 10);
    let reply = instruct_until(d, "what time is it", &mut replies, "\"sec\":4242");
    assert!(
        reply.contains("\"stamp\":{\"sec\":4242,\"nanosec\":5}")
            && reply.contains("what time is it"),
        "{reply}"
    );
}
