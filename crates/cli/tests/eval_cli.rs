//! `bibo eval` end to end: one generated living room, two of its tasks (a single sit and a
//! composite), each a real `bibo run` episode of the whole graph in lockstep on its own DDS
//! domain. A frame budget of 1 forces every episode to fail by the budget whatever the nodes
//! do, and the report must count exactly those episodes. A rerun resumes: nothing runs again.

mod common;
use common::*;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// DDS domains of this file: `--domain-base` of each evaluation (2 jobs each: 170 and 171,
/// 174 and 175, 178 and 179, 182 and 183; the tests run at once).
const DOMAIN_BASE: u16 = 170;
const SAME_POLL_DOMAIN_BASE: u16 = 174;
/// The sharding test's evaluations, one after the other: 182 and 183.
const SHARD_DOMAIN_BASE: u16 = 182;

/// One generated living room whose tasks.json keeps only its first sit and first composite.
fn scene_set(dir: &Path) -> PathBuf {
    let scenes = dir.join("scenes");
    let mut gen = bibo(0);
    gen.args([
        "scene",
        "gen",
        "--count",
        "1",
        "--living-room-share",
        "1",
        "--out",
    ])
    .arg(&scenes);
    let out = run(gen, Duration::from_secs(60));
    assert!(out.status.success(), "{}", text(&out));
    let file = scenes.join("livingroom_0000/tasks.json");
    let mut tasks: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let all = tasks["tasks"].as_array().unwrap().clone();
    let sit = all
        .iter()
        .find(|t| t["id"].as_str().unwrap().starts_with("sit"))
        .unwrap();
    let composite = all.iter().find(|t| t["kind"] != "single").unwrap();
    tasks["tasks"] = Value::Array(vec![sit.clone(), composite.clone()]);
    std::fs::write(&file, serde_json::to_string_pretty(&tasks).unwrap()).unwrap();
    scenes
}

/// `bibo eval` of the two tasks, two jobs from `domain_base`, every episode cut after one
/// frame; `extra` args.
fn eval(scenes: &Path, out: &Path, domain_base: u16, extra: &[&str]) -> std::process::Output {
    let mut c = bibo(0);
    c.arg("eval")
        .arg("--scenes")
        .arg(scenes)
        .arg("--out")
        .arg(out)
        .args(["--planner", "gt", "--jobs", "2"])
        .args(["--domain-base", &domain_base.to_string()])
        .args(["--max-frames", "1", "--time-limit", "20"])
        .args(extra);
    run(c, Duration::from_secs(180))
}

/// A second evaluation on the domains of a running one read the other's simulator in each
/// of its episodes ("the simulator restarted") and spoiled the running one's episodes too;
/// so did a second evaluation into the same output directory. Both now stop at once.
#[test]
fn regression_a_second_evaluation_on_the_same_domains_spoiled_both() {
    let dir = temp("claims");
    let scenes = scene_set(&dir);
    // Domains 178 and 179, not used by any other test.
    let held = bibo::claim::domains(179, 1).unwrap();
    let out = eval(&scenes, &dir.join("a"), 178, &[]);
    assert!(!out.status.success());
    assert!(
        text(&out).contains("DDS domain 179 is in use by another `bibo eval`")
            && text(&out).contains("--domain-base"),
        "{}",
        text(&out)
    );
    drop(held);
    std::fs::create_dir_all(dir.join("b")).unwrap();
    let writing = bibo::claim::output_dir(&dir.join("b")).unwrap();
    let out = eval(&scenes, &dir.join("b"), 178, &[]);
    assert!(!out.status.success());
    assert!(
        text(&out).contains("another `bibo eval` is writing there"),
        "{}",
        text(&out)
    );
    assert!(!dir.join("b/results.jsonl").exists(), "nothing ran");
    drop(writing);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Both jobs' episodes ending in the same poll left every slot empty, which ended the
/// evaluation with episodes still queued (58 of 179 in a benchmark run).
#[test]
fn regression_two_episodes_ending_in_the_same_poll_ended_the_evaluation_early() {
    let dir = temp("same_poll");
    let scenes = scene_set(&dir);
    let out_dir = dir.join("out");
    let out = eval(
        &scenes,
        &out_dir,
        SAME_POLL_DOMAIN_BASE,
        &["--repeats", "3"],
    );
    assert!(out.status.success(), "{}", text(&out));
    let results = std::fs::read_to_string(out_dir.join("results.jsonl")).unwrap();
    assert_eq!(results.lines().count(), 6, "{results}");
    // Unrecorded episodes are judged for Reach live: one frame cannot hold its 30.
    for line in results.lines() {
        let r: Value = serde_json::from_str(line).unwrap();
        assert_eq!(r["reached"], false, "{r}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_frame_budget_of_one_fails_every_episode_and_the_report_counts_exactly_those() {
    let dir = temp("budget");
    let scenes = scene_set(&dir);
    let out_dir = dir.join("out");
    let out = eval(
        &scenes,
        &out_dir,
        DOMAIN_BASE,
        &["--repeats", "1", "--record"],
    );
    let log = text(&out);
    assert!(out.status.success(), "{log}");
    assert!(
        log.contains("2/2 episodes, 0 successes"),
        "progress line: {log}"
    );

    let lines: Vec<Value> = std::fs::read_to_string(out_dir.join("results.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2, "{lines:?}");
    for r in &lines {
        assert_eq!(r["success"], false, "{r}");
        assert_eq!(r["failure"], "timed_out", "{r}");
        assert!(r["detail"].as_str().unwrap().contains("limit"), "{r}");
        // Each result is a real run's: its summary is in the episode's directory.
        let run_dir = out_dir
            .join("episodes/livingroom_0000")
            .join(r["task"].as_str().unwrap())
            .join("r0");
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(run_dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["ending"], "time_limit", "{summary}");
        assert!(
            summary["nodes"].as_array().unwrap().len() >= 5,
            "the graph ran: {summary}"
        );
        // The executed motion's metrics come from the episode's bag (at least the first frame).
        let frames = r["plausibility"]["frames"].as_u64().unwrap_or(0);
        assert!(frames >= 1, "{r}");
        // Re-judged from the bag: one frame cannot hold the reach criterion's 30.
        assert_eq!(r["reached"], false, "{r}");
    }
    // Each episode's seed reached the simulator: the two start poses differ.
    let starts: Vec<String> = lines
        .iter()
        .map(|r| {
            let log = out_dir
                .join("episodes/livingroom_0000")
                .join(r["task"].as_str().unwrap())
                .join("r0/nodes.log");
            let log = std::fs::read_to_string(log).unwrap();
            let line = log
                .lines()
                .find(|l| l.contains("start at StartPose"))
                .unwrap();
            line.split("start at ").nth(1).unwrap().to_string()
        })
        .collect();
    assert_ne!(starts[0], starts[1]);
    let composite_kind = lines.iter().find(|r| r["kind"] != "single").unwrap()["kind"]
        .as_str()
        .unwrap()
        .to_string();

    let report = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(
        report.contains(
            "| Planner | Reach | Watch | Sit | Sleep | Touch | Lift | Simple | Medium | Hard |"
        ),
        "{report}"
    );
    let row = report.lines().find(|l| l.starts_with("| gt |")).unwrap();
    let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
    let column = |name: &str| {
        [
            "gt", "reach", "watch", "sit", "sleep", "touch", "lift", "simple", "medium", "hard",
        ]
        .iter()
        .position(|c| *c == name)
        .unwrap()
    };
    assert_eq!(cells[column("sit")], "0.0 (0/1)", "{row}");
    assert_eq!(cells[column(&composite_kind)], "0.0 (0/1)", "{row}");
    // Reach is implied by the single task, judged from its bag.
    assert_eq!(cells[column("reach")], "0.0 (0/1)", "{row}");
    let filled = cells[1..].iter().filter(|c| **c != "–").count();
    assert_eq!(filled, 3, "only the two tasks' columns and reach: {row}");
    assert!(report.contains("| timed out | 2 |"), "{report}");
    assert!(report.contains("2 of 2 episodes finished"), "{report}");
    for plot in [
        "success_by_type.png",
        "success_by_room_size.png",
        "failure_reasons.png",
    ] {
        let bytes = std::fs::read(out_dir.join(plot)).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "{plot}");
        assert!(report.contains(&format!("({plot})")), "{report}");
    }

    // Resuming: every episode is finished, so nothing runs and the results stay.
    let summary_path = out_dir
        .join("episodes/livingroom_0000")
        .join(lines[0]["task"].as_str().unwrap())
        .join("r0/summary.json");
    let before = std::fs::metadata(&summary_path)
        .unwrap()
        .modified()
        .unwrap();
    let again = eval(
        &scenes,
        &out_dir,
        DOMAIN_BASE,
        &["--repeats", "1", "--record"],
    );
    assert!(again.status.success(), "{}", text(&again));
    assert!(
        text(&again).contains("2 episodes (2 finished before)"),
        "{}",
        text(&again)
    );
    assert_eq!(
        std::fs::metadata(&summary_path)
            .unwrap()
            .modified()
            .unwrap(),
        before
    );
    let results = std::fs::read_to_string(out_dir.join("results.jsonl")).unwrap();
    assert_eq!(results.lines().count(), 2);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The results of `path` by key: which episode each is (scene, task, repeat, seed, kind,
/// floor area) and how it ended (success, failure, frames, steps). Not the detail or the
/// force figures: with a budget of one frame, whether the run's judge saw that frame's
/// feedback before the stop is a race (one episode of a whole run wrote "frame limit of 1
/// reached" with no unmet conditions and no forces, its shard's twin both).
fn results_by_key(path: &Path) -> std::collections::BTreeMap<String, Value> {
    let kept = [
        "key",
        "scene",
        "task",
        "kind",
        "interaction",
        "repeat",
        "seed",
        "floor_area",
        "success",
        "failure",
        "frames",
        "steps",
    ];
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let mut r: Value = serde_json::from_str(l).unwrap();
            r.as_object_mut()
                .unwrap()
                .retain(|k, _| kept.contains(&k.as_str()));
            assert_eq!(r.as_object().unwrap().len(), kept.len(), "{r}");
            (r["key"].as_str().unwrap().to_string(), r)
        })
        .collect()
}

/// The report's Table 1 row (success per column), which the merge must reproduce.
fn table_row(dir: &Path) -> String {
    std::fs::read_to_string(dir.join("report.md"))
        .unwrap()
        .lines()
        .find(|l| l.starts_with("| gt |"))
        .unwrap_or_else(|| panic!("{}: no gt row in report.md", dir.display()))
        .to_string()
}

#[test]
fn sharded_evaluations_merged_equal_one_evaluation_of_the_same_seeds() {
    let dir = temp("shards");
    let scenes = scene_set(&dir);
    let one = eval(
        &scenes,
        &dir.join("one"),
        SHARD_DOMAIN_BASE,
        &["--repeats", "2"],
    );
    assert!(one.status.success(), "{}", text(&one));
    let mut shard_dirs = Vec::new();
    for k in 0..2 {
        let d = dir.join(format!("shard{k}"));
        let shard = format!("{k}/2");
        let out = eval(
            &scenes,
            &d,
            SHARD_DOMAIN_BASE,
            &["--repeats", "2", "--shard", &shard],
        );
        assert!(out.status.success(), "{}", text(&out));
        assert!(
            text(&out).contains("[eval] 2 episodes (0 finished before)"),
            "{shard}: {}",
            text(&out)
        );
        shard_dirs.push(d);
    }
    // Each shard holds its own half.
    let halves: Vec<_> = shard_dirs
        .iter()
        .map(|d| results_by_key(&d.join("results.jsonl")))
        .collect();
    assert!(halves[0].keys().all(|k| !halves[1].contains_key(k)));
    let merged = dir.join("merged");
    let mut c = bibo(0);
    c.args(["eval", "merge"])
        .args(&shard_dirs)
        .arg("--out")
        .arg(&merged);
    let out = run(c, Duration::from_secs(30));
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("4 of 4 planned episodes"),
        "{}",
        text(&out)
    );
    let whole = results_by_key(&dir.join("one/results.jsonl"));
    assert_eq!(whole.len(), 4);
    assert_eq!(results_by_key(&merged.join("results.jsonl")), whole);
    assert_eq!(table_row(&merged), table_row(&dir.join("one")));
    // Only one shard: the other's episodes were never planned here. A shard twice, or a
    // shard with the whole evaluation, is refused.
    let mut c = bibo(0);
    c.args(["eval", "merge"])
        .arg(&shard_dirs[0])
        .arg("--out")
        .arg(dir.join("half"));
    let out = run(c, Duration::from_secs(30));
    assert!(
        text(&out).contains("shards 1/2 are not among the inputs"),
        "{}",
        text(&out)
    );
    for (inputs, needle) in [
        (vec![&shard_dirs[0], &shard_dirs[0]], "planned by two"),
        (vec![&shard_dirs[0], &dir.join("one")], "planned by two"),
    ] {
        let mut c = bibo(0);
        c.args(["eval", "merge"])
            .args(inputs)
            .arg("--out")
            .arg(dir.join("refused"));
        let out = run(c, Duration::from_secs(30));
        assert!(
            !out.status.success() && text(&out).contains(needle),
            "{}",
            text(&out)
        );
        assert!(!dir.join("refused/results.jsonl").exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_arguments_fail_at_once_with_the_flag_named() {
    let dir = temp("bad");
    let broken = dir.join("broken_scenes/livingroom_0000");
    std::fs::create_dir_all(&broken).unwrap();
    std::fs::write(broken.join("scene.json"), "{ not json").unwrap();
    let broken_set = dir.join("broken_scenes").display().to_string();
    let cases: [(&[&str], &str); 6] = [
        (&["--scenes", "/no/such/dir"], "--scenes /no/such/dir"),
        (
            &["--scenes", ".", "--jobs", "0"],
            "--jobs must be at least 1",
        ),
        (
            &["--scenes", ".", "--domain-base", "230", "--jobs", "4"],
            "highest domain id 232",
        ),
        (
            &["--scenes", ".", "--no-image-labels"],
            "ablation 'no image labels' changes the compiler; --planner gt does not run it",
        ),
        (&["--scenes", &broken_set], "livingroom_0000/scene.json"),
        (&["--scenes", ".", "--shard", "2/2"], "--shard"),
    ];
    for (args, needle) in cases {
        let mut c = bibo(0);
        c.arg("eval").args(args).arg("--out").arg(dir.join("out"));
        let out = run(c, Duration::from_secs(20));
        assert!(!out.status.success());
        assert!(text(&out).contains(needle), "{args:?}: {}", text(&out));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
