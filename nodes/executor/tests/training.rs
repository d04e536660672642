//! Gradient coverage and loss decrease of the training steps.

mod common;

use bibo_executor::train::learning_rate;
use bibo_executor::{ExecutorModel, Trainer};
use candle_core::Device;
use candle_nn::VarMap;
use common::{denoiser_batch, randn, tiny_config};

/// Names of parameters whose gradient is missing or identically zero.
fn without_gradient(vars: &VarMap, grads: &candle_core::backprop::GradStore) -> Vec<String> {
    let data = vars.data().lock().unwrap();
    let mut missing: Vec<String> = data
        .iter()
        .filter(|(_, v)| match grads.get(v.as_tensor()) {
            Some(g) => {
                g.abs()
                    .unwrap()
                    .sum_all()
                    .unwrap()
                    .to_scalar::<f32>()
                    .unwrap()
                    == 0.0
            }
            None => true,
        })
        .map(|(k, _)| k.clone())
        .collect();
    missing.sort();
    missing
}

#[test]
fn every_vae_parameter_gets_a_gradient() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mut trainer = Trainer::new(&model).unwrap();
    let loss = trainer.vae_loss(&model, &randn(7, &[2, 8, 12])).unwrap();
    let grads = loss.backward().unwrap();
    assert!(model.vae_vars.all_vars().len() > 40);
    assert_eq!(
        without_gradient(&model.vae_vars, &grads),
        Vec::<String>::new()
    );
}

#[test]
fn every_denoiser_parameter_gets_a_gradient() {
    let mut cfg = tiny_config();
    // With dropout every sample would use either the condition or the null token; a batch
    // of 8 at 0.5 reaches both, so all parameters (null tokens included) are used.
    cfg.model.diffusion.cond_dropout = 0.5;
    let model = ExecutorModel::new(cfg.clone(), &Device::Cpu).unwrap();
    let mut trainer = Trainer::new(&model).unwrap();
    let mut batch = denoiser_batch(&cfg, 8, 10);
    // Every control signal present in every sample, so whichever samples keep the
    // condition reach all control MLPs.
    for c in &mut batch.controls {
        c.key_joints = [Some([0.1, 0.0, 0.9]); 6];
        c.speed = Some(0.5);
        c.location = Some([0.2, 0.1]);
    }
    let loss = trainer.denoiser_loss(&model, &batch).unwrap();
    let grads = loss.backward().unwrap();
    assert_eq!(
        without_gradient(&model.denoiser_vars, &grads),
        Vec::<String>::new()
    );
    // The denoiser loss must not train the VAE.
    let vae = model.vae_vars.all_vars();
    assert!(vae.iter().all(|v| grads.get(v.as_tensor()).is_none()));
}

#[test]
fn vae_loss_decreases_over_fifty_steps() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mut trainer = Trainer::new(&model).unwrap();
    let frames = randn(11, &[4, 8, 12]);
    let first = trainer.train_vae_step(&model, &frames).unwrap();
    let mut last = first;
    for _ in 0..49 {
        last = trainer.train_vae_step(&model, &frames).unwrap();
    }
    assert!(first.loss.is_finite() && first.grad_norm > 0.0);
    assert!(
        last.loss < 0.7 * first.loss,
        "loss {} -> {}",
        first.loss,
        last.loss
    );
}

#[test]
fn denoiser_loss_decreases_over_fifty_steps() {
    let cfg = tiny_config();
    let model = ExecutorModel::new(cfg.clone(), &Device::Cpu).unwrap();
    let mut trainer = Trainer::new(&model).unwrap();
    let batch = denoiser_batch(&cfg, 8, 20);
    // Average over a few steps: each step draws new timesteps and noise.
    let mean_loss = |trainer: &mut Trainer, n: usize| -> f32 {
        (0..n)
            .map(|_| trainer.train_denoiser_step(&model, &batch).unwrap().loss)
            .sum::<f32>()
            / n as f32
    };
    let early = mean_loss(&mut trainer, 5);
    for _ in 0..40 {
        trainer.train_denoiser_step(&model, &batch).unwrap();
    }
    let late = mean_loss(&mut trainer, 5);
    assert!(late < 0.8 * early, "loss {early} -> {late}");
}

#[test]
fn learning_rate_warms_up_linearly_then_decays_by_cosine() {
    let cfg = tiny_config().training; // peak 2e-3, warm-up 5, total 200
    assert!((learning_rate(&cfg, 0) - 2e-3 / 5.0).abs() < 1e-12);
    assert!((learning_rate(&cfg, 4) - 2e-3).abs() < 1e-12);
    assert!((learning_rate(&cfg, 5) - 2e-3).abs() < 1e-12);
    let halfway = 5 + (200 - 5) / 2;
    assert!((learning_rate(&cfg, halfway) - 1e-3).abs() < 2e-5);
    assert!(learning_rate(&cfg, 200) < 1e-12);
    assert!(learning_rate(&cfg, 1000) < 1e-12);
}

#[test]
fn training_is_reproducible_from_the_seed() {
    let run = || {
        let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
        let mut trainer = Trainer::new(&model).unwrap();
        let frames = randn(12, &[2, 8, 12]);
        (0..3)
            .map(|_| trainer.train_vae_step(&model, &frames).unwrap().loss)
            .collect::<Vec<_>>()
    };
    assert_eq!(run(), run());
}

#[test]
fn gradient_clipping_bounds_the_global_norm() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mut trainer = Trainer::new(&model).unwrap();
    let loss = trainer
        .vae_loss(&model, &randn(13, &[2, 8, 12]).affine(50.0, 0.0).unwrap())
        .unwrap();
    let mut grads = loss.backward().unwrap();
    let vars = model.vae_vars.all_vars();
    let before = bibo_executor::train::clip_gradients(&mut grads, &vars, 1.0).unwrap();
    assert!(before > 1.0, "test needs a large gradient, got {before}");
    let after = bibo_executor::train::clip_gradients(&mut grads, &vars, 1.0).unwrap();
    assert!((after - 1.0).abs() < 1e-3, "norm after clipping {after}");
}
