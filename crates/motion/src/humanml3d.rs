//! Reader for a HumanML3D directory (`new_joints/`, `new_joint_vecs/`, `texts/`,
//! `train.txt`/`val.txt`/`test.txt`, `Mean.npy`, `Std.npy`, and, for bibo's own corpus,
//! `controls/<id>.json`).
//!
//! Clips are cut as HumanML3D's text-to-motion loader does: a caption whose start and end
//! are both 0 describes the whole motion (all such captions share one clip); any other
//! caption describes frames `[⌊start·20⌋, ⌊end·20⌋)`. Clips outside
//! [`MIN_CLIP_FRAMES`]`..=`[`MAX_CLIP_FRAMES`] are dropped.

use std::fs;
use std::path::{Path, PathBuf};

use bibo_core::skeleton::NUM_JOINTS;

use crate::controls::{control_labels, ControlLabels};
use crate::features::{Features, Pose, FEATURE_DIM, FPS};
use crate::normalization::{MeanStd, NormalizationError};
use crate::npy::{read_floats, NpyError};

/// Shortest clip kept (frames, 2 s at 20 fps).
pub const MIN_CLIP_FRAMES: usize = 40;
/// Longest clip kept (frames, 10 s at 20 fps).
pub const MAX_CLIP_FRAMES: usize = 200;

/// Why a HumanML3D directory could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DatasetError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// An array file is unreadable or has the wrong shape.
    #[error(transparent)]
    Npy(#[from] NpyError),
    /// `Mean.npy`/`Std.npy` are unusable.
    #[error(transparent)]
    Stats(#[from] NormalizationError),
    /// A caption line is not `caption#tokens#start#end`.
    #[error("{path}:{line}: {reason}")]
    Caption {
        /// The text file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// `new_joints` and `new_joint_vecs` disagree on a clip's length.
    #[error("{id}: new_joints has {joints} frames but new_joint_vecs has {features} rows")]
    LengthMismatch {
        /// Motion id.
        id: String,
        /// Frames in `new_joints/<id>.npy`.
        joints: usize,
        /// Rows in `new_joint_vecs/<id>.npy`.
        features: usize,
    },
    /// A controls JSON file is malformed.
    #[error("{path}: {source}")]
    Controls {
        /// The JSON file.
        path: PathBuf,
        /// The parse error.
        source: serde_json::Error,
    },
}

/// One of the dataset's splits.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// `train.txt`.
    Train,
    /// `val.txt`.
    Val,
    /// `test.txt`.
    Test,
}

impl Split {
    /// The split's file name.
    pub fn file_name(self) -> &'static str {
        match self {
            Split::Train => "train.txt",
            Split::Val => "val.txt",
            Split::Test => "test.txt",
        }
    }
}

/// One annotated caption of a motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Caption {
    /// The sentence.
    pub text: String,
    /// The `word/POS` tokens.
    pub tokens: Vec<String>,
    /// Start of the described span (seconds); 0 with `end_s` 0 means the whole motion.
    pub start_s: f32,
    /// End of the described span (seconds).
    pub end_s: f32,
}

impl Caption {
    /// Whether the caption describes the whole motion.
    pub fn is_whole(&self) -> bool {
        self.start_s == 0.0 && self.end_s == 0.0
    }
}

/// A training clip: a span of one motion and the captions that describe it.
#[derive(Debug, Clone)]
pub struct Clip {
    /// Motion id (the file stem), with `#start#end` appended for a sub-span.
    pub id: String,
    /// The captions of this span.
    pub captions: Vec<Caption>,
    /// Joint positions of the span.
    pub joints: Vec<Pose>,
    /// Feature rows of the span.
    pub features: Features,
    /// Control labels: from `controls/<id>.json` for whole clips where present, otherwise
    /// computed from the span's joints (last frame only).
    pub controls: ControlLabels,
}

/// An opened HumanML3D-format directory.
#[derive(Debug, Clone)]
pub struct HumanMl3d {
    root: PathBuf,
    stats: MeanStd,
}

impl HumanMl3d {
    /// Opens the directory and reads its `Mean.npy` and `Std.npy`.
    pub fn open(root: &Path) -> Result<HumanMl3d, DatasetError> {
        let stats = MeanStd::read(&root.join("Mean.npy"), &root.join("Std.npy"))?;
        Ok(HumanMl3d {
            root: root.to_path_buf(),
            stats,
        })
    }

    /// The dataset's normalisation statistics.
    pub fn stats(&self) -> &MeanStd {
        &self.stats
    }

    /// The motion ids listed in a split file.
    pub fn split_ids(&self, split: Split) -> Result<Vec<String>, DatasetError> {
        let path = self.root.join(split.file_name());
        Ok(read_text(&path)?
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(str::to_string)
            .collect())
    }

    /// Joint positions `new_joints/<id>.npy` (T × 22 × 3).
    pub fn read_joints(&self, id: &str) -> Result<Vec<Pose>, DatasetError> {
        let path = self.root.join("new_joints").join(format!("{id}.npy"));
        let arr = read_floats(&path)?;
        if arr.shape.len() != 3 || arr.shape[1] != NUM_JOINTS as u64 || arr.shape[2] != 3 {
            return Err(NpyError::Shape {
                path,
                expected: format!("(T, {NUM_JOINTS}, 3)"),
                found: arr.shape,
            }
            .into());
        }
        Ok(arr
            .data
            .chunks_exact(NUM_JOINTS * 3)
            .map(|frame| {
                let mut pose = [[0.0; 3]; NUM_JOINTS];
                for (j, xyz) in frame.chunks_exact(3).enumerate() {
                    pose[j] = [xyz[0], xyz[1], xyz[2]];
                }
                pose
            })
            .collect())
    }

    /// Feature rows `new_joint_vecs/<id>.npy` (T × 263).
    pub fn read_features(&self, id: &str) -> Result<Features, DatasetError> {
        let path = self.root.join("new_joint_vecs").join(format!("{id}.npy"));
        let arr = read_floats(&path)?;
        arr.expect_rows_of(FEATURE_DIM as u64, &path)?;
        Ok(Features::from_flat(arr.data).expect("checked to be FEATURE_DIM wide"))
    }

    /// The captions `texts/<id>.txt`.
    pub fn read_captions(&self, id: &str) -> Result<Vec<Caption>, DatasetError> {
        let path = self.root.join("texts").join(format!("{id}.txt"));
        parse_captions(&read_text(&path)?, &path)
    }

    /// The stored control labels `controls/<id>.json`, if the file exists.
    pub fn read_controls(&self, id: &str) -> Result<Option<ControlLabels>, DatasetError> {
        let path = self.root.join("controls").join(format!("{id}.json"));
        if !path.exists() {
            return Ok(None);
        }
        let text = read_text(&path)?;
        serde_json::from_str(&text)
            .map(Some)
            .map_err(|source| DatasetError::Controls { path, source })
    }

    /// The clips of one motion, cut by its captions' spans.
    pub fn clips(&self, id: &str) -> Result<Vec<Clip>, DatasetError> {
        let joints = self.read_joints(id)?;
        let features = self.read_features(id)?;
        if joints.len() != features.rows() {
            return Err(DatasetError::LengthMismatch {
                id: id.to_string(),
                joints: joints.len(),
                features: features.rows(),
            });
        }
        let captions = self.read_captions(id)?;
        let keep = |n: usize| (MIN_CLIP_FRAMES..=MAX_CLIP_FRAMES).contains(&n);
        let mut clips = Vec::new();
        let whole: Vec<Caption> = captions.iter().filter(|c| c.is_whole()).cloned().collect();
        if !whole.is_empty() && keep(joints.len()) {
            let controls = match self.read_controls(id)? {
                Some(c) => c,
                None => control_labels(&joints, &[]).expect("clip is not empty"),
            };
            clips.push(Clip {
                id: id.to_string(),
                captions: whole,
                joints: joints.clone(),
                features: features.clone(),
                controls,
            });
        }
        for caption in captions.iter().filter(|c| !c.is_whole()) {
            let start = ((caption.start_s * FPS) as usize).min(joints.len());
            let end = ((caption.end_s * FPS) as usize).min(joints.len());
            if end <= start || !keep(end - start) {
                continue;
            }
            let span = joints[start..end].to_vec();
            clips.push(Clip {
                id: format!("{id}#{}#{}", caption.start_s, caption.end_s),
                captions: vec![caption.clone()],
                controls: control_labels(&span, &[]).expect("span is not empty"),
                joints: span,
                features: features.slice(start..end),
            });
        }
        Ok(clips)
    }

    /// All clips of a split, in split-file order.
    pub fn load_split(&self, split: Split) -> Result<Vec<Clip>, DatasetError> {
        let mut out = Vec::new();
        for id in self.split_ids(split)? {
            out.extend(self.clips(&id)?);
        }
        Ok(out)
    }
}

fn read_text(path: &Path) -> Result<String, DatasetError> {
    fs::read_to_string(path).map_err(|source| DatasetError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses `caption#tokens#start#end` lines (blank lines skipped; a NaN time reads as 0, as
/// HumanML3D's loader treats it).
pub fn parse_captions(text: &str, path: &Path) -> Result<Vec<Caption>, DatasetError> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let err = |reason: String| DatasetError::Caption {
            path: path.to_path_buf(),
            line: i + 1,
            reason,
        };
        let parts: Vec<&str> = line.split('#').collect();
        if parts.len() != 4 {
            return Err(err(format!(
                "expected 4 '#'-separated fields (caption#tokens#start#end), found {}",
                parts.len()
            )));
        }
        let time = |s: &str, name: &str| -> Result<f32, DatasetError> {
            let v: f32 = s
                .trim()
                .parse()
                .map_err(|_| err(format!("{name} time {s:?} is not a number")))?;
            Ok(if v.is_nan() { 0.0 } else { v })
        };
        let start_s = time(parts[2], "start")?;
        let end_s = time(parts[3], "end")?;
        if start_s < 0.0 || end_s < 0.0 {
            return Err(err("negative time".into()));
        }
        out.push(Caption {
            text: parts[0].trim().to_string(),
            tokens: parts[1].split_whitespace().map(str::to_string).collect(),
            start_s,
            end_s,
        });
    }
    Ok(out)
}

/// Writes motions in the HumanML3D directory format (what [`HumanMl3d`] reads).
#[derive(Debug, Clone)]
pub struct DatasetWriter {
    root: PathBuf,
}

impl DatasetWriter {
    /// Creates `root` and its `new_joints/`, `new_joint_vecs/`, `texts/`, `controls/`.
    pub fn create(root: &Path) -> Result<DatasetWriter, DatasetError> {
        for sub in ["new_joints", "new_joint_vecs", "texts", "controls"] {
            let dir = root.join(sub);
            fs::create_dir_all(&dir).map_err(|source| DatasetError::Io { path: dir, source })?;
        }
        Ok(DatasetWriter {
            root: root.to_path_buf(),
        })
    }

    /// Writes one motion's joints, features, captions and (optionally) control labels.
    pub fn write_motion(
        &self,
        id: &str,
        joints: &[Pose],
        features: &Features,
        captions: &[Caption],
        controls: Option<&ControlLabels>,
    ) -> Result<(), DatasetError> {
        let flat: Vec<f32> = joints.iter().flatten().flatten().copied().collect();
        crate::npy::write_f32(
            &self.root.join("new_joints").join(format!("{id}.npy")),
            &[joints.len() as u64, NUM_JOINTS as u64, 3],
            &flat,
        )?;
        crate::npy::write_f32(
            &self.root.join("new_joint_vecs").join(format!("{id}.npy")),
            &[features.rows() as u64, FEATURE_DIM as u64],
            features.as_flat(),
        )?;
        let text: String = captions
            .iter()
            .map(|c| {
                format!(
                    "{}#{}#{}#{}\n",
                    c.text,
                    c.tokens.join(" "),
                    c.start_s,
                    c.end_s
                )
            })
            .collect();
        write_text(&self.root.join("texts").join(format!("{id}.txt")), &text)?;
        if let Some(controls) = controls {
            let json = serde_json::to_string_pretty(controls).expect("labels serialise");
            write_text(
                &self.root.join("controls").join(format!("{id}.json")),
                &json,
            )?;
        }
        Ok(())
    }

    /// Writes a split file listing `ids`, one per line.
    pub fn write_split(&self, split: Split, ids: &[String]) -> Result<(), DatasetError> {
        let text: String = ids.iter().map(|id| format!("{id}\n")).collect();
        write_text(&self.root.join(split.file_name()), &text)
    }

    /// Writes `Mean.npy` and `Std.npy`.
    pub fn write_stats(&self, stats: &MeanStd) -> Result<(), DatasetError> {
        Ok(stats.write(&self.root.join("Mean.npy"), &self.root.join("Std.npy"))?)
    }
}

fn write_text(path: &Path, text: &str) -> Result<(), DatasetError> {
    fs::write(path, text).map_err(|source| DatasetError::Io {
        path: path.to_path_buf(),
        source,
    })
}
