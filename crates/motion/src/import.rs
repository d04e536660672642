//! `bibo motion import`: a folder of BVH files (CMU, Mixamo and Biovision rigs, see
//! [`crate::bvh`]) into the HumanML3D directory format, so that real motion capture can be
//! trained on beside the procedural corpus. Each clip is retargeted to the 22 joints at
//! 20 fps, encoded as the procedural corpus is (HumanML3D's own processing), and given its
//! captions from a sidecar `<name>.txt` (one caption per line) or from the command line.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::bvh::{load_bvh, BvhError, BvhOptions};
use crate::codec::{encode, recover_from_ric, CodecError, CodecMode};
use crate::controls::control_labels;
use crate::corpus::captions::tokens;
use crate::humanml3d::{Caption, DatasetError, DatasetWriter, Split};
use crate::normalization::{Moments, NormalizationError};
use crate::MeanStd;

/// What to import and how.
#[derive(Debug, Clone)]
pub struct ImportOptions {
    /// The folder searched (recursively) for `*.bvh` files.
    pub input: PathBuf,
    /// Captions for clips without a sidecar `<name>.txt`.
    pub captions: Vec<String>,
    /// How the files are read (unit, up axis).
    pub bvh: BvhOptions,
}

/// What an import wrote.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct ImportReport {
    /// Clips written.
    pub clips: usize,
    /// Feature rows written (20 per second).
    pub frames: usize,
    /// Clips per recognised rig.
    pub rigs: BTreeMap<String, usize>,
    /// Clips per split: train, val, test.
    pub splits: [usize; 3],
    /// Each clip's id and source file, in id order.
    pub sources: BTreeMap<String, PathBuf>,
}

/// Why an import failed; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// Listing the folder failed.
    #[error("{path}: {source}")]
    Io {
        /// The folder or file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The folder holds no BVH file.
    #[error("{0}: no .bvh file in it or below it")]
    Empty(PathBuf),
    /// A file could not be read or retargeted.
    #[error(transparent)]
    Bvh(#[from] BvhError),
    /// A clip has no caption.
    #[error("{path}: no caption (write one per line into {sidecar}, or pass --caption)")]
    NoCaption {
        /// The BVH file.
        path: PathBuf,
        /// The sidecar it could have.
        sidecar: PathBuf,
    },
    /// A retargeted clip could not be encoded (e.g. shorter than two frames at 20 fps).
    #[error("{path}: {source}")]
    Codec {
        /// The BVH file.
        path: PathBuf,
        /// The codec's complaint.
        source: CodecError,
    },
    /// Two files map to one clip id (e.g. `a/b.bvh` and `a_b.bvh`).
    #[error("{path}: its clip id {id} is taken by {other}")]
    DuplicateId {
        /// The second file.
        path: PathBuf,
        /// The id.
        id: String,
        /// The first file.
        other: PathBuf,
    },
    /// Writing the dataset failed.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// The statistics are degenerate.
    #[error(transparent)]
    Stats(#[from] NormalizationError),
}

/// Every `*.bvh` under `dir`, sorted, so that ids and splits do not depend on the order
/// the file system lists them in.
fn bvh_files(dir: &Path) -> Result<Vec<PathBuf>, ImportError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| ImportError::Io { path, source }
    };
    let mut found = Vec::new();
    let mut pending = vec![dir.to_path_buf()];
    while let Some(d) = pending.pop() {
        for entry in std::fs::read_dir(&d).map_err(io(&d))? {
            let path = entry.map_err(io(&d))?.path();
            if path.is_dir() {
                pending.push(path);
            } else if path
                .extension()
                .is_some_and(|e| e.eq_ignore_ascii_case("bvh"))
            {
                found.push(path);
            }
        }
    }
    found.sort();
    Ok(found)
}

/// A clip's id: its path below the folder, without the extension, `/` as `_`.
fn clip_id(dir: &Path, path: &Path) -> String {
    let relative = path.strip_prefix(dir).unwrap_or(path).with_extension("");
    relative
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("_")
}

/// The split of a clip, from its id (FNV-1a), so adding files moves no other clip:
/// 80 % train, 10 % val, 10 % test.
fn split_of(id: &str) -> Split {
    let hash = id.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    match hash % 10 {
        0 => Split::Val,
        1 => Split::Test,
        _ => Split::Train,
    }
}

/// The captions of `path`: its sidecar's non-empty lines, else `fallback`.
fn captions_of(path: &Path, fallback: &[String]) -> Result<Vec<String>, ImportError> {
    let sidecar = path.with_extension("txt");
    let lines: Vec<String> = match std::fs::read_to_string(&sidecar) {
        Ok(text) => text
            .lines()
            .map(str::trim)
            .filter(|l| !l.is_empty())
            .map(String::from)
            .collect(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => fallback.to_vec(),
        Err(source) => {
            return Err(ImportError::Io {
                path: sidecar,
                source,
            })
        }
    };
    if lines.is_empty() {
        return Err(ImportError::NoCaption {
            path: path.to_path_buf(),
            sidecar,
        });
    }
    Ok(lines)
}

/// Imports every BVH file under `opts.input` into `out` (created): the HumanML3D
/// directories, split files and `Mean.npy`/`Std.npy` over the train split (all clips when
/// none falls in it). The first bad file stops the import with an error naming it.
pub fn import_bvh(opts: &ImportOptions, out: &Path) -> Result<ImportReport, ImportError> {
    let files = bvh_files(&opts.input)?;
    if files.is_empty() {
        return Err(ImportError::Empty(opts.input.clone()));
    }
    let writer = DatasetWriter::create(out)?;
    let mut report = ImportReport {
        clips: 0,
        frames: 0,
        rigs: BTreeMap::new(),
        splits: [0; 3],
        sources: BTreeMap::new(),
    };
    let mut ids: [Vec<String>; 3] = Default::default();
    let (mut train, mut all) = (Moments::default(), Moments::default());
    for path in &files {
        let captions = captions_of(path, &opts.captions)?;
        let clip = load_bvh(path, &opts.bvh)?;
        let encoded =
            encode(&clip.frames, CodecMode::DatasetExact).map_err(|source| ImportError::Codec {
                path: path.clone(),
                source,
            })?;
        // As HumanML3D does (and the procedural corpus): the joints recovered from the
        // features; the control labels at the last frame.
        let joints = recover_from_ric(&encoded.features);
        let controls = control_labels(&joints, &[]);
        let captions: Vec<Caption> = captions
            .into_iter()
            .map(|text| Caption {
                tokens: tokens(&text),
                text,
                start_s: 0.0,
                end_s: 0.0,
            })
            .collect();
        let id = clip_id(&opts.input, path);
        if let Some(other) = report.sources.get(&id) {
            return Err(ImportError::DuplicateId {
                path: path.clone(),
                id,
                other: other.clone(),
            });
        }
        writer.write_motion(
            &id,
            &joints,
            &encoded.features,
            &captions,
            controls.as_ref(),
        )?;
        let split = split_of(&id);
        let s = match split {
            Split::Train => 0,
            Split::Val => 1,
            Split::Test => 2,
        };
        report.splits[s] += 1;
        report.clips += 1;
        report.frames += encoded.features.rows();
        *report.rigs.entry(clip.rig.to_string()).or_default() += 1;
        if split == Split::Train {
            train.add(&encoded.features);
        }
        all.add(&encoded.features);
        report.sources.insert(id.clone(), path.clone());
        ids[s].push(id);
    }
    writer.write_split(Split::Train, &ids[0])?;
    writer.write_split(Split::Val, &ids[1])?;
    writer.write_split(Split::Test, &ids[2])?;
    let moments = if train.rows() > 0 { &train } else { &all };
    writer.write_stats(&MeanStd::from_moments(moments)?)?;
    Ok(report)
}
