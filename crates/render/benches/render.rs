//! Rendering speed on generated rooms: one 512×384 corner view, the whole multi-view set,
//! the anchor views, the bird's-eye map and the grid view.

use bibo_render::{
    anchor_views, birds_eye, corner_cameras, grid_view, multi_views, render, BirdsEyeOptions,
    RenderOptions,
};
use bibo_scene::generate::{build_scene, GenOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn views(c: &mut Criterion) {
    let scene = build_scene(&GenOptions::default(), 0);
    let cam = corner_cameras(&scene)[0];
    let anchor = scene
        .objects
        .iter()
        .find(|o| o.parent.is_none())
        .map(|o| o.id)
        .unwrap_or(0);
    c.bench_function("render one 512x384 view", |b| {
        b.iter(|| black_box(render(&scene, &cam, &RenderOptions::default())))
    });
    c.bench_function("multi_views (labelled)", |b| {
        b.iter(|| black_box(multi_views(&scene)))
    });
    c.bench_function("anchor_views (8 directions)", |b| {
        b.iter(|| black_box(anchor_views(&scene, anchor).unwrap()))
    });
    c.bench_function("birds_eye", |b| {
        b.iter(|| black_box(birds_eye(&scene, &BirdsEyeOptions::default()).unwrap()))
    });
    c.bench_function("grid_view", |b| {
        b.iter(|| black_box(grid_view(&scene, anchor).unwrap()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = views
}
criterion_main!(benches);
