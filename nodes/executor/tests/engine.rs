//! The engine benchmark's fixed problems (`bibo_executor::engine`): what `export` writes
//! is complete and consistent, so another engine can reproduce it.

mod common;

use bibo_executor::engine::{export, DenoiserProblem, VaeProblem};
use bibo_executor::rng::SeededRng;
use bibo_executor::train::sorted_vars;
use bibo_executor::ExecutorModel;
use candle_core::Device;
use common::tiny_config;

#[test]
fn export_writes_weights_problems_and_every_gradient_and_the_losses_fall() {
    let device = Device::Cpu;
    let model = ExecutorModel::new(tiny_config(), &device).unwrap();
    let mut rng = SeededRng::new(9);
    let vae = VaeProblem::random(&model.config.model, 3, &mut rng, &device).unwrap();
    let den = DenoiserProblem::random(&model, 3, &mut rng, &device).unwrap();
    let initial_vae_loss: f32 = vae.loss(&model).unwrap().to_scalar().unwrap();
    let vae_names: Vec<String> = sorted_vars(&model.vae_vars)
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    let den_names: Vec<String> = sorted_vars(&model.denoiser_vars)
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let summary = export(&model, &vae, &den, 30, dir.path()).unwrap();

    assert_eq!(
        summary.vae_loss, initial_vae_loss,
        "the reference loss is the initial weights' loss"
    );
    assert_eq!(summary.vae_losses[0], summary.vae_loss);
    assert_eq!(summary.denoiser_losses[0], summary.denoiser_loss);
    assert!(
        summary.vae_losses[29] < 0.8 * summary.vae_losses[0],
        "{:?}",
        summary.vae_losses
    );
    assert!(
        summary.denoiser_losses[29] < summary.denoiser_losses[0],
        "{:?}",
        summary.denoiser_losses
    );

    let load = |f: &str| candle_core::safetensors::load(dir.path().join(f), &device).unwrap();
    let (params, problem, reference) = (
        load("params.safetensors"),
        load("problem.safetensors"),
        load("reference.safetensors"),
    );
    for n in &vae_names {
        assert!(params.contains_key(&format!("vae.{n}")), "weight vae.{n}");
        assert!(
            reference.contains_key(&format!("vae.grad.{n}")),
            "gradient vae.grad.{n}"
        );
    }
    for n in &den_names {
        assert!(
            params.contains_key(&format!("denoiser.{n}")),
            "weight denoiser.{n}"
        );
        assert!(
            reference.contains_key(&format!("denoiser.grad.{n}")),
            "gradient denoiser.grad.{n}"
        );
    }
    assert_eq!(problem["vae.frames"].dims(), &[3, 16, 12]);
    assert_eq!(problem["denoiser.t"].dims(), &[3]);
    assert_eq!(reference["vae.losses"].dims(), &[30]);
    // The exported weights are the initial ones: a fresh model of the same seed has them.
    let fresh = ExecutorModel::new(tiny_config(), &device).unwrap();
    for (n, var) in sorted_vars(&fresh.vae_vars) {
        let diff = (var.as_tensor() - &params[&format!("vae.{n}")])
            .unwrap()
            .abs()
            .unwrap();
        assert_eq!(
            diff.sum_all().unwrap().to_scalar::<f32>().unwrap(),
            0.0,
            "vae.{n}"
        );
    }
    assert!(dir.path().join("config.json").is_file());
}

#[test]
fn copy_denoiser_from_takes_the_other_models_denoiser_and_keeps_the_vae() {
    let device = Device::Cpu;
    let mut a = ExecutorModel::new(tiny_config(), &device).unwrap();
    let mut config = tiny_config();
    config.training.seed += 100;
    let b = ExecutorModel::new(config, &device).unwrap();
    let vae_before: Vec<f32> = sorted_vars(&a.vae_vars)[0]
        .1
        .as_tensor()
        .flatten_all()
        .unwrap()
        .to_vec1()
        .unwrap();
    a.copy_denoiser_from(&b).unwrap();
    for ((na, va), (_, vb)) in sorted_vars(&a.denoiser_vars)
        .into_iter()
        .zip(sorted_vars(&b.denoiser_vars))
    {
        let diff = (va.as_tensor() - vb.as_tensor()).unwrap().abs().unwrap();
        assert_eq!(
            diff.sum_all().unwrap().to_scalar::<f32>().unwrap(),
            0.0,
            "{na}"
        );
    }
    let vae_after: Vec<f32> = sorted_vars(&a.vae_vars)[0]
        .1
        .as_tensor()
        .flatten_all()
        .unwrap()
        .to_vec1()
        .unwrap();
    assert_eq!(vae_before, vae_after);
    let mut other = tiny_config();
    other.model.denoiser.ffn *= 2;
    let c = ExecutorModel::new(other, &device).unwrap();
    let err = a.copy_denoiser_from(&c).unwrap_err().to_string();
    assert!(err.contains("denoiser"), "{err}");
}
