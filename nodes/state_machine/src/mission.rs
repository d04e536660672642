//! Runs a ground-truth plan: sends one mission step's action commands, and the next step's
//! once the agent status reports every action of the current step done.

use bibo_msgs::{ActionCommand, ActionStatus, AgentStatus};

/// How a mission run stands.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum MissionState {
    /// Step `n` (0-based) is being executed.
    Running(usize),
    /// Every step was done.
    Finished,
    /// An action failed (its id and reason); the run stopped.
    Failed(String, String),
}

/// Steps of action commands and which one is running.
#[derive(Debug, Clone)]
pub struct MissionRunner {
    steps: Vec<Vec<ActionCommand>>,
    state: MissionState,
}

impl MissionRunner {
    /// A run of `steps`; call [`MissionRunner::begin`] for the first commands.
    pub fn new(steps: Vec<Vec<ActionCommand>>) -> Self {
        let state = if steps.is_empty() {
            MissionState::Finished
        } else {
            MissionState::Running(0)
        };
        MissionRunner { steps, state }
    }

    /// Where the run stands.
    pub fn state(&self) -> &MissionState {
        &self.state
    }

    /// The first step's commands.
    pub fn begin(&self) -> Vec<ActionCommand> {
        self.steps.first().cloned().unwrap_or_default()
    }

    /// The current step's commands that `status` does not list: a state machine that was
    /// restarted has forgotten them and needs them again.
    pub fn forgotten(&self, status: &AgentStatus) -> Vec<ActionCommand> {
        let MissionState::Running(step) = self.state else {
            return Vec::new();
        };
        self.steps[step]
            .iter()
            .filter(|c| !status.actions.iter().any(|a| a.id == c.id))
            .cloned()
            .collect()
    }

    /// Reads an agent status; returns the next step's commands when the current step is done.
    pub fn on_status(&mut self, status: &AgentStatus) -> Vec<ActionCommand> {
        let MissionState::Running(step) = self.state else {
            return Vec::new();
        };
        let report = |id: &str| status.actions.iter().find(|a| a.id == id);
        for c in &self.steps[step] {
            if let Some(a) = report(&c.id).filter(|a| a.status == ActionStatus::FAILED) {
                self.state = MissionState::Failed(a.id.clone(), a.reason.clone());
                return Vec::new();
            }
        }
        let done = self.steps[step]
            .iter()
            .all(|c| report(&c.id).is_some_and(|a| a.status == ActionStatus::DONE));
        if !done {
            return Vec::new();
        }
        if step + 1 == self.steps.len() {
            self.state = MissionState::Finished;
            return Vec::new();
        }
        self.state = MissionState::Running(step + 1);
        self.steps[step + 1].clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmd(id: &str) -> ActionCommand {
        ActionCommand {
            id: id.into(),
            ..Default::default()
        }
    }

    fn status(reports: &[(&str, u8)]) -> AgentStatus {
        AgentStatus {
            actions: reports
                .iter()
                .map(|&(id, status)| ActionStatus {
                    id: id.into(),
                    status,
                    reason: "why".into(),
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        }
    }

    #[test]
    fn advances_only_when_every_action_of_the_step_is_done() {
        let mut run = MissionRunner::new(vec![vec![cmd("a"), cmd("b")], vec![cmd("c")]]);
        assert_eq!(run.begin().len(), 2);
        assert!(run
            .on_status(&status(&[
                ("a", ActionStatus::DONE),
                ("b", ActionStatus::EXECUTING)
            ]))
            .is_empty());
        let next = run.on_status(&status(&[
            ("a", ActionStatus::DONE),
            ("b", ActionStatus::DONE),
        ]));
        assert_eq!(
            next.iter().map(|c| c.id.as_str()).collect::<Vec<_>>(),
            ["c"]
        );
        assert_eq!(run.state(), &MissionState::Running(1));
        assert!(run
            .on_status(&status(&[("c", ActionStatus::DONE)]))
            .is_empty());
        assert_eq!(run.state(), &MissionState::Finished);
    }

    #[test]
    fn actions_a_restarted_state_machine_no_longer_lists_are_forgotten() {
        let run = MissionRunner::new(vec![vec![cmd("a"), cmd("b")], vec![cmd("c")]]);
        let both = status(&[("a", ActionStatus::EXECUTING), ("b", ActionStatus::DONE)]);
        assert!(run.forgotten(&both).is_empty());
        let ids = |v: Vec<ActionCommand>| v.into_iter().map(|c| c.id).collect::<Vec<_>>();
        assert_eq!(ids(run.forgotten(&status(&[("a", 0)]))), ["b"]);
        assert_eq!(ids(run.forgotten(&status(&[]))), ["a", "b"]);
        let finished = MissionRunner::new(vec![]);
        assert!(finished.forgotten(&status(&[])).is_empty());
    }

    #[test]
    fn a_failed_action_stops_the_run() {
        let mut run = MissionRunner::new(vec![vec![cmd("a")], vec![cmd("b")]]);
        assert!(run
            .on_status(&status(&[("a", ActionStatus::FAILED)]))
            .is_empty());
        assert_eq!(run.state(), &MissionState::Failed("a".into(), "why".into()));
        assert!(run
            .on_status(&status(&[("a", ActionStatus::DONE)]))
            .is_empty());
    }
}
