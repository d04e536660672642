//! DDIM sampling with classifier-free guidance: shapes, determinism, conditioning, errors.

mod common;

use bibo_executor::{ControlInput, ExecutorModel, GenerationRequest};
use candle_core::{Device, Tensor};
use common::{max_abs_diff, randn, tiny_config};

struct Inputs {
    executed: Tensor,
    previous: Tensor,
    caption: Tensor,
    controls: Vec<ControlInput>,
}

fn inputs(b: usize) -> Inputs {
    Inputs {
        executed: randn(30, &[b, 8, 12]),
        previous: randn(31, &[b, 8, 12]),
        caption: randn(32, &[b, 16]),
        controls: vec![
            ControlInput {
                speed: Some(1.0),
                facing: Some(0.5),
                ..Default::default()
            };
            b
        ],
    }
}

fn request(i: &Inputs, seed: u64) -> GenerationRequest<'_> {
    GenerationRequest {
        executed: &i.executed,
        previous: &i.previous,
        caption: &i.caption,
        controls: &i.controls,
        seed,
    }
}

#[test]
fn generation_has_the_future_shape_and_is_deterministic_for_a_seed() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let i = inputs(3);
    let a = model.generate(&request(&i, 7)).unwrap();
    assert_eq!(a.dims(), &[3, 8, 12]);
    let b = model.generate(&request(&i, 7)).unwrap();
    assert_eq!(max_abs_diff(&a, &b), 0.0);
    let c = model.generate(&request(&i, 8)).unwrap();
    assert!(
        max_abs_diff(&a, &c) > 1e-4,
        "another seed must give other motion"
    );
}

#[test]
fn the_caption_changes_the_generated_motion() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mut i = inputs(1);
    let a = model.generate(&request(&i, 3)).unwrap();
    i.caption = randn(99, &[1, 16]);
    let b = model.generate(&request(&i, 3)).unwrap();
    assert!(max_abs_diff(&a, &b) > 1e-5);
}

#[test]
fn samples_of_a_batch_do_not_influence_each_other() {
    // The conditional and unconditional passes share one forward of batch 2B: sample 0 of
    // a batch of 2 must match the same sample generated alone (same initial noise row).
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let two = inputs(2);
    let both = model.generate(&request(&two, 5)).unwrap();
    let one = Inputs {
        executed: two.executed.narrow(0, 0, 1).unwrap(),
        previous: two.previous.narrow(0, 0, 1).unwrap(),
        caption: two.caption.narrow(0, 0, 1).unwrap(),
        controls: two.controls[..1].to_vec(),
    };
    // Noise for batch 1 is the first 1/2 of the batch-2 noise: rows are drawn in order.
    let alone = model.generate(&request(&one, 5)).unwrap();
    assert!(max_abs_diff(&both.narrow(0, 0, 1).unwrap(), &alone) < 1e-4);
}

#[test]
fn the_guidance_scale_changes_the_motion() {
    let mut cfg = tiny_config();
    cfg.model.diffusion.guidance_scale = 1.0;
    let guided = ExecutorModel::new(cfg.clone(), &Device::Cpu).unwrap();
    cfg.model.diffusion.guidance_scale = 7.5;
    let strong = ExecutorModel::new(cfg, &Device::Cpu).unwrap();
    let i = inputs(1);
    let a = guided.generate(&request(&i, 1)).unwrap();
    let b = strong.generate(&request(&i, 1)).unwrap();
    // Same weights (same seed), different guidance: the scale must matter.
    assert!(max_abs_diff(&a, &b) > 1e-5);
}

#[test]
fn a_nan_in_a_control_input_is_an_error_naming_it() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mut i = inputs(2);
    i.controls[1].key_joints[2] = Some([0.0, f32::NAN, 1.0]);
    let err = model.generate(&request(&i, 1)).unwrap_err().to_string();
    assert!(err.contains("control[1].key_joints.LeftWrist"), "{err}");
    i.controls[1] = ControlInput {
        speed: Some(f32::INFINITY),
        ..Default::default()
    };
    let err = model.generate(&request(&i, 1)).unwrap_err().to_string();
    assert!(err.contains("control[1].speed"), "{err}");
}

#[test]
fn a_nan_in_the_executed_motion_is_an_error() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mut i = inputs(1);
    let mut v = i.executed.flatten_all().unwrap().to_vec1::<f32>().unwrap();
    v[17] = f32::NAN;
    i.executed = Tensor::from_vec(v, (1, 8, 12), &Device::Cpu).unwrap();
    let err = model.generate(&request(&i, 1)).unwrap_err().to_string();
    assert!(
        err.contains("executed") && err.contains("index 17"),
        "{err}"
    );
}

#[test]
fn mismatched_batch_sizes_are_an_error() {
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mut i = inputs(2);
    i.controls.pop();
    assert!(model.generate(&request(&i, 1)).is_err());
}

#[test]
fn decoding_the_future_alone_ignores_the_previous_motion() {
    // Joint decoding conditions the future on M_g through the causal decoder; decoding S_f
    // alone (the ablation) must not depend on M_g at all.
    use bibo_executor::model::Decoding;
    let model = ExecutorModel::new(tiny_config(), &Device::Cpu).unwrap();
    let mut i = inputs(1);
    let joint = model.generate(&request(&i, 2)).unwrap();
    let alone = model
        .generate_decoding(&request(&i, 2), Decoding::FutureAlone)
        .unwrap();
    assert_eq!(alone.dims(), joint.dims());
    assert!(max_abs_diff(&joint, &alone) > 1e-5);
    i.previous = randn(77, &[1, 8, 12]);
    let joint_other = model.generate(&request(&i, 2)).unwrap();
    let alone_other = model
        .generate_decoding(&request(&i, 2), Decoding::FutureAlone)
        .unwrap();
    assert!(max_abs_diff(&joint, &joint_other) > 1e-5);
    assert_eq!(max_abs_diff(&alone, &alone_other), 0.0);
}
