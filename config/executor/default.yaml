# A small executor sized for training in under an hour on a loaded 2-core CPU (see
# models/executor/README.md); same code and sampler as paper.yaml.
model:
  feature_dim: 263
  frames_per_token: 4
  latent_dim: 64
  text_dim: 384
  prefix_frames: 20
  future_frames: 40
  kl_weight: 1.0e-4
  vae: {hidden: 64, ffn: 256, heads: 4, layers: 3}
  denoiser: {hidden: 128, ffn: 512, heads: 4, layers: 3}
  diffusion:
    train_timesteps: 1000
    beta_start: 0.00085
    beta_end: 0.012
    sample_steps: 5
    guidance_scale: 7.5
    cond_dropout: 0.1
training:
  learning_rate: 1.0e-3
  warmup_steps: 50
  total_steps: 1000
  grad_clip: 1.0
  seed: 1234
