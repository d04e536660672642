//! `bibo launch`: a launched graph answers instructions, respawns a killed node, runs
//! in-process, and rejects malformed launch files with one clear line.

mod common;
use common::*;
use std::time::Duration;

const DEMO: &str = "launch_yaml/demo.launch.yaml";

fn pid_of_relay(line: &str) -> u32 {
    // "[launch] started relay (pid 1234, start #1)"
    let after = line.split("(pid ").nth(1).unwrap();
    after.split(',').next().unwrap().parse().unwrap()
}

#[test]
fn launched_relay_answers_and_is_respawned_after_being_killed() {
    let d = domain(10);
    let mut launch = bibo(d);
    launch.args(["launch", DEMO, "prefix:=ack:"]);
    let mut launch = Proc::spawn(launch);
    let started = launch.wait_for("started relay", Duration::from_secs(20));
    launch.wait_for("ready", Duration::from_secs(20));

    let mut replies = echo(d, "/status_text", 2);
    instruct_until(d, "hello", &mut replies, "ack: hello");

    signal(pid_of_relay(&started), libc::SIGKILL);
    launch.wait_for("respawning relay", Duration::from_secs(10));
    launch.wait_for("start #2", Duration::from_secs(10));
    instruct_until(d, "again", &mut replies, "ack: again");

    let status = launch.interrupt(Duration::from_secs(15));
    // The killed process counts as a failure; the respawned one stopped cleanly on SIGTERM.
    assert_eq!(status.code(), Some(1), "{}", launch_seen(&launch));
}

fn launch_seen(p: &Proc) -> String {
    p.seen.join("\n")
}

#[test]
fn in_process_launch_answers_and_stops_on_sigint() {
    let d = domain(10);
    let mut launch = bibo(d);
    launch.args(["launch", DEMO, "--in-process"]);
    let mut launch = Proc::spawn(launch);
    launch.wait_for("ready", Duration::from_secs(20));
    let mut replies = echo(d, "/status_text", 1);
    instruct_until(
        d,
        "in process",
        &mut replies,
        "received instruction: in process",
    );
    let status = launch.interrupt(Duration::from_secs(10));
    assert!(status.success(), "{}", launch_seen(&launch));
}

#[test]
fn malformed_launch_files_fail_with_one_clear_line() {
    let dir = std::env::temp_dir().join(format!("bibo-launch-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (
            "broken.yaml",
            "launch:\n  - node: {exec: relay\n",
            "not valid YAML",
        ),
        (
            "unknown.yaml",
            "launch:\n- node: {exec: no_such_node_anywhere}\n",
            "no_such_node_anywhere",
        ),
        (
            "params.yaml",
            "launch:\n- node: {exec: relay, param: [{from: /no/params.yaml}]}\n",
            "/no/params.yaml",
        ),
    ];
    for (name, body, needle) in cases {
        let path = dir.join(name);
        std::fs::write(&path, body).unwrap();
        let mut c = bibo(domain(10));
        c.args(["launch", path.to_str().unwrap()]);
        let out = run(c, Duration::from_secs(30));
        let all = text(&out);
        assert!(!out.status.success(), "{name}: {all}");
        assert!(all.contains(needle), "{name}: expected {needle:?} in {all}");
        assert!(!all.contains("panicked"), "{name}: {all}");
    }
}
