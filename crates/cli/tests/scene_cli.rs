//! `bibo scene gen/stats/check` as a user runs them, including broken scene and task files.

mod common;

use common::{run, text};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

fn bibo_scene(args: &[&str]) -> std::process::Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_bibo"));
    c.arg("scene").args(args);
    run(c, Duration::from_secs(60))
}

/// A fresh directory under the system temp dir, removed when dropped.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let dir =
            std::env::temp_dir().join(format!("bibo_scene_cli_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn generate(out: &Path, count: usize) {
    let out_arg = out.to_str().unwrap();
    let r = bibo_scene(&[
        "gen",
        "--count",
        &count.to_string(),
        "--seed",
        "5",
        "--out",
        out_arg,
    ]);
    assert!(r.status.success(), "{}", text(&r));
}

fn scene_dirs(out: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("scene.json").is_file())
        .collect();
    dirs.sort();
    dirs
}

#[test]
fn gen_then_stats_and_check_describe_the_generated_scenes() {
    let tmp = TempDir::new("gen");
    generate(&tmp.0, 2);
    let dirs = scene_dirs(&tmp.0);
    assert_eq!(dirs.len(), 2);

    let stats = bibo_scene(&["stats", tmp.0.to_str().unwrap()]);
    assert!(stats.status.success(), "{}", text(&stats));
    let out = String::from_utf8_lossy(&stats.stdout);
    assert!(
        out.contains("scenes: 2 (1 living rooms, 1 bedrooms)"),
        "{out}"
    );

    let check = bibo_scene(&["check", tmp.0.to_str().unwrap()]);
    assert!(check.status.success(), "{}", text(&check));
    let out = String::from_utf8_lossy(&check.stdout);
    assert!(out.contains("2 of 2 scene(s) passed"), "{out}");

    // A single scene directory is checked on its own.
    let one = bibo_scene(&["check", dirs[0].to_str().unwrap()]);
    assert!(one.status.success(), "{}", text(&one));
    assert!(String::from_utf8_lossy(&one.stdout).contains("1 of 1"));
}

/// Runs `bibo scene check` and returns its error lines, asserting a clean non-zero exit.
fn check_fails(dir: &Path) -> Vec<String> {
    let r = bibo_scene(&["check", dir.to_str().unwrap()]);
    let all = text(&r);
    assert_eq!(r.status.code(), Some(1), "{all}");
    assert!(!all.contains("panicked"), "{all}");
    String::from_utf8_lossy(&r.stderr)
        .lines()
        .filter(|l| l.contains("error"))
        .map(str::to_string)
        .collect()
}

#[test]
fn broken_scene_and_task_files_give_one_error_line_naming_the_file() {
    let tmp = TempDir::new("broken");
    generate(&tmp.0, 2);
    let dirs = scene_dirs(&tmp.0);

    // Malformed JSON in the first scene's scene.json.
    std::fs::write(dirs[0].join("scene.json"), "{ \"version\": 1, ").unwrap();
    let errors = check_fails(&tmp.0);
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(
        errors[0].contains(&dirs[0].join("scene.json").display().to_string()),
        "{errors:?}"
    );

    // The second scene's tasks name an object that is not in it.
    let tasks = dirs[1].join("tasks.json");
    let text_before = std::fs::read_to_string(&tasks).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text_before).unwrap();
    let object = value["tasks"][0]["mission"][0][0]["object"]
        .as_str()
        .unwrap()
        .to_string();
    std::fs::write(
        &tasks,
        text_before.replace(&format!("\"{object}\""), "\"unicorn[0]\""),
    )
    .unwrap();
    let errors = check_fails(&dirs[1]);
    assert_eq!(errors.len(), 1, "{errors:?}");
    assert!(errors[0].contains("tasks.json"), "{errors:?}");

    // Stats stop at the broken scene file with its name too.
    let stats = bibo_scene(&["stats", tmp.0.to_str().unwrap()]);
    assert_eq!(stats.status.code(), Some(1), "{}", text(&stats));
    assert!(text(&stats).contains("scene.json"), "{}", text(&stats));
}

#[test]
fn a_directory_without_scenes_is_an_error_not_an_empty_success() {
    let tmp = TempDir::new("empty");
    for cmd in ["check", "stats"] {
        let r = bibo_scene(&[cmd, tmp.0.to_str().unwrap()]);
        assert_eq!(r.status.code(), Some(1), "{cmd}: {}", text(&r));
        assert!(text(&r).contains("scene"), "{cmd}: {}", text(&r));
    }
}
