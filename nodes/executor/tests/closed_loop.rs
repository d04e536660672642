//! Closed loop with the shipped checkpoint (`models/executor/default.safetensors`, from
//! `bibo train`): "A person is walking." towards a target 2 m ahead, each chunk executed
//! kinematically (the reference fed back as the executed motion, as a perfect tracker
//! would), for a bounded number of chunks; the root must end within 0.5 m of the target.
//! `BIBO_EXECUTOR_CHECKPOINT` points it at another checkpoint (e.g. an intermediate one).

use std::path::{Path, PathBuf};

use bibo_core::skeleton::Joint;
use bibo_executor::node::text_encoder_dir;
use bibo_executor::online::{Command, OnlineExtender, OnlineParams, RootFrame};
use bibo_executor::selection::control_cost;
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

/// The shipped model and caption encoder, with the online extension seeded by `seed`.
fn extender(seed: u64) -> OnlineExtender {
    extender_drawing(seed, OnlineParams::default().candidates)
}

/// [`extender`] drawing `candidates` futures per generation.
fn extender_drawing(seed: u64, candidates: usize) -> OnlineExtender {
    let path = checkpoint();
    let model = ExecutorModel::load(&path, &Device::Cpu).unwrap_or_else(|e| {
        panic!("{e} (the trained checkpoint comes from `bibo train`; see docs/executor.md)")
    });
    let text =
        TextEncoder::load(text_encoder_dir("", Path::new(REPO)).unwrap(), &Device::Cpu).unwrap();
    let params = OnlineParams {
        seed,
        candidates,
        ..OnlineParams::default()
    };
    OnlineExtender::new(model, text, params).unwrap()
}

/// Walks from (1, −1) facing +Y towards `target` for `chunks` chunks, each executed
/// kinematically; returns the root (x, y) after each chunk.
fn walk_towards(seed: u64, target: [f32; 2], chunks: usize) -> Vec<[f32; 2]> {
    let mut ex = extender(seed);
    let yaw = std::f32::consts::FRAC_PI_2;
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
    for _ in 0..chunks {
        let chunk = ex.step().unwrap().expect("lockstep: a chunk is due");
        for (k, pose) in chunk.frames.iter().enumerate() {
            ex.observe(chunk.start_frame + k as i64, *pose).unwrap();
        }
        let p = chunk.frames.last().unwrap()[Joint::Pelvis as usize];
        roots.push([p[0], p[1]]);
    }
    roots
}

fn distance(a: [f32; 2], b: [f32; 2]) -> f32 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

#[test]
fn walking_to_a_target_two_metres_ahead_ends_within_half_a_metre() {
    // Standing at (1, −1) facing +Y; the target is 2 m ahead.
    let target = [1.0, 1.0];
    let roots = walk_towards(11, target, CHUNKS);
    let end = *roots.last().unwrap();
    let error = distance(end, target);
    assert!(
        error <= 0.5,
        "root ends at {end:?}, {error:.2} m from {target:?}; root after each chunk: {roots:?} ({})",
        checkpoint().display()
    );
}

/// The first CPU-trained denoiser, which saw the control token only through cross-attention,
/// walked the same path whatever the location target: ahead, left, right or behind.
#[test]
fn regression_location_targets_were_ignored_and_every_target_gave_the_same_walk() {
    // Two metres to the agent's left and to its right (it faces +Y from (1, −1)).
    let (left, right) = ([-1.0, -1.0], [3.0, -1.0]);
    let to_left = walk_towards(11, left, 2);
    let to_right = walk_towards(11, right, 2);
    let (end_l, end_r) = (*to_left.last().unwrap(), *to_right.last().unwrap());
    assert!(
        distance(end_l, left) + 0.5 < distance(end_r, left)
            && distance(end_r, right) + 0.5 < distance(end_l, right),
        "each walk should end nearer its own target, by over 0.5 m: towards {left:?} ended at \
         {end_l:?}, towards {right:?} at {end_r:?}"
    );
}

/// Best of four draws: for a quarter turn in place, the kept chunk misses the command's
/// targets by no more than the single draw from the same first noise, and by less over
/// several seeds.
#[test]
fn four_candidates_keep_the_chunk_closest_to_the_targets() {
    let start = bibo_sim::poses::standing_frame([1.0, -1.0], std::f32::consts::FRAC_PI_2);
    let turn = Command {
        id: 1,
        caption: "A person is slowly turning around in place.".into(),
        location: Some([1.0, -1.0]),
        facing: Some([-1.0, 0.0]),
        speed: Some(0.0),
        ..Command::default()
    };
    let cost = |seed: u64, candidates: usize| {
        let mut ex = extender_drawing(seed, candidates);
        ex.observe(0, start).unwrap();
        ex.set_command(turn.clone()).unwrap();
        let chunk = ex.step().unwrap().expect("a chunk is due");
        let anchor = RootFrame::of(&start);
        let control = anchor.control(&turn, ex.params().max_reach);
        control_cost(&control, anchor, &chunk.frames)
    };
    let (mut single, mut best) = (0.0, 0.0);
    for seed in 0..4 {
        let (one, four) = (cost(seed, 1), cost(seed, 4));
        assert!(
            four <= one + 1e-3,
            "seed {seed}: best of 4 costs {four}, one draw {one}"
        );
        single += one;
        best += four;
    }
    assert!(
        best < single,
        "best of 4 {best} vs one draw {single} over 4 seeds"
    );
}

#[test]
fn regression_a_pelvis_target_chunk_continued_the_raw_reference_not_the_moved_body() {
    // The IK node moves chunks with a pelvis target on the floor; the executor went on from
    // its own (unmoved) reference while the drift stayed under `resync_distance`, so every
    // new chunk jumped back by the IK's offset.
    let offset = [0.25f32, 0.0];
    let next_start = |pelvis_target: bool| {
        let mut ex = extender_drawing(0, 1);
        ex.observe(0, bibo_sim::poses::standing_frame([0.0, 0.0], 0.0))
            .unwrap();
        let mut command = Command {
            id: 1,
            caption: "A person is walking.".into(),
            location: Some([2.0, 0.0]),
            ..Command::default()
        };
        if pelvis_target {
            command.joint_targets = vec![(Joint::Pelvis, [2.0, 0.0, 0.9])];
        }
        ex.set_command(command).unwrap();
        let first = ex.step().unwrap().expect("a new command triggers");
        // The body executes the chunk moved by `offset`, as the IK node refined it.
        for (k, pose) in first.frames[..30].iter().enumerate() {
            let mut moved = *pose;
            for joint in moved.iter_mut() {
                joint[0] += offset[0];
                joint[1] += offset[1];
            }
            ex.observe(1 + k as i64, moved).unwrap();
        }
        let second = ex.step().unwrap().expect("the buffer is low");
        let reference = first.frames[39][0];
        let start = second.frames[0][0];
        (start[0] - reference[0], start[1] - reference[1])
    };
    let (dx, dy) = next_start(false);
    assert!(
        dx.hypot(dy) < 0.1,
        "under resync_distance a plain command continues its reference: ({dx}, {dy})"
    );
    let (dx, dy) = next_start(true);
    assert!(
        (dx - offset[0]).hypot(dy - offset[1]) < 0.1,
        "a pelvis-target command continues from the moved body: ({dx}, {dy})"
    );
}
