//! Simulation speed: one 20 fps frame (six 120 Hz physics steps) of the humanoid walking,
//! in an empty room and in a room of 60 static and 10 dynamic boxes.

use criterion::{criterion_group, criterion_main, Criterion};

use std::f32::consts::PI;

use bibo_sim::testing::{cluttered_room, empty_room, turn, walk};
use bibo_sim::{SimConfig, StartPose, World};

fn bench_scene(c: &mut Criterion, name: &str, scene: bibo_core::scene::Scene) {
    let config = SimConfig {
        start: StartPose {
            position: [-3.0, 0.0],
            yaw: 0.0,
        },
        ..SimConfig::default()
    };
    let mut world = World::from_scene(&scene, &config).expect("benchmark scene builds");
    // Walk back and forth along the aisle, turning round at each end, forever.
    let mut motion = walk([-3.0, 0.0], [3.0, 0.0], 1.0);
    motion.extend(turn([3.0, 0.0], 0.0, PI, 30));
    motion.extend(walk([3.0, 0.0], [-3.0, 0.0], 1.0));
    motion.extend(turn([-3.0, 0.0], PI, 2.0 * PI, 30));
    let mut i = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let fb = world.step_frame(&motion[i % motion.len()]).expect("step");
            i += 1;
            fb
        })
    });
}

fn frame_step(c: &mut Criterion) {
    bench_scene(c, "step_frame/humanoid_only", empty_room(12.0, 10.0));
    bench_scene(c, "step_frame/60_static_10_dynamic", cluttered_room(60, 10));
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = frame_step
}
criterion_main!(benches);
