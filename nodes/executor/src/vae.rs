//! The causal transformer VAE: motion frames (B, F, D) ↔ latent tokens (B, F/k, latent_dim).

use candle_core::{Module, Tensor, D};
use candle_nn::VarBuilder;

use crate::causal::{decoder_keys, encoder_keys, growing_window_mask, self_mask, times, TimeKey};
use crate::config::ModelConfig;
use crate::layers::{linear, sinusoidal, AttentionInputs, Linear, SkipTransformer};
use crate::rng::SeededRng;
use crate::{ExecutorError, Result};

/// Gaussian posterior of the encoder, per latent token.
#[derive(Debug, Clone)]
pub struct Posterior {
    /// Mean (B, L, latent_dim).
    pub mean: Tensor,
    /// Log-variance (B, L, latent_dim).
    pub logvar: Tensor,
}

impl Posterior {
    /// A reparameterised sample `mean + exp(logvar/2)·ε`.
    pub fn sample(&self, rng: &mut SeededRng) -> Result<Tensor> {
        self.sample_with(&rng.randn(self.mean.shape(), self.mean.device())?)
    }

    /// `mean + exp(logvar/2)·eps` for given standard normal noise of the mean's shape.
    pub fn sample_with(&self, eps: &Tensor) -> Result<Tensor> {
        Ok((&self.mean + (self.logvar.affine(0.5, 0.0)?.exp()? * eps)?)?)
    }

    /// KL divergence to N(0, I), averaged over all elements.
    pub fn kl(&self) -> Result<Tensor> {
        let var = self.logvar.exp()?;
        let term = ((self.mean.sqr()? + var)? - &self.logvar)?.affine(0.5, -0.5)?;
        Ok(term.mean_all()?)
    }
}

/// Causal VAE with skip-transformer encoder and decoder.
#[derive(Debug, Clone)]
pub struct CausalVae {
    frame_in: Linear,
    latent_query: Tensor,
    encoder: SkipTransformer,
    to_posterior: Linear,
    latent_in: Linear,
    frame_query: Tensor,
    decoder: SkipTransformer,
    frame_out: Linear,
    type_embedding: Tensor,
    hidden: usize,
    frames_per_token: usize,
    feature_dim: usize,
    latent_dim: usize,
}

impl CausalVae {
    /// Creates the VAE parameters under `vb`.
    pub fn new(cfg: &ModelConfig, vb: VarBuilder) -> Result<Self> {
        let h = cfg.vae.hidden;
        let embed = candle_nn::Init::Randn {
            mean: 0.0,
            stdev: 0.02,
        };
        Ok(Self {
            frame_in: linear(cfg.feature_dim, h, vb.pp("frame_in"))?,
            latent_query: vb.get_with_hints((1, 1, h), "latent_query", embed)?,
            encoder: SkipTransformer::new(&cfg.vae, false, vb.pp("encoder"))?,
            to_posterior: linear(h, 2 * cfg.latent_dim, vb.pp("to_posterior"))?,
            latent_in: linear(cfg.latent_dim, h, vb.pp("latent_in"))?,
            frame_query: vb.get_with_hints((1, 1, h), "frame_query", embed)?,
            decoder: SkipTransformer::new(&cfg.vae, true, vb.pp("decoder"))?,
            frame_out: linear(h, cfg.feature_dim, vb.pp("frame_out"))?,
            type_embedding: vb.get_with_hints((2, h), "type_embedding", embed)?,
            hidden: h,
            frames_per_token: cfg.frames_per_token,
            feature_dim: cfg.feature_dim,
            latent_dim: cfg.latent_dim,
        })
    }

    /// Sinusoidal time embedding plus the frame/latent type embedding, (1, T, H).
    fn positions(&self, keys: &[TimeKey]) -> Result<Tensor> {
        let pos = sinusoidal(&times(keys), self.hidden, self.type_embedding.device())?;
        let ranks: Vec<u32> = keys.iter().map(|k| k.rank as u32).collect();
        let ranks = Tensor::new(ranks.as_slice(), self.type_embedding.device())?;
        Ok((pos + self.type_embedding.index_select(&ranks, 0)?)?.unsqueeze(0)?)
    }

    /// Encodes frames (B, F, D), F a multiple of `frames_per_token`; token l sees only
    /// frames before the end of its window.
    pub fn encode(&self, frames: &Tensor) -> Result<Posterior> {
        let (b, f, d) = frames.dims3()?;
        if d != self.feature_dim || f == 0 || f % self.frames_per_token != 0 {
            return Err(ExecutorError::input(
                "frames",
                format!(
                    "shape ({b}, {f}, {d}) needs a positive multiple of {} frames of {} features",
                    self.frames_per_token, self.feature_dim
                ),
            ));
        }
        let tokens = f / self.frames_per_token;
        let keys = encoder_keys(f, self.frames_per_token);
        let queries = self.latent_query.broadcast_as((b, tokens, self.hidden))?;
        let x = Tensor::cat(&[&self.frame_in.forward(frames)?, &queries], 1)?;
        let x = x.broadcast_add(&self.positions(&keys)?)?;
        let mask = self_mask(&keys, frames.device())?;
        let y = self.encoder.forward(
            &x,
            AttentionInputs {
                self_mask: Some(&mask),
                cross: None,
            },
        )?;
        let stats = self.to_posterior.forward(&y.narrow(1, f, tokens)?)?;
        Ok(Posterior {
            mean: stats.narrow(D::Minus1, 0, self.latent_dim)?,
            logvar: stats
                .narrow(D::Minus1, self.latent_dim, self.latent_dim)?
                .clamp(-30f32, 20f32)?,
        })
    }

    /// Decodes latent tokens (B, L, latent_dim) into frames (B, L·k, D); frame t sees only
    /// the tokens 0..=t/k, so a prefix of tokens always decodes to the same frames.
    pub fn decode(&self, latents: &Tensor) -> Result<Tensor> {
        let (b, tokens, ld) = latents.dims3()?;
        if ld != self.latent_dim || tokens == 0 {
            return Err(ExecutorError::input(
                "latents",
                format!(
                    "shape ({b}, {tokens}, {ld}) needs at least one token of {} dims",
                    self.latent_dim
                ),
            ));
        }
        let frames = tokens * self.frames_per_token;
        let keys = decoder_keys(tokens, self.frames_per_token);
        let pos = self.positions(&keys)?;
        let memory = self
            .latent_in
            .forward(latents)?
            .broadcast_add(&pos.narrow(1, 0, tokens)?)?;
        let queries = self.frame_query.broadcast_as((b, frames, self.hidden))?;
        let x = Tensor::cat(
            &[
                &memory,
                &queries.broadcast_add(&pos.narrow(1, tokens, frames)?)?,
            ],
            1,
        )?;
        let device = latents.device();
        let mask = self_mask(&keys, device)?;
        let window = growing_window_mask(&keys, tokens, self.frames_per_token, device)?;
        let y = self.decoder.forward(
            &x,
            AttentionInputs {
                self_mask: Some(&mask),
                cross: Some((&memory, Some(&window))),
            },
        )?;
        Ok(self.frame_out.forward(&y.narrow(1, tokens, frames)?)?)
    }
}
