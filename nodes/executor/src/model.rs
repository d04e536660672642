//! The executor model: VAE + denoiser + noise schedule + normalisation statistics, the
//! generation call (encode, DDIM with batched classifier-free guidance, joint decode).

use candle_core::{Device, Tensor};
use candle_nn::VarMap;

use crate::config::ExecutorConfig;
use crate::control::{pack_batch, ControlInput};
use crate::denoiser::{Condition, Denoiser};
use crate::diffusion::NoiseSchedule;
use crate::guidance::{ControlObjective, Guidance};
use crate::params::SeededVars;
use crate::rng::SeededRng;
use crate::vae::CausalVae;
use crate::{ExecutorError, Result};

/// One generation call: raw (un-normalised) features; the batch is B everywhere.
#[derive(Debug, Clone, Copy)]
pub struct GenerationRequest<'a> {
    /// Executed motion M_a (B, F_a, D), F_a a multiple of frames_per_token.
    pub executed: &'a Tensor,
    /// Previously generated motion M_g (B, F_g, D) that the new motion continues.
    pub previous: &'a Tensor,
    /// Caption embeddings (B, text_dim).
    pub caption: &'a Tensor,
    /// Control parameters, one per sample.
    pub controls: &'a [ControlInput],
    /// Seed of the initial noise.
    pub seed: u64,
}

/// Which latents the VAE decodes the future from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Decoding {
    /// `[S_g : S_f]` jointly, so the future continues M_g (the paper's design).
    Joint,
    /// `S_f` alone (the ablation without joint decoding).
    FutureAlone,
}

/// The whole latent diffusion executor.
pub struct ExecutorModel {
    /// The configuration the model was built from.
    pub config: ExecutorConfig,
    /// The causal VAE.
    pub vae: CausalVae,
    /// The ε-prediction denoiser.
    pub denoiser: Denoiser,
    /// Trainable VAE parameters.
    pub vae_vars: VarMap,
    /// Trainable denoiser parameters.
    pub denoiser_vars: VarMap,
    /// The DDPM schedule.
    pub schedule: NoiseSchedule,
    mean: Tensor,
    std: Tensor,
    device: Device,
}

impl std::fmt::Debug for ExecutorModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExecutorModel")
            .field("config", &self.config)
            .finish_non_exhaustive()
    }
}

impl ExecutorModel {
    /// Builds a freshly initialised model (seed `config.training.seed`) with identity
    /// normalisation (mean 0, std 1).
    pub fn new(config: ExecutorConfig, device: &Device) -> Result<Self> {
        config.validate("model")?;
        let m = &config.model;
        let vae_vars = VarMap::new();
        let denoiser_vars = VarMap::new();
        let seed = config.training.seed;
        let vae = CausalVae::new(m, SeededVars::new(vae_vars.clone(), seed).builder(device))?;
        let denoiser = Denoiser::new(
            m,
            SeededVars::new(denoiser_vars.clone(), seed.wrapping_add(1)).builder(device),
        )?;
        Ok(Self {
            schedule: NoiseSchedule::new(&m.diffusion),
            mean: Tensor::zeros((1, 1, m.feature_dim), candle_core::DType::F32, device)?,
            std: Tensor::ones((1, 1, m.feature_dim), candle_core::DType::F32, device)?,
            device: device.clone(),
            vae,
            denoiser,
            vae_vars,
            denoiser_vars,
            config,
        })
    }

    /// Copies the denoiser weights of `other` (same denoiser config) into this model, e.g.
    /// to warm-start a denoiser behind a retrained VAE.
    pub fn copy_denoiser_from(&mut self, other: &ExecutorModel) -> Result<()> {
        if self.config.model.denoiser != other.config.model.denoiser {
            return Err(ExecutorError::input(
                "denoiser",
                "the two models' denoiser configs differ",
            ));
        }
        let theirs: std::collections::HashMap<String, Tensor> =
            crate::train::sorted_vars(&other.denoiser_vars)
                .into_iter()
                .map(|(name, var)| (name, var.as_tensor().clone()))
                .collect();
        for (name, var) in crate::train::sorted_vars(&self.denoiser_vars) {
            let value = theirs.get(&name).ok_or_else(|| {
                ExecutorError::input("denoiser", format!("parameter {name} is missing"))
            })?;
            var.set(value)?;
        }
        Ok(())
    }

    /// The device the model lives on.
    pub fn device(&self) -> &Device {
        &self.device
    }

    /// Sets the feature normalisation (HumanML3D `Mean.npy`/`Std.npy`); std must be positive.
    pub fn set_normalisation(&mut self, mean: &[f32], std: &[f32]) -> Result<()> {
        let d = self.config.model.feature_dim;
        if mean.len() != d || std.len() != d {
            return Err(ExecutorError::input(
                "normalisation",
                format!(
                    "mean has {} and std {} values, expected {d}",
                    mean.len(),
                    std.len()
                ),
            ));
        }
        if let Some(i) = std.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(ExecutorError::input(
                format!("normalisation.std[{i}]"),
                format!("{} is not a positive number", std[i]),
            ));
        }
        if let Some(i) = mean.iter().position(|m| !m.is_finite()) {
            return Err(ExecutorError::input(
                format!("normalisation.mean[{i}]"),
                "not finite",
            ));
        }
        self.mean = Tensor::from_slice(mean, (1, 1, d), &self.device)?;
        self.std = Tensor::from_slice(std, (1, 1, d), &self.device)?;
        Ok(())
    }

    /// The normalisation statistics (mean, std) as (1, 1, D) tensors.
    pub fn normalisation(&self) -> (&Tensor, &Tensor) {
        (&self.mean, &self.std)
    }

    /// Raw features → normalised model space.
    pub fn normalise(&self, frames: &Tensor) -> Result<Tensor> {
        Ok(frames.broadcast_sub(&self.mean)?.broadcast_div(&self.std)?)
    }

    /// Normalised model space → raw features.
    pub fn denormalise(&self, frames: &Tensor) -> Result<Tensor> {
        Ok(frames.broadcast_mul(&self.std)?.broadcast_add(&self.mean)?)
    }

    /// Generates the next `future_frames` raw frames (B, F_f, D): encodes M_a and M_g,
    /// denoises S_f with DDIM and classifier-free guidance (conditional and unconditional
    /// passes batched in one forward), and decodes `[S_g : S_f]` jointly.
    pub fn generate(&self, req: &GenerationRequest) -> Result<Tensor> {
        self.generate_decoding(req, Decoding::Joint)
    }

    /// [`ExecutorModel::generate`] with a choice of what the future is decoded with.
    pub fn generate_decoding(&self, req: &GenerationRequest, decoding: Decoding) -> Result<Tensor> {
        self.generate_guided(req, decoding, Guidance::OFF)
    }

    /// [`ExecutorModel::generate_decoding`] with guidance towards the controls' targets
    /// ([`crate::guidance`]): at each DDIM step the predicted clean latents take
    /// `guidance.iterations` gradient steps on the control error of their decoded joints.
    pub fn generate_guided(
        &self,
        req: &GenerationRequest,
        decoding: Decoding,
        guidance: Guidance,
    ) -> Result<Tensor> {
        let m = &self.config.model;
        for (name, t) in [
            ("executed", req.executed),
            ("previous", req.previous),
            ("caption", req.caption),
        ] {
            check_finite(name, t)?;
        }
        let b = req.executed.dim(0)?;
        if req.controls.len() != b || req.previous.dim(0)? != b {
            return Err(ExecutorError::input(
                "controls",
                format!(
                    "{} controls and {} previous motions for a batch of {b}",
                    req.controls.len(),
                    req.previous.dim(0)?
                ),
            ));
        }
        let (values, masks) = pack_batch(req.controls, &self.device)?;
        let executed = self.vae.encode(&self.normalise(req.executed)?)?.mean;
        let previous = self.vae.encode(&self.normalise(req.previous)?)?.mean;
        let future_tokens = m.future_frames / m.frames_per_token;
        let mut rng = SeededRng::new(req.seed);
        let mut x = rng.randn((b, future_tokens, m.latent_dim), &self.device)?;
        let twice = |t: &Tensor| Tensor::cat(&[t, t], 0);
        let (executed2, caption2, values2, masks2) = (
            twice(&executed)?,
            twice(req.caption)?,
            twice(&values)?,
            twice(&masks)?,
        );
        let keep: Vec<f32> = (0..2 * b).map(|i| if i < b { 1.0 } else { 0.0 }).collect();
        let keep = Tensor::from_vec(keep, 2 * b, &self.device)?;
        let cond = Condition {
            executed: &executed2,
            caption: &caption2,
            control_values: &values2,
            control_masks: &masks2,
            keep: &keep,
        };
        let objective = if guidance.is_on() {
            let anchors = req
                .previous
                .narrow(1, req.previous.dim(1)? - 1, 1)?
                .squeeze(1)?;
            Some(ControlObjective::new(&anchors, req.controls)?).filter(|o| !o.is_empty())
        } else {
            None
        };
        let timesteps = self.schedule.ddim_timesteps(m.diffusion.sample_steps);
        let w = m.diffusion.guidance_scale;
        for (i, &t) in timesteps.iter().enumerate() {
            let eps = self
                .denoiser
                .forward(&twice(&x)?, &vec![t as f32; 2 * b], cond)?;
            let (eps_c, eps_u) = (eps.narrow(0, 0, b)?, eps.narrow(0, b, b)?);
            let guided = (&eps_u + ((eps_c - &eps_u)? * w)?)?;
            let prev = timesteps.get(i + 1).copied();
            let guide_here = i + guidance.last_steps >= timesteps.len();
            x = match &objective {
                Some(objective) if guide_here => {
                    let x0 = self.schedule.predict_x0(&x, &guided, t)?;
                    let x0 = self.descend(x0, &previous, decoding, objective, guidance)?;
                    self.schedule.ddim_from_x0(&x0, &guided, prev)?
                }
                _ => self.schedule.ddim_step(&x, &guided, t, prev)?,
            };
        }
        self.decode_future(&self.vae, &x, &previous, decoding)
    }

    /// Raw future frames (B, F_f, D) decoded by `vae` from future latents `x`, after the
    /// previous latents where `decoding` is joint.
    fn decode_future(
        &self,
        vae: &CausalVae,
        x: &Tensor,
        previous: &Tensor,
        decoding: Decoding,
    ) -> Result<Tensor> {
        let m = &self.config.model;
        let (latents, skip) = match decoding {
            Decoding::Joint => (
                Tensor::cat(&[previous, x], 1)?,
                previous.dim(1)? * m.frames_per_token,
            ),
            Decoding::FutureAlone => (x.clone(), 0),
        };
        let frames = vae.decode(&latents)?;
        self.denormalise(&frames.narrow(1, skip, m.future_frames)?)
    }

    /// The VAE with its weights as constants (sharing their storage), so that a backward
    /// pass through it computes the gradient of its input only.
    fn frozen_vae(&self) -> Result<CausalVae> {
        let weights: std::collections::HashMap<String, Tensor> =
            crate::train::sorted_vars(&self.vae_vars)
                .into_iter()
                .map(|(name, var)| (name, var.as_tensor().detach()))
                .collect();
        let vb =
            candle_nn::VarBuilder::from_tensors(weights, candle_core::DType::F32, &self.device);
        CausalVae::new(&self.config.model, vb)
    }

    /// Gradient steps on clean latents x0 down the control error of their decoded future.
    /// Each sample takes a Polyak step: the fraction `guidance.rate` of the way to where the
    /// linearised error is zero (its error over its squared gradient norm), at most
    /// `guidance.max_step` long, so the step size needs no tuning per signal or unit.
    fn descend(
        &self,
        mut x0: Tensor,
        previous: &Tensor,
        decoding: Decoding,
        objective: &ControlObjective,
        guidance: Guidance,
    ) -> Result<Tensor> {
        let vae = self.frozen_vae()?;
        for _ in 0..guidance.iterations {
            let var = candle_core::Var::from_tensor(&x0)?;
            let future = self.decode_future(&vae, var.as_tensor(), previous, decoding)?;
            let errors = objective.errors(&future)?;
            let grads = errors.sum_all()?.backward()?;
            let Some(grad) = grads.get(var.as_tensor()) else {
                break;
            };
            let norm2 = grad.sqr()?.sum_keepdim(2)?.sum_keepdim(1)?;
            let length = (errors.reshape(norm2.shape())? * guidance.rate)?
                .broadcast_div(&norm2.affine(1.0, 1e-12)?)?;
            // Cap the step's length |length · grad| at max_step.
            let cap = norm2
                .sqrt()?
                .affine(1.0, 1e-12)?
                .recip()?
                .affine(guidance.max_step, 0.0)?;
            let length = length.minimum(&cap)?;
            x0 = (x0 - grad.broadcast_mul(&length)?)?;
        }
        Ok(x0)
    }
}

/// Errors naming `name` if `t` holds a NaN or infinity.
pub fn check_finite(name: &str, t: &Tensor) -> Result<()> {
    let values = t
        .flatten_all()?
        .to_dtype(candle_core::DType::F32)?
        .to_vec1::<f32>()?;
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(ExecutorError::input(
            name,
            format!("non-finite value {} at flat index {i}", values[i]),
        )),
        None => Ok(()),
    }
}
