//! Checkpoint round trip and the errors of bad checkpoints and configs.

mod common;

use bibo_executor::{ControlInput, ExecutorConfig, ExecutorModel, GenerationRequest, Trainer};
use candle_core::Device;
use common::{max_abs_diff, randn, tiny_config};

fn trained_model() -> ExecutorModel {
    let mut model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mean: Vec<f32> = (0..12).map(|i| i as f32 * 0.1).collect();
    let std: Vec<f32> = (0..12).map(|i| 1.0 + i as f32 * 0.05).collect();
    model.set_normalisation(&mean, &std).unwrap();
    // A few updates so the weights differ from a fresh model of the same seed.
    let mut trainer = Trainer::new(&model).unwrap();
    for _ in 0..3 {
        trainer
            .train_vae_step(&model, &randn(40, &[2, 8, 12]))
            .unwrap();
    }
    model
}

#[test]
fn save_then_load_gives_the_same_generation() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("executor.safetensors");
    let model = trained_model();
    model.save(&path).unwrap();
    let loaded = ExecutorModel::load(&path, &Device::Cpu).unwrap();
    assert_eq!(loaded.config, model.config);
    let (executed, previous, caption) = (
        randn(41, &[1, 8, 12]),
        randn(42, &[1, 4, 12]),
        randn(43, &[1, 16]),
    );
    let controls = [ControlInput {
        location: Some([2.0, 0.0]),
        ..Default::default()
    }];
    let req = GenerationRequest {
        executed: &executed,
        previous: &previous,
        caption: &caption,
        controls: &controls,
        seed: 9,
    };
    let a = model.generate(&req).unwrap();
    let b = loaded.generate(&req).unwrap();
    assert_eq!(max_abs_diff(&a, &b), 0.0);
    assert_eq!(
        max_abs_diff(loaded.normalisation().1, model.normalisation().1),
        0.0
    );
    // And a fresh model of the same seed is different, so the load did set the weights.
    let fresh = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    assert!(max_abs_diff(&fresh.generate(&req).unwrap(), &a) > 1e-5);
}

#[test]
fn a_missing_checkpoint_names_the_file() {
    let err = ExecutorModel::load("/nonexistent/executor.safetensors", &Device::Cpu)
        .unwrap_err()
        .to_string();
    assert!(err.contains("/nonexistent/executor.safetensors"), "{err}");
}

#[test]
fn a_file_that_is_not_safetensors_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.safetensors");
    std::fs::write(&path, b"this is not a checkpoint").unwrap();
    let err = ExecutorModel::load(&path, &Device::Cpu)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bad.safetensors") && err.contains("not a safetensors file"),
        "{err}"
    );
}

#[test]
fn a_checkpoint_without_the_config_metadata_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plain.safetensors");
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    model.vae_vars.save(&path).unwrap();
    let err = ExecutorModel::load(&path, &Device::Cpu)
        .unwrap_err()
        .to_string();
    assert!(err.contains("format"), "{err}");
}

#[test]
fn a_checkpoint_missing_a_tensor_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("executor.safetensors");
    trained_model().save(&path).unwrap();
    // Rewrite the file without one tensor, keeping the metadata.
    let bytes = std::fs::read(&path).unwrap();
    let st = safetensors::SafeTensors::deserialize(&bytes).unwrap();
    let (_, header) = safetensors::SafeTensors::read_metadata(&bytes).unwrap();
    let kept: Vec<_> = st
        .tensors()
        .into_iter()
        .filter(|(name, _)| name != "denoiser.out.weight")
        .collect();
    let out = dir.path().join("cut.safetensors");
    safetensors::tensor::serialize_to_file(kept, header.metadata().clone(), &out).unwrap();
    let err = ExecutorModel::load(&out, &Device::Cpu)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("denoiser.out.weight") && err.contains("missing"),
        "{err}"
    );
}

#[test]
fn the_shipped_configs_parse_and_differ_in_size() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../config/executor");
    let paper = ExecutorConfig::from_file(format!("{root}/paper.yaml")).unwrap();
    let default = ExecutorConfig::from_file(format!("{root}/default.yaml")).unwrap();
    let d = &paper.model.denoiser;
    assert_eq!(
        (d.hidden, d.ffn, d.heads, d.layers, paper.model.latent_dim),
        (256, 1024, 4, 9, 64)
    );
    assert_eq!(paper.model.diffusion.sample_steps, 5);
    assert_eq!(paper.model.diffusion.guidance_scale, 7.5);
    assert!(default.model.denoiser.hidden < d.hidden);
}

#[test]
fn a_config_with_heads_not_dividing_hidden_names_the_field() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../config/executor/default.yaml"
    ))
    .unwrap();
    let bad = text.replace(
        "denoiser: {hidden: 128, ffn: 512, heads: 4",
        "denoiser: {hidden: 128, ffn: 512, heads: 3",
    );
    assert_ne!(bad, text);
    let err = ExecutorConfig::from_yaml(&bad, "bad.yaml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bad.yaml") && err.contains("model.denoiser.heads"),
        "{err}"
    );
}

#[test]
fn a_config_with_an_unknown_field_is_an_error() {
    let mut text = serde_yaml::to_string(&tiny_config()).unwrap();
    text = text.replace("kl_weight:", "kl_wieght:");
    let err = ExecutorConfig::from_yaml(&text, "typo.yaml")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("typo.yaml") && err.contains("kl_wieght"),
        "{err}"
    );
}

#[test]
fn frames_not_a_multiple_of_the_token_size_are_rejected() {
    let mut cfg = tiny_config();
    cfg.model.future_frames = 10;
    let err = ExecutorModel::new(cfg, &Device::Cpu)
        .unwrap_err()
        .to_string();
    assert!(err.contains("model.future_frames"), "{err}");
}
