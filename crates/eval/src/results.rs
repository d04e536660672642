//! What an episode ended as, read off `bibo run`'s `summary.json`, and the JSON-lines store
//! that keeps one line per finished episode (what resuming skips).

use crate::episodes::EpisodeSpec;
use crate::forces::ForceFigures;
use crate::physics::Plausibility;
use anyhow::Context as _;
use bibo_tasks::{InteractionType, TaskKind};
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// Why an episode failed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// The humanoid fell (an action failed with the state machine's fall reason).
    Fell,
    /// The time or frame budget ran out first.
    TimedOut,
    /// Every action finished but the task's success criteria were not met.
    WrongTarget,
    /// The planner refused or could not plan the task.
    PlannerFailure,
    /// An action failed for another reason (e.g. no path).
    ActionFailed,
    /// The run itself failed: bad setup, a node that kept dying, no summary written.
    RunError,
}

impl Failure {
    /// Every failure, in report order.
    pub const ALL: [Failure; 6] = [
        Failure::Fell,
        Failure::TimedOut,
        Failure::WrongTarget,
        Failure::PlannerFailure,
        Failure::ActionFailed,
        Failure::RunError,
    ];

    /// The name used in results and reports.
    pub fn name(self) -> &'static str {
        match self {
            Failure::Fell => "fell",
            Failure::TimedOut => "timed out",
            Failure::WrongTarget => "wrong target",
            Failure::PlannerFailure => "planner failure",
            Failure::ActionFailed => "action failed",
            Failure::RunError => "run error",
        }
    }
}

/// One finished episode: a line of `results.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeResult {
    /// The episode's key (`scene/task/rN`).
    pub key: String,
    /// Scene name.
    pub scene: String,
    /// Task id.
    pub task: String,
    /// Task difficulty.
    pub kind: TaskKind,
    /// For single tasks: the interaction type.
    pub interaction: Option<InteractionType>,
    /// Repeat index.
    pub repeat: u32,
    /// Start-pose seed.
    pub seed: u64,
    /// Floor area of the room, m².
    pub floor_area: f32,
    /// Whether the task's success criteria were met.
    pub success: bool,
    /// Per mission step, whether it was completed (steps complete in order).
    pub steps: Vec<bool>,
    /// Simulator frames from the instruction to the outcome (every action ended, the run's
    /// settle window after it left out), or to the end of a run cut short.
    pub frames: u32,
    /// Why it failed; `None` on success.
    pub failure: Option<Failure>,
    /// The run's own words on how it ended.
    pub detail: String,
    /// Wall seconds of the whole run.
    pub wall_s: f64,
    /// Whether every target was reached in order (reach is implied by every interaction):
    /// `bibo run`'s live judgement, or the recorded frames' when judged from a bag.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reached: Option<bool>,
    /// Transition discontinuity of the generated motion (`/motion/raw`), m/s², when measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub discontinuity_mps2: Option<f32>,
    /// Physical plausibility of the executed motion, when measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plausibility: Option<Plausibility>,
    /// The root assist's and the furniture's forces, body weights, when measured.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub forces: Option<ForceFigures>,
}

/// An episode's result from `bibo run`'s summary (`None` when the run wrote none, with
/// `exit` saying how the process ended).
pub fn classify_run(spec: &EpisodeSpec, summary: Option<&Value>, exit: &str) -> EpisodeResult {
    let mut result = EpisodeResult {
        key: spec.key(),
        scene: spec.scene.clone(),
        task: spec.task.clone(),
        kind: spec.kind,
        interaction: spec.interaction,
        repeat: spec.repeat,
        seed: spec.seed,
        floor_area: spec.floor_area,
        success: false,
        steps: Vec::new(),
        frames: 0,
        failure: Some(Failure::RunError),
        detail: exit.to_string(),
        wall_s: 0.0,
        reached: None,
        discontinuity_mps2: None,
        plausibility: None,
        forces: None,
    };
    let Some(s) = summary else {
        return result;
    };
    let ending = s["ending"].as_str().unwrap_or("");
    let reason = s["reason"].as_str().unwrap_or("").to_string();
    let task = &s["task"];
    let total = task["total_steps"].as_u64().unwrap_or(0) as usize;
    let completed = task["completed_steps"].as_u64().unwrap_or(0) as usize;
    result.steps = (0..total).map(|i| i < completed).collect();
    result.success = task["success"].as_bool().unwrap_or(false);
    result.reached = task["reached"].as_bool();
    // Up to the outcome: the settle window after it is not part of the episode.
    result.frames = s["frames_to_outcome"]
        .as_u64()
        .or(s["episode_frames"].as_u64())
        .unwrap_or(0) as u32;
    result.wall_s = s["wall_s"].as_f64().unwrap_or(0.0);
    result.forces = serde_json::from_value(s["forces"].clone()).ok().flatten();
    let failed_reasons: Vec<&str> = s["actions"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter(|a| a["status"] == "failed")
                .map(|a| a["reason"].as_str().unwrap_or(""))
                .collect()
        })
        .unwrap_or_default();
    result.detail = match task["unmet"].as_str() {
        Some(unmet) if !result.success => format!("{ending}: {reason}; unmet: {unmet}"),
        _ => format!("{ending}: {reason}"),
    };
    result.failure = if result.success {
        None
    } else if failed_reasons
        .iter()
        .any(|r| r.contains("the humanoid fell"))
    {
        // The state machine's reason, exactly: an action also fails when its object falls
        // off its table, and the body stood.
        Some(Failure::Fell)
    } else if ending == "time_limit" {
        Some(Failure::TimedOut)
    } else if reason.starts_with("planner:") {
        Some(Failure::PlannerFailure)
    } else if !failed_reasons.is_empty() {
        Some(Failure::ActionFailed)
    } else if ending == "done" {
        Some(Failure::WrongTarget)
    } else {
        Some(Failure::RunError)
    };
    result
}

/// The JSON-lines results file: one [`EpisodeResult`] per line, appended as episodes finish.
#[derive(Debug)]
pub struct ResultStore {
    path: PathBuf,
    results: BTreeMap<String, EpisodeResult>,
}

impl ResultStore {
    /// Opens (or starts) the store at `path`, reading the episodes already finished. A torn
    /// last line (an interrupted write) is dropped, so that episode runs again; any other bad
    /// line is an error naming the file and line.
    pub fn open(path: &Path) -> anyhow::Result<ResultStore> {
        let mut results = BTreeMap::new();
        if path.exists() {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading {}", path.display()))?;
            let lines: Vec<&str> = text.lines().collect();
            for (n, line) in lines.iter().enumerate() {
                if line.trim().is_empty() {
                    continue;
                }
                match serde_json::from_str::<EpisodeResult>(line) {
                    Ok(r) => {
                        results.insert(r.key.clone(), r);
                    }
                    Err(_) if n + 1 == lines.len() && !text.ends_with('\n') => {}
                    Err(e) => anyhow::bail!("{} line {}: {e}", path.display(), n + 1),
                }
            }
            // Rewrite without the torn line so appends start on a fresh line.
            let kept: String = results
                .values()
                .map(|r| serde_json::to_string(r).map(|l| l + "\n"))
                .collect::<Result<_, _>>()?;
            std::fs::write(path, kept).with_context(|| format!("writing {}", path.display()))?;
        }
        Ok(ResultStore {
            path: path.to_path_buf(),
            results,
        })
    }

    /// Whether the episode with this key has finished.
    pub fn has(&self, key: &str) -> bool {
        self.results.contains_key(key)
    }

    /// Appends one finished episode (one line, flushed).
    pub fn append(&mut self, result: EpisodeResult) -> anyhow::Result<()> {
        let line = serde_json::to_string(&result)? + "\n";
        let mut f = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&self.path)
            .with_context(|| format!("opening {}", self.path.display()))?;
        f.write_all(line.as_bytes())
            .with_context(|| format!("writing {}", self.path.display()))?;
        self.results.insert(result.key.clone(), result);
        Ok(())
    }

    /// Every finished episode, by key.
    pub fn results(&self) -> impl Iterator<Item = &EpisodeResult> {
        self.results.values()
    }
}

/// The results of several evaluations of disjoint episodes (the shards of one), as one set.
/// An episode in two of them is an error naming both: the parts were not disjoint, and
/// keeping either would hide that.
pub fn merge<'a>(
    parts: impl IntoIterator<Item = (&'a Path, &'a ResultStore)>,
) -> anyhow::Result<BTreeMap<String, EpisodeResult>> {
    let mut merged: BTreeMap<String, (EpisodeResult, &Path)> = BTreeMap::new();
    for (from, store) in parts {
        for r in store.results() {
            if let Some((_, first)) = merged.get(&r.key) {
                anyhow::bail!(
                    "episode {} is in both {} and {}: merge the shards of one evaluation, each once",
                    r.key,
                    first.display(),
                    from.display()
                );
            }
            merged.insert(r.key.clone(), (r.clone(), from));
        }
    }
    Ok(merged.into_iter().map(|(k, (r, _))| (k, r)).collect())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use serde_json::json;

    pub(crate) fn spec(
        task: &str,
        kind: TaskKind,
        interaction: Option<InteractionType>,
    ) -> EpisodeSpec {
        EpisodeSpec {
            scene: "livingroom_0000".into(),
            scene_dir: PathBuf::from("scenes/livingroom_0000"),
            task: task.into(),
            prompt: format!("do {task}"),
            kind,
            interaction,
            repeat: 0,
            seed: 7,
            floor_area: 20.0,
        }
    }

    fn summary(ending: &str, reason: &str, actions: Value, success: bool, done: u64) -> Value {
        json!({"ending": ending, "reason": reason, "actions": actions, "episode_frames": 300,
               "wall_s": 12.5, "task": {"success": success, "completed_steps": done, "total_steps": 2}})
    }

    #[test]
    fn summaries_are_classified_by_how_the_run_ended() {
        let s = spec("sit-1", TaskKind::Simple, None);
        let ok = classify_run(
            &s,
            Some(&summary("done", "all done", json!([]), true, 2)),
            "",
        );
        assert!(ok.success && ok.failure.is_none());
        assert_eq!(ok.steps, vec![true, true]);
        assert_eq!(ok.reached, None, "a summary without a reach judgement");
        let mut reached = summary("done", "all done", json!([]), false, 1);
        reached["task"]["reached"] = json!(true);
        assert_eq!(classify_run(&s, Some(&reached), "").reached, Some(true));
        assert_eq!(ok.frames, 300);
        let mut settled = summary("done", "all done", json!([]), true, 2);
        settled["frames_to_outcome"] = json!(120);
        assert_eq!(classify_run(&s, Some(&settled), "").frames, 120);
        let fell = json!([{"status": "failed", "reason": "the humanoid fell"}]);
        let r = classify_run(
            &s,
            Some(&summary("failed", "a1: the humanoid fell", fell, false, 1)),
            "",
        );
        assert_eq!(r.failure, Some(Failure::Fell));
        assert_eq!(r.steps, vec![true, false]);
        // A touch whose object was knocked off its table failed; the humanoid did not fall.
        let dropped = json!([{"status": "failed", "reason": "its object cup1 fell: 0.22 m below where it was"}]);
        let r = classify_run(
            &s,
            Some(&summary(
                "failed",
                "a1: its object cup1 fell",
                dropped,
                false,
                1,
            )),
            "",
        );
        assert_eq!(r.failure, Some(Failure::ActionFailed));
        let r = classify_run(
            &s,
            Some(&summary("time_limit", "frame limit", json!([]), false, 0)),
            "",
        );
        assert_eq!(r.failure, Some(Failure::TimedOut));
        let r = classify_run(
            &s,
            Some(&summary(
                "failed",
                "planner: no such object",
                json!([]),
                false,
                0,
            )),
            "",
        );
        assert_eq!(r.failure, Some(Failure::PlannerFailure));
        let r = classify_run(
            &s,
            Some(&summary("done", "all done", json!([]), false, 1)),
            "",
        );
        assert_eq!(r.failure, Some(Failure::WrongTarget));
        let mut unmet = summary("done", "all done", json!([]), false, 1);
        unmet["task"]["unmet"] = json!("step 1 of 1: sit sofa1: met for 3 of 30 frames");
        let r = classify_run(&s, Some(&unmet), "");
        assert_eq!(
            r.detail,
            "done: all done; unmet: step 1 of 1: sit sofa1: met for 3 of 30 frames"
        );
        let nopath = json!([{"status": "failed", "reason": "no path"}]);
        let r = classify_run(
            &s,
            Some(&summary("failed", "a1: no path", nopath, false, 0)),
            "",
        );
        assert_eq!(r.failure, Some(Failure::ActionFailed));
        let r = classify_run(
            &s,
            None,
            "bibo run exited with status 1: --task does not fit",
        );
        assert_eq!(r.failure, Some(Failure::RunError));
        assert!(r.detail.contains("does not fit"));
    }

    #[test]
    fn the_force_figures_come_from_the_summary_and_are_none_without_them() {
        let s = spec("sit-1", TaskKind::Simple, None);
        let mut with = summary("done", "all done", json!([]), true, 1);
        with["forces"] = json!({
            "assist": {"frames": 100, "mean": 0.2, "peak": 0.9},
            "assist_up": {"frames": 100, "mean": 0.1, "peak": 0.5},
            "walking_assist": {"frames": 40, "mean": 0.25, "peak": 0.6},
            "resting_support": {"frames": 50, "mean": 1.1, "peak": 1.4},
        });
        let f = classify_run(&s, Some(&with), "").forces.unwrap();
        assert_eq!(f.walking_assist.frames, 40);
        assert_eq!(f.resting_support.mean, 1.1);
        let plain = summary("done", "all done", json!([]), true, 1);
        assert_eq!(classify_run(&s, Some(&plain), "").forces, None);
        let mut null = plain.clone();
        null["forces"] = json!(null);
        assert_eq!(classify_run(&s, Some(&null), "").forces, None);
    }

    #[test]
    fn a_reopened_store_resumes_and_drops_a_torn_last_line() {
        let dir = std::env::temp_dir().join(format!("bibo_eval_store_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("results.jsonl");
        let mut store = ResultStore::open(&path).unwrap();
        let r = classify_run(
            &spec("sit-1", TaskKind::Single, Some(InteractionType::Sit)),
            None,
            "x",
        );
        store.append(r.clone()).unwrap();
        drop(store);
        // An interrupted write of a second result.
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .unwrap();
        f.write_all(b"{\"key\":\"livingroom_0000/touch-2/r0\",\"sce")
            .unwrap();
        drop(f);
        let mut store = ResultStore::open(&path).unwrap();
        assert!(store.has(&r.key));
        assert!(!store.has("livingroom_0000/touch-2/r0"));
        let mut r2 = r.clone();
        r2.key = "livingroom_0000/touch-2/r0".into();
        store.append(r2).unwrap();
        let again = ResultStore::open(&path).unwrap();
        assert_eq!(again.results().count(), 2);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_corrupt_middle_line_is_an_error_naming_file_and_line() {
        let dir = std::env::temp_dir().join(format!("bibo_eval_corrupt_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("results.jsonl");
        std::fs::write(&path, "not json\n{}\n").unwrap();
        let err = ResultStore::open(&path).unwrap_err().to_string();
        assert!(err.contains("results.jsonl line 1"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn merging_joins_disjoint_stores_and_refuses_an_episode_in_two() {
        let dir = std::env::temp_dir().join(format!("bibo_eval_merge_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let result = |task: &str| {
            classify_run(
                &spec(task, TaskKind::Single, Some(InteractionType::Sit)),
                None,
                "x",
            )
        };
        let mut stores = Vec::new();
        for (name, tasks) in [("a", ["sit-1", "sit-3"]), ("b", ["sit-2", "sit-4"])] {
            let mut s = ResultStore::open(&dir.join(format!("{name}.jsonl"))).unwrap();
            for t in tasks {
                s.append(result(t)).unwrap();
            }
            stores.push((dir.join(name), s));
        }
        let merged = merge(stores.iter().map(|(p, s)| (p.as_path(), s))).unwrap();
        let keys: Vec<&str> = merged.keys().map(String::as_str).collect();
        assert_eq!(
            keys,
            ["sit-1", "sit-2", "sit-3", "sit-4"].map(|t| format!("livingroom_0000/{t}/r0")),
        );
        assert_eq!(merged["livingroom_0000/sit-2/r0"], result("sit-2"));
        stores[1].1.append(result("sit-3")).unwrap();
        let err = merge(stores.iter().map(|(p, s)| (p.as_path(), s)))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("livingroom_0000/sit-3/r0") && err.contains("a") && err.contains("b"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
