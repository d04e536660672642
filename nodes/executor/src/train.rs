//! Training step functions for the VAE and the denoiser: AdamW (β 0.9/0.999, ε 1e-8, no
//! weight decay), linear warm-up then cosine decay, global gradient clipping, seeded noise.
//! The optimiser state (step, moments, noise generator) can be exported and restored, so a
//! run resumes exactly where a checkpoint left it.

use std::collections::HashMap;

use candle_core::{backprop::GradStore, Tensor, Var};
use candle_nn::VarMap;

use crate::config::TrainConfig;
use crate::control::{pack_batch, ControlInput};
use crate::denoiser::Condition;
use crate::model::{check_finite, ExecutorModel};
use crate::rng::SeededRng;
use crate::Result;

/// Learning rate at `step`: linear warm-up to the peak, then cosine decay to 0 at `total_steps`.
pub fn learning_rate(cfg: &TrainConfig, step: usize) -> f64 {
    if step < cfg.warmup_steps {
        return cfg.learning_rate * (step + 1) as f64 / cfg.warmup_steps as f64;
    }
    let span = cfg.total_steps.saturating_sub(cfg.warmup_steps).max(1);
    let progress = ((step - cfg.warmup_steps) as f64 / span as f64).min(1.0);
    cfg.learning_rate * 0.5 * (1.0 + (std::f64::consts::PI * progress).cos())
}

/// What one training step measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    /// The optimised loss.
    pub loss: f32,
    /// Global gradient norm before clipping.
    pub grad_norm: f32,
    /// Learning rate used.
    pub learning_rate: f64,
}

/// One training batch of the denoiser (normalised features).
#[derive(Debug, Clone)]
pub struct DenoiserBatch {
    /// Executed-motion prefix (B, F_a, D).
    pub executed: Tensor,
    /// Motion to generate (B, F_f, D).
    pub future: Tensor,
    /// Caption embeddings (B, text_dim).
    pub caption: Tensor,
    /// Control parameters, one per sample.
    pub controls: Vec<ControlInput>,
}

const BETA1: f64 = 0.9;
const BETA2: f64 = 0.999;
const EPSILON: f64 = 1e-8;

/// AdamW without weight decay (the paper's setting) with its schedule over one parameter
/// set. Written out here rather than candle's `AdamW`, whose moments are private, so that
/// they can be checkpointed.
struct ScheduledAdamW {
    /// Parameters sorted by name, so the order does not depend on hash-map order.
    vars: Vec<(String, Var)>,
    first_moment: Vec<Tensor>,
    second_moment: Vec<Tensor>,
    step: usize,
}

/// The variables of a var map sorted by name, so their order does not depend on hash-map
/// order.
pub fn sorted_vars(vars: &VarMap) -> Vec<(String, Var)> {
    let mut vars: Vec<(String, Var)> = vars
        .data()
        .lock()
        .expect("var map mutex poisoned")
        .iter()
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    vars.sort_by(|a, b| a.0.cmp(&b.0));
    vars
}

impl ScheduledAdamW {
    fn new(vars: &VarMap) -> Result<Self> {
        let vars = sorted_vars(vars);
        let zeros = vars
            .iter()
            .map(|(_, v)| v.as_tensor().zeros_like())
            .collect::<candle_core::Result<Vec<_>>>()?;
        Ok(Self {
            first_moment: zeros.clone(),
            second_moment: zeros,
            vars,
            step: 0,
        })
    }

    /// Backpropagates `loss`, clips the global gradient norm and applies one update.
    fn step(&mut self, loss: &Tensor, cfg: &TrainConfig) -> Result<StepReport> {
        let mut grads = loss.backward()?;
        let vars: Vec<Var> = self.vars.iter().map(|(_, v)| v.clone()).collect();
        let grad_norm = clip_gradients(&mut grads, &vars, cfg.grad_clip)?;
        let lr = learning_rate(cfg, self.step);
        self.step += 1;
        let t = self.step as i32;
        let (scale_m, scale_v) = (1.0 / (1.0 - BETA1.powi(t)), 1.0 / (1.0 - BETA2.powi(t)));
        for (i, (_, var)) in self.vars.iter().enumerate() {
            let Some(g) = grads.get(var.as_tensor()) else {
                continue;
            };
            let m = ((&self.first_moment[i] * BETA1)? + (g * (1.0 - BETA1))?)?;
            let v = ((&self.second_moment[i] * BETA2)? + (g.sqr()? * (1.0 - BETA2))?)?;
            let update = ((&m * scale_m)? / ((&v * scale_v)?.sqrt()? + EPSILON)?)?;
            var.set(&var.as_tensor().sub(&(update * lr)?)?)?;
            self.first_moment[i] = m;
            self.second_moment[i] = v;
        }
        Ok(StepReport {
            loss: loss.to_scalar::<f32>()?,
            grad_norm,
            learning_rate: lr,
        })
    }

    /// The moments as named tensors (`<prefix>m.<var>`, `<prefix>v.<var>`).
    fn export(&self, prefix: &str, out: &mut Vec<(String, Tensor)>) {
        for (i, (name, _)) in self.vars.iter().enumerate() {
            out.push((format!("{prefix}m.{name}"), self.first_moment[i].clone()));
            out.push((format!("{prefix}v.{name}"), self.second_moment[i].clone()));
        }
    }

    /// Restores the moments written by [`Self::export`]; names a missing or mis-shaped one.
    fn restore(
        &mut self,
        prefix: &str,
        tensors: &HashMap<String, Tensor>,
        step: usize,
    ) -> std::result::Result<(), String> {
        for (i, (name, var)) in self.vars.iter().enumerate() {
            for (kind, slot) in [
                ("m", &mut self.first_moment[i]),
                ("v", &mut self.second_moment[i]),
            ] {
                let key = format!("{prefix}{kind}.{name}");
                let value = tensors
                    .get(&key)
                    .ok_or_else(|| format!("optimiser tensor {key} is missing"))?;
                if value.shape() != var.shape() {
                    return Err(format!(
                        "optimiser tensor {key} has shape {:?}, the model needs {:?}",
                        value.dims(),
                        var.dims()
                    ));
                }
                *slot = value.clone();
            }
        }
        self.step = step;
        Ok(())
    }
}

/// Scales all gradients of `vars` so that their global L2 norm is at most `max_norm`;
/// returns the norm before clipping.
pub fn clip_gradients(grads: &mut GradStore, vars: &[Var], max_norm: f64) -> Result<f32> {
    let mut total = 0f64;
    for var in vars {
        if let Some(g) = grads.get(var.as_tensor()) {
            total += g.sqr()?.sum_all()?.to_scalar::<f32>()? as f64;
        }
    }
    let norm = total.sqrt();
    if norm > max_norm {
        let scale = max_norm / (norm + 1e-6);
        for var in vars {
            if let Some(g) = grads.remove(var.as_tensor()) {
                grads.insert(var.as_tensor(), (g * scale)?);
            }
        }
    }
    Ok(norm as f32)
}

/// Optimiser state of the VAE and the denoiser, and the seeded generator of training noise.
pub struct Trainer {
    config: TrainConfig,
    vae: ScheduledAdamW,
    denoiser: ScheduledAdamW,
    rng: SeededRng,
}

impl Trainer {
    /// Creates optimisers over the model's parameters, seeded by `config.training.seed`.
    pub fn new(model: &ExecutorModel) -> Result<Self> {
        let config = model.config.training.clone();
        Ok(Self {
            vae: ScheduledAdamW::new(&model.vae_vars)?,
            denoiser: ScheduledAdamW::new(&model.denoiser_vars)?,
            rng: SeededRng::new(config.seed.wrapping_add(2)),
            config,
        })
    }

    /// The VAE loss of normalised frames (B, F, D): reconstruction MSE + kl_weight·KL.
    pub fn vae_loss(&mut self, model: &ExecutorModel, frames: &Tensor) -> Result<Tensor> {
        vae_loss(model, frames, &mut self.rng)
    }

    /// One VAE update on normalised frames (B, F, D).
    pub fn train_vae_step(&mut self, model: &ExecutorModel, frames: &Tensor) -> Result<StepReport> {
        let loss = self.vae_loss(model, frames)?;
        self.vae_update(&loss)
    }

    /// One VAE update that minimises `loss` (a VAE loss computed by the caller).
    pub fn vae_update(&mut self, loss: &Tensor) -> Result<StepReport> {
        self.vae.step(loss, &self.config)
    }

    /// One denoiser update that minimises `loss` (a denoiser loss computed by the caller).
    pub fn denoiser_update(&mut self, loss: &Tensor) -> Result<StepReport> {
        self.denoiser.step(loss, &self.config)
    }

    /// The ε-prediction loss of a batch: the VAE (not trained here) encodes prefix and future
    /// to latent means, the future is noised at a random timestep, and the caption and
    /// control are dropped with probability `cond_dropout`.
    pub fn denoiser_loss(
        &mut self,
        model: &ExecutorModel,
        batch: &DenoiserBatch,
    ) -> Result<Tensor> {
        denoiser_loss(model, batch, &mut self.rng)
    }

    /// One denoiser update.
    pub fn train_denoiser_step(
        &mut self,
        model: &ExecutorModel,
        batch: &DenoiserBatch,
    ) -> Result<StepReport> {
        let loss = self.denoiser_loss(model, batch)?;
        self.denoiser_update(&loss)
    }

    /// The optimiser state of both stacks: tensors (moments) and metadata (steps, noise
    /// generator), for [`Trainer::restore`].
    pub fn state(&self) -> TrainerState {
        let mut tensors = Vec::new();
        self.vae.export("vae.", &mut tensors);
        self.denoiser.export("denoiser.", &mut tensors);
        TrainerState {
            tensors,
            vae_step: self.vae.step,
            denoiser_step: self.denoiser.step,
            rng_state: self.rng.state(),
        }
    }

    /// Restores a state from [`Trainer::state`] (possibly read back from disk); the error
    /// names the missing or mis-shaped tensor.
    pub fn restore(
        &mut self,
        tensors: &HashMap<String, Tensor>,
        vae_step: usize,
        denoiser_step: usize,
        rng_state: u64,
    ) -> std::result::Result<(), String> {
        self.vae.restore("vae.", tensors, vae_step)?;
        self.denoiser.restore("denoiser.", tensors, denoiser_step)?;
        self.rng = SeededRng::from_state(rng_state);
        Ok(())
    }

    /// Updates applied to the VAE so far.
    pub fn vae_steps(&self) -> usize {
        self.vae.step
    }

    /// Updates applied to the denoiser so far.
    pub fn denoiser_steps(&self) -> usize {
        self.denoiser.step
    }
}

/// What [`Trainer::state`] exports.
#[derive(Debug, Clone)]
pub struct TrainerState {
    /// AdamW moments, `vae.m.<var>`, `vae.v.<var>`, `denoiser.m.<var>`, ...
    pub tensors: Vec<(String, Tensor)>,
    /// VAE updates so far.
    pub vae_step: usize,
    /// Denoiser updates so far.
    pub denoiser_step: usize,
    /// State of the training-noise generator.
    pub rng_state: u64,
}

/// The VAE loss of normalised frames (B, F, D): reconstruction MSE + kl_weight·KL, with the
/// posterior sample drawn from `rng`.
pub fn vae_loss(model: &ExecutorModel, frames: &Tensor, rng: &mut SeededRng) -> Result<Tensor> {
    check_finite("frames", frames)?;
    let posterior = model.vae.encode(frames)?;
    let eps = rng.randn(posterior.mean.shape(), posterior.mean.device())?;
    vae_loss_of(model, frames, &posterior, &eps)
}

/// The VAE loss with the posterior's reparameterisation noise `eps` given (B, L, latent_dim).
pub fn vae_loss_given(model: &ExecutorModel, frames: &Tensor, eps: &Tensor) -> Result<Tensor> {
    vae_loss_of(model, frames, &model.vae.encode(frames)?, eps)
}

fn vae_loss_of(
    model: &ExecutorModel,
    frames: &Tensor,
    posterior: &crate::vae::Posterior,
    eps: &Tensor,
) -> Result<Tensor> {
    let z = posterior.sample_with(eps)?;
    let recon = candle_nn::loss::mse(&model.vae.decode(&z)?, frames)?;
    Ok((recon + (posterior.kl()? * model.config.model.kl_weight)?)?)
}

pub fn denoiser_loss(
    model: &ExecutorModel,
    batch: &DenoiserBatch,
    rng: &mut SeededRng,
) -> Result<Tensor> {
    for (name, t) in [
        ("executed", &batch.executed),
        ("future", &batch.future),
        ("caption", &batch.caption),
    ] {
        check_finite(name, t)?;
    }
    let device = model.device();
    let (values, masks) = pack_batch(&batch.controls, device)?;
    let executed = model.vae.encode(&batch.executed)?.mean.detach();
    let x0 = model.vae.encode(&batch.future)?.mean.detach();
    let b = x0.dim(0)?;
    let t: Vec<usize> = (0..b).map(|_| rng.below(model.schedule.len())).collect();
    let noise = rng.randn(x0.shape(), device)?;
    let noisy = model.schedule.add_noise(&x0, &noise, &t)?;
    let dropout = model.config.model.diffusion.cond_dropout;
    let keep: Vec<f32> = (0..b)
        .map(|_| if rng.uniform() < dropout { 0.0 } else { 1.0 })
        .collect();
    let keep = Tensor::from_vec(keep, b, device)?;
    let t: Vec<f32> = t.iter().map(|&v| v as f32).collect();
    let cond = Condition {
        executed: &executed,
        caption: &batch.caption,
        control_values: &values,
        control_masks: &masks,
        keep: &keep,
    };
    denoiser_loss_given(model, &noisy, &t, cond, &noise)
}

/// The ε-prediction loss of noisy latents (B, L_f, latent_dim) at timesteps `t` whose
/// injected noise was `noise`.
pub fn denoiser_loss_given(
    model: &ExecutorModel,
    noisy: &Tensor,
    t: &[f32],
    cond: Condition,
    noise: &Tensor,
) -> Result<Tensor> {
    let eps = model.denoiser.forward(noisy, t, cond)?;
    Ok(candle_nn::loss::mse(&eps, noise)?)
}
