//! Cost of building one scene in memory and of writing one to disk with URDFs, tasks and the
//! floor plan.

use bibo_scene::{build_scene, generate_scenes, GenOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let opts = GenOptions {
        count: 1,
        seed: 7,
        living_room_share: 0.5,
    };
    c.bench_function("build_scene (bedroom, in memory)", |b| {
        b.iter(|| build_scene(black_box(&opts), 0))
    });
    c.bench_function("build_scene (living room, in memory)", |b| {
        b.iter(|| build_scene(black_box(&opts), 1))
    });
    let out = std::env::temp_dir().join(format!("bibo_scene_bench_{}", std::process::id()));
    c.bench_function("generate_scenes (1 scene to disk)", |b| {
        b.iter(|| generate_scenes(black_box(&opts), &out).map(|p| p.len()))
    });
    let _ = std::fs::remove_dir_all(&out);
}

criterion_group!(benches, bench);
criterion_main!(benches);
