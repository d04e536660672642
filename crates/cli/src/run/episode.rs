//! Follows an episode from what the graph publishes (planned actions, agent status, simulator
//! frames) and decides when it is over: done, failed, or still running.

use bibo_msgs::{ActionCommand, ActionStatus, AgentStatus};
use serde::Serialize;
use std::collections::BTreeMap;

/// When an episode counts as settled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SettleRule {
    /// Simulator frames every action must have stayed finished, with no new action planned.
    pub frames: u32,
    /// Wall seconds of the same, so a planner that takes a while to answer can still add one.
    pub wall_s: f64,
}

/// `bibo run --settle`'s default: time for a VLM planner's next step.
pub const DEFAULT_SETTLE_WALL_S: f64 = 3.0;

impl Default for SettleRule {
    fn default() -> Self {
        // 2 s of simulated time: long enough for the planner's next step to arrive.
        SettleRule {
            frames: 40,
            wall_s: DEFAULT_SETTLE_WALL_S,
        }
    }
}

impl SettleRule {
    /// The default rule with `wall_s` wall seconds (`--settle`); errs on a negative or
    /// non-finite value.
    pub fn with_wall(wall_s: f64) -> anyhow::Result<Self> {
        if !(wall_s.is_finite() && wall_s >= 0.0) {
            anyhow::bail!("--settle must be a non-negative number of seconds, got {wall_s}");
        }
        Ok(SettleRule {
            wall_s,
            ..SettleRule::default()
        })
    }
}

/// How an action ended, or where it stands.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ActionRecord {
    /// The action command's id.
    pub id: String,
    /// Its motion caption.
    pub caption: String,
    /// `pending`, `executing`, `done` or `failed`.
    pub status: String,
    /// Frames it executed.
    pub elapsed_frames: u32,
    /// Why it failed, empty otherwise.
    pub reason: String,
}

/// The verdict on an episode.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Still running.
    Running,
    /// Every planned action was done.
    Done,
    /// An action or the planner failed; the reason.
    Failed(String),
}

/// The episode as seen so far.
#[derive(Debug, Clone, Default)]
pub struct Episode {
    actions: BTreeMap<String, ActionRecord>,
    order: Vec<String>,
    frames: u32,
    last_state: Option<u8>,
    last_message: String,
    /// A failure reported before any action was planned (the planner's own status).
    planner_failure: Option<String>,
    /// The latest frame number read from `/feedback` itself.
    feedback_frame: Option<u32>,
    /// The frame at which the simulator started again from an earlier frame.
    restarted_at: Option<u32>,
    /// Frame and wall time (s) at which everything was last seen finished, if it still is.
    settled_since: Option<(u32, f64)>,
    rule: SettleRule,
}

fn status_name(s: u8) -> &'static str {
    match s {
        ActionStatus::DONE => "done",
        ActionStatus::FAILED => "failed",
        ActionStatus::PENDING => "pending",
        _ => "executing",
    }
}

impl Episode {
    /// An episode judged with `rule`.
    pub fn new(rule: SettleRule) -> Self {
        Episode {
            rule,
            ..Default::default()
        }
    }

    /// A planned action (from `/action_command`).
    pub fn on_command(&mut self, c: &ActionCommand) {
        if c.op != ActionCommand::OP_START {
            return;
        }
        self.settled_since = None;
        self.planner_failure = None;
        if !self.actions.contains_key(&c.id) {
            self.order.push(c.id.clone());
        }
        self.actions.insert(
            c.id.clone(),
            ActionRecord {
                id: c.id.clone(),
                caption: c.caption.clone(),
                status: "pending".into(),
                elapsed_frames: 0,
                reason: String::new(),
            },
        );
    }

    /// An agent status (from `/agent_status`). Actions a restarted state machine no longer
    /// lists keep their last known state.
    pub fn on_status(&mut self, s: &AgentStatus) {
        for a in &s.actions {
            if a.id.is_empty() {
                // A rejected command: the reason is all there is.
                self.last_message = a.reason.clone();
                continue;
            }
            if !self.actions.contains_key(&a.id) {
                self.order.push(a.id.clone());
            }
            let r = self
                .actions
                .entry(a.id.clone())
                .or_insert_with(|| ActionRecord {
                    id: a.id.clone(),
                    caption: a.caption.clone(),
                    status: String::new(),
                    elapsed_frames: 0,
                    reason: String::new(),
                });
            r.status = status_name(a.status).into();
            r.elapsed_frames = a.elapsed_frames;
            r.reason = a.reason.clone();
            if r.caption.is_empty() {
                r.caption = a.caption.clone();
            }
        }
        self.last_state = Some(s.state);
        if !s.message.is_empty() {
            self.last_message = s.message.clone();
        }
        if s.state == AgentStatus::STATE_FAILED && self.actions.is_empty() {
            self.planner_failure = Some(s.message.clone());
        }
        self.frames = self.frames.max(s.frame);
    }

    /// A simulator frame number (from `/feedback`). A frame well behind the latest
    /// feedback frame means the simulator was restarted: its world began again, so the
    /// episode cannot go on. (Only feedback counts: statuses of later frames may be read
    /// before the feedback that preceded them.)
    pub fn on_frame(&mut self, frame: u32) {
        if let Some(latest) = self.feedback_frame {
            if frame + 1 < latest && self.restarted_at.is_none() {
                self.restarted_at = Some(latest);
            }
        }
        self.feedback_frame = Some(self.feedback_frame.map_or(frame, |l| l.max(frame)));
        self.frames = self.frames.max(frame);
    }

    /// The highest simulator frame seen.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// The actions in the order they were first seen.
    pub fn actions(&self) -> Vec<ActionRecord> {
        self.order
            .iter()
            .filter_map(|id| self.actions.get(id).cloned())
            .collect()
    }

    /// The ids of the actions still pending or executing, in the order first seen.
    pub fn unfinished(&self) -> Vec<String> {
        self.actions()
            .into_iter()
            .filter(|a| a.status == "pending" || a.status == "executing")
            .map(|a| a.id)
            .collect()
    }

    fn finished(&self) -> bool {
        let idle = matches!(
            self.last_state,
            Some(AgentStatus::STATE_IDLE | AgentStatus::STATE_FAILED)
        );
        let all_final = self
            .actions
            .values()
            .all(|a| a.status == "done" || a.status == "failed");
        let planner_failed = self.actions.is_empty() && self.planner_failure.is_some();
        planner_failed || (idle && !self.actions.is_empty() && all_final)
    }

    /// The frame from which every action had ended (the settle window's start), while the
    /// episode stays finished.
    pub fn ended_at(&self) -> Option<u32> {
        self.settled_since.map(|(frame, _)| frame)
    }

    /// The verdict at wall time `now_s` (seconds on any steady clock).
    pub fn outcome(&mut self, now_s: f64) -> Outcome {
        if let Some(frame) = self.restarted_at {
            return Outcome::Failed(format!(
                "the simulator restarted after frame {frame}; the episode's world is gone"
            ));
        }
        if !self.finished() {
            self.settled_since = None;
            return Outcome::Running;
        }
        let (frame0, t0) = *self.settled_since.get_or_insert((self.frames, now_s));
        // Nothing moves after a planner failure (a lockstep simulator holds its start frame
        // until the first action), so only the wall time settles it.
        let frames_ok =
            self.actions.is_empty() || self.frames.saturating_sub(frame0) >= self.rule.frames;
        if !(frames_ok && now_s - t0 >= self.rule.wall_s) {
            return Outcome::Running;
        }
        let failed: Vec<String> = self
            .actions()
            .into_iter()
            .filter(|a| a.status == "failed")
            .map(|a| format!("{}: {}", a.id, a.reason))
            .collect();
        if let (true, Some(why)) = (self.actions.is_empty(), &self.planner_failure) {
            Outcome::Failed(format!("planner: {why}"))
        } else if failed.is_empty() {
            Outcome::Done
        } else {
            Outcome::Failed(failed.join("; "))
        }
    }
}

/// Notices a graph whose simulator stopped producing frames (in lockstep it waits for
/// motion, so a lost command or chunk would otherwise hold the run until its time limit).
#[derive(Debug, Clone)]
pub struct StallWatch {
    frames: u32,
    since_s: f64,
    limit_s: f64,
}

impl StallWatch {
    /// A watch that calls `limit_s` seconds without a new frame a stall; `now_s` starts it.
    pub fn new(limit_s: f64, now_s: f64) -> Self {
        StallWatch {
            frames: 0,
            since_s: now_s,
            limit_s,
        }
    }

    /// The frame count seen at wall time `now_s`; the frame it is stuck at once it has not
    /// moved for the limit.
    pub fn check(&mut self, frames: u32, now_s: f64) -> Option<u32> {
        if frames != self.frames {
            self.frames = frames;
            self.since_s = now_s;
            return None;
        }
        (now_s - self.since_s >= self.limit_s).then_some(frames)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn start(id: &str) -> ActionCommand {
        ActionCommand {
            id: id.into(),
            caption: format!("do {id}"),
            ..Default::default()
        }
    }

    fn status(frame: u32, state: u8, actions: &[(&str, u8)]) -> AgentStatus {
        AgentStatus {
            frame,
            state,
            actions: actions
                .iter()
                .map(|&(id, status)| ActionStatus {
                    id: id.into(),
                    status,
                    reason: if status == ActionStatus::FAILED {
                        "timed out".into()
                    } else {
                        String::new()
                    },
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        }
    }

    const RULE: SettleRule = SettleRule {
        frames: 40,
        wall_s: 1.0,
    };

    #[test]
    fn done_only_after_the_settle_window_in_frames_and_wall_time() {
        let mut e = Episode::new(RULE);
        assert_eq!(e.outcome(0.0), Outcome::Running);
        e.on_command(&start("sit"));
        e.on_status(&status(10, AgentStatus::STATE_INTERACTING, &[("sit", 0)]));
        assert_eq!(e.outcome(0.5), Outcome::Running);
        e.on_status(&status(
            100,
            AgentStatus::STATE_IDLE,
            &[("sit", ActionStatus::DONE)],
        ));
        assert_eq!(e.outcome(1.0), Outcome::Running);
        assert_eq!(
            e.ended_at(),
            Some(100),
            "the settle window starts at the last status"
        );
        e.on_frame(139);
        assert_eq!(e.outcome(3.0), Outcome::Running, "39 frames are not 40");
        e.on_frame(140);
        assert_eq!(e.outcome(1.5), Outcome::Running, "0.5 s is not 1 s");
        assert_eq!(e.outcome(2.0), Outcome::Done);
        assert_eq!(e.actions()[0].status, "done");
        assert_eq!(e.actions()[0].caption, "do sit");
    }

    #[test]
    fn a_new_action_during_the_window_keeps_the_episode_running() {
        let mut e = Episode::new(RULE);
        e.on_command(&start("a"));
        e.on_status(&status(50, AgentStatus::STATE_IDLE, &[("a", 1)]));
        assert_eq!(e.outcome(0.0), Outcome::Running);
        e.on_command(&start("b"));
        e.on_frame(200);
        assert_eq!(e.outcome(5.0), Outcome::Running, "b is still pending");
        e.on_status(&status(300, AgentStatus::STATE_IDLE, &[("a", 1), ("b", 2)]));
        assert_eq!(e.outcome(6.0), Outcome::Running);
        e.on_frame(340);
        assert_eq!(e.outcome(7.0), Outcome::Failed("b: timed out".into()));
    }

    #[test]
    fn a_restarted_state_machine_forgetting_an_action_does_not_end_the_episode() {
        let mut e = Episode::new(RULE);
        e.on_command(&start("sit"));
        e.on_status(&status(10, AgentStatus::STATE_NAVIGATING, &[("sit", 0)]));
        // The restarted state machine reports idle with no actions.
        e.on_status(&status(11, AgentStatus::STATE_IDLE, &[]));
        e.on_frame(500);
        assert_eq!(e.outcome(100.0), Outcome::Running);
        assert_eq!(e.outcome(200.0), Outcome::Running);
        assert_eq!(e.actions()[0].status, "executing");
    }

    #[test]
    fn a_restarted_simulator_ends_the_episode_at_once() {
        let mut e = Episode::new(RULE);
        e.on_command(&start("sit"));
        e.on_frame(36);
        e.on_frame(36); // the latest frame sent again to a new reader is no restart
        assert_eq!(e.outcome(0.0), Outcome::Running);
        e.on_frame(0);
        assert_eq!(
            e.outcome(0.1),
            Outcome::Failed(
                "the simulator restarted after frame 36; the episode's world is gone".into()
            )
        );
    }

    #[test]
    fn regression_statuses_read_before_older_feedback_looked_like_a_simulator_restart() {
        let mut e = Episode::new(RULE);
        e.on_command(&start("sit"));
        e.on_frame(54);
        // One poll: the state machine's statuses up to frame 63 are read first, then the
        // feedback of frames 55..=63 that they answered.
        for f in 55..=63 {
            e.on_status(&status(
                f,
                AgentStatus::STATE_NAVIGATING,
                &[("sit", ActionStatus::EXECUTING)],
            ));
        }
        for f in 55..=63 {
            e.on_frame(f);
        }
        assert_eq!(e.outcome(0.0), Outcome::Running);
        assert_eq!(e.frames(), 63);
    }

    #[test]
    fn frames_that_stop_advancing_are_a_stall_after_the_limit() {
        let mut w = StallWatch::new(60.0, 0.0);
        assert_eq!(w.check(0, 30.0), None);
        assert_eq!(w.check(5, 40.0), None);
        assert_eq!(w.check(5, 99.0), None);
        assert_eq!(w.check(5, 100.0), Some(5));
        assert_eq!(w.check(6, 101.0), None);
    }

    #[test]
    fn a_planner_failure_without_actions_ends_the_episode_with_its_message() {
        let mut e = Episode::new(RULE);
        let mut s = status(5, AgentStatus::STATE_FAILED, &[]);
        s.message = "instruction names no object of the scene: piano".into();
        e.on_status(&s);
        // The state machine, knowing no action, goes on reporting idle.
        e.on_status(&status(6, AgentStatus::STATE_IDLE, &[]));
        assert_eq!(e.outcome(0.0), Outcome::Running);
        e.on_frame(46);
        assert_eq!(
            e.outcome(1.0),
            Outcome::Failed("planner: instruction names no object of the scene: piano".into())
        );
    }

    #[test]
    fn regression_a_planner_failure_waited_for_frames_a_lockstep_simulator_never_made() {
        let mut e = Episode::new(RULE);
        let mut s = status(0, AgentStatus::STATE_FAILED, &[]);
        s.message = "planner timed out".into();
        e.on_status(&s);
        assert_eq!(e.outcome(0.0), Outcome::Running);
        // Still frame 0: the simulator holds its start frame until an action comes.
        assert_eq!(
            e.outcome(RULE.wall_s + 0.1),
            Outcome::Failed("planner: planner timed out".into())
        );
    }
}
