//! Analytic FLOP count of one generation (2 FLOPs per multiply-add of every matrix product:
//! linear layers and attention; norms, activations and softmax are left out, they are a few
//! percent at these sizes).

use crate::config::{ModelConfig, TransformerConfig};

/// FLOPs of a linear layer applied to `n` tokens.
fn linear(n: usize, input: usize, output: usize) -> u64 {
    2 * (n * input * output) as u64
}

/// FLOPs of attention of `tq` queries over `tk` keys at width `h`.
fn attention(tq: usize, tk: usize, h: usize) -> u64 {
    2 * linear(tq, h, h) + 2 * linear(tk, h, h) + 2 * 2 * (tq * tk * h) as u64
}

/// FLOPs of a skip-transformer stack over `t` tokens, cross-attending to `memory` tokens.
pub fn skip_transformer(cfg: &TransformerConfig, t: usize, memory: Option<usize>) -> u64 {
    let h = cfg.hidden;
    let layer = attention(t, t, h)
        + memory.map_or(0, |m| attention(t, m, h))
        + linear(t, h, cfg.ffn)
        + linear(t, cfg.ffn, h);
    cfg.layers as u64 * layer + (cfg.layers / 2) as u64 * linear(t, 2 * h, h)
}

/// FLOPs of encoding `frames` frames.
pub fn encode(cfg: &ModelConfig, frames: usize) -> u64 {
    let tokens = frames / cfg.frames_per_token;
    let h = cfg.vae.hidden;
    linear(frames, cfg.feature_dim, h)
        + skip_transformer(&cfg.vae, frames + tokens, None)
        + linear(tokens, h, 2 * cfg.latent_dim)
}

/// FLOPs of decoding `tokens` latent tokens.
pub fn decode(cfg: &ModelConfig, tokens: usize) -> u64 {
    let frames = tokens * cfg.frames_per_token;
    let h = cfg.vae.hidden;
    linear(tokens, cfg.latent_dim, h)
        + skip_transformer(&cfg.vae, tokens + frames, Some(tokens))
        + linear(frames, h, cfg.feature_dim)
}

/// FLOPs of one denoiser forward for one sample (the control MLPs included).
pub fn denoise(cfg: &ModelConfig, executed_tokens: usize, future_tokens: usize) -> u64 {
    let h = cfg.denoiser.hidden;
    let control = 9 * linear(1, h, h) + linear(1, 23, h);
    linear(future_tokens + executed_tokens, cfg.latent_dim, h)
        + linear(1, cfg.text_dim, h)
        + control
        + 2 * linear(1, h, h)
        + skip_transformer(&cfg.denoiser, future_tokens, Some(executed_tokens + 2))
        + linear(future_tokens, h, cfg.latent_dim)
}

/// FLOPs of one generation of batch 1: encode M_a and M_g (`prefix_frames` each), DDIM
/// steps with both guidance passes, decode `[S_g : S_f]`.
pub fn generation(cfg: &ModelConfig) -> u64 {
    let k = cfg.frames_per_token;
    let (prefix, future) = (cfg.prefix_frames / k, cfg.future_frames / k);
    2 * encode(cfg, cfg.prefix_frames)
        + cfg.diffusion.sample_steps as u64 * 2 * denoise(cfg, prefix, future)
        + decode(cfg, prefix + future)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skip_transformer_counts_attention_ffn_and_skip_projections() {
        let one = TransformerConfig {
            hidden: 4,
            ffn: 8,
            heads: 1,
            layers: 1,
        };
        // q, out: 2·(2·4·4)·2 = 128; k, v: 128; scores and mixing: 2·2·(2·2·4) = 64;
        // feed-forward: 2·(2·4·8)·2 = 256.
        assert_eq!(skip_transformer(&one, 2, None), 576);
        let three = TransformerConfig {
            layers: 3,
            ..one.clone()
        };
        // One long skip projects 2·4 → 4 for 2 tokens: 2·2·8·4 = 128.
        assert_eq!(skip_transformer(&three, 2, None), 3 * 576 + 128);
        // Cross-attention over 3 memory tokens: q, out 128; k, v 2·(2·3·4·4) = 192;
        // scores and mixing 2·2·(2·3·4) = 96.
        assert_eq!(skip_transformer(&one, 2, Some(3)) - 576, 128 + 192 + 96);
    }
}
