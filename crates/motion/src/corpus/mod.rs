//! The procedural motion corpus: the default training data, written in the HumanML3D
//! directory format with captions and control labels.
//!
//! A clip is a short script of motion pieces ([`pieces`]) animated by a small kinematic
//! system: a footstep planner with planted feet ([`gait`]), keyframed pelvis, spine and
//! hand/foot targets ([`crate::track`]), and two-bone IK for legs and arms ([`ik`]), on a
//! body with sampled proportions ([`body`]). Every clip starts from a standing prefix.
//! Each clip depends only on `(seed, index)`, so the output is byte-identical for a seed
//! whatever the number of threads.

pub mod body;
pub mod captions;
pub mod gait;
pub mod ik;
pub mod pieces;
pub mod rng;
pub mod script;

use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;

use serde::Serialize;

use crate::codec::{encode, recover_from_ric, CodecError, CodecMode};
use crate::controls::control_labels;
use crate::features::{Pose, FPS};
use crate::humanml3d::{
    Caption, DatasetError, DatasetWriter, Split, MAX_CLIP_FRAMES, MIN_CLIP_FRAMES,
};
use crate::normalization::{MeanStd, Moments, NormalizationError};
use body::Body;
use captions::Phrase;
use rng::Rng;
use script::Script;

/// The motion kinds the corpus samples, each with its sampling weight.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[allow(missing_docs)]
pub enum Kind {
    Idle,
    Walk,
    WalkBackward,
    WalkSideways,
    Run,
    TurnInPlace,
    SitDown,
    SitThenStandUp,
    LieDown,
    LieDownThenGetUp,
    Reach,
    PickUp,
    Carry,
    Wave,
    Point,
    RaiseHands,
    Squat,
    Jump,
    Kick,
    Punch,
    WalkThenSit,
    SitAndWave,
    TurnThenWalk,
    WalkThenWave,
}

impl Kind {
    /// Every kind with its relative sampling weight (locomotion, the executor's most used
    /// skill, is sampled most).
    pub const WEIGHTED: [(Kind, u32); 24] = [
        (Kind::Idle, 4),
        (Kind::Walk, 14),
        (Kind::WalkBackward, 3),
        (Kind::WalkSideways, 3),
        (Kind::Run, 4),
        (Kind::TurnInPlace, 8),
        (Kind::SitDown, 5),
        (Kind::SitThenStandUp, 4),
        (Kind::LieDown, 3),
        (Kind::LieDownThenGetUp, 2),
        (Kind::Reach, 8),
        (Kind::PickUp, 4),
        (Kind::Carry, 3),
        (Kind::Wave, 4),
        (Kind::Point, 3),
        (Kind::RaiseHands, 3),
        (Kind::Squat, 3),
        (Kind::Jump, 3),
        (Kind::Kick, 3),
        (Kind::Punch, 3),
        (Kind::WalkThenSit, 4),
        (Kind::SitAndWave, 2),
        (Kind::TurnThenWalk, 4),
        (Kind::WalkThenWave, 2),
    ];

    fn sample(rng: &mut Rng) -> Kind {
        let total: u32 = Kind::WEIGHTED.iter().map(|k| k.1).sum();
        let mut x = (rng.unit() * total as f64) as u32;
        for (kind, w) in Kind::WEIGHTED {
            if x < w {
                return kind;
            }
            x -= w;
        }
        Kind::Walk
    }
}

/// One generated clip before it is written.
#[derive(Debug, Clone)]
pub struct GeneratedClip {
    /// What kind of motion it is.
    pub kind: Kind,
    /// The body it was generated on.
    pub body: Body,
    /// Joint positions, `frames + 1` of them (the codec turns `T` frames into `T − 1` rows).
    pub joints: Vec<Pose>,
    /// Captions (distinct phrasings).
    pub captions: Vec<String>,
    /// Frames chosen for key-joint control labels.
    pub key_frames: Vec<usize>,
}

/// Tries at fitting a clip's pieces into the longest clip length.
const MAX_ATTEMPTS: usize = 64;

/// Generates clip `index` of the corpus for `seed`.
pub fn generate_clip(seed: u64, index: u64, captions_per_clip: usize) -> GeneratedClip {
    let mut rng = Rng::new(seed, index);
    let body = Body::sample(&mut rng);
    let kind = Kind::sample(&mut rng);
    let max_t = MAX_CLIP_FRAMES as f64 / FPS as f64;
    // Re-sample durations until the script fits in the longest clip; after a bounded
    // number of tries the shortest attempt is kept and cut at the longest clip length.
    let mut best: Option<(Script, Vec<Phrase>, f64)> = None;
    for _ in 0..MAX_ATTEMPTS {
        let mut s = Script::standing(MAX_CLIP_FRAMES + 1, 0.0);
        let prefix = rng.range(0.5, 1.0);
        let (end, phrases) = build(kind, &mut s, &body, &mut rng, prefix);
        let end = end + rng.range(0.3, 0.8);
        if best.as_ref().is_none_or(|b| end < b.2) {
            best = Some((s, phrases, end));
        }
        if end <= max_t {
            break;
        }
    }
    let (mut script, phrases, end) = best.expect("at least one attempt");
    let frames = ((end * FPS as f64).round() as usize).clamp(MIN_CLIP_FRAMES, MAX_CLIP_FRAMES) + 1;
    script.truncate(frames);
    let joints = script.evaluate(&body);
    let captions = captions::captions(&phrases, &mut rng, captions_per_clip);
    GeneratedClip {
        kind,
        body,
        joints,
        captions,
        key_frames: script.key_frames.clone(),
    }
}

/// Animates the pieces of `kind` from `t0`; returns the end time and the phrases.
fn build(kind: Kind, s: &mut Script, body: &Body, rng: &mut Rng, t0: f64) -> (f64, Vec<Phrase>) {
    use pieces::*;
    let one = |(t, p): (f64, Phrase)| (t, vec![p]);
    match kind {
        Kind::Idle => {
            let d = rng.range(2.0, 6.0);
            one(idle(s, rng, t0, d))
        }
        Kind::Walk => {
            let d = rng.range(3.0, 7.0);
            let stop = rng.chance(0.5);
            let (t, p) = walk(s, rng, t0, d, stop);
            (t + hold_after(rng, stop), vec![p])
        }
        Kind::WalkBackward => {
            let d = rng.range(2.5, 5.0);
            one(step_away(s, rng, t0, d, 0))
        }
        Kind::WalkSideways => {
            let d = rng.range(2.5, 5.0);
            let dir = 1 + rng.below(2);
            one(step_away(s, rng, t0, d, dir))
        }
        Kind::Run => {
            let d = rng.range(2.5, 5.0);
            one(run(s, body, rng, t0, d))
        }
        Kind::TurnInPlace => {
            let angle = rng.range(1.2, PI) * rng.sign();
            let fast = rng.chance(0.4);
            one(turn(s, rng, t0, angle, fast))
        }
        Kind::SitDown => {
            let seat = rng.range(0.38, 0.55);
            let (t, p) = sit_down(s, body, rng, t0, seat);
            (t + rng.range(0.5, 1.5), vec![p])
        }
        Kind::SitThenStandUp => {
            let seat = rng.range(0.38, 0.55);
            let (t, p1) = sit_down(s, body, rng, t0, seat);
            let pause = rng.range(0.4, 1.2);
            let (t, p2) = stand_up(s, rng, t + pause);
            (t, vec![p1, p2])
        }
        Kind::LieDown => {
            let bed = rng.range(0.42, 0.6);
            let (t, p) = lie_down(s, body, rng, t0, bed);
            (t + rng.range(0.5, 1.5), vec![p])
        }
        Kind::LieDownThenGetUp => {
            let bed = rng.range(0.42, 0.6);
            let (t, p1) = lie_down(s, body, rng, t0, bed);
            let pause = rng.range(0.3, 0.6);
            let (t, p2) = get_up(s, body, rng, t + pause);
            (t, vec![p1, p2])
        }
        Kind::Reach => one(reach(s, body, rng, t0)),
        Kind::PickUp => one(pick_up(s, body, rng, t0, false)),
        Kind::Carry => one(pick_up(s, body, rng, t0, true)),
        Kind::Wave => one(wave(s, body, rng, t0, false)),
        Kind::Point => one(point(s, body, rng, t0)),
        Kind::RaiseHands => one(raise_hands(s, body, rng, t0)),
        Kind::Squat => {
            let reps = 1 + rng.below(2);
            one(squat(s, body, rng, t0, reps))
        }
        Kind::Jump => one(jump(s, body, rng, t0)),
        Kind::Kick => one(kick(s, body, rng, t0)),
        Kind::Punch => {
            let count = 1 + rng.below(4);
            one(punch(s, body, rng, t0, count))
        }
        Kind::WalkThenSit => {
            let d = rng.range(2.0, 3.5);
            let (t, p1) = walk(s, rng, t0, d, true);
            let angle = PI * rng.sign();
            let (t, _) = turn(s, rng, t + 0.3, angle, false);
            let seat = rng.range(0.38, 0.55);
            let (t, p2) = sit_down(s, body, rng, t + 0.2, seat);
            (t + 0.3, vec![p1, p2])
        }
        Kind::SitAndWave => {
            let seat = rng.range(0.38, 0.55);
            let (t, p1) = sit_down(s, body, rng, t0, seat);
            let (t, p2) = wave(s, body, rng, t + 0.3, true);
            (t, vec![p1, p2])
        }
        Kind::TurnThenWalk => {
            let angle = rng.range(1.2, PI) * rng.sign();
            let fast = rng.chance(0.3);
            let (t, p1) = turn(s, rng, t0, angle, fast);
            let d = rng.range(2.5, 4.5);
            let stop = rng.chance(0.5);
            let (t, p2) = walk(s, rng, t + 0.2, d, stop);
            (t + hold_after(rng, stop), vec![p1, p2])
        }
        Kind::WalkThenWave => {
            let d = rng.range(2.5, 4.0);
            let (t, p1) = walk(s, rng, t0, d, true);
            let (t, p2) = wave(s, body, rng, t + 0.3, false);
            (t, vec![p1, p2])
        }
    }
}

/// Seconds a walk that `stop`s stands on before the clip ends: windows of a walker
/// arriving and staying put teach the executor to stop at a location target under a
/// walking caption, as the state machine's last waypoint asks.
fn hold_after(rng: &mut Rng, stop: bool) -> f64 {
    if stop {
        rng.range(1.0, 2.5)
    } else {
        0.0
    }
}

/// Options of [`generate_corpus`].
#[derive(Debug, Clone)]
pub struct CorpusOptions {
    /// Number of clips.
    pub clips: usize,
    /// Random seed; the same seed gives byte-identical output.
    pub seed: u64,
    /// Worker threads (the output does not depend on it).
    pub threads: usize,
    /// Captions written per clip.
    pub captions_per_clip: usize,
}

impl Default for CorpusOptions {
    fn default() -> CorpusOptions {
        CorpusOptions {
            clips: 2000,
            seed: 0,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            captions_per_clip: 5,
        }
    }
}

/// What [`generate_corpus`] wrote.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorpusReport {
    /// Clips written.
    pub clips: usize,
    /// Feature rows written over all clips.
    pub frames: usize,
    /// Clips per kind.
    pub kinds: BTreeMap<Kind, usize>,
    /// Clips in train, val and test.
    pub splits: [usize; 3],
}

/// Why the corpus could not be generated.
#[derive(Debug, thiserror::Error)]
pub enum CorpusError {
    /// Writing the dataset failed.
    #[error(transparent)]
    Dataset(#[from] DatasetError),
    /// A generated clip could not be encoded (a bug in a motion piece).
    #[error("clip {index}: {source}")]
    Codec {
        /// The clip.
        index: usize,
        /// The codec's complaint.
        source: CodecError,
    },
    /// The statistics are degenerate (e.g. zero clips in the train split).
    #[error(transparent)]
    Stats(#[from] NormalizationError),
}

struct Written {
    kind: Kind,
    rows: usize,
    split: Split,
    moments: Moments,
}

/// Clip `index`'s split: 80 % train, 10 % val, 10 % test, by the seed's stream.
fn split_of(seed: u64, index: u64) -> Split {
    match Rng::new(seed ^ 0x5EED_5B11, index).below(10) {
        0 => Split::Val,
        1 => Split::Test,
        _ => Split::Train,
    }
}

fn write_clip(
    writer: &DatasetWriter,
    opts: &CorpusOptions,
    index: usize,
) -> Result<Written, CorpusError> {
    let clip = generate_clip(opts.seed, index as u64, opts.captions_per_clip);
    let encoded = encode(&clip.joints, CodecMode::DatasetExact)
        .map_err(|source| CorpusError::Codec { index, source })?;
    // As HumanML3D does, new_joints holds the positions recovered from the features.
    let joints = recover_from_ric(&encoded.features);
    let controls = control_labels(&joints, &clip.key_frames).expect("clips are not empty");
    let captions: Vec<Caption> = clip
        .captions
        .iter()
        .map(|text| Caption {
            tokens: captions::tokens(text),
            text: text.clone(),
            start_s: 0.0,
            end_s: 0.0,
        })
        .collect();
    let id = format!("{index:06}");
    writer.write_motion(&id, &joints, &encoded.features, &captions, Some(&controls))?;
    let mut moments = Moments::default();
    moments.add(&encoded.features);
    let split = split_of(opts.seed, index as u64);
    Ok(Written {
        kind: clip.kind,
        rows: encoded.features.rows(),
        split,
        moments,
    })
}

/// Generates `opts.clips` clips into `out` in the HumanML3D directory format (with
/// `controls/<id>.json` and `Mean.npy`/`Std.npy` over the train split). Zero clips is an
/// error (there are no statistics to write).
pub fn generate_corpus(opts: &CorpusOptions, out: &Path) -> Result<CorpusReport, CorpusError> {
    let writer = DatasetWriter::create(out)?;
    let threads = opts.threads.clamp(1, 64);
    let mut results: Vec<Option<Result<Written, CorpusError>>> =
        (0..opts.clips).map(|_| None).collect();
    std::thread::scope(|scope| {
        let chunks: Vec<_> = (0..threads)
            .map(|w| {
                let writer = &writer;
                scope.spawn(move || {
                    (w..opts.clips)
                        .step_by(threads)
                        .map(|i| (i, write_clip(writer, opts, i)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for handle in chunks {
            for (i, r) in handle.join().expect("corpus worker panicked") {
                results[i] = Some(r);
            }
        }
    });
    let mut report = CorpusReport {
        clips: 0,
        frames: 0,
        kinds: BTreeMap::new(),
        splits: [0; 3],
    };
    let (mut train_moments, mut all_moments) = (Moments::default(), Moments::default());
    let mut ids: [Vec<String>; 3] = Default::default();
    for (i, r) in results.into_iter().enumerate() {
        let w = r.expect("every index was generated")?;
        report.clips += 1;
        report.frames += w.rows;
        *report.kinds.entry(w.kind).or_default() += 1;
        let s = match w.split {
            Split::Train => 0,
            Split::Val => 1,
            Split::Test => 2,
        };
        report.splits[s] += 1;
        ids[s].push(format!("{i:06}"));
        if w.split == Split::Train {
            train_moments.merge(&w.moments);
        }
        all_moments.merge(&w.moments);
    }
    writer.write_split(Split::Train, &ids[0])?;
    writer.write_split(Split::Val, &ids[1])?;
    writer.write_split(Split::Test, &ids[2])?;
    // Statistics over the train split, as HumanML3D; a tiny corpus with no train clip
    // falls back to all clips.
    let moments = if train_moments.rows() > 0 {
        &train_moments
    } else {
        &all_moments
    };
    writer.write_stats(&MeanStd::from_moments(moments)?)?;
    Ok(report)
}
