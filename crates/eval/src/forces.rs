//! Honest forces: how much of the body the simulator's root assist carries, and what the
//! furniture carries while the body rests on it, in body weights, per episode.
//!
//! The root assist is an external spring on the pelvis (docs/simulator.md); its force comes
//! on `/sim/root_assist` each frame. A frame is *resting* when the pelvis touches a scene
//! object (a seat, a bed): the support there is the upward force of every scene object on the
//! body. A frame is *walking* when the pelvis moved at least [`WALKING_SPEED`] over the last
//! [`SPEED_WINDOW`] frames and is not resting. The targets (issue #26) are a resting support
//! between [`SUPPORT_RANGE`] body weights and a mean walking assist of at most
//! [`WALKING_ASSIST_LIMIT`].

use bibo_core::skeleton::Joint;
use bibo_tasks::success::FrameState;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::ops::RangeInclusive;

/// Simulator frames per second.
const FPS: f32 = 20.0;
/// Frames over which the pelvis speed is measured (0.5 s).
pub const SPEED_WINDOW: usize = 10;
/// The horizontal pelvis speed that makes a frame a walking one, m/s.
pub const WALKING_SPEED: f32 = 0.3;
/// The furniture support a resting body should get, body weights.
pub const SUPPORT_RANGE: RangeInclusive<f64> = 0.6..=1.3;
/// The most a walking body's mean assist should be, body weights.
pub const WALKING_ASSIST_LIMIT: f64 = 0.3;

/// Mean and peak of a per-frame figure, body weights.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Figure {
    /// Frames it was measured over.
    pub frames: u32,
    /// Mean over those frames.
    pub mean: f64,
    /// Largest value.
    pub peak: f64,
}

impl Figure {
    fn add(&mut self, value: f64) {
        self.mean += (value - self.mean) / f64::from(self.frames + 1);
        self.peak = if self.frames == 0 {
            value
        } else {
            self.peak.max(value)
        };
        self.frames += 1;
    }

    /// Frame-weighted mean and overall peak of several figures; `None` when none has frames.
    pub fn pooled<'f>(figures: impl IntoIterator<Item = &'f Figure>) -> Option<Figure> {
        let mut out = Figure::default();
        let mut sum = 0.0;
        for f in figures.into_iter().filter(|f| f.frames > 0) {
            out.peak = if out.frames == 0 {
                f.peak
            } else {
                out.peak.max(f.peak)
            };
            out.frames += f.frames;
            sum += f.mean * f64::from(f.frames);
        }
        (out.frames > 0).then(|| Figure {
            mean: sum / f64::from(out.frames),
            ..out
        })
    }
}

/// An episode's force figures, body weights.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ForceFigures {
    /// The root assist's force magnitude over every frame.
    pub assist: Figure,
    /// Its vertical component over every frame (+: holds the body up, −: presses it down).
    pub assist_up: Figure,
    /// The assist's force magnitude over the walking frames.
    pub walking_assist: Figure,
    /// The furniture's upward force on the body over the resting frames.
    pub resting_support: Figure,
}

impl ForceFigures {
    /// Whether the resting support met its target, `None` when the body never rested.
    pub fn support_ok(&self) -> Option<bool> {
        (self.resting_support.frames > 0)
            .then(|| SUPPORT_RANGE.contains(&self.resting_support.mean))
    }

    /// Whether the walking assist met its target, `None` when the body never walked.
    pub fn walking_ok(&self) -> Option<bool> {
        (self.walking_assist.frames > 0).then(|| self.walking_assist.mean <= WALKING_ASSIST_LIMIT)
    }
}

/// One frame's root assist: its force on the pelvis (N, world) and the body's weight (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AssistSample {
    /// Simulator frame.
    pub frame: u64,
    /// Force on the pelvis, newtons.
    pub force: [f32; 3],
    /// The humanoid's weight, newtons.
    pub body_weight: f32,
}

/// What the ledger keeps of a frame until its assist sample is there.
#[derive(Debug, Clone, Copy)]
struct FrameFacts {
    frame: u64,
    resting: bool,
    walking: bool,
    /// Upward force of the scene objects on the body, newtons.
    support_up: f32,
}

/// Follows an episode's frames and assist samples into its [`ForceFigures`]. The two come
/// on different topics, so either may come first; each topic keeps its own order.
#[derive(Debug, Clone, Default)]
pub struct ForceLedger {
    figures: ForceFigures,
    /// Frames and assist samples not yet paired, in frame order.
    frames: VecDeque<FrameFacts>,
    assists: VecDeque<AssistSample>,
    /// Pelvis positions of the last frames, oldest first.
    pelvis: VecDeque<[f32; 3]>,
}

/// The most unpaired entries kept: a lost message must not make the queues grow.
const MAX_UNPAIRED: usize = 64;

impl ForceLedger {
    /// An empty ledger.
    pub fn new() -> Self {
        Self::default()
    }

    /// A root-assist sample.
    pub fn on_assist(&mut self, sample: AssistSample) {
        push_bounded(&mut self.assists, sample);
        self.pair();
    }

    /// A frame's state.
    pub fn on_frame(&mut self, state: &FrameState) {
        let pelvis = state.joints[Joint::Pelvis as usize];
        self.pelvis.push_back(pelvis);
        if self.pelvis.len() > SPEED_WINDOW + 1 {
            self.pelvis.pop_front();
        }
        let resting = state
            .contacts
            .iter()
            .any(|c| c.body == Joint::Pelvis as usize && c.object.is_some());
        let moving = self.pelvis.len() == SPEED_WINDOW + 1 && {
            let from = self.pelvis[0];
            let travelled = (pelvis[0] - from[0]).hypot(pelvis[1] - from[1]);
            travelled / (SPEED_WINDOW as f32 / FPS) >= WALKING_SPEED
        };
        let support_up = state
            .contacts
            .iter()
            .filter(|c| c.object.is_some())
            .map(|c| c.force[2])
            .sum();
        let facts = FrameFacts {
            frame: state.frame,
            resting,
            walking: moving && !resting,
            support_up,
        };
        push_bounded(&mut self.frames, facts);
        self.pair();
    }

    /// Accounts every frame whose assist sample is there; drops what can no longer pair.
    fn pair(&mut self) {
        while let (Some(f), Some(a)) = (self.frames.front(), self.assists.front()) {
            if f.frame < a.frame {
                self.frames.pop_front(); // its sample was lost: later ones are here
            } else if a.frame < f.frame {
                self.assists.pop_front(); // a frame never read (before judging began)
            } else {
                let (f, a) = (*f, *a);
                self.frames.pop_front();
                self.assists.pop_front();
                self.account(f, a);
            }
        }
    }

    fn account(&mut self, f: FrameFacts, a: AssistSample) {
        if !(a.body_weight > 0.0) {
            return;
        }
        let weight = f64::from(a.body_weight);
        let [x, y, z] = a.force.map(f64::from);
        let magnitude = (x * x + y * y + z * z).sqrt() / weight;
        self.figures.assist.add(magnitude);
        self.figures.assist_up.add(z / weight);
        if f.resting {
            self.figures
                .resting_support
                .add(f64::from(f.support_up) / weight);
        } else if f.walking {
            self.figures.walking_assist.add(magnitude);
        }
    }

    /// The figures so far; `None` when no frame had its assist sample.
    pub fn figures(&self) -> Option<ForceFigures> {
        (self.figures.assist.frames > 0).then_some(self.figures)
    }
}

fn push_bounded<T>(queue: &mut VecDeque<T>, item: T) {
    queue.push_back(item);
    if queue.len() > MAX_UNPAIRED {
        queue.pop_front();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bibo_tasks::success::{synthetic, Contact};

    const WEIGHT: f32 = 700.0;

    fn frame(n: u64, x: f32, seat: Option<f32>) -> FrameState {
        let joints = synthetic::standing([x, 0.0, 0.9], 0.0);
        FrameState {
            frame: n,
            joints,
            contacts: seat
                .map(|up| Contact {
                    body: Joint::Pelvis as usize,
                    object: Some("sofa1".into()),
                    force: [0.0, 0.0, up],
                    point: [x, 0.0, 0.45],
                })
                .into_iter()
                .collect(),
            objects: Vec::new(),
        }
    }

    fn assist(n: u64, z: f32) -> AssistSample {
        AssistSample {
            frame: n,
            force: [0.0, 0.0, z],
            body_weight: WEIGHT,
        }
    }

    #[test]
    fn walking_frames_average_the_assist_and_resting_frames_the_seat() {
        let mut ledger = ForceLedger::new();
        // 30 frames walking at 1 m/s with the assist holding up 0.2 body weights...
        for n in 0..30 {
            ledger.on_assist(assist(n, 0.2 * WEIGHT));
            ledger.on_frame(&frame(n, n as f32 * 0.05, None));
        }
        // ...then 20 seated on a sofa carrying 1.5 body weights, the assist pressing 0.5 down.
        for n in 30..50 {
            ledger.on_assist(assist(n, -0.5 * WEIGHT));
            ledger.on_frame(&frame(n, 1.5, Some(1.5 * WEIGHT)));
        }
        let f = ledger.figures().unwrap();
        assert_eq!(f.assist.frames, 50);
        assert!((f.assist.peak - 0.5).abs() < 1e-6);
        assert!((f.assist_up.mean - (30.0 * 0.2 - 20.0 * 0.5) / 50.0).abs() < 1e-6);
        // The first SPEED_WINDOW frames have no speed yet.
        assert_eq!(f.walking_assist.frames, 30 - SPEED_WINDOW as u32);
        assert!((f.walking_assist.mean - 0.2).abs() < 1e-6);
        assert_eq!(f.resting_support.frames, 20);
        assert!((f.resting_support.mean - 1.5).abs() < 1e-6);
        assert_eq!(f.walking_ok(), Some(true));
        assert_eq!(f.support_ok(), Some(false), "1.5 body weights is too much");
    }

    #[test]
    fn standing_still_is_not_walking_and_frames_without_an_assist_sample_are_not_counted() {
        let mut ledger = ForceLedger::new();
        for n in 0..40 {
            if n % 2 == 0 {
                ledger.on_assist(assist(n, 0.0));
            }
            ledger.on_frame(&frame(n, 0.0, None));
        }
        let f = ledger.figures().unwrap();
        assert_eq!(f.assist.frames, 20);
        assert_eq!(f.walking_assist.frames, 0);
        assert_eq!(f.walking_ok(), None);
        assert_eq!(f.support_ok(), None);
        assert!(ForceLedger::new().figures().is_none());
    }

    #[test]
    fn frames_and_assist_samples_pair_by_frame_whichever_comes_first() {
        let mut ledger = ForceLedger::new();
        ledger.on_assist(assist(0, 0.1 * WEIGHT)); // before judging began: never paired
        ledger.on_frame(&frame(1, 0.0, None));
        ledger.on_assist(assist(1, WEIGHT));
        ledger.on_assist(assist(2, 0.5 * WEIGHT));
        ledger.on_frame(&frame(2, 0.0, None));
        ledger.on_frame(&frame(3, 0.0, None)); // its sample is lost...
        ledger.on_frame(&frame(4, 0.0, None));
        ledger.on_assist(assist(4, 0.0)); // ...and frame 4's comes later
        let f = ledger.figures().unwrap();
        assert_eq!(f.assist.frames, 3);
        assert!((f.assist.mean - 0.5).abs() < 1e-6);
        assert_eq!(ledger.frames.len() + ledger.assists.len(), 0);
    }

    #[test]
    fn pooled_figures_weight_each_episode_by_its_frames() {
        let a = Figure {
            frames: 30,
            mean: 0.1,
            peak: 0.4,
        };
        let b = Figure {
            frames: 10,
            mean: 0.5,
            peak: 0.9,
        };
        let p = Figure::pooled([&a, &b, &Figure::default()]).unwrap();
        assert_eq!(p.frames, 40);
        assert!((p.mean - 0.2).abs() < 1e-9);
        assert_eq!(p.peak, 0.9);
        assert!(Figure::pooled([&Figure::default()]).is_none());
    }
}
