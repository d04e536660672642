//! The training loop on a small procedural corpus: loss goes down, checkpoints are written,
//! and a resumed run continues the step count and ends where an uninterrupted run ends.

use std::ops::ControlFlow;
use std::path::Path;

use bibo_executor::config::{DiffusionConfig, TransformerConfig};
use bibo_executor::data::HumanMl3dDir;
use bibo_executor::dataset::WindowOptions;
use bibo_executor::training::{load_split, state_path, RunOptions, SplitData, Stage, TrainingRun};
use bibo_executor::{ExecutorConfig, ExecutorModel, ModelConfig, TrainConfig};
use candle_core::Device;

fn config(total_steps: usize) -> ExecutorConfig {
    let stack = TransformerConfig {
        hidden: 32,
        ffn: 64,
        heads: 2,
        layers: 1,
    };
    ExecutorConfig {
        model: ModelConfig {
            feature_dim: 263,
            frames_per_token: 4,
            latent_dim: 8,
            text_dim: 384,
            prefix_frames: 20,
            future_frames: 40,
            kl_weight: 1e-4,
            vae: stack.clone(),
            denoiser: stack,
            diffusion: DiffusionConfig {
                train_timesteps: 1000,
                beta_start: 0.00085,
                beta_end: 0.012,
                sample_steps: 5,
                guidance_scale: 7.5,
                cond_dropout: 0.1,
            },
        },
        training: TrainConfig {
            learning_rate: 3e-3,
            warmup_steps: 2,
            total_steps,
            grad_clip: 1.0,
            seed: 5,
        },
    }
}

fn data(dir: &Path) -> (SplitData, SplitData, HumanMl3dDir) {
    let opts = bibo_motion::CorpusOptions {
        clips: 24,
        seed: 11,
        threads: 1,
        captions_per_clip: 1,
    };
    bibo_motion::generate_corpus(&opts, dir).unwrap();
    let dir = HumanMl3dDir::open(dir).unwrap();
    let w = WindowOptions::new(20, 40);
    let train = load_split(&dir, Some("train"), w.clone(), None).unwrap();
    let val = load_split(&dir, Some("val"), w, None).unwrap();
    (train, val, dir)
}

fn model(total_steps: usize, dir: &HumanMl3dDir) -> ExecutorModel {
    let mut model = ExecutorModel::new(config(total_steps), &Device::Cpu).unwrap();
    let (mean, std) = dir.stats().unwrap();
    model.set_normalisation(&mean, &std).unwrap();
    model
}

fn options(out: &Path, steps: usize) -> RunOptions {
    RunOptions {
        stage: Stage::Vae,
        steps,
        batch: 4,
        validate_every: 0,
        validation_batches: 2,
        checkpoint_every: 3,
        out_dir: out.to_path_buf(),
        data_seed: 9,
    }
}

fn flat(model: &ExecutorModel) -> Vec<f32> {
    let data = model.vae_vars.data().lock().unwrap();
    let mut names: Vec<_> = data.keys().cloned().collect();
    names.sort();
    names
        .iter()
        .flat_map(|n| {
            data[n]
                .as_tensor()
                .flatten_all()
                .unwrap()
                .to_vec1::<f32>()
                .unwrap()
        })
        .collect()
}

/// A model trained `steps` steps without interruption, into `out`.
fn trained_straight(
    steps: usize,
    dir: &HumanMl3dDir,
    train: &SplitData,
    val: &SplitData,
    out: &Path,
) -> ExecutorModel {
    let m = model(steps, dir);
    TrainingRun::new(&m, train, val, options(out, steps))
        .unwrap()
        .run(|_| ControlFlow::Continue(()))
        .unwrap();
    m
}

/// The largest difference between the two models' VAE weights.
fn largest_difference(a: &ExecutorModel, b: &ExecutorModel) -> f32 {
    flat(a)
        .iter()
        .zip(&flat(b))
        .map(|(x, y)| (x - y).abs())
        .fold(0f32, f32::max)
}

#[test]
fn vae_training_lowers_the_validation_loss_and_writes_checkpoints() {
    let tmp = tempfile::tempdir().unwrap();
    let (train, val, dir) = data(&tmp.path().join("corpus"));
    let model = model(40, &dir);
    let out = tmp.path().join("run");
    let mut run = TrainingRun::new(&model, &train, &val, options(&out, 40)).unwrap();
    let before = run.validation_loss().unwrap();
    let mut seen = Vec::new();
    let summary = run
        .run(|p| {
            seen.push(p.step);
            ControlFlow::Continue(())
        })
        .unwrap();
    assert_eq!(seen, (1..=40).collect::<Vec<_>>());
    assert_eq!(summary.steps, 40);
    assert!(
        summary.validation_loss < 0.8 * before,
        "validation loss {before} -> {}",
        summary.validation_loss
    );
    for step in [3, 39, 40] {
        let ckpt = out.join(format!("vae-{step:06}.safetensors"));
        assert!(
            ckpt.is_file() && state_path(&ckpt).is_file(),
            "{}",
            ckpt.display()
        );
    }
    let loaded = ExecutorModel::load(&summary.checkpoint, &Device::Cpu).unwrap();
    assert_eq!(flat(&loaded), flat(&model));
}

#[test]
fn a_resumed_run_continues_the_step_count_and_matches_an_uninterrupted_one() {
    let tmp = tempfile::tempdir().unwrap();
    let (train, val, dir) = data(&tmp.path().join("corpus"));
    let straight = trained_straight(8, &dir, &train, &val, &tmp.path().join("a"));

    let first = model(8, &dir);
    let out = tmp.path().join("b");
    TrainingRun::new(&first, &train, &val, options(&out, 3))
        .unwrap()
        .run(|_| ControlFlow::Continue(()))
        .unwrap();
    let ckpt = out.join("vae-000003.safetensors");
    let resumed = ExecutorModel::load(&ckpt, &Device::Cpu).unwrap();
    let mut run = TrainingRun::new(&resumed, &train, &val, options(&out, 8)).unwrap();
    run.resume_from(&ckpt).unwrap();
    assert_eq!(run.step(), 3);
    let mut steps = Vec::new();
    run.run(|p| {
        steps.push(p.step);
        ControlFlow::Continue(())
    })
    .unwrap();
    assert_eq!(steps, vec![4, 5, 6, 7, 8]);
    let worst = largest_difference(&straight, &resumed);
    assert!(worst < 1e-5, "resumed weights differ by {worst}");
}

#[test]
fn a_run_stopped_by_its_progress_callback_saves_a_resumable_checkpoint_of_that_step() {
    let tmp = tempfile::tempdir().unwrap();
    let (train, val, dir) = data(&tmp.path().join("corpus"));
    let straight = trained_straight(8, &dir, &train, &val, &tmp.path().join("a"));

    let stopped = model(8, &dir);
    let out = tmp.path().join("b");
    // Stops at step 5, which is no multiple of checkpoint_every (3).
    let summary = TrainingRun::new(&stopped, &train, &val, options(&out, 8))
        .unwrap()
        .run(|p| {
            if p.step == 5 {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        })
        .unwrap();
    assert!(summary.interrupted);
    assert_eq!(summary.steps, 5);
    assert_eq!(summary.checkpoint, out.join("vae-000005.safetensors"));
    assert!(
        !out.join("vae.safetensors").exists(),
        "an interrupted run wrote the final file"
    );

    let resumed = ExecutorModel::load(&summary.checkpoint, &Device::Cpu).unwrap();
    let mut run = TrainingRun::new(&resumed, &train, &val, options(&out, 8)).unwrap();
    run.resume_from(&summary.checkpoint).unwrap();
    let end = run.run(|_| ControlFlow::Continue(())).unwrap();
    assert!(!end.interrupted);
    let worst = largest_difference(&straight, &resumed);
    assert!(
        worst < 1e-5,
        "stopped-and-resumed weights differ by {worst}"
    );
}

#[test]
fn resuming_a_vae_state_as_the_denoiser_is_an_error_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let (train, val, dir) = data(&tmp.path().join("corpus"));
    let m = model(3, &dir);
    let out = tmp.path().join("run");
    TrainingRun::new(&m, &train, &val, options(&out, 3))
        .unwrap()
        .run(|_| ControlFlow::Continue(()))
        .unwrap();
    let ckpt = out.join("vae-000003.safetensors");
    let mut opts = options(&out, 6);
    opts.stage = Stage::Denoiser;
    let mut run = TrainingRun::new(&m, &train, &val, opts).unwrap();
    let err = run.resume_from(&ckpt).unwrap_err().to_string();
    assert!(
        err.contains("vae-000003.state.safetensors") && err.contains("vae state"),
        "{err}"
    );
    let missing = run
        .resume_from(&out.join("nope.safetensors"))
        .unwrap_err()
        .to_string();
    assert!(missing.contains("nope.state.safetensors"), "{missing}");
}
