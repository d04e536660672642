//! Saves each planning step for inspection: `<dir>/step-NNNN-<trigger>/plan.json` (the
//! instruction, every stage call's query and answer, the commands sent and the resulting
//! state) plus the backend's exchanges (`NN-<stage>.txt` with prompt and answer, and the
//! images it showed).

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use crate::pipeline::StepOutcome;

/// Writes planning steps under one directory.
#[derive(Debug)]
pub struct StepWriter {
    dir: PathBuf,
    steps: usize,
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
    /// A writer into `dir` (created if missing).
    pub fn new(dir: &Path) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir).with_context(|| format!("output_dir {}", dir.display()))?;
        Ok(StepWriter {
            dir: dir.to_path_buf(),
            steps: 0,
        })
    }

    /// Saves one step; returns its directory.
    pub fn write(&mut self, instruction: &str, out: &StepOutcome) -> anyhow::Result<PathBuf> {
        self.steps += 1;
        let trigger = serde_json::to_value(&out.trigger)?
            .as_str()
            .unwrap_or("step")
            .to_string();
        let dir = self.dir.join(format!("step-{:04}-{trigger}", self.steps));
        std::fs::create_dir_all(&dir).with_context(|| format!("{}", dir.display()))?;
        let plan = serde_json::json!({
            "instruction": instruction,
            "trigger": out.trigger,
            "state": out.state,
            "stages": out.log,
            "commands": out.commands,
        });
        let path = dir.join("plan.json");
        std::fs::write(&path, serde_json::to_vec_pretty(&plan)?)
            .with_context(|| format!("{}", path.display()))?;
        for (i, x) in out.exchanges.iter().enumerate() {
            let stem = format!("{:02}-{}", i + 1, x.stage);
            let text = format!("PROMPT\n{}\n\nANSWER\n{}\n", x.prompt, x.answer);
            std::fs::write(dir.join(format!("{stem}.txt")), text)?;
            for image in &x.images {
                std::fs::write(
                    dir.join(format!("{stem}-{}", safe(&image.name))),
                    &image.png,
                )?;
            }
        }
        Ok(dir)
    }
}
