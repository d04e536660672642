//! Time of one generation (encode M_a and M_g, 5 DDIM steps with batched CFG, joint decode)
//! for the `default` and `paper` configs, batch 1, without and with control guidance. Run single-threaded with
//! `RAYON_NUM_THREADS=1 cargo bench -p bibo_executor --bench generation`.

use std::time::Duration;

use bibo_executor::guidance::Guidance;
use bibo_executor::model::Decoding;
use bibo_executor::rng::SeededRng;
use bibo_executor::{flops, ControlInput, ExecutorConfig, ExecutorModel, GenerationRequest};
use candle_core::Device;
use criterion::{criterion_group, criterion_main, Criterion};

fn generation(c: &mut Criterion) {
    let mut group = c.benchmark_group("executor_generation");
    group
        .sample_size(10)
        .measurement_time(Duration::from_secs(8));
    for name in ["default", "paper"] {
        let path = format!(
            "{}/../../config/executor/{name}.yaml",
            env!("CARGO_MANIFEST_DIR")
        );
        let config = ExecutorConfig::from_file(&path).expect("shipped config");
        let m = config.model.clone();
        let model = ExecutorModel::new(config, &Device::Cpu).expect("model");
        let mut rng = SeededRng::new(1);
        let executed = rng
            .randn((1, m.prefix_frames, m.feature_dim), &Device::Cpu)
            .unwrap();
        let previous = rng
            .randn((1, m.prefix_frames, m.feature_dim), &Device::Cpu)
            .unwrap();
        let caption = rng.randn((1, m.text_dim), &Device::Cpu).unwrap();
        let controls = [ControlInput {
            location: Some([2.0, 0.5]),
            speed: Some(1.0),
            ..Default::default()
        }];
        let request = GenerationRequest {
            executed: &executed,
            previous: &previous,
            caption: &caption,
            controls: &controls,
            seed: 3,
        };
        eprintln!(
            "{name}: {:.3} GFLOP per generation",
            flops::generation(&m) as f64 / 1e9
        );
        group.bench_function(name, |b| b.iter(|| model.generate(&request).unwrap()));
        // With the control guidance the executor node can turn on (3 gradient steps on the
        // decoded future per DDIM step).
        group.bench_function(format!("{name}_guided"), |b| {
            b.iter(|| {
                model
                    .generate_guided(&request, Decoding::Joint, Guidance::DEFAULT)
                    .unwrap()
            })
        });
    }
    group.finish();
}

criterion_group!(benches, generation);
criterion_main!(benches);
