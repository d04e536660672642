//! DDPM forward process (scaled-linear betas) and the deterministic DDIM sampler.

use candle_core::Tensor;

use crate::config::DiffusionConfig;
use crate::Result;

/// Cumulative products ᾱ_t of the training noise schedule.
#[derive(Debug, Clone)]
pub struct NoiseSchedule {
    alphas_cumprod: Vec<f64>,
}

impl NoiseSchedule {
    /// The scaled-linear schedule: β_t = (√β_start + (√β_end − √β_start)·t/(T−1))².
    pub fn new(cfg: &DiffusionConfig) -> Self {
        let n = cfg.train_timesteps;
        let (a, b) = (cfg.beta_start.sqrt(), cfg.beta_end.sqrt());
        let mut prod = 1.0;
        let alphas_cumprod = (0..n)
            .map(|t| {
                let frac = if n > 1 {
                    t as f64 / (n - 1) as f64
                } else {
                    0.0
                };
                let beta = (a + (b - a) * frac).powi(2);
                prod *= 1.0 - beta;
                prod
            })
            .collect();
        Self { alphas_cumprod }
    }

    /// Number of training timesteps T.
    pub fn len(&self) -> usize {
        self.alphas_cumprod.len()
    }

    /// Whether the schedule has no steps (never true for a validated config).
    pub fn is_empty(&self) -> bool {
        self.alphas_cumprod.is_empty()
    }

    /// ᾱ_t.
    pub fn alpha_bar(&self, t: usize) -> f64 {
        self.alphas_cumprod[t]
    }

    /// Noises clean latents (B, …) to x_t = √ᾱ_t·x0 + √(1−ᾱ_t)·ε with a timestep per sample.
    pub fn add_noise(&self, x0: &Tensor, noise: &Tensor, t: &[usize]) -> Result<Tensor> {
        let b = x0.dim(0)?;
        let per_sample = |f: &dyn Fn(f64) -> f64| -> Result<Tensor> {
            let v: Vec<f32> = t.iter().map(|&ti| f(self.alpha_bar(ti)) as f32).collect();
            let mut shape = vec![b];
            shape.extend(std::iter::repeat_n(1, x0.rank() - 1));
            Ok(Tensor::from_vec(v, shape, x0.device())?)
        };
        let signal = per_sample(&|ab| ab.sqrt())?;
        let noise_scale = per_sample(&|ab| (1.0 - ab).sqrt())?;
        Ok((x0.broadcast_mul(&signal)? + noise.broadcast_mul(&noise_scale)?)?)
    }

    /// DDIM timesteps for `steps` steps, high to low ("leading" spacing: 800, 600, … 0 for
    /// T = 1000 and 5 steps).
    pub fn ddim_timesteps(&self, steps: usize) -> Vec<usize> {
        let ratio = self.len() / steps;
        (0..steps).rev().map(|i| i * ratio).collect()
    }

    /// One deterministic DDIM step (η = 0) from x_t to x_prev given the predicted ε;
    /// `prev` is `None` for the last step (ᾱ = 1).
    pub fn ddim_step(
        &self,
        x: &Tensor,
        eps: &Tensor,
        t: usize,
        prev: Option<usize>,
    ) -> Result<Tensor> {
        let x0 = self.predict_x0(x, eps, t)?;
        self.ddim_from_x0(&x0, eps, prev)
    }

    /// The clean sample that x_t and the predicted ε imply.
    pub fn predict_x0(&self, x: &Tensor, eps: &Tensor, t: usize) -> Result<Tensor> {
        let ab = self.alpha_bar(t);
        Ok(((x - eps.affine((1.0 - ab).sqrt(), 0.0)?)? / ab.sqrt())?)
    }

    /// The second half of a DDIM step: x_prev from a (possibly guided) clean sample.
    pub fn ddim_from_x0(&self, x0: &Tensor, eps: &Tensor, prev: Option<usize>) -> Result<Tensor> {
        let ab_prev = prev.map_or(1.0, |p| self.alpha_bar(p));
        Ok((x0.affine(ab_prev.sqrt(), 0.0)? + eps.affine((1.0 - ab_prev).sqrt(), 0.0)?)?)
    }
}
