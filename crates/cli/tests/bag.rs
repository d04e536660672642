//! Bags: a recorded run reads back in the Python `rosbags` library with the right counts
//! and fields; a bag written by rosbags plays through bibo; damaged bags fail cleanly and
//! corrupted chunks (CRC mismatch) are refused.

mod common;
use common::*;
use std::path::{Path, PathBuf};
use std::time::Duration;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bibo-bag-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn rosbags_read(dir: &Path) -> serde_json::Value {
    let mut c = std::process::Command::new(python());
    c.arg(root().join("tests/python/read_bag.py")).arg(dir);
    let out = run(c, Duration::from_secs(60));
    assert!(
        out.status.success(),
        "rosbags could not read {}: {}",
        dir.display(),
        text(&out)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn recorded_run_reads_back_in_rosbags_with_counts_and_fields() {
    let d = domain(40);
    let out = scratch("recorded");
    let mut relay = bibo(d);
    relay.args(["node", "relay"]);
    let mut relay = Proc::spawn(relay);
    relay.wait_for("ready", Duration::from_secs(20));
    let mut rec = bibo(d);
    rec.args([
        "bag",
        "record",
        "-o",
        out.to_str().unwrap(),
        "/instruction",
        "/agent_status",
        "/status_text",
    ]);
    let mut rec = Proc::spawn(rec);
    rec.wait_for("recording 3 topic(s)", Duration::from_secs(20));
    let mut replies = echo(d, "/status_text", 3);
    // The first instruction also proves every endpoint has matched.
    instruct_until(d, "first", &mut replies, "first");
    std::thread::sleep(Duration::from_secs(1));
    instruct(d, "second");
    instruct(d, "third");
    replies.wait_for("third", Duration::from_secs(20));
    std::thread::sleep(Duration::from_secs(1));
    let status = rec.interrupt(Duration::from_secs(10));
    assert!(status.success(), "recorder: {}", rec.seen.join("\n"));

    let bag = rosbags_read(&out);
    let topics = &bag["topics"];
    let instructions: Vec<&str> = topics["/instruction"]["messages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["data"].as_str().unwrap())
        .collect();
    // instruct_until may have sent "first" more than once before the reply path was up.
    let n = instructions.len();
    assert!(
        n >= 3 && instructions.ends_with(&["second", "third"]),
        "{instructions:?}"
    );
    assert!(instructions[..n - 2].iter().all(|i| *i == "first"));
    assert_eq!(topics["/instruction"]["type"], "std_msgs/msg/String");
    assert_eq!(topics["/agent_status"]["type"], "bibo_msgs/msg/AgentStatus");
    assert_eq!(topics["/agent_status"]["count"], n as u64);
    assert_eq!(topics["/status_text"]["count"], n as u64);
    let last = topics["/agent_status"]["messages"]
        .as_array()
        .unwrap()
        .last()
        .unwrap()
        .clone();
    assert_eq!(last["message"], "received instruction: third");
    assert_eq!(last["frame"], n as u64);
    assert_eq!(last["header"]["frame_id"], "world");

    let mut info = bibo(d);
    info.args(["bag", "info", out.to_str().unwrap()]);
    let info = run(info, Duration::from_secs(30));
    assert!(info.status.success(), "{}", text(&info));
    assert!(
        text(&info).contains(&format!(
            "Topic: /agent_status | Type: bibo_msgs/msg/AgentStatus | Count: {n}"
        )),
        "{}",
        text(&info)
    );
}

#[test]
fn bag_written_by_rosbags_plays_through_bibo_with_clock() {
    let d = domain(40);
    let dir = scratch("from-rosbags");
    let mut w = std::process::Command::new(python());
    w.arg(root().join("tests/python/write_bag.py"))
        .arg(&dir)
        .arg("5");
    let w = run(w, Duration::from_secs(60));
    assert!(w.status.success(), "{}", text(&w));

    let mut info = bibo(d);
    info.args(["bag", "info", dir.to_str().unwrap()]);
    let info = run(info, Duration::from_secs(30));
    assert!(
        info.status.success() && text(&info).contains("Count: 5"),
        "{}",
        text(&info)
    );

    let mut heard = echo(d, "/instruction", 5);
    let mut clock = echo(d, "/clock", 1);
    std::thread::sleep(Duration::from_secs(1));
    let mut play = bibo(d);
    play.args([
        "bag",
        "play",
        dir.to_str().unwrap(),
        "--clock",
        "--rate",
        "2",
        "--wait-matched",
        "10",
    ]);
    let played = run(play, Duration::from_secs(60));
    assert!(
        played.status.success() && text(&played).contains("played 5 message(s)"),
        "{}",
        text(&played)
    );
    for i in 0..5 {
        heard.wait_for(&format!("instruction {i}"), Duration::from_secs(20));
    }
    // Bag time: the first message is at 1.0 s, the last at 1.2 s.
    let tick = clock.wait_for("\"clock\"", Duration::from_secs(20));
    assert!(tick.contains("\"sec\":1"), "{tick}");
}

#[test]
fn damaged_bags_fail_with_a_clear_error_and_no_panic() {
    let dir = scratch("damaged");
    let mut w = std::process::Command::new(python());
    w.arg(root().join("tests/python/write_bag.py"))
        .arg(&dir)
        .arg("20");
    assert!(run(w, Duration::from_secs(60)).status.success());
    let mcap = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .unwrap();
    let bytes = std::fs::read(&mcap).unwrap();
    std::fs::write(&mcap, &bytes[..bytes.len() / 2]).unwrap();
    let d = dir.to_str().unwrap();
    for args in [
        vec!["bag", "info", d],
        vec!["bag", "play", d, "--wait-matched", "0"],
    ] {
        let cmd = args[1];
        let mut c = bibo(domain(40));
        c.args(&args);
        let out = run(c, Duration::from_secs(30));
        let all = text(&out);
        assert!(!out.status.success(), "{cmd}: {all}");
        assert!(
            all.contains(mcap.to_str().unwrap()) && all.contains("MCAP"),
            "{cmd}: {all}"
        );
        assert!(!all.contains("panicked"), "{cmd}: {all}");
    }
    std::fs::write(&mcap, b"not an mcap file at all").unwrap();
    let mut c = bibo(domain(40));
    c.args(["bag", "info", dir.to_str().unwrap()]);
    let all = text(&run(c, Duration::from_secs(30)));
    assert!(all.contains("not a readable MCAP file"), "{all}");

    std::fs::write(
        dir.join("metadata.yaml"),
        "rosbag2_bagfile_information: [oops",
    )
    .unwrap();
    let mut c = bibo(domain(40));
    c.args(["bag", "info", dir.to_str().unwrap()]);
    let all = text(&run(c, Duration::from_secs(30)));
    assert!(
        all.contains("metadata.yaml") && !all.contains("panicked"),
        "{all}"
    );

    let mut c = bibo(domain(40));
    c.args(["bag", "info", "/no/such/bag"]);
    let all = text(&run(c, Duration::from_secs(30)));
    assert!(all.contains("/no/such/bag"), "{all}");
}

/// #30 point 9: a bag whose chunk bytes were corrupted is refused by `bag info` and `bag play`
/// with the file, the chunk's offset and both CRCs, instead of being replayed.
#[test]
fn regression_bag_chunk_crc_mismatch_is_refused() {
    use bibo::bag::metadata::QosDict;
    use bibo::bag::BagWriter;
    use bibo_msgs::topics::STATUS_TEXT;
    let dir = scratch("crc");
    let mut w = BagWriter::create(&dir).unwrap();
    w.add_topic(
        STATUS_TEXT.name,
        STATUS_TEXT.type_name,
        QosDict::from_kind(STATUS_TEXT.qos),
    )
    .unwrap();
    for i in 0..20u64 {
        let msg = bibo_msgs::std_msgs::String {
            data: format!("status line {i} INTACT"),
        };
        w.write(
            STATUS_TEXT.name,
            1_000_000 * (i + 1),
            &bibo_msgs::cdr::encode(&msg),
        )
        .unwrap();
    }
    w.finish().unwrap();
    let mcap = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.extension().is_some_and(|e| e == "mcap"))
        .unwrap();
    let d = dir.to_str().unwrap();
    let mut c = bibo(domain(40));
    c.args(["bag", "info", d]);
    let out = run(c, Duration::from_secs(30));
    assert!(out.status.success(), "intact bag: {}", text(&out));

    // Find the chunk (opcode 0x06) walking the records after the magic, then flip one byte
    // of a message inside it.
    let mut bytes = std::fs::read(&mcap).unwrap();
    let mut pos = 8;
    let chunk = loop {
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        if bytes[pos] == 0x06 {
            break pos;
        }
        pos += 9 + len;
    };
    let at = chunk
        + bytes[chunk..]
            .windows(6)
            .position(|w| w == b"INTACT")
            .unwrap();
    bytes[at] ^= 0x20;
    std::fs::write(&mcap, &bytes).unwrap();
    for args in [
        vec!["bag", "info", d],
        vec!["bag", "play", d, "--wait-matched", "0"],
    ] {
        let cmd = args[1];
        let mut c = bibo(domain(40));
        c.args(&args);
        let out = run(c, Duration::from_secs(30));
        let all = text(&out);
        assert!(!out.status.success(), "{cmd}: {all}");
        assert!(
            all.contains(mcap.to_str().unwrap())
                && all.contains("Chunk checksum mismatch")
                && all.contains(&format!("byte offset {chunk}"))
                && all.matches("0x").count() >= 2,
            "{cmd}: {all}"
        );
    }
}

/// #30 point 2: the bag of a `bibo run` killed with SIGKILL had no metadata.yaml and an MCAP
/// file without its summary, which `bag info` and `bag play` refused. The recorder now
/// checkpoints (chunk flushed, metadata rewritten) every second and marks the bag while it
/// records; such a bag reads back up to its last checkpoint with a note, with or without
/// its metadata.
#[test]
fn regression_a_bag_whose_recorder_was_killed_reads_back_with_a_note() {
    use bibo::bag::metadata::QosDict;
    use bibo::bag::BagWriter;
    use bibo_msgs::topics::STATUS_TEXT;
    let dir = scratch("killed");
    let mut w = BagWriter::create(&dir).unwrap();
    w.add_topic(
        STATUS_TEXT.name,
        STATUS_TEXT.type_name,
        QosDict::from_kind(STATUS_TEXT.qos),
    )
    .unwrap();
    let line = |i: u64| {
        bibo_msgs::cdr::encode(&bibo_msgs::std_msgs::String {
            data: format!("status line {i}"),
        })
    };
    for i in 0..30u64 {
        w.write(STATUS_TEXT.name, 1_000_000 * (i + 1), &line(i))
            .unwrap();
        if i == 19 {
            w.checkpoint().unwrap();
        }
    }
    // SIGKILL: no finish, no drop; what was not checkpointed never reaches the file.
    std::mem::forget(w);
    let d = dir.to_str().unwrap();
    let info = |expect: &str| {
        let mut c = bibo(domain(40));
        c.args(["bag", "info", d]);
        let out = run(c, Duration::from_secs(30));
        let all = text(&out);
        assert!(out.status.success(), "{all}");
        assert!(
            all.contains("Note:") && all.contains(expect) && all.contains("Messages:          20"),
            "{all}"
        );
        assert!(
            all.contains("Topic: /status_text") && all.contains("Count: 20"),
            "{all}"
        );
    };
    info("its recorder did not finish");
    let mut c = bibo(domain(40));
    c.args(["bag", "play", d, "--wait-matched", "0", "--rate", "100"]);
    let out = run(c, Duration::from_secs(30));
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("note:"), "{}", text(&out));
    // A bag left before the recorder checkpointed had no metadata at all.
    std::fs::remove_file(dir.join("metadata.yaml")).unwrap();
    info("no metadata.yaml");
}

/// `bibo bag forces` reads the root assist's figures back from a recorded run: 40 standing
/// frames with the assist holding up 0.1 body weights, and a bag without the topic is an
/// error naming it.
#[test]
fn bag_forces_reads_the_root_assist_back_and_names_a_bag_without_it() {
    use bibo::bag::metadata::QosDict;
    use bibo::bag::BagWriter;
    use bibo_core::skeleton::JOINT_NAMES;
    use bibo_msgs::geometry_msgs::Vector3;
    use bibo_msgs::topics::{FEEDBACK, ROOT_ASSIST};
    let write = |name: &str, with_assist: bool| {
        let dir = scratch(name);
        let mut w = BagWriter::create(&dir).unwrap();
        for t in [FEEDBACK, ROOT_ASSIST] {
            w.add_topic(t.name, t.type_name, QosDict::from_kind(t.qos))
                .unwrap();
        }
        let body = bibo_tasks::success::synthetic::standing([1.0, 2.0, 0.9], 0.0);
        for frame in 0..40u32 {
            let time = 50_000_000 * u64::from(frame + 1);
            if with_assist {
                let assist = bibo_msgs::RootAssist {
                    frame,
                    force: Vector3::from_f32([0.0, 0.0, 70.0]),
                    body_weight: 700.0,
                    ..Default::default()
                };
                w.write(ROOT_ASSIST.name, time, &bibo_msgs::cdr::encode(&assist))
                    .unwrap();
            }
            let fb = bibo_msgs::SimFeedback {
                frame,
                joint_names: JOINT_NAMES.iter().map(|s| s.to_string()).collect(),
                joint_positions: body.iter().flatten().copied().collect(),
                ..Default::default()
            };
            w.write(FEEDBACK.name, time + 1, &bibo_msgs::cdr::encode(&fb))
                .unwrap();
        }
        w.finish().unwrap();
        dir
    };
    let dir = write("forces", true);
    let mut c = bibo(domain(41));
    c.args(["bag", "forces", dir.to_str().unwrap()]);
    let out = run(c, Duration::from_secs(30));
    let all = text(&out);
    assert!(out.status.success(), "{all}");
    assert!(
        all.contains("root assist mean 0.10, peak 0.10 body weights (+0.10 upward on average) over 40 frames"),
        "{all}"
    );
    assert!(!all.contains("walking"), "standing still is no walk: {all}");
    let bare = write("forces-bare", false);
    let mut c = bibo(domain(41));
    c.args(["bag", "forces", bare.to_str().unwrap()]);
    let out = run(c, Duration::from_secs(30));
    let all = text(&out);
    assert!(!out.status.success(), "{all}");
    assert!(
        all.contains("/sim/root_assist") && all.contains(bare.to_str().unwrap()),
        "{all}"
    );
}
