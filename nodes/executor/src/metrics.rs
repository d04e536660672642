//! Model metrics on held-out windows: the VAE's reconstruction MPJPE (paper: 7.58 mm on
//! HumanML3D) and the control errors of generation when one signal is given (paper
//! Table 9): facing (rad), speed (m/s), location and each key joint (m, Euclidean).

use std::collections::BTreeMap;

use bibo_core::skeleton::KEY_JOINTS;
use bibo_motion::features::Pose;
use bibo_motion::{recover_from_ric, Features, FEATURE_DIM};
use candle_core::Tensor;
use serde::Serialize;

use crate::control::{ControlInput, KEY_JOINT_COUNT};
use crate::control_table::{window_targets, wrap_angle, ControlCombination, WindowTargets};
use crate::dataset::{
    window_poses, window_rows, Window, WindowOptions, WindowPoses, WindowSampler,
};
use crate::guidance::Guidance;
use crate::model::{Decoding, ExecutorModel, GenerationRequest};
use crate::rng::SeededRng;
use crate::training::SplitData;
use crate::{ExecutorError, Result};

/// Windows generated per call.
const BATCH: usize = 16;

/// How many held-out windows to measure and with which seed.
#[derive(Debug, Clone, Copy)]
pub struct MetricsOptions {
    /// Windows per measured quantity.
    pub windows: usize,
    /// Seed of the window choice and the generation noise.
    pub seed: u64,
    /// Control guidance during generation ([`Guidance::OFF`]: the paper's sampler).
    pub guidance: Guidance,
}

/// Mean absolute control errors, each with only that signal given (and the caption).
#[derive(Debug, Clone, Serialize)]
pub struct ControlErrors {
    /// Windows per signal.
    pub windows: usize,
    /// Location: distance of the final pelvis from the target (m).
    pub location_m: f32,
    /// Facing: absolute relative-yaw error (rad).
    pub facing_rad: f32,
    /// Speed: absolute mean-speed error (m/s).
    pub speed_mps: f32,
    /// Each key joint at the last frame: distance from the target (m).
    pub key_joints_m: BTreeMap<String, f32>,
}

/// Regular (non-stance) held-out windows, uniformly drawn.
fn held_out_windows(
    split: &SplitData,
    model: &ExecutorModel,
    n: usize,
    rng: &mut SeededRng,
) -> Result<Vec<Window>> {
    let m = &model.config.model;
    let options = WindowOptions {
        stance_fraction: 0.0,
        moving_fraction: 0.0,
        arriving_fraction: 0.0,
        ..WindowOptions::new(m.prefix_frames, m.future_frames)
    };
    let sampler = WindowSampler::new(&split.corpus, options)?;
    Ok((0..n).map(|_| sampler.sample(rng)).collect())
}

/// Joint positions of raw feature rows (rows × FEATURE_DIM).
fn joints_of(rows: Vec<f32>) -> Result<Vec<Pose>> {
    let features = Features::from_flat(rows)
        .ok_or_else(|| ExecutorError::input("features", "not whole rows of 263 values"))?;
    Ok(recover_from_ric(&features))
}

/// Mean per-joint position error (mm) between the held-out windows (prefix + future rows)
/// and their VAE reconstructions (posterior mean), both turned into joints.
pub fn reconstruction_mpjpe(
    model: &ExecutorModel,
    split: &SplitData,
    opts: &MetricsOptions,
) -> Result<f32> {
    let m = &model.config.model;
    let (p, f) = (m.prefix_frames, m.future_frames);
    let mut rng = SeededRng::new(opts.seed);
    let windows = held_out_windows(split, model, opts.windows, &mut rng)?;
    let (mut total, mut count) = (0f64, 0usize);
    for chunk in windows.chunks(BATCH) {
        let rows: Vec<f32> = chunk
            .iter()
            .flat_map(|w| window_rows(&split.corpus, w, p, f))
            .collect();
        let raw = Tensor::from_vec(
            rows.clone(),
            (chunk.len(), p + f, FEATURE_DIM),
            model.device(),
        )?;
        let latents = model.vae.encode(&model.normalise(&raw)?)?.mean;
        let recon = model.denormalise(&model.vae.decode(&latents)?)?;
        let recon: Vec<f32> = recon.flatten_all()?.to_vec1()?;
        let per = (p + f) * FEATURE_DIM;
        for i in 0..chunk.len() {
            let truth = joints_of(rows[i * per..(i + 1) * per].to_vec())?;
            let guess = joints_of(recon[i * per..(i + 1) * per].to_vec())?;
            for (a, b) in truth.iter().zip(&guess) {
                for (x, y) in a.iter().zip(b) {
                    let d2: f32 = x.iter().zip(y).map(|(u, v)| (u - v).powi(2)).sum();
                    total += d2.sqrt() as f64;
                    count += 1;
                }
            }
        }
    }
    Ok((total / count.max(1) as f64 * 1000.0) as f32)
}

/// The targets reached by generating from each window with `combo`'s signals of the
/// window's true targets; returns (truth, generated) pairs.
fn generated_targets(
    model: &ExecutorModel,
    split: &SplitData,
    windows: &[Window],
    combo: &ControlCombination,
    guidance: Guidance,
    rng: &mut SeededRng,
) -> Result<Vec<(WindowTargets, WindowTargets)>> {
    let m = &model.config.model;
    let (p, f) = (m.prefix_frames, m.future_frames);
    let captions = split
        .captions
        .as_ref()
        .ok_or_else(|| ExecutorError::input("captions", "metrics need caption embeddings"))?;
    let mut pairs = Vec::with_capacity(windows.len());
    for chunk in windows.chunks(BATCH) {
        let mut prefix = Vec::new();
        let mut caption = Vec::new();
        let mut truths = Vec::new();
        let mut controls: Vec<ControlInput> = Vec::new();
        for w in chunk {
            let rows = window_rows(&split.corpus, w, p, f);
            prefix.extend_from_slice(&rows[..p * FEATURE_DIM]);
            caption.extend_from_slice(captions.pick(w.clip, rng));
            let truth = window_targets(&window_poses(&split.corpus, w, f));
            controls.push(combo.apply(&truth));
            truths.push(truth);
        }
        let b = chunk.len();
        let executed = Tensor::from_vec(prefix.clone(), (b, p, FEATURE_DIM), model.device())?;
        let caption = Tensor::from_vec(caption, (b, captions.dim()), model.device())?;
        let generated = model.generate_guided(
            &GenerationRequest {
                executed: &executed,
                previous: &executed,
                caption: &caption,
                controls: &controls,
                seed: rng.next_u64(),
            },
            Decoding::Joint,
            guidance,
        )?;
        let generated: Vec<f32> = generated.flatten_all()?.to_vec1()?;
        for (i, truth) in truths.into_iter().enumerate() {
            let mut rows = prefix[i * p * FEATURE_DIM..(i + 1) * p * FEATURE_DIM].to_vec();
            rows.extend_from_slice(&generated[i * f * FEATURE_DIM..(i + 1) * f * FEATURE_DIM]);
            let joints = joints_of(rows)?;
            let reached = window_targets(&WindowPoses {
                reference: &joints[p - 1],
                future: &joints[p..],
            });
            pairs.push((truth, reached));
        }
    }
    Ok(pairs)
}

fn distance(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f32>()
        .sqrt()
}

fn mean(values: impl Iterator<Item = f32>) -> f32 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    sum / n.max(1) as f32
}

/// Control errors of generation on held-out windows, one signal given at a time.
pub fn control_errors(
    model: &ExecutorModel,
    split: &SplitData,
    opts: &MetricsOptions,
) -> Result<ControlErrors> {
    let mut rng = SeededRng::new(opts.seed.wrapping_add(1));
    let windows = held_out_windows(split, model, opts.windows, &mut rng)?;
    let none = ControlCombination {
        location: false,
        facing: false,
        speed: false,
        key_joints: [false; KEY_JOINT_COUNT],
    };
    let mut run = |combo: ControlCombination| {
        generated_targets(model, split, &windows, &combo, opts.guidance, &mut rng)
    };
    let location = run(ControlCombination {
        location: true,
        ..none
    })?;
    let facing = run(ControlCombination {
        facing: true,
        ..none
    })?;
    let speed = run(ControlCombination {
        speed: true,
        ..none
    })?;
    let mut key_joints_m = BTreeMap::new();
    for (j, joint) in KEY_JOINTS.iter().enumerate() {
        let mut given = [false; KEY_JOINT_COUNT];
        given[j] = true;
        let pairs = run(ControlCombination {
            key_joints: given,
            ..none
        })?;
        key_joints_m.insert(
            joint.name().to_string(),
            mean(
                pairs
                    .iter()
                    .map(|(t, g)| distance(&t.key_joints[j], &g.key_joints[j])),
            ),
        );
    }
    Ok(ControlErrors {
        windows: windows.len(),
        location_m: mean(
            location
                .iter()
                .map(|(t, g)| distance(&t.location, &g.location)),
        ),
        facing_rad: mean(
            facing
                .iter()
                .map(|(t, g)| wrap_angle(t.facing - g.facing).abs()),
        ),
        speed_mps: mean(speed.iter().map(|(t, g)| (t.speed - g.speed).abs())),
        key_joints_m,
    })
}
