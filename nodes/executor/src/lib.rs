//! BiBo's motion diffusion executor model (paper section 3.3, appendix D): a causal
//! transformer VAE between motion frames and latent tokens, a skip-transformer denoiser
//! conditioned on executed-motion latents, a caption token and a control token, DDPM
//! training, and DDIM sampling with classifier-free guidance. Works on plain
//! (B, T, feature_dim) tensors of normalised HumanML3D-style features.

pub mod attention_kernel;
pub mod causal;
pub mod checkpoint;
pub mod config;
pub mod control;
pub mod control_table;
pub mod data;
pub mod dataset;
pub mod denoiser;
pub mod diffusion;
pub mod engine;
pub mod error;
pub mod flops;
pub mod fused;
pub mod guidance;
pub mod layers;
pub mod metrics;
pub mod model;
pub mod node;
pub mod online;
pub mod params;
pub mod rng;
pub mod selection;
pub mod text;
pub mod train;
pub mod training;
pub mod vae;

pub use config::{ExecutorConfig, ModelConfig, TrainConfig};
pub use control::ControlInput;
pub use error::{ExecutorError, Result};
pub use model::{ExecutorModel, GenerationRequest};
pub use train::{DenoiserBatch, StepReport, Trainer};
