//! Per-dimension feature mean and standard deviation (`Mean.npy`, `Std.npy`).
//!
//! [`MeanStd::from_features`] follows HumanML3D's `cal_mean_variance`: the plain per-column
//! mean, and a standard deviation that is replaced, within each feature group of
//! [`layout::STD_GROUPS`], by the group's average. Giving every column of a group one scale
//! keeps the groups' relative geometry (e.g. the ric positions) undistorted by the
//! normalisation. No extra weighting factor is applied (HumanML3D divides by 1.0). A group
//! whose values never vary gets a standard deviation of 1 (HumanML3D would divide by zero).

use std::path::Path;

use crate::features::{layout, Features, FEATURE_DIM};
use crate::npy::{read_floats, write_f32, NpyError};

/// Why normalisation statistics are unusable.
#[derive(Debug, thiserror::Error)]
pub enum NormalizationError {
    /// Reading or writing a file failed.
    #[error(transparent)]
    Npy(#[from] NpyError),
    /// A file does not hold [`FEATURE_DIM`] values.
    #[error("{path}: expected {FEATURE_DIM} values, found {found}")]
    Length {
        /// The file.
        path: String,
        /// How many values it holds.
        found: usize,
    },
    /// A standard deviation is zero, negative or not finite.
    #[error("{source_name}: standard deviation of column {column} is {value}, must be positive")]
    BadStd {
        /// Where the statistics came from.
        source_name: String,
        /// The offending column.
        column: usize,
        /// Its value.
        value: f32,
    },
    /// No feature rows were given.
    #[error("cannot compute statistics of zero feature rows")]
    Empty,
}

/// Running per-column sums of feature rows, for statistics over many clips without holding
/// them all; adding in a fixed order gives bit-identical results.
#[derive(Debug, Clone, PartialEq)]
pub struct Moments {
    sum: Vec<f64>,
    sum_sq: Vec<f64>,
    rows: usize,
}

impl Default for Moments {
    fn default() -> Moments {
        Moments {
            sum: vec![0.0; FEATURE_DIM],
            sum_sq: vec![0.0; FEATURE_DIM],
            rows: 0,
        }
    }
}

impl Moments {
    /// Adds every row of `features`.
    pub fn add(&mut self, features: &Features) {
        for t in 0..features.rows() {
            for (c, &v) in features.row(t).iter().enumerate() {
                self.sum[c] += v as f64;
                self.sum_sq[c] += (v as f64) * (v as f64);
            }
            self.rows += 1;
        }
    }

    /// Rows added so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Adds another accumulator's sums.
    pub fn merge(&mut self, other: &Moments) {
        for c in 0..FEATURE_DIM {
            self.sum[c] += other.sum[c];
            self.sum_sq[c] += other.sum_sq[c];
        }
        self.rows += other.rows;
    }
}

/// Mean and standard deviation of each feature column.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanStd {
    /// Per-column mean.
    pub mean: Vec<f32>,
    /// Per-column standard deviation (group-averaged when computed here).
    pub std: Vec<f32>,
}

impl MeanStd {
    /// Computes HumanML3D-style statistics over all rows of all clips.
    pub fn from_features<'a>(
        clips: impl IntoIterator<Item = &'a Features>,
    ) -> Result<MeanStd, NormalizationError> {
        let mut moments = Moments::default();
        for clip in clips {
            moments.add(clip);
        }
        MeanStd::from_moments(&moments)
    }

    /// Computes HumanML3D-style statistics from accumulated moments.
    pub fn from_moments(moments: &Moments) -> Result<MeanStd, NormalizationError> {
        let (sum, sum_sq, n) = (&moments.sum, &moments.sum_sq, moments.rows);
        if n == 0 {
            return Err(NormalizationError::Empty);
        }
        let mean: Vec<f64> = sum.iter().map(|s| s / n as f64).collect();
        let mut std: Vec<f64> = (0..FEATURE_DIM)
            .map(|c| (sum_sq[c] / n as f64 - mean[c] * mean[c]).max(0.0).sqrt())
            .collect();
        for group in layout::STD_GROUPS {
            let avg = std[group.clone()].iter().sum::<f64>() / group.len() as f64;
            // A group that never varies (e.g. no turning in a tiny corpus) is left unscaled
            // rather than divided by zero.
            let avg = if avg > 0.0 { avg } else { 1.0 };
            std[group].iter_mut().for_each(|s| *s = avg);
        }
        let stats = MeanStd {
            mean: mean.iter().map(|&m| m as f32).collect(),
            std: std.iter().map(|&s| s as f32).collect(),
        };
        stats.validate("computed statistics")?;
        Ok(stats)
    }

    /// Reads `Mean.npy` and `Std.npy` (float32 or float64, 263 values each).
    pub fn read(mean_path: &Path, std_path: &Path) -> Result<MeanStd, NormalizationError> {
        let load = |path: &Path| -> Result<Vec<f32>, NormalizationError> {
            let arr = read_floats(path)?;
            if arr.data.len() != FEATURE_DIM {
                return Err(NormalizationError::Length {
                    path: path.display().to_string(),
                    found: arr.data.len(),
                });
            }
            Ok(arr.data)
        };
        let stats = MeanStd {
            mean: load(mean_path)?,
            std: load(std_path)?,
        };
        stats.validate(&std_path.display().to_string())?;
        Ok(stats)
    }

    /// Writes the statistics as 1-D float32 `.npy` files.
    pub fn write(&self, mean_path: &Path, std_path: &Path) -> Result<(), NormalizationError> {
        write_f32(mean_path, &[FEATURE_DIM as u64], &self.mean)?;
        write_f32(std_path, &[FEATURE_DIM as u64], &self.std)?;
        Ok(())
    }

    /// `(x − mean) / std`, in place.
    pub fn normalize(&self, features: &mut Features) {
        for t in 0..features.rows() {
            for (c, v) in features.row_mut(t).iter_mut().enumerate() {
                *v = (*v - self.mean[c]) / self.std[c];
            }
        }
    }

    /// `x · std + mean`, in place.
    pub fn denormalize(&self, features: &mut Features) {
        for t in 0..features.rows() {
            for (c, v) in features.row_mut(t).iter_mut().enumerate() {
                *v = *v * self.std[c] + self.mean[c];
            }
        }
    }

    fn validate(&self, source_name: &str) -> Result<(), NormalizationError> {
        match self.std.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
            Some(column) => Err(NormalizationError::BadStd {
                source_name: source_name.to_string(),
                column,
                value: self.std[column],
            }),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn std_is_averaged_within_each_feature_group() {
        // Column c of row t is (c + 1)·t: per-column std grows with c, so averaging shows.
        let rows = 10;
        let data = (0..rows * FEATURE_DIM)
            .map(|i| ((i % FEATURE_DIM + 1) * (i / FEATURE_DIM)) as f32)
            .collect();
        let feats = Features::from_flat(data).unwrap();
        let stats = MeanStd::from_features([&feats]).unwrap();
        let t_std = (0..rows).map(|t| t as f64).collect::<Vec<_>>();
        let mean_t = t_std.iter().sum::<f64>() / rows as f64;
        let sd_t = (t_std.iter().map(|t| (t - mean_t).powi(2)).sum::<f64>() / rows as f64).sqrt();
        for group in layout::STD_GROUPS {
            let avg_c = group.clone().map(|c| c as f64 + 1.0).sum::<f64>() / group.len() as f64;
            for c in group {
                assert!(
                    (stats.std[c] as f64 - avg_c * sd_t).abs() < 1e-3 * (1.0 + avg_c * sd_t),
                    "column {c}"
                );
            }
        }
        assert!((stats.mean[5] as f64 - 6.0 * mean_t).abs() < 1e-4);
        let mut round = feats.clone();
        stats.normalize(&mut round);
        stats.denormalize(&mut round);
        assert!(round
            .as_flat()
            .iter()
            .zip(feats.as_flat())
            .all(|(a, b)| (a - b).abs() < 1e-3));
    }

    #[test]
    fn constant_groups_get_unit_std_and_bad_files_are_rejected() {
        let feats = Features::from_flat(vec![1.0; 3 * FEATURE_DIM]).unwrap();
        let stats = MeanStd::from_features([&feats]).unwrap();
        assert!(stats.std.iter().all(|&s| s == 1.0));
        assert!(stats.mean.iter().all(|&m| m == 1.0));
        let dir = std::env::temp_dir().join(format!("bibo_stats_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (mean, std) = (dir.join("Mean.npy"), dir.join("Std.npy"));
        let mut zero = stats.clone();
        zero.std[7] = 0.0;
        zero.write(&mean, &std).unwrap();
        let err = MeanStd::read(&mean, &std).unwrap_err().to_string();
        assert!(err.contains("Std.npy") && err.contains("column 7"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
