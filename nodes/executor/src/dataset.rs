//! Training windows cut from a HumanML3D-format corpus: `prefix` executed rows followed by
//! `future` rows to generate, with the joint positions recovered from the features (for the
//! control targets), the captions, and a seeded sampler that mixes in stance-prefix windows
//! (the motion starting from rest) and windows where the root travels (walking to a target).

use bibo_motion::features::{layout, Pose};
use bibo_motion::{recover_from_ric, Features, FEATURE_DIM};

use std::ops::Range;

use crate::data::HumanMl3dDir;
use crate::rng::SeededRng;
use crate::{ExecutorError, Result};

/// One clip held in memory for training.
#[derive(Debug, Clone)]
pub struct MotionClip {
    /// The clip id (file stem).
    pub id: String,
    /// Raw (un-normalised) features, `rows × FEATURE_DIM`, row-major.
    pub features: Vec<f32>,
    /// Joint positions recovered from the features, one pose per row (HumanML3D frame).
    pub joints: Vec<Pose>,
    /// The clip's caption sentences (time spans are not used: each caption labels the clip).
    pub captions: Vec<String>,
}

impl MotionClip {
    /// Number of feature rows.
    pub fn rows(&self) -> usize {
        self.joints.len()
    }

    /// Feature row `t`.
    pub fn row(&self, t: usize) -> &[f32] {
        &self.features[t * FEATURE_DIM..(t + 1) * FEATURE_DIM]
    }

    /// The standing row that a stance prefix repeats: row 0 with every velocity set to 0
    /// and all four feet in contact, i.e. the first pose held still.
    pub fn stance_row(&self) -> Vec<f32> {
        let mut row = self.row(0).to_vec();
        row[layout::ROOT_YAW_VEL] = 0.0;
        row[layout::ROOT_XZ_VEL].fill(0.0);
        row[layout::LOCAL_VEL].fill(0.0);
        row[layout::FOOT_CONTACT].fill(1.0);
        row
    }
}

/// The clips of one split of a corpus, with its normalisation statistics.
#[derive(Debug, Clone)]
pub struct MotionCorpus {
    /// The clips, in id order.
    pub clips: Vec<MotionClip>,
    /// `Mean.npy` of the corpus.
    pub mean: Vec<f32>,
    /// `Std.npy` of the corpus.
    pub std: Vec<f32>,
}

impl MotionCorpus {
    /// Loads the clips listed in `<split>.txt` (every clip when `split` is `None`); clips
    /// shorter than `min_rows` are skipped. Errors name the file.
    pub fn load(dir: &HumanMl3dDir, split: Option<&str>, min_rows: usize) -> Result<Self> {
        let (mean, std) = dir.stats()?;
        if mean.len() != FEATURE_DIM {
            return Err(ExecutorError::Data {
                path: dir.root().join("Mean.npy"),
                message: format!("{} values, expected {FEATURE_DIM}", mean.len()),
            });
        }
        // Clips load on the rayon pool (`--threads`), in their listed order.
        let load = |id: String| -> Result<Option<MotionClip>> {
            let clip = dir.clip(&id)?;
            if clip.feature_dim != FEATURE_DIM {
                return Err(ExecutorError::Data {
                    path: dir.root().join("new_joint_vecs").join(format!("{id}.npy")),
                    message: format!(
                        "{} features per row, expected {FEATURE_DIM}",
                        clip.feature_dim
                    ),
                });
            }
            if clip.frames < min_rows.max(2) {
                return Ok(None);
            }
            let features =
                Features::from_flat(clip.features).expect("row length checked just above");
            let joints = recover_from_ric(&features);
            Ok(Some(MotionClip {
                id,
                features: features.as_flat().to_vec(),
                joints,
                captions: clip.captions.into_iter().map(|c| c.text).collect(),
            }))
        };
        use rayon::prelude::*;
        let clips: Vec<MotionClip> = dir
            .ids(split)?
            .into_par_iter()
            .map(load)
            .collect::<Result<Vec<_>>>()?
            .into_iter()
            .flatten()
            .collect();
        if clips.is_empty() {
            return Err(ExecutorError::Data {
                path: dir.root().to_path_buf(),
                message: format!(
                    "no clip of split {} has {min_rows} rows or more",
                    split.unwrap_or("(all)")
                ),
            });
        }
        Ok(Self { clips, mean, std })
    }
}

/// Where a training window lies in its clip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Index of the clip in [`MotionCorpus::clips`].
    pub clip: usize,
    /// First future row; the prefix is the `prefix` rows before it.
    pub start: usize,
    /// The prefix is the clip's stance row repeated (and `start` is 0).
    pub stance: bool,
}

/// Shape and mix of the sampled windows.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowOptions {
    /// Executed prefix rows (20 in the paper).
    pub prefix: usize,
    /// Future rows (40 in the paper).
    pub future: usize,
    /// Fraction of windows with a stance prefix.
    pub stance_fraction: f64,
    /// Fraction of the other windows drawn among those whose root travels at least
    /// `moving_distance` over the future (walking to a location).
    pub moving_fraction: f64,
    /// Horizontal root travel (metres) that makes a window a moving one.
    pub moving_distance: f32,
    /// Fraction of the other windows drawn among the arriving ones: the root travels at
    /// least `moving_distance` over the prefix and stands still over the future's last
    /// [`ARRIVAL_STILL_ROWS`] rows (walking up to a location and stopping there). Without
    /// them a walker almost never stops at a location target under a walking caption.
    pub arriving_fraction: f64,
}

/// Rows at the end of an arriving window's future over which its root moves under 5 cm.
pub const ARRIVAL_STILL_ROWS: usize = 10;

impl WindowOptions {
    /// The default mix for prefix/future lengths: 20 % stance; of the rest 15 % arriving,
    /// then half moving ≥ 0.5 m.
    pub fn new(prefix: usize, future: usize) -> Self {
        Self {
            prefix,
            future,
            stance_fraction: 0.2,
            moving_fraction: 0.5,
            moving_distance: 0.5,
            arriving_fraction: 0.15,
        }
    }
}

/// The prefix and future poses of a window: `reference` is the pose at the end of the prefix
/// (for a stance window the first pose), `future` the poses of the future rows.
#[derive(Debug, Clone, Copy)]
pub struct WindowPoses<'a> {
    /// Pose at the end of the executed prefix.
    pub reference: &'a Pose,
    /// Poses of the future rows.
    pub future: &'a [Pose],
}

/// How many windows each pool of a [`WindowSampler`] holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WindowCounts {
    /// Every window with a real prefix.
    pub regular: usize,
    /// Windows whose root travels over the future.
    pub moving: usize,
    /// Windows that walk in and stop.
    pub arriving: usize,
    /// Stance-prefix windows.
    pub stance: usize,
}

/// A seeded sampler of windows over a corpus, or over a mixture of corpora loaded one after
/// the other into one [`MotionCorpus`], each drawn from with its own weight.
#[derive(Debug, Clone)]
pub struct WindowSampler {
    options: WindowOptions,
    sources: Vec<Pools>,
    /// The sources' weights, summed and normalised to end at 1.
    cumulative: Vec<f64>,
}

/// The windows of one source, by kind.
#[derive(Debug, Clone, Default)]
struct Pools {
    regular: Vec<Window>,
    moving: Vec<Window>,
    arriving: Vec<Window>,
    stance: Vec<Window>,
}

impl Pools {
    /// The windows of `corpus`'s clips in `clips`.
    fn new(corpus: &MotionCorpus, clips: Range<usize>, options: &WindowOptions) -> Self {
        let (p, f) = (options.prefix, options.future);
        let mut pools = Pools::default();
        let still = ARRIVAL_STILL_ROWS.min(f);
        for c in clips {
            let clip = &corpus.clips[c];
            if clip.rows() >= f {
                pools.stance.push(Window {
                    clip: c,
                    start: 0,
                    stance: true,
                });
            }
            if clip.rows() < p + f {
                continue;
            }
            for start in p..=clip.rows() - f {
                let w = Window {
                    clip: c,
                    start,
                    stance: false,
                };
                pools.regular.push(w);
                let poses = window_poses(corpus, &w, f);
                if root_travel(poses.reference, &poses.future[f - 1]) >= options.moving_distance {
                    pools.moving.push(w);
                }
                let joints = &clip.joints;
                let prefix_travel = root_travel(&joints[start - p], poses.reference);
                let end_travel = root_travel(&poses.future[f - still], &poses.future[f - 1]);
                if prefix_travel >= options.moving_distance && end_travel < 0.05 {
                    pools.arriving.push(w);
                }
            }
        }
        pools
    }

    fn is_empty(&self) -> bool {
        self.regular.is_empty() && self.stance.is_empty()
    }

    /// Draws one window: stance with probability `stance_fraction` (or when no regular
    /// window exists), else an arriving one with probability `arriving_fraction`, else a
    /// moving one with probability `moving_fraction`, else any.
    fn sample(&self, o: &WindowOptions, rng: &mut SeededRng) -> Window {
        let stance = rng.uniform() < o.stance_fraction;
        let moving = rng.uniform() < o.moving_fraction;
        let arriving = rng.uniform() < o.arriving_fraction;
        let pool = if (stance && !self.stance.is_empty()) || self.regular.is_empty() {
            &self.stance
        } else if arriving && !self.arriving.is_empty() {
            &self.arriving
        } else if moving && !self.moving.is_empty() {
            &self.moving
        } else {
            &self.regular
        };
        pool[rng.below(pool.len())]
    }
}

impl WindowSampler {
    /// Lists the windows of `corpus`; errors if it has no window of the needed length.
    pub fn new(corpus: &MotionCorpus, options: WindowOptions) -> Result<Self> {
        Self::mixture(corpus, options, &[(0..corpus.clips.len(), None)])
    }

    /// Lists the windows of each source, a range of `corpus`'s clips with the weight of
    /// its share of the draws (weights need not sum to 1; `None`: its number of windows,
    /// as if the sources were one corpus); errors name the source whose weight is unusable
    /// or that has no window of the needed length.
    pub fn mixture(
        corpus: &MotionCorpus,
        options: WindowOptions,
        sources: &[(Range<usize>, Option<f64>)],
    ) -> Result<Self> {
        if sources.is_empty() {
            return Err(ExecutorError::input("corpus", "no source of windows"));
        }
        let mut pools = Vec::with_capacity(sources.len());
        let mut cumulative = Vec::with_capacity(sources.len());
        let mut total = 0.0;
        for (k, (clips, weight)) in sources.iter().enumerate() {
            let name = if sources.len() == 1 {
                "corpus".to_string()
            } else {
                format!("source {} (clips {}..{})", k + 1, clips.start, clips.end)
            };
            let source = Pools::new(corpus, clips.clone(), &options);
            if source.is_empty() {
                return Err(ExecutorError::input(
                    &name,
                    format!("no clip has the {} rows a window needs", options.future),
                ));
            }
            let weight = weight.unwrap_or((source.regular.len() + source.stance.len()) as f64);
            if !(weight.is_finite() && weight > 0.0) {
                return Err(ExecutorError::input(
                    &name,
                    format!("weight {weight} must be a positive number"),
                ));
            }
            pools.push(source);
            total += weight;
            cumulative.push(total);
        }
        for c in &mut cumulative {
            *c /= total;
        }
        Ok(Self {
            options,
            sources: pools,
            cumulative,
        })
    }

    /// The options the sampler was built with.
    pub fn options(&self) -> &WindowOptions {
        &self.options
    }

    /// Number of windows available per pool, over every source.
    pub fn counts(&self) -> WindowCounts {
        let sum = |f: fn(&Pools) -> usize| self.sources.iter().map(f).sum();
        WindowCounts {
            regular: sum(|p| p.regular.len()),
            moving: sum(|p| p.moving.len()),
            arriving: sum(|p| p.arriving.len()),
            stance: sum(|p| p.stance.len()),
        }
    }

    /// Draws one window: from a source chosen by weight (a single source takes no draw, so
    /// a one-corpus run samples exactly as before mixtures existed), then by kind as
    /// [`WindowOptions`] says.
    pub fn sample(&self, rng: &mut SeededRng) -> Window {
        let source = if self.sources.len() == 1 {
            &self.sources[0]
        } else {
            let u = rng.uniform();
            let k = self.cumulative.partition_point(|&c| c <= u);
            &self.sources[k.min(self.sources.len() - 1)]
        };
        source.sample(&self.options, rng)
    }
}

/// The reference and future poses of window `w` with `future` future rows.
pub fn window_poses<'a>(corpus: &'a MotionCorpus, w: &Window, future: usize) -> WindowPoses<'a> {
    let joints = &corpus.clips[w.clip].joints;
    let reference = if w.stance {
        &joints[0]
    } else {
        &joints[w.start - 1]
    };
    WindowPoses {
        reference,
        future: &joints[w.start..w.start + future],
    }
}

/// The raw feature rows of window `w`: `prefix` rows (the stance row repeated for a stance
/// window) followed by `future` rows, row-major.
pub fn window_rows(corpus: &MotionCorpus, w: &Window, prefix: usize, future: usize) -> Vec<f32> {
    let clip = &corpus.clips[w.clip];
    let mut rows = Vec::with_capacity((prefix + future) * FEATURE_DIM);
    if w.stance {
        let still = clip.stance_row();
        for _ in 0..prefix {
            rows.extend_from_slice(&still);
        }
    } else {
        rows.extend_from_slice(
            &clip.features[(w.start - prefix) * FEATURE_DIM..w.start * FEATURE_DIM],
        );
    }
    rows.extend_from_slice(&clip.features[w.start * FEATURE_DIM..(w.start + future) * FEATURE_DIM]);
    rows
}

/// Horizontal distance between the pelvis of two poses.
fn root_travel(a: &Pose, b: &Pose) -> f32 {
    let (p, q) = (a[0], b[0]);
    ((q[0] - p[0]).powi(2) + (q[2] - p[2]).powi(2)).sqrt()
}
