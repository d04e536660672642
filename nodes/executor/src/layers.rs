//! Transformer building blocks with gradients everywhere: attention's core is the kernel
//! of [`crate::attention_kernel`], layer norm and GELU those of [`crate::fused`], each with
//! its own backward pass (candle's fused `softmax_last_dim` and `LayerNorm::forward` have
//! none).

use candle_core::{DType, Device, Module, Tensor, D};
use candle_nn::VarBuilder;

use crate::config::TransformerConfig;
use crate::Result;
use crate::{attention_kernel, fused};

/// A dense layer `x·Wᵀ + b` over the last dimension, with candle_nn's parameters (names
/// `weight` and `bias`, the same initialisation) and the bias added by
/// [`fused::add_trailing`], whose backward is one pass.
#[derive(Debug, Clone)]
pub struct Linear {
    weight: Tensor,
    bias: Option<Tensor>,
}

/// A dense layer `in_dim → out_dim` with a bias.
pub fn linear(in_dim: usize, out_dim: usize, vb: VarBuilder) -> Result<Linear> {
    let l = candle_nn::linear(in_dim, out_dim, vb)?;
    Ok(Linear {
        weight: l.weight().clone(),
        bias: l.bias().cloned(),
    })
}

/// A dense layer `in_dim → out_dim` without a bias.
pub fn linear_no_bias(in_dim: usize, out_dim: usize, vb: VarBuilder) -> Result<Linear> {
    let l = candle_nn::linear_no_bias(in_dim, out_dim, vb)?;
    Ok(Linear {
        weight: l.weight().clone(),
        bias: None,
    })
}

impl Module for Linear {
    fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        let dims = x.dims();
        let (last, lead) = match dims.split_last() {
            Some((&last, lead)) => (last, lead),
            None => candle_core::bail!("linear: a scalar input"),
        };
        // One product over all leading rows (a broadcast matmul is much slower on the CPU).
        let rows: usize = lead.iter().product();
        let y = x.reshape((rows, last))?.matmul(&self.weight.t()?)?;
        let y = match &self.bias {
            Some(b) => fused::add_trailing(&y, b)?,
            None => y,
        };
        let mut out = lead.to_vec();
        out.push(self.weight.dim(0)?);
        y.reshape(out)
    }
}

/// Layer normalisation over the last dimension with a learned scale and shift.
#[derive(Debug, Clone)]
pub struct Norm {
    gamma: Tensor,
    beta: Tensor,
}

impl Norm {
    /// Creates the parameters `weight` (ones) and `bias` (zeros) of width `dim`.
    pub fn new(dim: usize, vb: VarBuilder) -> Result<Self> {
        Ok(Self {
            gamma: vb.get_with_hints(dim, "weight", candle_nn::Init::Const(1.0))?,
            beta: vb.get_with_hints(dim, "bias", candle_nn::Init::Const(0.0))?,
        })
    }

    /// Normalises `x` (…, dim).
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        Ok(fused::layer_norm(x, &self.gamma, &self.beta, 1e-5)?)
    }
}

/// Multi-head attention with an additive mask.
#[derive(Debug, Clone)]
pub struct Attention {
    q: Linear,
    k: Linear,
    v: Linear,
    out: Linear,
    heads: usize,
}

impl Attention {
    /// Creates projections for width `hidden` split into `heads`.
    pub fn new(hidden: usize, heads: usize, vb: VarBuilder) -> Result<Self> {
        Ok(Self {
            q: linear(hidden, hidden, vb.pp("q"))?,
            // A key bias only adds a per-query constant to the scores, which the softmax
            // cancels: it would never get a gradient.
            k: linear_no_bias(hidden, hidden, vb.pp("k"))?,
            v: linear(hidden, hidden, vb.pp("v"))?,
            out: linear(hidden, hidden, vb.pp("out"))?,
            heads,
        })
    }

    /// Attends queries `x` (B, Tq, H) to `memory` (B, Tk, H); `mask` (Tq, Tk) holds 0 for
    /// allowed and a large negative number for blocked pairs.
    pub fn forward(&self, x: &Tensor, memory: &Tensor, mask: Option<&Tensor>) -> Result<Tensor> {
        let hd = x.dim(2)? / self.heads;
        let mixed = attention_kernel::attention(
            &self.q.forward(x)?,
            &self.k.forward(memory)?,
            &self.v.forward(memory)?,
            self.heads,
            1.0 / (hd as f64).sqrt(),
            mask,
        )?;
        Ok(self.out.forward(&mixed)?)
    }
}

/// Two-layer GELU feed-forward block.
#[derive(Debug, Clone)]
pub struct FeedForward {
    up: Linear,
    down: Linear,
}

impl FeedForward {
    /// Creates a block `hidden → ffn → hidden`.
    pub fn new(hidden: usize, ffn: usize, vb: VarBuilder) -> Result<Self> {
        Ok(Self {
            up: linear(hidden, ffn, vb.pp("up"))?,
            down: linear(ffn, hidden, vb.pp("down"))?,
        })
    }

    /// Applies the block.
    pub fn forward(&self, x: &Tensor) -> Result<Tensor> {
        Ok(self.down.forward(&fused::gelu(&self.up.forward(x)?)?)?)
    }
}

/// Pre-norm transformer layer: self-attention, optional cross-attention, feed-forward.
#[derive(Debug, Clone)]
pub struct TransformerLayer {
    self_norm: Norm,
    self_attn: Attention,
    cross: Option<(Norm, Attention)>,
    ffn_norm: Norm,
    ffn: FeedForward,
}

/// Masks and memory of one pass through a [`TransformerLayer`] stack.
#[derive(Debug, Clone, Copy)]
pub struct AttentionInputs<'a> {
    /// Additive self-attention mask (T, T), or none for full attention.
    pub self_mask: Option<&'a Tensor>,
    /// Cross-attention memory (B, M, H) and its additive mask (T, M); none for an encoder.
    pub cross: Option<(&'a Tensor, Option<&'a Tensor>)>,
}

impl TransformerLayer {
    /// Creates a layer; `cross_attention` adds the cross-attention sublayer.
    pub fn new(cfg: &TransformerConfig, cross_attention: bool, vb: VarBuilder) -> Result<Self> {
        let h = cfg.hidden;
        let cross = if cross_attention {
            Some((
                Norm::new(h, vb.pp("cross_norm"))?,
                Attention::new(h, cfg.heads, vb.pp("cross_attn"))?,
            ))
        } else {
            None
        };
        Ok(Self {
            self_norm: Norm::new(h, vb.pp("self_norm"))?,
            self_attn: Attention::new(h, cfg.heads, vb.pp("self_attn"))?,
            cross,
            ffn_norm: Norm::new(h, vb.pp("ffn_norm"))?,
            ffn: FeedForward::new(h, cfg.ffn, vb.pp("ffn"))?,
        })
    }

    /// Applies the layer to `x` (B, T, H).
    pub fn forward(&self, x: &Tensor, inputs: AttentionInputs) -> Result<Tensor> {
        let n = self.self_norm.forward(x)?;
        let mut x = (x + self.self_attn.forward(&n, &n, inputs.self_mask)?)?;
        if let (Some((norm, attn)), Some((memory, mask))) = (&self.cross, inputs.cross) {
            x = (&x + attn.forward(&norm.forward(&x)?, memory, mask)?)?;
        }
        Ok((&x + self.ffn.forward(&self.ffn_norm.forward(&x)?)?)?)
    }
}

/// A stack of transformer layers with U-ViT long skips: the output of input layer i is
/// concatenated to the input of the mirrored output layer and projected back to `hidden`.
#[derive(Debug, Clone)]
pub struct SkipTransformer {
    input_layers: Vec<TransformerLayer>,
    middle: Option<TransformerLayer>,
    output_layers: Vec<(Linear, TransformerLayer)>,
    final_norm: Norm,
}

impl SkipTransformer {
    /// Creates `cfg.layers` layers (an odd count has a middle layer without skip).
    pub fn new(cfg: &TransformerConfig, cross_attention: bool, vb: VarBuilder) -> Result<Self> {
        let half = cfg.layers / 2;
        let input_layers = (0..half)
            .map(|i| TransformerLayer::new(cfg, cross_attention, vb.pp(format!("in{i}"))))
            .collect::<Result<Vec<_>>>()?;
        let middle = if cfg.layers % 2 == 1 {
            Some(TransformerLayer::new(cfg, cross_attention, vb.pp("mid"))?)
        } else {
            None
        };
        let output_layers = (0..half)
            .map(|i| {
                let skip = linear(2 * cfg.hidden, cfg.hidden, vb.pp(format!("skip{i}")))?;
                Ok((
                    skip,
                    TransformerLayer::new(cfg, cross_attention, vb.pp(format!("out{i}")))?,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            input_layers,
            middle,
            output_layers,
            final_norm: Norm::new(cfg.hidden, vb.pp("final_norm"))?,
        })
    }

    /// Applies the stack to `x` (B, T, H).
    pub fn forward(&self, x: &Tensor, inputs: AttentionInputs) -> Result<Tensor> {
        let mut skips = Vec::with_capacity(self.input_layers.len());
        let mut x = x.clone();
        for layer in &self.input_layers {
            x = layer.forward(&x, inputs)?;
            skips.push(x.clone());
        }
        if let Some(layer) = &self.middle {
            x = layer.forward(&x, inputs)?;
        }
        for (skip, layer) in &self.output_layers {
            let s = skips.pop().expect("one skip per output layer");
            x = skip.forward(&Tensor::cat(&[&x, &s], D::Minus1)?)?;
            x = layer.forward(&x, inputs)?;
        }
        self.final_norm.forward(&x)
    }
}

/// Sinusoidal embedding (N, dim) of the positions or timesteps `values`.
pub fn sinusoidal(values: &[f32], dim: usize, device: &Device) -> Result<Tensor> {
    let half = dim / 2;
    let mut data = Vec::with_capacity(values.len() * dim);
    for &v in values {
        for i in 0..dim {
            let freq = (-(10_000f32.ln()) * (i % half.max(1)) as f32 / half.max(1) as f32).exp();
            data.push(if i < half {
                (v * freq).sin()
            } else {
                (v * freq).cos()
            });
        }
    }
    Ok(Tensor::from_vec(data, (values.len(), dim), device)?.to_dtype(DType::F32)?)
}
