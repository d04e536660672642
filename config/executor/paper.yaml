# The paper's executor (BiBo, appendix D and F): 9-layer skip transformers, hidden 256,
# FFN 1024, 4 heads, latent 64 per token of 4 frames at 20 fps; DDIM 5 steps, CFG 7.5.
model:
  feature_dim: 263
  frames_per_token: 4
  latent_dim: 64
  text_dim: 384
  prefix_frames: 20
  future_frames: 40
  kl_weight: 1.0e-4
  vae: {hidden: 256, ffn: 1024, heads: 4, layers: 9}
  denoiser: {hidden: 256, ffn: 1024, heads: 4, layers: 9}
  diffusion:
    train_timesteps: 1000
    beta_start: 0.00085
    beta_end: 0.012
    sample_steps: 5
    guidance_scale: 7.5
    cond_dropout: 0.1
training:
  learning_rate: 5.0e-4
  warmup_steps: 2000
  total_steps: 200000
  grad_clip: 1.0
  seed: 1234
