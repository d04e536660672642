//! Saves each planning step for inspection: `<dir>/step-NNNN-<trigger>/plan.json` (the
//! instruction, every stage call's query and answer, the commands sent and the resulting
//! state) plus the backend's exchanges (`NN-<stage>.txt` with prompt and answer, and the
//! images it showed).
//!
//! The directory holds at most `max_bytes` (the node's `max_dump_bytes`): answers come from
//! a server and prompts grow with them, so a run's dumps are bounded like its inputs. The
//! first step that would not fit is not written; a `dumps-stopped.txt` says so and why.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use crate::pipeline::StepOutcome;

/// Default bound on a run's planning dumps, bytes (an offline run writes tens of kB, a VLM
/// run with its images a few MB).
pub const MAX_DUMP_BYTES: u64 = 50_000_000;
/// The note left in the directory when dumps stop.
pub const STOPPED_NOTE: &str = "dumps-stopped.txt";

/// Writes planning steps under one directory.
#[derive(Debug)]
pub struct StepWriter {
    dir: PathBuf,
    steps: usize,
    used: u64,
    max_bytes: u64,
    stopped: bool,
}

/// A file name made of safe characters only.
fn safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl StepWriter {
    /// A writer into `dir` (created if missing) holding at most [`MAX_DUMP_BYTES`].
    pub fn new(dir: &Path) -> anyhow::Result<Self> {
        Self::with_limit(dir, MAX_DUMP_BYTES)
    }

    /// A writer into `dir` holding at most `max_bytes` in all. What `dir` holds already (a
    /// restarted compiler's earlier steps) counts, and numbering goes on after it.
    pub fn with_limit(dir: &Path, max_bytes: u64) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("output_dir {}", dir.display()))?;
        let (steps, used) = existing(dir);
        Ok(StepWriter {
            dir: dir.to_path_buf(),
            steps,
            used,
            max_bytes,
            stopped: dir.join(STOPPED_NOTE).exists(),
        })
    }

    /// Saves one step; returns its directory, or `None` once the dumps reached their limit.
    pub fn write(
        &mut self,
        instruction: &str,
        out: &StepOutcome,
    ) -> anyhow::Result<Option<PathBuf>> {
        if self.stopped {
            return Ok(None);
        }
        let files = step_files(instruction, out)?;
        let size: u64 = files.iter().map(|(_, bytes)| bytes.len() as u64).sum();
        if self.used + size > self.max_bytes {
            self.stop(size)?;
            return Ok(None);
        }
        self.steps += 1;
        let trigger = serde_json::to_value(&out.trigger)?
            .as_str()
            .unwrap_or("step")
            .to_string();
        let dir = self.dir.join(format!("step-{:04}-{trigger}", self.steps));
        std::fs::create_dir_all(&dir).with_context(|| format!("{}", dir.display()))?;
        for (name, bytes) in &files {
            let path = dir.join(name);
            std::fs::write(&path, bytes).with_context(|| format!("{}", path.display()))?;
        }
        self.used += size;
        Ok(Some(dir))
    }

    /// Stops saving: leaves the note and warns, once.
    fn stop(&mut self, size: u64) -> anyhow::Result<()> {
        self.stopped = true;
        let why = format!(
            "planning steps are no longer saved: step {} ({size} bytes) would take the dumps \
             past max_dump_bytes = {} bytes ({} bytes written)\n",
            self.steps + 1,
            self.max_bytes,
            self.used
        );
        tracing::warn!("{}", why.trim_end());
        let path = self.dir.join(STOPPED_NOTE);
        std::fs::write(&path, why).with_context(|| format!("{}", path.display()))
    }
}

/// The files of one step, named, with their contents.
fn step_files(instruction: &str, out: &StepOutcome) -> anyhow::Result<Vec<(String, Vec<u8>)>> {
    let plan = serde_json::json!({
        "instruction": instruction,
        "trigger": out.trigger,
        "state": out.state,
        "stages": out.log,
        "commands": out.commands,
    });
    let mut files = vec![("plan.json".to_string(), serde_json::to_vec_pretty(&plan)?)];
    for (i, x) in out.exchanges.iter().enumerate() {
        let stem = format!("{:02}-{}", i + 1, x.stage);
        let text = format!("PROMPT\n{}\n\nANSWER\n{}\n", x.prompt, x.answer);
        files.push((format!("{stem}.txt"), text.into_bytes()));
        for image in &x.images {
            files.push((format!("{stem}-{}", safe(&image.name)), image.png.clone()));
        }
    }
    Ok(files)
}

/// The step directories `dir` holds and the bytes of their files.
fn existing(dir: &Path) -> (usize, u64) {
    let entries = std::fs::read_dir(dir).into_iter().flatten().flatten();
    let steps: Vec<PathBuf> = entries
        .map(|e| e.path())
        .filter(|p| {
            p.is_dir()
                && p.file_name()
                    .and_then(|n| n.to_str())
                    .is_some_and(|n| n.starts_with("step-"))
        })
        .collect();
    let bytes = steps
        .iter()
        .flat_map(|d| std::fs::read_dir(d).into_iter().flatten().flatten())
        .filter_map(|e| e.metadata().ok())
        .map(|m| m.len())
        .sum();
    (steps.len(), bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::{Exchange, Stage};
    use crate::pipeline::{CompilerState, Trigger};

    fn step(answer_bytes: usize) -> StepOutcome {
        StepOutcome {
            trigger: Trigger::Instruction,
            commands: Vec::new(),
            state: CompilerState::Running,
            log: Vec::new(),
            exchanges: vec![Exchange {
                stage: Stage::Refine,
                prompt: "Refine: sit".into(),
                answer: "x".repeat(answer_bytes),
                images: Vec::new(),
            }],
        }
    }

    fn bytes_under(dir: &Path) -> u64 {
        let (_, bytes) = existing(dir);
        bytes
    }

    #[test]
    fn regression_planner_dumps_stop_at_max_dump_bytes() {
        let dir = std::env::temp_dir().join(format!("bibo-dump-limit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut w = StepWriter::with_limit(&dir, 10_000).unwrap();
        let mut written = 0;
        for _ in 0..20 {
            if w.write("sit", &step(2_000)).unwrap().is_some() {
                written += 1;
            }
        }
        assert!((2..20).contains(&written), "{written} steps written");
        assert!(bytes_under(&dir) <= 10_000, "{} bytes", bytes_under(&dir));
        let note = std::fs::read_to_string(dir.join(STOPPED_NOTE)).unwrap();
        assert!(note.contains("max_dump_bytes = 10000 bytes"), "{note}");
        // A restarted compiler keeps to the same budget and numbering.
        let mut again = StepWriter::with_limit(&dir, 10_000).unwrap();
        assert_eq!(again.write("sit", &step(10)).unwrap(), None);
        let _ = std::fs::remove_dir_all(&dir);
        let mut fresh = StepWriter::with_limit(&dir, 10_000).unwrap();
        let first = fresh.write("sit", &step(10)).unwrap().unwrap();
        let mut restarted = StepWriter::with_limit(&dir, 10_000).unwrap();
        let second = restarted.write("sit", &step(10)).unwrap().unwrap();
        assert_ne!(first, second, "numbering goes on after a restart");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
