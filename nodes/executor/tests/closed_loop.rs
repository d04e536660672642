//! Closed loop with the shipped checkpoint (`models/executor/default.safetensors`, from
//! `bibo train`): "A person is walking." towards a target 2 m ahead, each chunk executed
//! kinematically (the reference fed back as the executed motion, as a perfect tracker
//! would), for a bounded number of chunks; the root must end within 0.5 m of the target.
//! `BIBO_EXECUTOR_CHECKPOINT` points it at another checkpoint (e.g. an intermediate one).

use std::path::{Path, PathBuf};

use bibo_core::skeleton::Joint;
use bibo_executor::node::text_encoder_dir;
use bibo_executor::online::{Command, OnlineExtender, OnlineParams};
use bibo_executor::text::TextEncoder;
use bibo_executor::ExecutorModel;
use candle_core::Device;

const REPO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
/// Chunks of 40 frames: 8 s, enough to walk 2 m and settle.
const CHUNKS: usize = 4;

fn checkpoint() -> PathBuf {
    std::env::var_os("BIBO_EXECUTOR_CHECKPOINT")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(REPO).join("models/executor/default.safetensors"))
}

#[test]
#[ignore = "the shipped checkpoint is under-trained (models/executor/README.md); run once it is retrained"]
fn walking_to_a_target_two_metres_ahead_ends_within_half_a_metre() {
    let path = checkpoint();
    let model = ExecutorModel::load(&path, &Device::Cpu).unwrap_or_else(|e| {
        panic!("{e} (the trained checkpoint comes from `bibo train`; see docs/executor.md)")
    });
    let text =
        TextEncoder::load(text_encoder_dir("", Path::new(REPO)).unwrap(), &Device::Cpu).unwrap();
    let params = OnlineParams {
        seed: 11,
        ..OnlineParams::default()
    };
    let mut ex = OnlineExtender::new(model, text, params).unwrap();
    // Standing at (1, −1) facing +Y; the target is 2 m ahead.
    let yaw = std::f32::consts::FRAC_PI_2;
    let target = [1.0, 1.0];
    ex.observe(0, bibo_sim::poses::standing_frame([1.0, -1.0], yaw))
        .unwrap();
    ex.set_command(Command {
        id: 1,
        caption: "A person is walking.".into(),
        location: Some(target),
        ..Command::default()
    })
    .unwrap();
    let mut roots = Vec::new();
    for _ in 0..CHUNKS {
        let chunk = ex.step().unwrap().expect("lockstep: a chunk is due");
        for (k, pose) in chunk.frames.iter().enumerate() {
            ex.observe(chunk.start_frame + k as i64, *pose).unwrap();
        }
        let p = chunk.frames.last().unwrap()[Joint::Pelvis as usize];
        roots.push([p[0], p[1]]);
    }
    let end = roots.last().unwrap();
    let error = ((end[0] - target[0]).powi(2) + (end[1] - target[1]).powi(2)).sqrt();
    assert!(
        error <= 0.5,
        "root ends at {end:?}, {error:.2} m from {target:?}; root after each chunk: {roots:?} ({})",
        path.display()
    );
}
