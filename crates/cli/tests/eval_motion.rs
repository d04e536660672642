//! `bibo eval evaluator` and `bibo eval motion` end to end on a small generated corpus: the
//! evaluator trains and saves, and Table 3 comes out with a row per motion source whose
//! numbers are finite and come from the motions (another generation seed changes the
//! generated row and leaves the real one as it was; the executed row carries its
//! plausibility); a bad evaluator file is an error naming it.

mod common;
use common::*;
use std::path::Path;
use std::process::Output;
use std::time::Duration;

/// `bibo eval motion` on three test clips of `corpus` with `evaluator`, into `out`.
fn motion_table(corpus: &Path, evaluator: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut c = bibo(0);
    c.args(["eval", "motion", "--clips", "3", "--data"])
        .arg(corpus)
        .arg("--evaluator")
        .arg(evaluator)
        .arg("--out")
        .arg(out)
        .args(extra);
    run(c, Duration::from_secs(600))
}

/// The rows of a written table.
fn rows_of(out: &Path) -> Vec<serde_json::Value> {
    let json = std::fs::read_to_string(out.join("motion_quality.json")).unwrap();
    serde_json::from_str(&json).unwrap()
}

#[test]
fn evaluator_training_and_the_motion_table_end_to_end() {
    let dir = temp("eval_motion");
    let corpus = dir.join("corpus");
    let mut c = bibo(0);
    c.args(["motion", "corpus", "--clips", "400", "--seed", "4", "--out"])
        .arg(&corpus);
    let out = run(c, Duration::from_secs(120));
    assert!(out.status.success(), "{}", text(&out));

    let evaluator = dir.join("evaluator.safetensors");
    let mut c = bibo(0);
    c.args([
        "eval",
        "evaluator",
        "--steps",
        "60",
        "--batch",
        "16",
        "--data",
    ])
    .arg(&corpus)
    .arg("--out")
    .arg(&evaluator);
    let out = run(c, Duration::from_secs(300));
    assert!(out.status.success(), "{}", text(&out));
    assert!(evaluator.is_file());

    let table = dir.join("table");
    let out = motion_table(&corpus, &evaluator, &table, &["--physics"]);
    assert!(out.status.success(), "{}", text(&out));
    let rows = rows_of(&table);
    let names: Vec<&str> = rows.iter().map(|r| r["motion"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "real (test split)",
            "generated (kinematic loop)",
            "executed (bibo_sim)"
        ]
    );
    for r in &rows {
        let q = &r["quality"];
        assert_eq!(q["samples"], 3, "{r}");
        for k in ["fid", "matching_distance", "diversity"] {
            let v = q[k].as_f64().unwrap();
            assert!(v.is_finite() && v >= 0.0, "{k} = {v} in {r}");
        }
        // Three clips make no batch of 32.
        assert!(q["r_precision"].is_null(), "{r}");
    }
    assert!(rows[2]["plausibility"]["frames"].as_u64().unwrap() > 0);
    let md = std::fs::read_to_string(table.join("motion_quality.md")).unwrap();
    assert!(md.contains("| executed (bibo_sim) |"), "{md}");

    // Another seed: other generated motion, so another generated row; the real row is the
    // clips' own and stays. (Three samples are too few to compare FIDs across rows.)
    let reseeded = dir.join("reseeded");
    let out = motion_table(&corpus, &evaluator, &reseeded, &["--seed", "1"]);
    assert!(out.status.success(), "{}", text(&out));
    let again = rows_of(&reseeded);
    let quality = |rows: &[serde_json::Value], i: usize, k: &str| rows[i]["quality"][k].clone();
    assert_eq!(quality(&again, 0, "fid"), quality(&rows, 0, "fid"));
    assert_eq!(
        quality(&again, 0, "matching_distance"),
        quality(&rows, 0, "matching_distance")
    );
    assert_ne!(
        quality(&again, 1, "matching_distance"),
        quality(&rows, 1, "matching_distance")
    );

    std::fs::write(&evaluator, b"not safetensors").unwrap();
    let out = motion_table(&corpus, &evaluator, &table, &[]);
    assert!(!out.status.success());
    assert!(
        text(&out).contains("evaluator.safetensors"),
        "{}",
        text(&out)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
