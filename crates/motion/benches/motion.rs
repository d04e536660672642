//! Throughput of the codec, the corpus generator and the BVH retargeter.
use std::hint::black_box;
use std::path::Path;

use bibo_motion::bvh::{load_bvh, BvhOptions};
use bibo_motion::corpus::generate_clip;
use bibo_motion::{encode, recover_from_ric, CodecMode};
use criterion::{criterion_group, criterion_main, Criterion};

fn codec(c: &mut Criterion) {
    // A 200-frame clip (the longest the corpus writes).
    let clip = (0..200u64)
        .map(|i| generate_clip(1, i, 5))
        .find(|c| c.joints.len() == 201)
        .expect("some clip has 201 frames");
    c.bench_function("encode dataset-exact, 201 frames", |b| {
        b.iter(|| encode(black_box(&clip.joints), CodecMode::DatasetExact).unwrap())
    });
    c.bench_function("encode causal, 201 frames", |b| {
        b.iter(|| {
            encode(
                black_box(&clip.joints),
                CodecMode::Causal { floor_height: 0.0 },
            )
            .unwrap()
        })
    });
    let features = encode(&clip.joints, CodecMode::DatasetExact)
        .unwrap()
        .features;
    c.bench_function("recover_from_ric, 200 rows", |b| {
        b.iter(|| recover_from_ric(black_box(&features)))
    });
}

fn corpus(c: &mut Criterion) {
    let mut i = 0u64;
    c.bench_function("generate_clip (mixed kinds)", |b| {
        b.iter(|| {
            i += 1;
            generate_clip(black_box(9), i % 64, 5)
        })
    });
}

fn bvh(c: &mut Criterion) {
    let path = Path::new("/usr/share/assimp/models/BVH/01_01.bvh");
    if path.exists() {
        c.bench_function("load_bvh CMU 01_01 (2752 frames at 120 fps)", |b| {
            b.iter(|| load_bvh(black_box(path), &BvhOptions::default()).unwrap())
        });
    }
}

criterion_group!(benches, codec, corpus, bvh);
criterion_main!(benches);
