//! The CPU's matrix-product peak as candle reaches it: one f32 (n × n) · (n × n) matmul,
//! 2·n³ FLOPs, for the executor's achieved GFLOP/s in docs/executor.md. Thread count from
//! `RAYON_NUM_THREADS`: `RAYON_NUM_THREADS=1 cargo bench -p bibo_executor --bench matmul`.

use std::time::Duration;

use bibo_executor::rng::SeededRng;
use candle_core::Device;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn matmul(c: &mut Criterion) {
    let mut group = c.benchmark_group("candle_matmul_f32");
    group.sample_size(20).measurement_time(Duration::from_secs(5));
    for n in [256usize, 512] {
        let mut rng = SeededRng::new(n as u64);
        let a = rng.randn((n, n), &Device::Cpu).unwrap();
        let b = rng.randn((n, n), &Device::Cpu).unwrap();
        // Criterion prints elements/s; one "element" is one FLOP here.
        group.throughput(Throughput::Elements(2 * (n * n * n) as u64));
        group.bench_function(format!("{n}x{n}x{n}"), |bench| {
            bench.iter(|| a.matmul(&b).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, matmul);
criterion_main!(benches);
