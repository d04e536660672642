//! What the sim_bridge node adds per 20 fps frame on top of physics: checking a reference
//! chunk, building the `/feedback` and skeleton `/markers` messages and CDR-encoding them.

use criterion::{criterion_group, criterion_main, Criterion};

use bibo_msgs::builtin_interfaces::Time;
use bibo_sim::bridge::Bridge;
use bibo_sim::convert::{chunk_frames, motion_chunk, sim_feedback};
use bibo_sim::markers::{scene_markers, skeleton_marker};
use bibo_sim::testing::{cluttered_room, stand};
use bibo_sim::SimConfig;

fn node_frame(c: &mut Criterion) {
    let scene = cluttered_room(60, 10);
    let config = SimConfig::default();
    let bridge = Bridge::new(&scene, &config).expect("benchmark scene builds");
    let feedback = bridge.initial_feedback().clone();
    let chunk = motion_chunk(1, 20.0, &stand(config.start.position, 0.0, 40));

    c.bench_function("node/chunk_frames_40", |b| {
        b.iter(|| chunk_frames(&chunk, 20.0).expect("valid chunk"))
    });
    c.bench_function("node/feedback_and_skeleton_to_cdr", |b| {
        b.iter(|| {
            let fb = bibo_msgs::cdr::encode(&sim_feedback(&feedback, Time::default()));
            let sk = bibo_msgs::cdr::encode(&skeleton_marker(&feedback.joints, Time::default()));
            (fb, sk)
        })
    });
    c.bench_function("node/scene_markers_to_cdr", |b| {
        b.iter(|| bibo_msgs::cdr::encode(&scene_markers(&scene, Time::default())))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = node_frame
}
criterion_main!(benches);
