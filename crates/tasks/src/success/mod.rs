//! Task success evaluation (paper 4.1): per-frame criteria held for 30 frames, missions judged
//! step by step. The simulator fills a [`FrameState`] per frame; [`MissionEvaluator`] or
//! [`evaluate_episode`] turn the frames into a verdict.

pub mod criteria;
pub mod evaluator;
pub mod state;
pub mod synthetic;

#[cfg(test)]
mod tests;

pub use criteria::{checks, holds, Bound, Check, Criteria};
pub use evaluator::{
    evaluate_episode, reach_mission, EpisodeReport, MissionEvaluator, MissionJudge,
};
pub use state::{Contact, FrameState, ObjectState};
