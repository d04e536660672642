//! The text–motion evaluator: gradients reach every parameter, a checkpoint round-trips
//! (and a broken one is an error naming the file), and a short training run on a small
//! generated corpus matches its captions to their motions far above chance.

use std::path::Path;

use bibo_eval::motion_quality::r_precision;
use bibo_eval::text_motion::{first_captions, train, EvaluatorConfig, TextMotionEvaluator};
use bibo_executor::data::HumanMl3dDir;
use bibo_executor::dataset::MotionCorpus;
use bibo_executor::node::text_encoder_dir;
use bibo_executor::text::TextEncoder;
use bibo_motion::FEATURE_DIM;
use candle_core::Device;

const REPO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");

fn corpus(dir: &Path, clips: usize) -> MotionCorpus {
    let opts = bibo_motion::CorpusOptions {
        clips,
        seed: 9,
        threads: 2,
        captions_per_clip: 2,
    };
    bibo_motion::generate_corpus(&opts, dir).unwrap();
    MotionCorpus::load(&HumanMl3dDir::open(dir).unwrap(), None, 40).unwrap()
}

fn small() -> EvaluatorConfig {
    EvaluatorConfig {
        max_frames: 120,
        hidden: 32,
        embed: 32,
        batch: 16,
        ..EvaluatorConfig::default()
    }
}

fn evaluator(corpus: &MotionCorpus, config: EvaluatorConfig) -> TextMotionEvaluator {
    let (mean, std) = (corpus.mean.clone(), corpus.std.clone());
    TextMotionEvaluator::new(config, mean, std, 384, &Device::Cpu).unwrap()
}

fn text() -> TextEncoder {
    TextEncoder::load(text_encoder_dir("", Path::new(REPO)).unwrap(), &Device::Cpu).unwrap()
}

#[test]
fn every_evaluator_parameter_receives_a_gradient() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path(), 8);
    let ev = evaluator(&corpus, small());
    let clips: Vec<&[f32]> = corpus.clips.iter().map(|c| c.features.as_slice()).collect();
    let captions: Vec<Vec<f32>> = (0..clips.len())
        .map(|i| {
            (0..384)
                .map(|k| ((i * 7 + k) as f32 * 0.37).sin())
                .collect()
        })
        .collect();
    let grads = ev.loss(&clips, &captions).unwrap().backward().unwrap();
    for (name, var) in ev.parameters() {
        let g = grads
            .get(var.as_tensor())
            .unwrap_or_else(|| panic!("{name} has no gradient"));
        let norm = g
            .sqr()
            .unwrap()
            .sum_all()
            .unwrap()
            .to_scalar::<f32>()
            .unwrap();
        assert!(norm > 0.0, "{name} has a zero gradient");
    }
}

#[test]
fn a_saved_evaluator_loads_back_identical_and_a_broken_file_names_itself() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(&tmp.path().join("corpus"), 4);
    let ev = evaluator(&corpus, small());
    let path = tmp.path().join("evaluator.safetensors");
    ev.save(&path).unwrap();
    let back = TextMotionEvaluator::load(&path, &Device::Cpu).unwrap();
    assert_eq!(back.config, ev.config);
    let clips: Vec<&[f32]> = corpus.clips.iter().map(|c| c.features.as_slice()).collect();
    assert_eq!(
        back.embed_motions(&clips).unwrap(),
        ev.embed_motions(&clips).unwrap()
    );
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let err = TextMotionEvaluator::load(&path, &Device::Cpu)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("evaluator.safetensors"), "{err}");
    let bad = vec![f32::NAN; FEATURE_DIM * 3];
    let err = ev.embed_motions(&[&bad]).unwrap_err().to_string();
    assert!(err.contains("not finite"), "{err}");
}

#[test]
fn a_short_training_run_matches_captions_to_their_motions_far_above_chance() {
    let tmp = tempfile::tempdir().unwrap();
    let corpus = corpus(tmp.path(), 96);
    let text = text();
    let config = EvaluatorConfig {
        steps: 150,
        ..small()
    };
    let ev = evaluator(&corpus, config);
    let clips: Vec<&[f32]> = corpus.clips.iter().map(|c| c.features.as_slice()).collect();
    let captions = first_captions(&corpus, &text).unwrap();
    let before = r_precision(
        &ev.embed_texts(&captions).unwrap(),
        &ev.embed_motions(&clips).unwrap(),
    )
    .unwrap();
    let report = train(&ev, &corpus, &corpus, &text, |_, _| true).unwrap();
    assert_eq!(report.steps, 150);
    // Chance top-3 is 3/32 ≈ 0.09; on its own training clips it must do far better.
    let after = report.validation_r_precision.unwrap();
    assert!(
        after[2] > 0.5 && after[2] > before[2] + 0.3,
        "top-3 before {before:?}, after {after:?} (loss {})",
        report.final_loss
    );
}
