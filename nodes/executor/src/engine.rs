//! The engine benchmark: fixed training problems that another engine can load and solve
//! (`scripts/engine_vs_torch.py` restates the model in PyTorch), and timed training steps
//! with their achieved GFLOP/s against the CPU's matrix-product peak.
//!
//! A fixed problem has every random input drawn here (frames, reparameterisation noise,
//! latents, timesteps, noise, conditions), so two engines given the same initial weights
//! must give the same loss and gradients, and the same losses over repeated updates.

use std::collections::HashMap;
use std::path::Path;
use std::time::Instant;

use candle_core::{Device, Tensor};

use crate::config::ModelConfig;
use crate::control::{pack_batch, ControlInput, KEY_JOINT_COUNT};
use crate::denoiser::Condition;
use crate::flops;
use crate::model::ExecutorModel;
use crate::rng::SeededRng;
use crate::train::{denoiser_loss_given, sorted_vars, vae_loss_given, DenoiserBatch, Trainer};
use crate::{ExecutorError, Result};

/// Which network a benchmark trains.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Network {
    /// The causal VAE (reconstruction + KL).
    Vae,
    /// The denoiser (ε-prediction), behind the frozen VAE's encoder.
    Denoiser,
}

/// A VAE problem: normalised frames (B, F, D) and the posterior noise (B, L, latent_dim).
#[derive(Debug, Clone)]
pub struct VaeProblem {
    /// Input frames.
    pub frames: Tensor,
    /// Reparameterisation noise.
    pub eps: Tensor,
}

/// A denoiser problem on latents: everything the ε-prediction loss takes.
#[derive(Debug, Clone)]
pub struct DenoiserProblem {
    /// Noisy future latents (B, L_f, latent_dim).
    pub noisy: Tensor,
    /// Executed-motion latents (B, L_a, latent_dim).
    pub executed: Tensor,
    /// Caption embeddings (B, text_dim), unit length.
    pub caption: Tensor,
    /// Packed control values (B, CONTROL_VALUES).
    pub control_values: Tensor,
    /// Packed control masks (B, CONTROL_SIGNALS).
    pub control_masks: Tensor,
    /// 1 to keep caption and control, 0 for the null condition (B).
    pub keep: Tensor,
    /// Timesteps, one per sample.
    pub t: Vec<f32>,
    /// The noise to predict (B, L_f, latent_dim).
    pub noise: Tensor,
}

fn random_controls(batch: usize, rng: &mut SeededRng) -> Vec<ControlInput> {
    let coin = |rng: &mut SeededRng| rng.uniform() < 0.5;
    (0..batch)
        .map(|_| {
            let mut c = ControlInput::default();
            if coin(rng) {
                c.location = Some([rng.normal() as f32, rng.normal() as f32]);
            }
            if coin(rng) {
                c.facing = Some(rng.normal() as f32);
            }
            if coin(rng) {
                c.speed = Some(rng.uniform() as f32);
            }
            for j in 0..KEY_JOINT_COUNT {
                if rng.uniform() < 0.2 {
                    c.key_joints[j] = Some([0, 1, 2].map(|_| rng.normal() as f32));
                }
            }
            c
        })
        .collect()
}

fn unit_rows(rows: usize, dim: usize, rng: &mut SeededRng, device: &Device) -> Result<Tensor> {
    let t = rng.randn((rows, dim), device)?;
    Ok(t.broadcast_div(&t.sqr()?.sum_keepdim(1)?.sqrt()?)?)
}

impl VaeProblem {
    /// Draws a problem of `batch` windows of the config's prefix + future frames.
    pub fn random(
        cfg: &ModelConfig,
        batch: usize,
        rng: &mut SeededRng,
        device: &Device,
    ) -> Result<Self> {
        let frames = cfg.prefix_frames + cfg.future_frames;
        Ok(Self {
            frames: rng.randn((batch, frames, cfg.feature_dim), device)?,
            eps: rng.randn(
                (batch, frames / cfg.frames_per_token, cfg.latent_dim),
                device,
            )?,
        })
    }

    /// The VAE loss of this problem.
    pub fn loss(&self, model: &ExecutorModel) -> Result<Tensor> {
        vae_loss_given(model, &self.frames, &self.eps)
    }
}

impl DenoiserProblem {
    /// Draws a problem of `batch` samples; the noisy latents are the model's forward
    /// diffusion of random clean latents.
    pub fn random(
        model: &ExecutorModel,
        batch: usize,
        rng: &mut SeededRng,
        device: &Device,
    ) -> Result<Self> {
        let cfg = &model.config.model;
        let k = cfg.frames_per_token;
        let (la, lf) = (cfg.prefix_frames / k, cfg.future_frames / k);
        let x0 = rng.randn((batch, lf, cfg.latent_dim), device)?;
        let noise = rng.randn((batch, lf, cfg.latent_dim), device)?;
        let steps: Vec<usize> = (0..batch)
            .map(|_| rng.below(model.schedule.len()))
            .collect();
        let (control_values, control_masks) = pack_batch(&random_controls(batch, rng), device)?;
        let keep: Vec<f32> = (0..batch)
            .map(|_| if rng.uniform() < 0.1 { 0.0 } else { 1.0 })
            .collect();
        Ok(Self {
            noisy: model.schedule.add_noise(&x0, &noise, &steps)?,
            executed: rng.randn((batch, la, cfg.latent_dim), device)?,
            caption: unit_rows(batch, cfg.text_dim, rng, device)?,
            control_values,
            control_masks,
            keep: Tensor::from_vec(keep, batch, device)?,
            t: steps.iter().map(|&s| s as f32).collect(),
            noise,
        })
    }

    /// The ε-prediction loss of this problem.
    pub fn loss(&self, model: &ExecutorModel) -> Result<Tensor> {
        let cond = Condition {
            executed: &self.executed,
            caption: &self.caption,
            control_values: &self.control_values,
            control_masks: &self.control_masks,
            keep: &self.keep,
        };
        denoiser_loss_given(model, &self.noisy, &self.t, cond, &self.noise)
    }
}

/// Gradients of `loss` for every variable of `vars`, named as in the var map.
fn gradients(loss: &Tensor, vars: &candle_nn::VarMap) -> Result<Vec<(String, Tensor)>> {
    let grads = loss.backward()?;
    sorted_vars(vars)
        .into_iter()
        .map(|(name, var)| {
            let g = grads.get(var.as_tensor()).cloned().ok_or_else(|| {
                ExecutorError::input("gradients", format!("parameter {name} got no gradient"))
            })?;
            Ok((name, g))
        })
        .collect()
}

/// What [`export`] wrote.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ExportSummary {
    /// Loss of the VAE problem at the initial weights.
    pub vae_loss: f32,
    /// Loss of the denoiser problem at the initial weights.
    pub denoiser_loss: f32,
    /// Losses of `steps` updates on the VAE problem (the first is `vae_loss`).
    pub vae_losses: Vec<f32>,
    /// Losses of `steps` updates on the denoiser problem.
    pub denoiser_losses: Vec<f32>,
}

/// Writes into `dir`: `params.safetensors` (the model's initial weights, `vae.<name>` and
/// `denoiser.<name>`), `problem.safetensors` (both problems' inputs), `reference.safetensors`
/// (losses and gradients at the initial weights, `vae.grad.<name>`, `denoiser.grad.<name>`,
/// and the losses of `steps` AdamW updates on each problem) and `config.json`. The model's
/// weights are trained by the updates: pass a fresh model.
pub fn export(
    model: &ExecutorModel,
    vae: &VaeProblem,
    den: &DenoiserProblem,
    steps: usize,
    dir: &Path,
) -> Result<ExportSummary> {
    std::fs::create_dir_all(dir).map_err(|source| ExecutorError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut params = HashMap::new();
    for (prefix, vars) in [("vae", &model.vae_vars), ("denoiser", &model.denoiser_vars)] {
        for (name, var) in sorted_vars(vars) {
            params.insert(format!("{prefix}.{name}"), var.as_tensor().copy()?);
        }
    }
    let scalar = |v: f32| Tensor::new(&[v], model.device());
    let problem: HashMap<String, Tensor> = [
        ("vae.frames", vae.frames.clone()),
        ("vae.eps", vae.eps.clone()),
        ("denoiser.noisy", den.noisy.clone()),
        ("denoiser.executed", den.executed.clone()),
        ("denoiser.caption", den.caption.clone()),
        ("denoiser.control_values", den.control_values.clone()),
        ("denoiser.control_masks", den.control_masks.clone()),
        ("denoiser.keep", den.keep.clone()),
        ("denoiser.t", Tensor::new(den.t.as_slice(), model.device())?),
        ("denoiser.noise", den.noise.clone()),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    let mut reference = HashMap::new();
    let vae_loss = vae.loss(model)?;
    for (name, g) in gradients(&vae_loss, &model.vae_vars)? {
        reference.insert(format!("vae.grad.{name}"), g);
    }
    let den_loss = den.loss(model)?;
    for (name, g) in gradients(&den_loss, &model.denoiser_vars)? {
        reference.insert(format!("denoiser.grad.{name}"), g);
    }
    let mut trainer = Trainer::new(model)?;
    let mut vae_losses = Vec::with_capacity(steps);
    let mut denoiser_losses = Vec::with_capacity(steps);
    for _ in 0..steps {
        vae_losses.push(trainer.vae_update(&vae.loss(model)?)?.loss);
    }
    for _ in 0..steps {
        denoiser_losses.push(trainer.denoiser_update(&den.loss(model)?)?.loss);
    }
    let summary = ExportSummary {
        vae_loss: vae_loss.to_scalar()?,
        denoiser_loss: den_loss.to_scalar()?,
        vae_losses,
        denoiser_losses,
    };
    reference.insert("vae.loss".into(), scalar(summary.vae_loss)?);
    reference.insert("denoiser.loss".into(), scalar(summary.denoiser_loss)?);
    reference.insert(
        "vae.losses".into(),
        Tensor::new(summary.vae_losses.as_slice(), model.device())?,
    );
    reference.insert(
        "denoiser.losses".into(),
        Tensor::new(summary.denoiser_losses.as_slice(), model.device())?,
    );
    for (file, tensors) in [
        ("params.safetensors", &params),
        ("problem.safetensors", &problem),
        ("reference.safetensors", &reference),
    ] {
        candle_core::safetensors::save(tensors, dir.join(file))?;
    }
    let config = serde_json::to_string_pretty(&model.config)
        .map_err(|e| ExecutorError::input("config", e.to_string()))?;
    std::fs::write(dir.join("config.json"), config).map_err(|source| ExecutorError::Io {
        path: dir.join("config.json"),
        source,
    })?;
    Ok(summary)
}

/// Matrix-product FLOPs of one training step per sample: forward and backward (3 forward
/// passes' worth) of the trained network, plus the frozen VAE encoder's forward for the
/// denoiser (prefix and future).
pub fn training_flops_per_sample(cfg: &ModelConfig, network: Network) -> u64 {
    let k = cfg.frames_per_token;
    let frames = cfg.prefix_frames + cfg.future_frames;
    match network {
        Network::Vae => 3 * (flops::encode(cfg, frames) + flops::decode(cfg, frames / k)),
        Network::Denoiser => {
            flops::encode(cfg, cfg.prefix_frames)
                + flops::encode(cfg, cfg.future_frames)
                + 3 * flops::denoise(cfg, cfg.prefix_frames / k, cfg.future_frames / k)
        }
    }
}

/// Measured speed of training steps.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StepTiming {
    /// Timed steps (after the warm-up steps).
    pub steps: usize,
    /// Their wall time, seconds.
    pub seconds: f64,
    /// Steps per second.
    pub steps_per_second: f64,
    /// Achieved matrix-product GFLOP/s ([`training_flops_per_sample`] × batch × steps/s).
    pub gflops: f64,
}

/// Times `steps` full training steps (loss, backward, clipping, AdamW) of `network` at
/// `batch` on random data, after `warmup` untimed steps; the denoiser's steps include the
/// frozen VAE encoding of prefix and future, as in training.
pub fn time_training(
    model: &ExecutorModel,
    network: Network,
    batch: usize,
    warmup: usize,
    steps: usize,
    seed: u64,
) -> Result<StepTiming> {
    let cfg = &model.config.model;
    let device = model.device();
    let mut rng = SeededRng::new(seed);
    let mut trainer = Trainer::new(model)?;
    let frames = |rng: &mut SeededRng, n: usize| rng.randn((batch, n, cfg.feature_dim), device);
    let vae_frames = frames(&mut rng, cfg.prefix_frames + cfg.future_frames)?;
    let den_batch = DenoiserBatch {
        executed: frames(&mut rng, cfg.prefix_frames)?,
        future: frames(&mut rng, cfg.future_frames)?,
        caption: unit_rows(batch, cfg.text_dim, &mut rng, device)?,
        controls: random_controls(batch, &mut rng),
    };
    let step = |trainer: &mut Trainer| -> Result<()> {
        match network {
            Network::Vae => trainer.train_vae_step(model, &vae_frames)?,
            Network::Denoiser => trainer.train_denoiser_step(model, &den_batch)?,
        };
        Ok(())
    };
    for _ in 0..warmup {
        step(&mut trainer)?;
    }
    let started = Instant::now();
    for _ in 0..steps {
        step(&mut trainer)?;
    }
    let seconds = started.elapsed().as_secs_f64();
    let steps_per_second = steps as f64 / seconds;
    let flops = training_flops_per_sample(cfg, network) as f64 * batch as f64;
    Ok(StepTiming {
        steps,
        seconds,
        steps_per_second,
        gflops: flops * steps_per_second / 1e9,
    })
}

/// The best GFLOP/s of `reps` f32 (n × n)·(n × n) products (2n³ FLOPs each) in candle.
pub fn matmul_peak(n: usize, reps: usize, device: &Device) -> Result<f64> {
    let mut rng = SeededRng::new(n as u64);
    let a = rng.randn((n, n), device)?;
    let b = rng.randn((n, n), device)?;
    let mut best = f64::INFINITY;
    for _ in 0..reps.max(1) {
        let started = Instant::now();
        let c = a.matmul(&b)?;
        // Read one value so the product is not optimised away or left pending.
        c.get(0)?.get(0)?.to_scalar::<f32>()?;
        best = best.min(started.elapsed().as_secs_f64());
    }
    Ok(2.0 * (n * n * n) as f64 / best / 1e9)
}
