//! The latent denoiser: a skip transformer decoder over the noisy future latents that
//! cross-attends to `[S_a, s_m, s_c]` and predicts the injected noise ε.

use candle_core::{Module, Tensor};
use candle_nn::VarBuilder;

use crate::config::ModelConfig;
use crate::control::ControlEncoder;
use crate::layers::{linear, sinusoidal, AttentionInputs, Linear, SkipTransformer};
use crate::{ExecutorError, Result};

/// The condition of one denoiser call (batch B).
#[derive(Debug, Clone, Copy)]
pub struct Condition<'a> {
    /// Executed-motion latents S_a (B, L_a, latent_dim).
    pub executed: &'a Tensor,
    /// Caption embeddings (B, text_dim).
    pub caption: &'a Tensor,
    /// Packed control values (B, CONTROL_VALUES).
    pub control_values: &'a Tensor,
    /// Packed control masks (B, CONTROL_SIGNALS).
    pub control_masks: &'a Tensor,
    /// Per sample 1 to use caption and control, 0 for the learned null condition
    /// (classifier-free guidance and condition dropout), (B,).
    pub keep: &'a Tensor,
}

/// ε-prediction network.
#[derive(Debug, Clone)]
pub struct Denoiser {
    latent_in: Linear,
    executed_in: Linear,
    caption_in: Linear,
    control: ControlEncoder,
    null_caption: Tensor,
    null_control: Tensor,
    time_mlp: (Linear, Linear),
    backbone: SkipTransformer,
    out: Linear,
    hidden: usize,
    latent_dim: usize,
    text_dim: usize,
}

impl Denoiser {
    /// Creates the denoiser parameters under `vb`.
    pub fn new(cfg: &ModelConfig, vb: VarBuilder) -> Result<Self> {
        let h = cfg.denoiser.hidden;
        let embed = candle_nn::Init::Randn {
            mean: 0.0,
            stdev: 0.02,
        };
        Ok(Self {
            latent_in: linear(cfg.latent_dim, h, vb.pp("latent_in"))?,
            executed_in: linear(cfg.latent_dim, h, vb.pp("executed_in"))?,
            caption_in: linear(cfg.text_dim, h, vb.pp("caption_in"))?,
            control: ControlEncoder::new(h, vb.pp("control"))?,
            null_caption: vb.get_with_hints((1, h), "null_caption", embed)?,
            null_control: vb.get_with_hints((1, h), "null_control", embed)?,
            time_mlp: (
                linear(h, h, vb.pp("time_mlp.0"))?,
                linear(h, h, vb.pp("time_mlp.1"))?,
            ),
            backbone: SkipTransformer::new(&cfg.denoiser, true, vb.pp("backbone"))?,
            out: linear(h, cfg.latent_dim, vb.pp("out"))?,
            hidden: h,
            latent_dim: cfg.latent_dim,
            text_dim: cfg.text_dim,
        })
    }

    /// Predicts ε for noisy future latents (B, L_f, latent_dim) at timesteps `t` (B values).
    pub fn forward(&self, noisy: &Tensor, t: &[f32], cond: Condition) -> Result<Tensor> {
        let (b, future, ld) = noisy.dims3()?;
        let (be, executed, lde) = cond.executed.dims3()?;
        if ld != self.latent_dim || lde != self.latent_dim || be != b || t.len() != b {
            return Err(ExecutorError::input(
                "denoiser",
                format!("noisy ({b}, {future}, {ld}), executed ({be}, {executed}, {lde}) and {} timesteps disagree", t.len()),
            ));
        }
        if cond.caption.dims() != [b, self.text_dim] {
            return Err(ExecutorError::input(
                "caption",
                format!(
                    "shape {:?}, expected ({b}, {})",
                    cond.caption.dims(),
                    self.text_dim
                ),
            ));
        }
        let device = noisy.device();
        let keep = cond.keep.reshape((b, 1))?;
        let choose = |c: Tensor, null: &Tensor| -> Result<Tensor> {
            let drop = keep.affine(-1.0, 1.0)?;
            Ok((c.broadcast_mul(&keep)? + null.broadcast_mul(&drop)?)?)
        };
        let caption = choose(self.caption_in.forward(cond.caption)?, &self.null_caption)?;
        let control = choose(
            self.control
                .forward(cond.control_values, cond.control_masks)?,
            &self.null_control,
        )?;
        // Executed tokens take positions 0..L_a, future tokens continue at L_a.. in time.
        let positions: Vec<f32> = (0..executed + future).map(|i| i as f32).collect();
        let pos = sinusoidal(&positions, self.hidden, device)?;
        let time = sinusoidal(t, self.hidden, device)?;
        let time = self
            .time_mlp
            .1
            .forward(&self.time_mlp.0.forward(&time)?.silu()?)?;
        // The control token is also added to every query, like the timestep: through the
        // cross-attention alone, CPU-length training learned to ignore location targets.
        let x = self
            .latent_in
            .forward(noisy)?
            .broadcast_add(&pos.narrow(0, executed, future)?.unsqueeze(0)?)?
            .broadcast_add(&(time + &control)?.unsqueeze(1)?)?;
        let executed_tokens = self
            .executed_in
            .forward(cond.executed)?
            .broadcast_add(&pos.narrow(0, 0, executed)?.unsqueeze(0)?)?;
        let memory = Tensor::cat(
            &[
                executed_tokens,
                caption.unsqueeze(1)?,
                control.unsqueeze(1)?,
            ],
            1,
        )?;
        let y = self.backbone.forward(
            &x,
            AttentionInputs {
                self_mask: None,
                cross: Some((&memory, None)),
            },
        )?;
        Ok(self.out.forward(&y)?)
    }
}
