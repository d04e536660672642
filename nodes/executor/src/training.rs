//! The training loop of the VAE and denoiser stages: seeded batches of corpus windows,
//! periodic validation on the held-out split, checkpoints every N steps and at the end, and
//! resuming from a checkpoint with its optimiser state (step, AdamW moments, generators).
//!
//! Files in the output directory, for stage `vae` (likewise `denoiser`):
//! `vae-<step>.safetensors` (an [`ExecutorModel`] checkpoint), `vae-<step>.state.safetensors`
//! (optimiser moments and the generator states, for `--resume`) and `vae.safetensors` (the
//! latest model checkpoint).

use std::collections::HashMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use candle_core::{DType, Tensor};

use crate::control_table::{control_table, window_targets, ControlCombination};
use crate::dataset::{window_poses, window_rows, MotionCorpus, Window, WindowSampler};
use crate::model::ExecutorModel;
use crate::rng::SeededRng;
use crate::text::TextEncoder;
use crate::train::{denoiser_loss, vae_loss, DenoiserBatch, Trainer};
use crate::{ExecutorError, Result};

/// Which network a run trains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// The causal VAE (reconstruction + KL on prefix+future windows).
    Vae,
    /// The latent denoiser (the VAE frozen).
    Denoiser,
}

impl Stage {
    /// The stage's name in file names and metadata.
    pub fn name(self) -> &'static str {
        match self {
            Stage::Vae => "vae",
            Stage::Denoiser => "denoiser",
        }
    }

    fn from_name(name: &str) -> Option<Self> {
        match name {
            "vae" => Some(Stage::Vae),
            "denoiser" => Some(Stage::Denoiser),
            _ => None,
        }
    }
}

/// How long and how a run trains.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The stage.
    pub stage: Stage,
    /// Total steps of the stage (a resumed run continues up to it).
    pub steps: usize,
    /// Windows per batch.
    pub batch: usize,
    /// Validation every this many steps (0: only at the end).
    pub validate_every: usize,
    /// Validation batches (fixed windows of the held-out split).
    pub validation_batches: usize,
    /// Checkpoint every this many steps (0: only at the end).
    pub checkpoint_every: usize,
    /// Output directory of checkpoints.
    pub out_dir: PathBuf,
    /// Seed of the window, caption and control sampling.
    pub data_seed: u64,
}

/// One progress report of [`TrainingRun::run`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Progress {
    /// Steps done.
    pub step: usize,
    /// Total steps of the stage.
    pub total: usize,
    /// Loss of the last step.
    pub loss: f32,
    /// Last validation loss, if one was computed yet.
    pub validation_loss: Option<f32>,
    /// Steps per second since this run started.
    pub steps_per_second: f64,
    /// Estimated seconds to the end.
    pub eta_seconds: f64,
}

/// What a finished run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// The stage trained.
    pub stage: Stage,
    /// Steps done (the total, unless interrupted).
    pub steps: usize,
    /// The progress callback stopped the run before the total (e.g. on Ctrl-C).
    pub interrupted: bool,
    /// Mean training loss over the last up-to-100 steps of this run.
    pub final_loss: f32,
    /// Validation loss at the end.
    pub validation_loss: f32,
    /// Wall time of this run (seconds).
    pub wall_seconds: f64,
    /// The final model checkpoint (the step's own file when interrupted).
    pub checkpoint: PathBuf,
}

/// Caption embeddings of every clip of a corpus, computed once.
#[derive(Debug, Clone)]
pub struct CaptionBank {
    /// Per clip, the embeddings of its captions (each `dim` long).
    per_clip: Vec<Vec<Vec<f32>>>,
    dim: usize,
}

impl CaptionBank {
    /// Embeds every caption of `corpus` (identical sentences once); a clip without
    /// captions gets the empty caption.
    pub fn new(corpus: &MotionCorpus, encoder: &TextEncoder) -> Result<Self> {
        Self::new_cached(corpus, encoder, None)
    }

    /// [`CaptionBank::new`], first reading the embeddings saved in `cache` by an earlier
    /// run of the same encoder and saving the union back when any were new. A cache that
    /// cannot be read or written is reported and skipped: it only saves time.
    pub fn new_cached(
        corpus: &MotionCorpus,
        encoder: &TextEncoder,
        cache: Option<&Path>,
    ) -> Result<Self> {
        let mut all: Vec<&str> = vec![""];
        for clip in &corpus.clips {
            all.extend(clip.captions.iter().map(String::as_str));
        }
        if let Some(path) = cache.filter(|p| p.is_file()) {
            match encoder.load_cache(path) {
                Ok(n) => tracing::info!("{n} caption embeddings from {}", path.display()),
                Err(e) => tracing::warn!("caption embedding cache skipped: {e}"),
            }
        }
        let new = encoder.embed_all(&all)?;
        if let Some(path) = cache.filter(|_| new > 0) {
            if let Err(e) = encoder.save_cache(path) {
                tracing::warn!("caption embedding cache not saved: {e}");
            }
        }
        let mut per_clip = Vec::with_capacity(corpus.clips.len());
        for clip in &corpus.clips {
            let mut embeddings = Vec::with_capacity(clip.captions.len().max(1));
            for caption in &clip.captions {
                embeddings.push(encoder.embed(caption)?);
            }
            if embeddings.is_empty() {
                embeddings.push(encoder.embed("")?);
            }
            per_clip.push(embeddings);
        }
        Ok(Self {
            per_clip,
            dim: encoder.dim(),
        })
    }

    /// One of clip `clip`'s caption embeddings, chosen by `rng`.
    pub fn pick(&self, clip: usize, rng: &mut SeededRng) -> &[f32] {
        let options = &self.per_clip[clip];
        &options[rng.below(options.len())]
    }

    /// Embedding width.
    pub fn dim(&self) -> usize {
        self.dim
    }
}

/// One split of the data, ready to be batched.
pub struct SplitData {
    /// The clips.
    pub corpus: MotionCorpus,
    /// Its windows.
    pub sampler: WindowSampler,
    /// Caption embeddings (needed by the denoiser stage only).
    pub captions: Option<CaptionBank>,
}

/// Draws batches of a split for either stage.
pub struct BatchMaker<'a> {
    data: &'a SplitData,
    table: Vec<ControlCombination>,
    prefix: usize,
    future: usize,
}

impl<'a> BatchMaker<'a> {
    /// Batches of `data` with the model's prefix and future lengths.
    pub fn new(data: &'a SplitData, model: &ExecutorModel) -> Self {
        let m = &model.config.model;
        Self {
            data,
            table: control_table(),
            prefix: m.prefix_frames,
            future: m.future_frames,
        }
    }

    /// `n` windows drawn by `rng`.
    pub fn windows(&self, n: usize, rng: &mut SeededRng) -> Vec<Window> {
        (0..n).map(|_| self.data.sampler.sample(rng)).collect()
    }

    /// Normalised prefix+future frames of `windows` as (B, prefix + future, D).
    pub fn frames(&self, model: &ExecutorModel, windows: &[Window]) -> Result<Tensor> {
        let rows = self.prefix + self.future;
        let mut data = Vec::with_capacity(windows.len() * rows * bibo_motion::FEATURE_DIM);
        for w in windows {
            data.extend(window_rows(&self.data.corpus, w, self.prefix, self.future));
        }
        let t = Tensor::from_vec(
            data,
            (windows.len(), rows, bibo_motion::FEATURE_DIM),
            model.device(),
        )?;
        model.normalise(&t)
    }

    /// A denoiser batch of `windows`: prefix and future split, a caption per window and a
    /// control combination from the table applied to the window's own targets.
    pub fn denoiser_batch(
        &self,
        model: &ExecutorModel,
        windows: &[Window],
        rng: &mut SeededRng,
    ) -> Result<DenoiserBatch> {
        let captions = self.data.captions.as_ref().ok_or_else(|| {
            ExecutorError::input("captions", "the denoiser stage needs caption embeddings")
        })?;
        let frames = self.frames(model, windows)?;
        let mut caption = Vec::with_capacity(windows.len() * captions.dim());
        let mut controls = Vec::with_capacity(windows.len());
        for w in windows {
            caption.extend_from_slice(captions.pick(w.clip, rng));
            let targets = window_targets(&window_poses(&self.data.corpus, w, self.future));
            controls.push(self.table[rng.below(self.table.len())].apply(&targets));
        }
        Ok(DenoiserBatch {
            executed: frames.narrow(1, 0, self.prefix)?,
            future: frames.narrow(1, self.prefix, self.future)?,
            caption: Tensor::from_vec(caption, (windows.len(), captions.dim()), model.device())?,
            controls,
        })
    }
}

/// A training run of one stage over a model.
pub struct TrainingRun<'a> {
    /// The model being trained.
    pub model: &'a ExecutorModel,
    /// Its optimiser state.
    pub trainer: Trainer,
    /// The training split.
    pub train: &'a SplitData,
    /// The held-out split.
    pub validation: &'a SplitData,
    /// Options.
    pub options: RunOptions,
    /// Generator of windows, captions and controls.
    pub data_rng: SeededRng,
}

impl<'a> TrainingRun<'a> {
    /// A fresh run (step 0).
    pub fn new(
        model: &'a ExecutorModel,
        train: &'a SplitData,
        validation: &'a SplitData,
        options: RunOptions,
    ) -> Result<Self> {
        Ok(Self {
            trainer: Trainer::new(model)?,
            data_rng: SeededRng::new(options.data_seed),
            model,
            train,
            validation,
            options,
        })
    }

    /// Steps of this stage done so far.
    pub fn step(&self) -> usize {
        match self.options.stage {
            Stage::Vae => self.trainer.vae_steps(),
            Stage::Denoiser => self.trainer.denoiser_steps(),
        }
    }

    /// Continues from the optimiser state next to `checkpoint` (see
    /// [`state_path`]); the stage must match.
    pub fn resume_from(&mut self, checkpoint: &Path) -> Result<()> {
        let path = state_path(checkpoint);
        let fail = |message: String| ExecutorError::Checkpoint {
            path: path.clone(),
            message,
        };
        let bytes = std::fs::read(&path).map_err(|source| ExecutorError::Io {
            path: path.clone(),
            source,
        })?;
        let (_, header) = safetensors::SafeTensors::read_metadata(&bytes)
            .map_err(|e| fail(format!("not a safetensors file: {e}")))?;
        let meta = header.metadata().clone().unwrap_or_default();
        let get = |key: &str| -> Result<u64> {
            meta.get(key)
                .ok_or_else(|| fail(format!("metadata {key} is missing")))?
                .parse::<u64>()
                .map_err(|e| fail(format!("metadata {key}: {e}")))
        };
        let stage = meta
            .get("stage")
            .and_then(|s| Stage::from_name(s))
            .ok_or_else(|| fail("metadata stage is missing or unknown".into()))?;
        if stage != self.options.stage {
            return Err(fail(format!(
                "it is a {} state, this run trains the {}",
                stage.name(),
                self.options.stage.name()
            )));
        }
        let tensors = candle_core::safetensors::load_buffer(&bytes, self.model.device())
            .map_err(|e| fail(e.to_string()))?;
        self.trainer
            .restore(
                &tensors,
                get("vae_step")? as usize,
                get("denoiser_step")? as usize,
                get("noise_rng")?,
            )
            .map_err(fail)?;
        self.data_rng = SeededRng::from_state(get("data_rng")?);
        Ok(())
    }

    /// The loss on the fixed validation windows (same windows and noise every call).
    pub fn validation_loss(&self) -> Result<f32> {
        let maker = BatchMaker::new(self.validation, self.model);
        let mut rng = SeededRng::new(self.options.data_seed ^ 0x5EED_0F_7E57);
        let mut total = 0.0;
        let n = self.options.validation_batches.max(1);
        for _ in 0..n {
            let windows = maker.windows(self.options.batch, &mut rng);
            let loss = match self.options.stage {
                Stage::Vae => vae_loss(self.model, &maker.frames(self.model, &windows)?, &mut rng)?,
                Stage::Denoiser => {
                    let batch = maker.denoiser_batch(self.model, &windows, &mut rng)?;
                    denoiser_loss(self.model, &batch, &mut rng)?
                }
            };
            total += loss.to_dtype(DType::F32)?.to_scalar::<f32>()?;
        }
        Ok(total / n as f32)
    }

    /// Trains until `options.steps`, calling `progress` after every step; writes the
    /// checkpoints and returns the summary. When `progress` breaks, the run stops there
    /// and saves a resumable checkpoint of that step (not the stage's final file).
    pub fn run(
        &mut self,
        mut progress: impl FnMut(&Progress) -> ControlFlow<()>,
    ) -> Result<RunSummary> {
        std::fs::create_dir_all(&self.options.out_dir).map_err(|source| ExecutorError::Io {
            path: self.options.out_dir.clone(),
            source,
        })?;
        let started = Instant::now();
        let first = self.step();
        let total = self.options.steps;
        let mut recent: Vec<f32> = Vec::new();
        let mut validation = None;
        let maker = BatchMaker::new(self.train, self.model);
        let mut interrupted = false;
        while self.step() < total {
            let windows = maker.windows(self.options.batch, &mut self.data_rng);
            let report = match self.options.stage {
                Stage::Vae => {
                    let frames = maker.frames(self.model, &windows)?;
                    self.trainer.train_vae_step(self.model, &frames)?
                }
                Stage::Denoiser => {
                    let batch = maker.denoiser_batch(self.model, &windows, &mut self.data_rng)?;
                    self.trainer.train_denoiser_step(self.model, &batch)?
                }
            };
            if !report.loss.is_finite() {
                return Err(ExecutorError::input(
                    "training",
                    format!("loss became {} at step {}", report.loss, self.step()),
                ));
            }
            recent.push(report.loss);
            if recent.len() > 100 {
                recent.remove(0);
            }
            let step = self.step();
            let every = |n: usize| n > 0 && step.is_multiple_of(n);
            if every(self.options.validate_every) {
                validation = Some(self.validation_loss()?);
            }
            if every(self.options.checkpoint_every) && step < total {
                self.save(step)?;
            }
            let elapsed = started.elapsed().as_secs_f64();
            let rate = (step - first) as f64 / elapsed.max(1e-9);
            let flow = progress(&Progress {
                step,
                total,
                loss: report.loss,
                validation_loss: validation,
                steps_per_second: rate,
                eta_seconds: (total - step) as f64 / rate.max(1e-9),
            });
            if flow.is_break() && step < total {
                interrupted = true;
                break;
            }
        }
        let validation_loss = self.validation_loss()?;
        let mut checkpoint = self.save(self.step())?;
        if !interrupted {
            let latest = self
                .options
                .out_dir
                .join(format!("{}.safetensors", self.options.stage.name()));
            std::fs::copy(&checkpoint, &latest).map_err(|source| ExecutorError::Io {
                path: latest.clone(),
                source,
            })?;
            checkpoint = latest;
        }
        Ok(RunSummary {
            stage: self.options.stage,
            steps: self.step(),
            interrupted,
            final_loss: recent.iter().sum::<f32>() / recent.len().max(1) as f32,
            validation_loss,
            wall_seconds: started.elapsed().as_secs_f64(),
            checkpoint,
        })
    }

    /// Writes the model checkpoint and the optimiser state of `step`; returns the model's path.
    pub fn save(&self, step: usize) -> Result<PathBuf> {
        let path = self.options.out_dir.join(format!(
            "{}-{step:06}.safetensors",
            self.options.stage.name()
        ));
        self.model.save(&path)?;
        let state = self.trainer.state();
        let metadata = HashMap::from([
            ("stage".to_string(), self.options.stage.name().to_string()),
            ("vae_step".to_string(), state.vae_step.to_string()),
            ("denoiser_step".to_string(), state.denoiser_step.to_string()),
            ("noise_rng".to_string(), state.rng_state.to_string()),
            ("data_rng".to_string(), self.data_rng.state().to_string()),
        ]);
        let state_file = state_path(&path);
        safetensors::tensor::serialize_to_file(state.tensors, Some(metadata), &state_file)
            .map_err(|e| ExecutorError::Checkpoint {
                path: state_file.clone(),
                message: e.to_string(),
            })?;
        Ok(path)
    }
}

/// The optimiser-state file that belongs to a model checkpoint: `x.safetensors` →
/// `x.state.safetensors`.
pub fn state_path(checkpoint: &Path) -> PathBuf {
    let stem = checkpoint
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    checkpoint.with_file_name(format!("{stem}.state.safetensors"))
}

/// The file in a corpus directory where [`load_split`] keeps the caption embeddings
/// (with the encoder's fingerprint), so that a resumed or repeated run does not embed
/// thousands of captions again.
pub const CAPTION_CACHE: &str = "caption-embeddings.bin";

/// Loads one split of a HumanML3D directory: clips, windows and (with an encoder) caption
/// embeddings, which are cached in the directory.
pub fn load_split(
    dir: &crate::data::HumanMl3dDir,
    split: Option<&str>,
    options: crate::dataset::WindowOptions,
    encoder: Option<&TextEncoder>,
) -> Result<SplitData> {
    load_mixture(&[(dir, None)], split, options, encoder)
}

/// Loads one split of several HumanML3D directories into one corpus, each source drawn
/// from with its weight (`bibo train --data A --data B --data-weights 3,1`; `None`: in
/// proportion to its windows, as if the directories were one corpus). The
/// normalisation (`Mean`/`Std`) is the first source's, so a mixture led by the procedural
/// corpus keeps the statistics its checkpoints were trained with. Every source must have
/// clips in the split: errors name the directory.
pub fn load_mixture(
    sources: &[(&crate::data::HumanMl3dDir, Option<f64>)],
    split: Option<&str>,
    options: crate::dataset::WindowOptions,
    encoder: Option<&TextEncoder>,
) -> Result<SplitData> {
    let mut corpus: Option<MotionCorpus> = None;
    let mut ranges = Vec::with_capacity(sources.len());
    let mut captions: Option<CaptionBank> = None;
    for &(dir, weight) in sources {
        let part = MotionCorpus::load(dir, split, options.future)?;
        let bank = encoder
            .map(|e| CaptionBank::new_cached(&part, e, Some(&dir.root().join(CAPTION_CACHE))))
            .transpose()?;
        match (captions.as_mut(), bank) {
            (Some(all), Some(bank)) => all.per_clip.extend(bank.per_clip),
            (None, bank) => captions = bank,
            (Some(_), None) => {}
        }
        let all = corpus.get_or_insert_with(|| MotionCorpus {
            clips: Vec::new(),
            mean: part.mean.clone(),
            std: part.std.clone(),
        });
        let start = all.clips.len();
        all.clips.extend(part.clips);
        ranges.push((start..all.clips.len(), weight));
    }
    let corpus = corpus.ok_or_else(|| crate::ExecutorError::input("--data", "no directory"))?;
    let sampler = WindowSampler::mixture(&corpus, options, &ranges)?;
    Ok(SplitData {
        corpus,
        sampler,
        captions,
    })
}
