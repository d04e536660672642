//! Judging a whole mission over a stream of frames: steps in order, the interactions of a step
//! together, each held for the criteria's number of frames, wildcards bound as they complete.

use super::criteria::{checks, holds, Check, Criteria};
use super::state::FrameState;
use crate::error::TaskError;
use crate::model::{Interaction, InteractionType, Task};
use crate::object_ref::ObjectRef;
use bibo_core::scene::Scene;
use std::collections::BTreeMap;

/// Progress through one mission.
#[derive(Debug, Clone)]
pub struct MissionEvaluator<'s> {
    scene: &'s Scene,
    criteria: Criteria,
    steps: Vec<Vec<(ObjectRef, Interaction)>>,
    step: usize,
    visited: Vec<u32>,
    /// Per interaction of the current step: candidate object id → frames held in a row.
    streaks: Vec<BTreeMap<u32, u32>>,
    matched: Vec<Vec<u32>>,
}

impl<'s> MissionEvaluator<'s> {
    /// An evaluator for `task` in `scene`; fails on names that do not parse.
    pub fn new(task: &Task, scene: &'s Scene, criteria: Criteria) -> Result<Self, TaskError> {
        let steps = task
            .mission
            .iter()
            .enumerate()
            .map(|(s, step)| {
                step.iter()
                    .enumerate()
                    .map(|(k, i)| {
                        let r =
                            ObjectRef::parse(&i.object).map_err(|message| TaskError::Invalid {
                                path: None,
                                task: "<evaluated>".into(),
                                prompt: task.prompt.clone(),
                                field: format!("mission[{s}][{k}].object"),
                                message,
                            })?;
                        Ok((r, i.clone()))
                    })
                    .collect::<Result<Vec<_>, TaskError>>()
            })
            .collect::<Result<Vec<_>, TaskError>>()?;
        let first = steps.first().map_or(0, Vec::len);
        Ok(Self {
            scene,
            criteria,
            steps,
            step: 0,
            visited: Vec::new(),
            streaks: vec![BTreeMap::new(); first],
            matched: Vec::new(),
        })
    }

    /// Feeds one frame; returns whether the mission is complete.
    pub fn update(&mut self, frame: &FrameState) -> bool {
        if self.is_complete() {
            return true;
        }
        let hold = self.criteria.hold_frames;
        for (k, (r, i)) in self.steps[self.step].iter().enumerate() {
            let streak = &mut self.streaks[k];
            let candidates = r.candidates(self.scene, &self.visited);
            let mut next = BTreeMap::new();
            for o in candidates {
                if holds(i.kind, i.hand, o, frame, &self.criteria) {
                    next.insert(o.id, streak.get(&o.id).copied().unwrap_or(0) + 1);
                }
            }
            *streak = next;
        }
        // Done when every interaction has an object it has held long enough, all at once.
        let options: Vec<Vec<u32>> = self
            .streaks
            .iter()
            .map(|s| {
                s.iter()
                    .filter(|(_, &n)| n >= hold)
                    .map(|(id, _)| *id)
                    .collect()
            })
            .collect();
        let bare: Vec<bool> = self.steps[self.step]
            .iter()
            .map(|(r, _)| r.index.is_none())
            .collect();
        if let Some(ids) = distinct_assignment(&options, &bare) {
            for ((r, _), id) in self.steps[self.step].iter().zip(&ids) {
                if !r.keep {
                    self.visited.push(*id);
                }
            }
            self.matched.push(ids);
            self.step += 1;
            let n = self.steps.get(self.step).map_or(0, Vec::len);
            self.streaks = vec![BTreeMap::new(); n];
        }
        self.is_complete()
    }

    /// What the current step misses in `frame`: per interaction, the candidate object nearest
    /// to meeting its criterion (fewest failed checks) and its failed checks, or how long it
    /// has held; `None` once the mission is complete.
    pub fn unmet(&self, frame: &FrameState) -> Option<String> {
        let step = self.steps.get(self.step)?;
        let parts: Vec<String> = step
            .iter()
            .enumerate()
            .map(|(k, (r, i))| {
                let kind = i.kind.name();
                let best = r
                    .candidates(self.scene, &self.visited)
                    .into_iter()
                    .map(|o| {
                        let failed: Vec<Check> = checks(i.kind, i.hand, o, frame, &self.criteria)
                            .into_iter()
                            .filter(|c| !c.passes())
                            .collect();
                        (failed, o)
                    })
                    .min_by_key(|(failed, _)| failed.len());
                match best {
                    None => format!("{kind} {}: no such object", i.object),
                    Some((failed, o)) if failed.is_empty() => format!(
                        "{kind} {}: met for {} of {} frames",
                        o.name,
                        self.streaks[k].get(&o.id).copied().unwrap_or(0),
                        self.criteria.hold_frames
                    ),
                    Some((failed, o)) => {
                        let failed: Vec<String> = failed.iter().map(Check::to_string).collect();
                        format!("{kind} {}: {}", o.name, failed.join(", "))
                    }
                }
            })
            .collect();
        Some(format!(
            "step {} of {}: {}",
            self.step + 1,
            self.steps.len(),
            parts.join("; ")
        ))
    }

    /// Whether the current step's criterion holds in the last frame for an object but has
    /// not yet held long enough: the verdict is still open.
    pub fn is_holding(&self) -> bool {
        !self.is_complete() && self.streaks.iter().any(|s| !s.is_empty())
    }

    /// Whether every step is done.
    pub fn is_complete(&self) -> bool {
        self.step == self.steps.len()
    }

    /// Number of steps done.
    pub fn completed_steps(&self) -> usize {
        self.step
    }

    /// The object ids that completed each finished step.
    pub fn matched(&self) -> &[Vec<u32>] {
        &self.matched
    }
}

/// One object per interaction from its options, where the bare-category (wildcard)
/// interactions of a step take different objects from each other: "touch a cup and a cup"
/// means two cups. Depth-first over the (few) options; `None` if no such choice exists.
fn distinct_assignment(options: &[Vec<u32>], bare: &[bool]) -> Option<Vec<u32>> {
    fn go(k: usize, options: &[Vec<u32>], bare: &[bool], chosen: &mut Vec<u32>) -> bool {
        if k == options.len() {
            return true;
        }
        for &id in &options[k] {
            let taken = bare[k] && (0..k).any(|j| bare[j] && chosen[j] == id);
            if !taken {
                chosen.push(id);
                if go(k + 1, options, bare, chosen) {
                    return true;
                }
                chosen.pop();
            }
        }
        false
    }
    let mut chosen = Vec::with_capacity(options.len());
    go(0, options, bare, &mut chosen).then_some(chosen)
}

/// The outcome of one episode.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EpisodeReport {
    /// Whether the task succeeded.
    pub success: bool,
    /// Whether the agent reached every target in order (reach is implied by every interaction).
    pub reached: bool,
    /// Steps completed of the task.
    pub completed_steps: usize,
    /// Steps in the task.
    pub total_steps: usize,
    /// Object ids that completed each finished step.
    pub matched: Vec<Vec<u32>>,
}

/// The same mission with every interaction replaced by reaching its target.
pub fn reach_mission(task: &Task) -> Task {
    Task {
        prompt: task.prompt.clone(),
        mission: task
            .mission
            .iter()
            .map(|s| {
                s.iter()
                    .map(|i| Interaction {
                        kind: InteractionType::Reach,
                        hand: None,
                        object: i.object.clone(),
                    })
                    .collect()
            })
            .collect(),
    }
}

/// A task's mission followed frame by frame, and beside it the same mission with every
/// interaction replaced by reaching its target (the paper's Reach column).
pub struct MissionJudge<'s> {
    mission: MissionEvaluator<'s>,
    reach: MissionEvaluator<'s>,
}

impl<'s> MissionJudge<'s> {
    /// A judge of `task` in `scene`.
    pub fn new(task: &Task, scene: &'s Scene, criteria: Criteria) -> Result<Self, TaskError> {
        Ok(MissionJudge {
            mission: MissionEvaluator::new(task, scene, criteria)?,
            reach: MissionEvaluator::new(&reach_mission(task), scene, criteria)?,
        })
    }

    /// Reads the next frame; true once the whole mission is complete.
    pub fn update(&mut self, frame: &FrameState) -> bool {
        self.reach.update(frame);
        self.mission.update(frame)
    }

    /// The mission's own evaluator.
    pub fn mission(&self) -> &MissionEvaluator<'s> {
        &self.mission
    }

    /// Whether every target of the mission was reached, in order.
    pub fn reached(&self) -> bool {
        self.reach.is_complete()
    }
}

/// Evaluates a task over an episode's frames.
pub fn evaluate_episode<'f>(
    task: &Task,
    scene: &Scene,
    criteria: Criteria,
    frames: impl IntoIterator<Item = &'f FrameState>,
) -> Result<EpisodeReport, TaskError> {
    let mut judge = MissionJudge::new(task, scene, criteria)?;
    for f in frames {
        judge.update(f);
    }
    let mission = judge.mission();
    Ok(EpisodeReport {
        success: mission.is_complete(),
        reached: judge.reached(),
        completed_steps: mission.completed_steps(),
        total_steps: task.mission.len(),
        matched: mission.matched().to_vec(),
    })
}
