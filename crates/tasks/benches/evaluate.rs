//! Cost of judging one frame: a three-step mission over a scene of 40 objects, held on its
//! first step (a wildcard touch, so all 20 book stacks are checked every frame; the body is
//! placed so that nothing completes).

use bibo_core::scene::{BoxPart, Placement, RoomType, Scene, SceneObject};
use bibo_tasks::success::{Contact, Criteria, FrameState, MissionEvaluator};
use bibo_tasks::{parse_task, Task};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn scene() -> Scene {
    let objects = (0..40u32)
        .map(|i| {
            let category = if i % 2 == 0 { "book stack" } else { "sofa" };
            SceneObject {
                id: i,
                name: format!("{category}{}", i / 2 + 1),
                category: category.into(),
                placement: Placement {
                    position: [i as f32 * 0.5, 0.0, 0.0],
                    yaw: 0.3,
                },
                size: [0.5, 0.5, 0.5],
                parts: vec![BoxPart {
                    name: "seat".into(),
                    center: [0.0, 0.0, 0.25],
                    size: [0.5, 0.5, 0.5],
                }],
                dynamic: false,
                parent: None,
            }
        })
        .collect();
    Scene {
        name: "bench".into(),
        room_type: RoomType::LivingRoom,
        floor: vec![[-1.0, -5.0], [25.0, -5.0], [25.0, 5.0], [-1.0, 5.0]],
        wall_height: 2.8,
        objects,
    }
}

fn task() -> Task {
    parse_task(
        r#"{"prompt": "grab a book, sit on a sofa while touching it, put the book back",
            "mission": [[{"object": "book stack*", "type": "touch"}],
                        [{"object": "sofa", "type": "sit"}, {"object": "book stack", "type": "touch"}],
                        [{"object": "book stack", "type": "touch"}]]}"#,
    )
    .expect("the bench task parses")
}

fn bench(c: &mut Criterion) {
    let scene = scene();
    let task = task();
    let mut joints = [[0.0f32; 3]; 22];
    for (i, j) in joints.iter_mut().enumerate() {
        *j = [3.0, 1.0 + i as f32 * 0.01, 0.1 * i as f32];
    }
    let contacts = (0..20)
        .map(|i| Contact {
            body: i,
            object: Some(format!("book stack{}", i + 1)),
            force: [0.0, 0.0, 5.0],
            point: [0.0; 3],
        })
        .collect();
    let frame = FrameState {
        frame: 0,
        joints,
        contacts,
        objects: vec![],
    };
    c.bench_function(
        "MissionEvaluator::update (40 objects, wildcard step)",
        |b| {
            let mut eval =
                MissionEvaluator::new(&task, &scene, Criteria::default()).expect("valid task");
            b.iter(|| eval.update(black_box(&frame)))
        },
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
