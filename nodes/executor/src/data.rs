//! Reader of a corpus in the HumanML3D directory layout: `new_joint_vecs/<id>.npy` (T×D
//! features), `texts/<id>.txt` (`caption#tokens#start#end` lines), `Mean.npy`, `Std.npy`,
//! and optional split lists `<split>.txt`.

use std::path::{Path, PathBuf};

use candle_core::{Device, Tensor};

use crate::{ExecutorError, Result};

/// One caption of a clip; `start`/`end` in seconds, both 0 for the whole clip.
#[derive(Debug, Clone, PartialEq)]
pub struct Caption {
    /// The sentence.
    pub text: String,
    /// Start of the described span in seconds.
    pub start: f32,
    /// End of the described span in seconds.
    pub end: f32,
}

/// One motion clip with its captions.
#[derive(Debug, Clone, PartialEq)]
pub struct Clip {
    /// The file stem, e.g. `000123`.
    pub id: String,
    /// Row-major features, `frames × feature_dim`.
    pub features: Vec<f32>,
    /// Number of frames.
    pub frames: usize,
    /// Feature dimension of each frame.
    pub feature_dim: usize,
    /// Captions from `texts/<id>.txt` (empty if the file is absent).
    pub captions: Vec<Caption>,
}

impl Clip {
    /// The features as a (1, frames, feature_dim) tensor.
    pub fn to_tensor(&self, device: &Device) -> Result<Tensor> {
        Ok(Tensor::from_slice(
            &self.features,
            (1, self.frames, self.feature_dim),
            device,
        )?)
    }
}

/// A corpus directory in the HumanML3D layout.
#[derive(Debug, Clone)]
pub struct HumanMl3dDir {
    root: PathBuf,
}

impl HumanMl3dDir {
    /// Opens `root`, which must hold `new_joint_vecs/`.
    pub fn open(root: impl AsRef<Path>) -> Result<Self> {
        let root = root.as_ref().to_path_buf();
        let vecs = root.join("new_joint_vecs");
        if !vecs.is_dir() {
            return Err(data_error(&vecs, "directory of motion features is missing"));
        }
        Ok(Self { root })
    }

    /// The corpus directory.
    pub fn root(&self) -> &Path {
        &self.root
    }

    /// Clip ids: the lines of `<split>.txt`, or every `new_joint_vecs/*.npy` when `split` is
    /// `None`; sorted, so the order is reproducible.
    pub fn ids(&self, split: Option<&str>) -> Result<Vec<String>> {
        let mut ids: Vec<String> = match split {
            Some(name) => {
                let path = self.root.join(format!("{name}.txt"));
                read_text(&path)?
                    .lines()
                    .map(str::trim)
                    .filter(|l| !l.is_empty())
                    .map(String::from)
                    .collect()
            }
            None => {
                let dir = self.root.join("new_joint_vecs");
                let entries = std::fs::read_dir(&dir).map_err(|source| ExecutorError::Io {
                    path: dir.clone(),
                    source,
                })?;
                let mut ids = Vec::new();
                for entry in entries {
                    let path = entry
                        .map_err(|source| ExecutorError::Io {
                            path: dir.clone(),
                            source,
                        })?
                        .path();
                    if path.extension().is_some_and(|e| e == "npy") {
                        if let Some(stem) = path.file_stem().and_then(|s| s.to_str()) {
                            ids.push(stem.to_string());
                        }
                    }
                }
                ids
            }
        };
        ids.sort();
        Ok(ids)
    }

    /// The normalisation statistics (`Mean.npy`, `Std.npy`), each of length D.
    pub fn stats(&self) -> Result<(Vec<f32>, Vec<f32>)> {
        let read_1d = |name: &str| -> Result<Vec<f32>> {
            let path = self.root.join(name);
            let (values, shape) = read_npy(&path)?;
            if shape.len() != 1 {
                return Err(data_error(
                    &path,
                    &format!("expected a 1-D array, found shape {shape:?}"),
                ));
            }
            Ok(values)
        };
        let (mean, std) = (read_1d("Mean.npy")?, read_1d("Std.npy")?);
        if mean.len() != std.len() {
            return Err(data_error(
                &self.root.join("Std.npy"),
                &format!("{} values but Mean.npy has {}", std.len(), mean.len()),
            ));
        }
        Ok((mean, std))
    }

    /// Loads one clip's features and captions.
    pub fn clip(&self, id: &str) -> Result<Clip> {
        let path = self.root.join("new_joint_vecs").join(format!("{id}.npy"));
        let (features, shape) = read_npy(&path)?;
        let &[frames, feature_dim] = shape.as_slice() else {
            return Err(data_error(
                &path,
                &format!("expected a 2-D array (frames × features), found shape {shape:?}"),
            ));
        };
        if let Some(i) = features.iter().position(|v| !v.is_finite()) {
            return Err(data_error(
                &path,
                &format!(
                    "non-finite value at frame {}, feature {}",
                    i / feature_dim.max(1),
                    i % feature_dim.max(1)
                ),
            ));
        }
        let text_path = self.root.join("texts").join(format!("{id}.txt"));
        let captions = if text_path.exists() {
            parse_captions(&text_path, &read_text(&text_path)?)?
        } else {
            Vec::new()
        };
        Ok(Clip {
            id: id.to_string(),
            features,
            frames,
            feature_dim,
            captions,
        })
    }
}

fn data_error(path: &Path, message: &str) -> ExecutorError {
    ExecutorError::Data {
        path: path.to_path_buf(),
        message: message.to_string(),
    }
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| ExecutorError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Parses HumanML3D caption lines `caption#tokens#start#end`; NaN spans (as written by
/// HumanML3D for whole clips) read as 0.
fn parse_captions(path: &Path, text: &str) -> Result<Vec<Caption>> {
    let mut captions = Vec::new();
    for (n, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let fields: Vec<&str> = line.split('#').collect();
        let time = |i: usize| -> Result<f32> {
            match fields.get(i).map(|s| s.trim()) {
                None | Some("") => Ok(0.0),
                Some(s) => s
                    .parse::<f32>()
                    .map(|v| if v.is_nan() { 0.0 } else { v })
                    .map_err(|_| {
                        data_error(
                            path,
                            &format!(
                                "line {}: time field {} is {s:?}, not a number",
                                n + 1,
                                i + 1
                            ),
                        )
                    }),
            }
        };
        captions.push(Caption {
            text: fields[0].trim().to_string(),
            start: time(2)?,
            end: time(3)?,
        });
    }
    Ok(captions)
}

/// Reads a C-order f32 or f64 `.npy` array as f32 values and its shape.
fn read_npy(path: &Path) -> Result<(Vec<f32>, Vec<usize>)> {
    let bytes = std::fs::read(path).map_err(|source| ExecutorError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let npy = npyz::NpyFile::new(&bytes[..])
        .map_err(|e| data_error(path, &format!("not a .npy file: {e}")))?;
    if npy.order() != npyz::Order::C {
        return Err(data_error(path, "Fortran-order arrays are not supported"));
    }
    let shape: Vec<usize> = npy.shape().iter().map(|&d| d as usize).collect();
    let dtype = match npy.dtype() {
        npyz::DType::Plain(ts) => ts.to_string(),
        other => return Err(data_error(path, &format!("unsupported dtype {other:?}"))),
    };
    let values = if dtype.ends_with("f4") {
        npy.into_vec::<f32>()
    } else if dtype.ends_with("f8") {
        npy.into_vec::<f64>()
            .map(|v| v.into_iter().map(|x| x as f32).collect())
    } else {
        return Err(data_error(
            path,
            &format!("dtype {dtype} is not float32 or float64"),
        ));
    }
    .map_err(|e| data_error(path, &format!("reading the array: {e}")))?;
    Ok((values, shape))
}
