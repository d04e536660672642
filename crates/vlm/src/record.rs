//! Saves what each planning step asked and got: one transcript per request (prompt text,
//! answer or failure) and its images as PNG files, under `<run dir>/step_<n>/`.

use crate::chat::Conversation;
use crate::secret::{scrub, ApiKey};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// Writes one planning step's requests into its own folder; safe to share across the
/// threads of a vote. Text is scrubbed of the API key before it is written.
#[derive(Debug)]
pub struct StepRecorder {
    dir: PathBuf,
    next: AtomicU32,
    key: Option<ApiKey>,
}

impl StepRecorder {
    /// Creates `<run_dir>/step_<step>/` (zero-padded) for the step's files.
    pub fn create(run_dir: &Path, step: u32, key: Option<ApiKey>) -> std::io::Result<Self> {
        let dir = run_dir.join(format!("step_{step:03}"));
        std::fs::create_dir_all(&dir)?;
        Ok(Self { dir, next: AtomicU32::new(1), key })
    }

    /// The step's folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Saves one request as `<seq>_<label>.txt` (transcript, then the answer or the error) and
    /// its images as `<seq>_<label>_<image name>.png`; returns the transcript's path.
    pub fn save(&self, label: &str, conversation: &Conversation, answer: Result<&str, &str>) -> std::io::Result<PathBuf> {
        let seq = self.next.fetch_add(1, Ordering::Relaxed);
        let stem = format!("{seq:02}_{}", file_safe(label));
        let file_of = |name: &str| format!("{stem}_{}.png", file_safe(name));
        for message in &conversation.messages {
            for image in message.images() {
                std::fs::write(self.dir.join(file_of(&image.name)), &image.bytes)?;
            }
        }
        let mut text = conversation.transcript(|i| file_of(&i.name));
        match answer {
            Ok(a) => text.push_str(&format!("### answer\n{a}\n")),
            Err(e) => text.push_str(&format!("### failed\n{e}\n")),
        }
        let path = self.dir.join(format!("{stem}.txt"));
        std::fs::write(&path, scrub(self.key.as_ref(), &text))?;
        Ok(path)
    }
}

/// `name` with anything but letters, digits, `-` and `_` replaced by `_`.
fn file_safe(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}
