//! The causal VAE: prefix-stable decoding, causal encoding, shapes and gradients.

mod common;

use bibo_executor::ExecutorModel;
use candle_core::{Device, Tensor};
use common::{max_abs_diff, randn, tiny_config};

#[test]
fn decoding_concatenated_latents_keeps_the_prefix_frames() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let s_g = randn(1, &[2, 3, 8]);
    let s_f = randn(2, &[2, 4, 8]);
    let alone = model.vae.decode(&s_g).unwrap();
    let joint = model
        .vae
        .decode(&Tensor::cat(&[&s_g, &s_f], 1).unwrap())
        .unwrap();
    assert_eq!(alone.dims(), &[2, 12, 12]);
    assert_eq!(joint.dims(), &[2, 28, 12]);
    let prefix = joint.narrow(1, 0, 12).unwrap();
    assert!(
        max_abs_diff(&prefix, &alone) < 1e-5,
        "prefix frames changed by {}",
        max_abs_diff(&prefix, &alone)
    );
    // The future tokens do influence the frames they cover (the check above is not vacuous).
    let other_future = model
        .vae
        .decode(&Tensor::cat(&[&s_g, &randn(3, &[2, 4, 8])], 1).unwrap())
        .unwrap();
    assert!(
        max_abs_diff(
            &joint.narrow(1, 12, 16).unwrap(),
            &other_future.narrow(1, 12, 16).unwrap()
        ) > 1e-3
    );
}

#[test]
fn encoding_a_token_ignores_later_frames() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let frames = randn(4, &[1, 16, 12]);
    let changed_tail = Tensor::cat(
        &[&frames.narrow(1, 0, 8).unwrap(), &randn(5, &[1, 8, 12])],
        1,
    )
    .unwrap();
    let a = model.vae.encode(&frames).unwrap().mean;
    let b = model.vae.encode(&changed_tail).unwrap().mean;
    assert_eq!(a.dims(), &[1, 4, 8]);
    assert!(max_abs_diff(&a.narrow(1, 0, 2).unwrap(), &b.narrow(1, 0, 2).unwrap()) < 1e-5);
    assert!(max_abs_diff(&a.narrow(1, 2, 2).unwrap(), &b.narrow(1, 2, 2).unwrap()) > 1e-4);
}

#[test]
fn encoding_rejects_a_frame_count_that_is_not_whole_tokens() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let err = model
        .vae
        .encode(&randn(6, &[1, 10, 12]))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("frames") && err.contains("multiple of 4"),
        "{err}"
    );
}
