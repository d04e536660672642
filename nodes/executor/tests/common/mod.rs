//! Tiny configurations and random inputs shared by the executor's tests.
#![allow(dead_code)]

use bibo_executor::config::{DiffusionConfig, TransformerConfig};
use bibo_executor::rng::SeededRng;
use bibo_executor::{ControlInput, DenoiserBatch, ExecutorConfig, ModelConfig, TrainConfig};
use candle_core::{Device, Tensor};

/// A model small enough that a forward pass takes milliseconds.
pub fn tiny_config() -> ExecutorConfig {
    let stack = TransformerConfig {
        hidden: 32,
        ffn: 64,
        heads: 4,
        layers: 3,
    };
    ExecutorConfig {
        model: ModelConfig {
            feature_dim: 12,
            frames_per_token: 4,
            latent_dim: 8,
            text_dim: 16,
            prefix_frames: 8,
            future_frames: 8,
            kl_weight: 1e-4,
            vae: stack.clone(),
            denoiser: stack,
            diffusion: DiffusionConfig {
                train_timesteps: 1000,
                beta_start: 0.00085,
                beta_end: 0.012,
                sample_steps: 5,
                guidance_scale: 7.5,
                cond_dropout: 0.1,
            },
        },
        training: TrainConfig {
            learning_rate: 2e-3,
            warmup_steps: 5,
            total_steps: 200,
            grad_clip: 1.0,
            seed: 1234,
        },
    }
}

/// Standard normal tensor from a seed.
pub fn randn(seed: u64, shape: &[usize]) -> Tensor {
    SeededRng::new(seed).randn(shape, &Device::Cpu).unwrap()
}

/// A denoiser batch of random motion with a mix of control signals.
pub fn denoiser_batch(cfg: &ExecutorConfig, b: usize, seed: u64) -> DenoiserBatch {
    let m = &cfg.model;
    let controls = (0..b)
        .map(|i| ControlInput {
            location: (i % 2 == 0).then_some([1.0, 0.5]),
            facing: Some(0.3 * i as f32),
            speed: (i % 3 == 0).then_some(1.0),
            key_joints: [None, None, Some([0.4, 0.2, 1.0]), None, None, None],
        })
        .collect();
    DenoiserBatch {
        executed: randn(seed, &[b, m.prefix_frames, m.feature_dim]),
        future: randn(seed + 1, &[b, m.future_frames, m.feature_dim]),
        caption: randn(seed + 2, &[b, m.text_dim]),
        controls,
    }
}

/// Largest absolute difference of two tensors.
pub fn max_abs_diff(a: &Tensor, b: &Tensor) -> f32 {
    (a - b)
        .unwrap()
        .abs()
        .unwrap()
        .flatten_all()
        .unwrap()
        .max(0)
        .unwrap()
        .to_scalar::<f32>()
        .unwrap()
}
