//! `bibo online turn` as a user runs it: the shipped checkpoint turning in place in the
//! kinematic closed loop prints one row per seed and the summary line; bad arguments fail.

mod common;

use common::{root, run, text};
use std::process::Command;
use std::time::Duration;

fn online(args: &[&str]) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bibo"));
    c.current_dir(root()).arg("online").args(args);
    run(c, Duration::from_secs(300))
}

#[test]
fn online_turn_prints_a_row_per_seed_and_the_summary() {
    let out = online(&["turn", "--angle", "-120", "--seeds", "2", "--chunks", "2"]);
    assert!(out.status.success(), "{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let rows: Vec<&str> = stdout.lines().filter(|l| l.starts_with("seed ")).collect();
    assert_eq!(rows.len(), 2, "{stdout}");
    for row in rows {
        // Two chunks: two "error°/drift" cells, each a number of degrees in [0, 180].
        let cells: Vec<&str> = row.split_whitespace().skip(2).collect();
        assert_eq!(cells.len(), 2, "{row}");
        for cell in cells {
            let (deg, drift) = cell.split_once("°/").unwrap_or_else(|| panic!("{row}"));
            let deg: f32 = deg.parse().unwrap();
            let drift: f32 = drift.parse().unwrap();
            assert!((0.0..=180.0).contains(&deg) && drift >= 0.0, "{row}");
        }
    }
    assert!(stdout.contains("after 2 chunks: "), "{stdout}");
}

#[test]
fn online_turn_refuses_a_negative_step_and_a_missing_checkpoint() {
    let out = online(&["turn", "--step=-10"]);
    assert!(!out.status.success());
    assert!(text(&out).contains("--step"), "{}", text(&out));
    let out = online(&[
        "turn",
        "--checkpoint",
        "no/such.safetensors",
        "--seeds",
        "1",
    ]);
    assert!(!out.status.success());
    assert!(text(&out).contains("no/such.safetensors"), "{}", text(&out));
}

#[test]
fn online_sit_with_the_root_refinement_ends_nearer_its_target() {
    // One seed, kinematic: the refined chunk's last pelvis is on the target (the raw sit
    // ends about 0.4 m behind it).
    let miss = |shift: &str| -> f32 {
        let out = online(&[
            "sit",
            "--seeds",
            "1",
            "--chunks",
            "1",
            "--pelvis-max-shift",
            shift,
        ]);
        assert!(out.status.success(), "{}", text(&out));
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(stdout.contains("within 0.25 m"), "{stdout}");
        let row = stdout
            .lines()
            .find(|l| l.starts_with("seed 0:"))
            .unwrap()
            .to_string();
        let m = row.split("), ").nth(1).unwrap().split(' ').next().unwrap();
        m.parse().unwrap_or_else(|_| panic!("{row}"))
    };
    let (raw, refined) = (miss("0"), miss("0.6"));
    assert!(refined < raw, "refined {refined} m, raw {raw} m");
}
