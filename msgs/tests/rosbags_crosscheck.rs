//! Cross-checks every message's CDR bytes with the Python `rosbags` library, both ways.

use bibo_msgs::{cdr, registry, samples};
use std::path::PathBuf;
use std::process::Command;

fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The project's Python (with rosbags), made by `scripts/setup-python.sh`.
fn python() -> PathBuf {
    let py = repo_root().join(".venv/bin/python");
    assert!(
        py.exists(),
        "{} is missing: run scripts/setup-python.sh (the README test command does)",
        py.display()
    );
    py
}

#[test]
fn rosbags_reads_what_bibo_writes_and_bibo_reads_what_rosbags_writes() {
    let mut cases: Vec<(String, Vec<u8>, serde_json::Value)> = samples::all();
    let [(req, req_json), (resp, resp_json)] = samples::plan_path();
    cases.push(("bibo_msgs/srv/PlanPath_Request".into(), req, req_json));
    cases.push(("bibo_msgs/srv/PlanPath_Response".into(), resp, resp_json));
    let listed: Vec<serde_json::Value> = cases
        .iter()
        .map(|(ty, bytes, json)| serde_json::json!({"type": ty, "cdr": hex(bytes), "json": json}))
        .collect();

    let dir = tempdir();
    let input = dir.join("samples.json");
    let output = dir.join("rosbags.json");
    std::fs::write(&input, serde_json::to_vec(&listed).unwrap()).unwrap();
    let run = Command::new(python())
        .arg(repo_root().join("tests/python/cdr_crosscheck.py"))
        .arg(&input)
        .arg(&output)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "rosbags disagrees:\n{}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );

    let back: Vec<serde_json::Value> =
        serde_json::from_slice(&std::fs::read(&output).unwrap()).unwrap();
    assert_eq!(back.len(), cases.len());
    for ((ty, ours, json), theirs) in cases.iter().zip(&back) {
        let theirs = unhex(theirs["cdr"].as_str().unwrap());
        // Same bytes up to the final alignment padding some writers add.
        let n = ours.len().min(theirs.len());
        assert_eq!(ours[..n], theirs[..n], "{ty}: CDR bytes differ");
        assert!(
            ours.len().abs_diff(theirs.len()) < 4,
            "{ty}: lengths {} vs {}",
            ours.len(),
            theirs.len()
        );
        // And rosbags' bytes decode back into the same message.
        if registry::lookup(ty).is_some() {
            let yaml = registry::cdr_to_yaml(ty, &theirs).unwrap();
            let as_json: serde_json::Value = serde_json::to_value(&yaml).unwrap();
            assert_json_eq(&as_json, json, ty);
        } else if ty.ends_with("_Request") {
            let r: bibo_msgs::plan_path::Request = cdr::decode(&theirs).unwrap();
            assert_eq!(&serde_json::to_value(&r).unwrap(), json);
        } else {
            let r: bibo_msgs::plan_path::Response = cdr::decode(&theirs).unwrap();
            assert_eq!(&serde_json::to_value(&r).unwrap(), json);
        }
    }
}

/// JSON equality where YAML's round trip may turn f32 values into nearby f64 text.
fn assert_json_eq(got: &serde_json::Value, want: &serde_json::Value, path: &str) {
    use serde_json::Value::*;
    match (got, want) {
        (Number(a), Number(b)) => {
            let (a, b) = (a.as_f64().unwrap(), b.as_f64().unwrap());
            assert!(
                (a - b).abs() <= 1e-6 * b.abs().max(1.0),
                "{path}: {a} vs {b}"
            );
        }
        (Array(a), Array(b)) => {
            assert_eq!(a.len(), b.len(), "{path}");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert_json_eq(x, y, &format!("{path}[{i}]"));
            }
        }
        (Object(a), Object(b)) => {
            assert_eq!(a.len(), b.len(), "{path}");
            for (k, y) in b {
                assert_json_eq(&a[k], y, &format!("{path}.{k}"));
            }
        }
        _ => assert_eq!(got, want, "{path}"),
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).unwrap())
        .collect()
}

fn tempdir() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bibo-cdr-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}
