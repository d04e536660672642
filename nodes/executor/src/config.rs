//! Model, diffusion and training hyperparameters, loaded from `config/executor/*.yaml`.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::{ExecutorError, Result};

/// Size of one transformer stack (VAE encoder/decoder or denoiser).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TransformerConfig {
    /// Model width.
    pub hidden: usize,
    /// Feed-forward inner width.
    pub ffn: usize,
    /// Attention heads (must divide `hidden`).
    pub heads: usize,
    /// Number of layers (long skips pair layer i with layer n-1-i).
    pub layers: usize,
}

/// The DDPM noise schedule and DDIM sampling settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiffusionConfig {
    /// Number of forward-process steps T.
    pub train_timesteps: usize,
    /// First beta of the scaled-linear schedule.
    pub beta_start: f64,
    /// Last beta of the scaled-linear schedule.
    pub beta_end: f64,
    /// DDIM steps at inference.
    pub sample_steps: usize,
    /// Classifier-free guidance scale.
    pub guidance_scale: f64,
    /// Probability of dropping the caption and control condition in training.
    pub cond_dropout: f64,
}

/// Everything that fixes the shapes and behaviour of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelConfig {
    /// Dimension of one motion frame (263 for HumanML3D features).
    pub feature_dim: usize,
    /// Frames covered by one latent token (F/L).
    pub frames_per_token: usize,
    /// Dimension of one latent token.
    pub latent_dim: usize,
    /// Dimension of the caption embedding (384 for MiniLM).
    pub text_dim: usize,
    /// Executed-motion prefix length in frames.
    pub prefix_frames: usize,
    /// Generated motion length in frames.
    pub future_frames: usize,
    /// Weight of the KL term in the VAE loss.
    pub kl_weight: f64,
    /// VAE encoder and decoder stacks.
    pub vae: TransformerConfig,
    /// Denoiser stack.
    pub denoiser: TransformerConfig,
    /// Noise schedule and sampler.
    pub diffusion: DiffusionConfig,
}

/// Optimiser settings of the training step functions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainConfig {
    /// Peak learning rate.
    pub learning_rate: f64,
    /// Steps of linear warm-up from 0 to the peak.
    pub warmup_steps: usize,
    /// Total steps; the cosine decay reaches 0 here.
    pub total_steps: usize,
    /// Global gradient-norm clipping threshold.
    pub grad_clip: f64,
    /// Seed of initialisation, noise and condition dropout.
    pub seed: u64,
}

/// A whole `config/executor/*.yaml` file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExecutorConfig {
    /// Model shapes and diffusion.
    pub model: ModelConfig,
    /// Optimiser.
    pub training: TrainConfig,
}

impl ExecutorConfig {
    /// Reads and validates a YAML config file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| ExecutorError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_yaml(&text, &path.display().to_string())
    }

    /// Parses and validates YAML text; `origin` names it in errors.
    pub fn from_yaml(text: &str, origin: &str) -> Result<Self> {
        let config: Self = serde_yaml::from_str(text).map_err(|e| ExecutorError::Config {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        config.validate(origin)?;
        Ok(config)
    }

    /// Checks the values that the model relies on; errors name the field.
    pub fn validate(&self, origin: &str) -> Result<()> {
        let fail = |message: String| {
            Err(ExecutorError::Config {
                origin: origin.to_string(),
                message,
            })
        };
        let m = &self.model;
        for (name, value) in [
            ("model.feature_dim", m.feature_dim),
            ("model.frames_per_token", m.frames_per_token),
            ("model.latent_dim", m.latent_dim),
            ("model.text_dim", m.text_dim),
            ("model.prefix_frames", m.prefix_frames),
            ("model.future_frames", m.future_frames),
            (
                "model.diffusion.train_timesteps",
                m.diffusion.train_timesteps,
            ),
            ("model.diffusion.sample_steps", m.diffusion.sample_steps),
        ] {
            if value == 0 {
                return fail(format!("{name} must be positive"));
            }
        }
        for (name, frames) in [
            ("model.prefix_frames", m.prefix_frames),
            ("model.future_frames", m.future_frames),
        ] {
            if frames % m.frames_per_token != 0 {
                return fail(format!(
                    "{name} = {frames} is not a multiple of model.frames_per_token = {}",
                    m.frames_per_token
                ));
            }
        }
        for (name, t) in [("model.vae", &m.vae), ("model.denoiser", &m.denoiser)] {
            if t.hidden == 0 || t.ffn == 0 || t.heads == 0 || t.layers == 0 {
                return fail(format!(
                    "{name}: hidden, ffn, heads and layers must be positive"
                ));
            }
            if t.hidden % t.heads != 0 {
                return fail(format!(
                    "{name}.heads = {} does not divide {name}.hidden = {}",
                    t.heads, t.hidden
                ));
            }
        }
        let d = &m.diffusion;
        if d.sample_steps > d.train_timesteps {
            return fail("model.diffusion.sample_steps exceeds train_timesteps".into());
        }
        if !(0.0 < d.beta_start && d.beta_start <= d.beta_end && d.beta_end < 1.0) {
            return fail("model.diffusion: need 0 < beta_start <= beta_end < 1".into());
        }
        if !(0.0..1.0).contains(&d.cond_dropout) {
            return fail("model.diffusion.cond_dropout must be in [0, 1)".into());
        }
        let t = &self.training;
        if !(t.learning_rate > 0.0 && t.grad_clip > 0.0 && t.total_steps > 0) {
            return fail(
                "training: learning_rate, grad_clip and total_steps must be positive".into(),
            );
        }
        Ok(())
    }
}
