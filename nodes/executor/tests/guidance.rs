//! Control guidance: the differentiable objective measures what `window_targets` measures,
//! and guiding the shipped model lowers its control error on a fixed seed.

use std::path::Path;

use bibo_executor::control::{ControlInput, KEY_JOINT_COUNT};
use bibo_executor::control_table::{window_targets, WindowTargets};
use bibo_executor::data::HumanMl3dDir;
use bibo_executor::dataset::{
    window_poses, window_rows, MotionCorpus, WindowOptions, WindowSampler,
};
use bibo_executor::guidance::{ControlObjective, Guidance};
use bibo_executor::model::Decoding;
use bibo_executor::rng::SeededRng;
use bibo_executor::{ExecutorModel, GenerationRequest};
use bibo_motion::FEATURE_DIM;
use candle_core::{Device, Tensor};

const PREFIX: usize = 20;
const FUTURE: usize = 40;

fn corpus(dir: &Path) -> MotionCorpus {
    let opts = bibo_motion::CorpusOptions {
        clips: 16,
        seed: 5,
        threads: 1,
        captions_per_clip: 1,
    };
    bibo_motion::generate_corpus(&opts, dir).unwrap();
    MotionCorpus::load(&HumanMl3dDir::open(dir).unwrap(), None, 80).unwrap()
}

/// `n` regular windows: their raw rows (prefix + future) and the targets their futures reach.
fn windows(corpus: &MotionCorpus, n: usize, seed: u64) -> Vec<(Vec<f32>, WindowTargets)> {
    let options = WindowOptions {
        stance_fraction: 0.0,
        moving_fraction: 0.5,
        arriving_fraction: 0.0,
        ..WindowOptions::new(PREFIX, FUTURE)
    };
    let sampler = WindowSampler::new(corpus, options).unwrap();
    let mut rng = SeededRng::new(seed);
    (0..n)
        .map(|_| {
            let w = sampler.sample(&mut rng);
            let rows = window_rows(corpus, &w, PREFIX, FUTURE);
            (rows, window_targets(&window_poses(corpus, &w, FUTURE)))
        })
        .collect()
}

fn anchor_and_future(rows: &[f32]) -> (Tensor, Tensor) {
    let anchor = &rows[(PREFIX - 1) * FEATURE_DIM..PREFIX * FEATURE_DIM];
    let future = &rows[PREFIX * FEATURE_DIM..];
    (
        Tensor::from_slice(anchor, (1, FEATURE_DIM), &Device::Cpu).unwrap(),
        Tensor::from_slice(future, (1, FUTURE, FEATURE_DIM), &Device::Cpu).unwrap(),
    )
}

fn error_of(anchor: &Tensor, future: &Tensor, control: ControlInput) -> f32 {
    let objective = ControlObjective::new(anchor, &[control]).unwrap();
    objective.errors(future).unwrap().to_vec1::<f32>().unwrap()[0]
}

#[test]
fn the_objective_measures_each_signal_as_window_targets_does() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path());
    for (rows, truth) in windows(&corpus, 12, 1) {
        let (anchor, future) = anchor_and_future(&rows);
        let close = |got: f32, want: f32, what: &str| {
            assert!(
                (got - want).abs() <= 2e-3 * want.max(1e-2),
                "{what}: objective {got}, window_targets {want}"
            );
        };
        let location = [truth.location[0] + 0.3, truth.location[1] - 0.2];
        close(
            error_of(
                &anchor,
                &future,
                ControlInput {
                    location: Some(location),
                    ..Default::default()
                },
            ),
            0.13,
            "location",
        );
        close(
            error_of(
                &anchor,
                &future,
                ControlInput {
                    facing: Some(truth.facing + 0.4),
                    ..Default::default()
                },
            ),
            1.0 - 0.4f32.cos(),
            "facing",
        );
        close(
            error_of(
                &anchor,
                &future,
                ControlInput {
                    speed: Some(truth.speed + 0.1),
                    ..Default::default()
                },
            ),
            0.01,
            "speed",
        );
        for j in 0..KEY_JOINT_COUNT {
            let mut key_joints = [None; KEY_JOINT_COUNT];
            let t = truth.key_joints[j];
            key_joints[j] = Some([t[0] + 0.1, t[1] - 0.2, t[2] + 0.3]);
            close(
                error_of(
                    &anchor,
                    &future,
                    ControlInput {
                        key_joints,
                        ..Default::default()
                    },
                ),
                0.14,
                &format!("key joint {j}"),
            );
        }
        // Its own targets cost nothing; the errors of several signals add up.
        let all = ControlInput {
            location: Some(truth.location),
            facing: Some(truth.facing),
            speed: Some(truth.speed),
            key_joints: truth.key_joints.map(Some),
        };
        assert!(error_of(&anchor, &future, all.clone()) < 1e-4);
        let two = ControlInput {
            location: Some(location),
            speed: Some(truth.speed + 0.1),
            ..Default::default()
        };
        close(error_of(&anchor, &future, two), 0.14, "location and speed");
    }
}

#[test]
fn an_objective_with_no_signal_is_empty_and_a_mismatched_batch_is_an_error() {
    let anchors = Tensor::zeros((2, FEATURE_DIM), candle_core::DType::F32, &Device::Cpu).unwrap();
    let none = ControlObjective::new(&anchors, &vec![ControlInput::default(); 2]).unwrap();
    assert!(none.is_empty());
    let err = ControlObjective::new(&anchors, &[ControlInput::default()]).unwrap_err();
    assert!(err.to_string().contains("controls"), "{err}");
}

/// The shipped model, guided and not, on the same windows and noise: guidance must bring the
/// final pelvis closer to the location target.
#[test]
fn guidance_lowers_the_shipped_models_location_error_on_a_fixed_seed() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/executor");
    let model = ExecutorModel::load(&root.join("default.safetensors"), &Device::Cpu).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path());
    let samples = windows(&corpus, 8, 2);
    let b = samples.len();
    let mut prefix = Vec::new();
    let mut controls = Vec::new();
    for (rows, truth) in &samples {
        prefix.extend_from_slice(&rows[..PREFIX * FEATURE_DIM]);
        // A target 1 m to the side of where the clip went, so it must be steered to.
        controls.push(ControlInput {
            location: Some([truth.location[0], truth.location[1] + 1.0]),
            ..Default::default()
        });
    }
    let executed = Tensor::from_vec(prefix, (b, PREFIX, FEATURE_DIM), &Device::Cpu).unwrap();
    let caption = Tensor::zeros(
        (b, model.config.model.text_dim),
        candle_core::DType::F32,
        &Device::Cpu,
    )
    .unwrap();
    let request = GenerationRequest {
        executed: &executed,
        previous: &executed,
        caption: &caption,
        controls: &controls,
        seed: 11,
    };
    let anchors = executed
        .narrow(1, PREFIX - 1, 1)
        .unwrap()
        .squeeze(1)
        .unwrap();
    let objective = ControlObjective::new(&anchors, &controls).unwrap();
    let mean_error = |guidance: Guidance| {
        let future = model
            .generate_guided(&request, Decoding::Joint, guidance)
            .unwrap();
        let e: Vec<f32> = objective.errors(&future).unwrap().to_vec1().unwrap();
        e.iter().map(|v| v.sqrt()).sum::<f32>() / b as f32
    };
    let plain = mean_error(Guidance::OFF);
    let guided = mean_error(Guidance::DEFAULT);
    assert!(
        guided < 0.5 * plain,
        "guided location error {guided} m against {plain} m unguided"
    );
    // Off is the paper's sampler, bit for bit.
    let a = model.generate(&request).unwrap();
    let b = model
        .generate_guided(&request, Decoding::Joint, Guidance::OFF)
        .unwrap();
    let diff: f32 = (a - b)
        .unwrap()
        .abs()
        .unwrap()
        .max_all()
        .unwrap()
        .to_scalar()
        .unwrap();
    assert_eq!(diff, 0.0);
}

/// A sit sends its stand point as the location and the hips behind it as the pelvis target;
/// pulling towards both put the hips halfway between them.
#[test]
fn regression_a_sits_location_pulled_the_hips_off_their_target() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path());
    let (rows, truth) = windows(&corpus, 1, 3).remove(0);
    let (anchor, future) = anchor_and_future(&rows);
    let mut key_joints = [None; KEY_JOINT_COUNT];
    key_joints[0] = Some(truth.key_joints[0]);
    let sit = ControlInput {
        location: Some([truth.location[0] + 0.4, truth.location[1]]),
        key_joints,
        ..Default::default()
    };
    assert!(error_of(&anchor, &future, sit) < 1e-4);
}
