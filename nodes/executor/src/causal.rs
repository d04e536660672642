//! Attention masks that make the VAE causal in time: a frame or latent token attends only to
//! frames and tokens at or before its own time, so decoding `[S_g : S_f]` leaves the `S_g`
//! frames unchanged.

use candle_core::{Device, Tensor};

use crate::Result;

/// Additive value of a blocked attention pair (exp underflows to exactly 0 in f32).
pub const BLOCKED: f32 = -1e9;

/// Ordering key of one token in a causal sequence: time in frames, then a rank that breaks
/// ties between a frame and a latent token of the same time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct TimeKey {
    /// Frame index the token stands at.
    pub time: usize,
    /// Tie-break rank (lower goes first).
    pub rank: u8,
}

/// Encoder sequence `[frames 0..F, latent tokens 0..L]`: latent token l summarises frames
/// `..(l+1)k` and sits after its last frame.
pub fn encoder_keys(frames: usize, frames_per_token: usize) -> Vec<TimeKey> {
    let tokens = frames / frames_per_token;
    (0..frames)
        .map(|f| TimeKey { time: f, rank: 0 })
        .chain((0..tokens).map(|l| TimeKey {
            time: (l + 1) * frames_per_token - 1,
            rank: 1,
        }))
        .collect()
}

/// Decoder sequence `[latent tokens 0..L, frames 0..F]`: latent token l opens its window of
/// frames `l·k..(l+1)k` and sits before its first frame.
pub fn decoder_keys(tokens: usize, frames_per_token: usize) -> Vec<TimeKey> {
    (0..tokens)
        .map(|l| TimeKey {
            time: l * frames_per_token,
            rank: 0,
        })
        .chain((0..tokens * frames_per_token).map(|f| TimeKey { time: f, rank: 1 }))
        .collect()
}

/// Self-attention mask (T, T): query q sees key j iff `keys[j] <= keys[q]`.
pub fn self_mask(keys: &[TimeKey], device: &Device) -> Result<Tensor> {
    let n = keys.len();
    let data: Vec<f32> = keys
        .iter()
        .flat_map(|q| keys.iter().map(move |k| if k <= q { 0.0 } else { BLOCKED }))
        .collect();
    Ok(Tensor::from_vec(data, (n, n), device)?)
}

/// Growing cross-attention window (T, L) of the decoder: a query at time t sees the latent
/// tokens 0..=t/k, the token covering its own frame and all earlier ones.
pub fn growing_window_mask(
    keys: &[TimeKey],
    tokens: usize,
    frames_per_token: usize,
    device: &Device,
) -> Result<Tensor> {
    let data: Vec<f32> = keys
        .iter()
        .flat_map(|q| {
            let last = q.time / frames_per_token;
            (0..tokens).map(move |m| if m <= last { 0.0 } else { BLOCKED })
        })
        .collect();
    Ok(Tensor::from_vec(data, (keys.len(), tokens), device)?)
}

/// The time indices of `keys`, for positional embeddings that do not depend on the length.
pub fn times(keys: &[TimeKey]) -> Vec<f32> {
    keys.iter().map(|k| k.time as f32).collect()
}
