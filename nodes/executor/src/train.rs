//! Training step functions for the VAE and the denoiser: AdamW (β 0.9/0.999, ε 1e-8, no
//! weight decay), linear warm-up then cosine decay, global gradient clipping, seeded noise.

use candle_core::{backprop::GradStore, Tensor, Var};
use candle_nn::{AdamW, Optimizer, ParamsAdamW, VarMap};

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

/// An AdamW optimiser with its schedule over one parameter set.
struct ScheduledAdamW {
    vars: Vec<Var>,
    optimizer: AdamW,
    step: usize,
}

impl ScheduledAdamW {
    fn new(vars: &VarMap, cfg: &TrainConfig) -> Result<Self> {
        // Sorted by name so that the update order does not depend on hash-map order.
        let mut named: Vec<(String, Var)> = vars
            .data()
            .lock()
            .expect("var map mutex poisoned")
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        named.sort_by(|a, b| a.0.cmp(&b.0));
        let vars: Vec<Var> = named.into_iter().map(|(_, v)| v).collect();
        let params = ParamsAdamW {
            lr: learning_rate(cfg, 0),
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.0,
        };
        Ok(Self {
            optimizer: AdamW::new(vars.clone(), params)?,
            vars,
            step: 0,
        })
    }

    /// Backpropagates `loss`, clips the global gradient norm and applies one update.
    fn step(&mut self, loss: &Tensor, cfg: &TrainConfig) -> Result<StepReport> {
        let mut grads = loss.backward()?;
        let grad_norm = clip_gradients(&mut grads, &self.vars, cfg.grad_clip)?;
        let lr = learning_rate(cfg, self.step);
        self.optimizer.set_learning_rate(lr);
        self.optimizer.step(&grads)?;
        self.step += 1;
        Ok(StepReport {
            loss: loss.to_scalar::<f32>()?,
            grad_norm,
            learning_rate: lr,
        })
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
            vae: ScheduledAdamW::new(&model.vae_vars, &config)?,
            denoiser: ScheduledAdamW::new(&model.denoiser_vars, &config)?,
            rng: SeededRng::new(config.seed.wrapping_add(2)),
            config,
        })
    }

    /// The VAE loss of normalised frames (B, F, D): reconstruction MSE + kl_weight·KL.
    pub fn vae_loss(&mut self, model: &ExecutorModel, frames: &Tensor) -> Result<Tensor> {
        check_finite("frames", frames)?;
        let posterior = model.vae.encode(frames)?;
        let z = posterior.sample(&mut self.rng)?;
        let recon = candle_nn::loss::mse(&model.vae.decode(&z)?, frames)?;
        Ok((recon + (posterior.kl()? * model.config.model.kl_weight)?)?)
    }

    /// One VAE update on normalised frames (B, F, D).
    pub fn train_vae_step(&mut self, model: &ExecutorModel, frames: &Tensor) -> Result<StepReport> {
        let loss = self.vae_loss(model, frames)?;
        self.vae.step(&loss, &self.config)
    }

    /// The ε-prediction loss of a batch: the VAE (not trained here) encodes prefix and future
    /// to latent means, the future is noised at a random timestep, and the caption and
    /// control are dropped with probability `cond_dropout`.
    pub fn denoiser_loss(
        &mut self,
        model: &ExecutorModel,
        batch: &DenoiserBatch,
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
        let t: Vec<usize> = (0..b)
            .map(|_| self.rng.below(model.schedule.len()))
            .collect();
        let noise = self.rng.randn(x0.shape(), device)?;
        let noisy = model.schedule.add_noise(&x0, &noise, &t)?;
        let dropout = model.config.model.diffusion.cond_dropout;
        let keep: Vec<f32> = (0..b)
            .map(|_| {
                if self.rng.uniform() < dropout {
                    0.0
                } else {
                    1.0
                }
            })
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
        let eps = model.denoiser.forward(&noisy, &t, cond)?;
        Ok(candle_nn::loss::mse(&eps, &noise)?)
    }

    /// One denoiser update.
    pub fn train_denoiser_step(
        &mut self,
        model: &ExecutorModel,
        batch: &DenoiserBatch,
    ) -> Result<StepReport> {
        let loss = self.denoiser_loss(model, batch)?;
        self.denoiser.step(&loss, &self.config)
    }
}
