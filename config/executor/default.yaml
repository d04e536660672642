# A smaller executor sized for training on a 2-core CPU; same code and sampler as paper.yaml.
model:
  feature_dim: 263
  frames_per_token: 4
  latent_dim: 64
  text_dim: 384
  prefix_frames: 20
  future_frames: 40
  kl_weight: 1.0e-4
  vae: {hidden: 128, ffn: 512, heads: 4, layers: 5}
  denoiser: {hidden: 128, ffn: 512, heads: 4, layers: 5}
  diffusion:
    train_timesteps: 1000
    beta_start: 0.00085
    beta_end: 0.012
    sample_steps: 5
    guidance_scale: 7.5
    cond_dropout: 0.1
training:
  learning_rate: 5.0e-4
  warmup_steps: 500
  total_steps: 20000
  grad_clip: 1.0
  seed: 1234
