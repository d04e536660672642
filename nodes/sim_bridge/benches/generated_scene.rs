//! Simulation speed in a generated room: the humanoid standing on a free floor spot of
//! `livingroom_0003` of the default dataset (`bibo_scene`, 100 scenes, seed 0; the room the
//! success-criteria tests use), one 20 fps frame (six 120 Hz physics steps) per iteration,
//! every object of the room in the physics world.

use criterion::{criterion_group, criterion_main, Criterion};

use bibo_scene::{build_scene, sample_start, GenOptions};
use bibo_sim::testing::stand;
use bibo_sim::{SimConfig, StartPose, World};

fn standing_in_a_generated_living_room(c: &mut Criterion) {
    let opts = GenOptions {
        count: 100,
        seed: 0,
        living_room_share: 0.5,
    };
    let scene = build_scene(&opts, 3);
    let position = sample_start(&scene, 0.3, 0).expect("the room has free floor");
    let start = StartPose { position, yaw: 0.0 };
    let config = SimConfig {
        start,
        ..SimConfig::default()
    };
    let mut world = World::from_scene(&scene, &config).expect("generated scene builds");
    let standing = stand(position, 0.0, 1)[0];
    let name = format!(
        "step_frame/standing_in_generated_{}_{}_objects",
        scene.name,
        scene.objects.len()
    );
    c.bench_function(&name, |b| {
        b.iter(|| world.step_frame(&standing).expect("step"))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = standing_in_a_generated_living_room
}
criterion_main!(benches);
